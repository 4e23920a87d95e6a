"""The conventional single-coefficient model: F_rr = RRC Fz (ISO 28580 single point).

This is the paper's "conventional approach" at one operating point: the coefficient
measured at ISO 28580 conditions applies at every load and speed and ignores the wheel
alignment (no lateral force, no aligning moment). Alternatives with the same signature:
:mod:`mjroll.tyre.j2452` (speed and load), :mod:`mjroll.tyre.mf61` (MF6.1 moment),
:mod:`mjroll.tyre.ebm` (brush model with alignment).
"""

# ruff: noqa: PLR0124
# (hot path: x != x is the cheapest NaN test)

from __future__ import annotations

import numpy as np

from mjroll.errors import InputError
from mjroll.tyre.base import TyreModel, TyreResult, check_floats, check_inputs

#: Default coefficient: the EBM's value at ISO 28580 conditions (the EBM is calibrated to
#: it, see docs/ebm.md), so that "conventional" and "proposed" share one ISO figure.
DEFAULT_RRC = 0.0090


def constant_rolling_resistance(fz_N, speed_mps, rrc=DEFAULT_RRC):
    """Rolling resistance force and loss of a constant-coefficient tyre.

    Parameters
    ----------
    fz_N : array, vertical load [N]; Fz <= 0 gives 0
    speed_mps : array, rolling speed [m/s] (its magnitude is used)
    rrc : float, rolling resistance coefficient [-]

    Returns
    -------
    frr_N, loss_W : F_rr = rrc max(Fz, 0) [N]; P = F_rr |V| [W]

    Reference: ISO 28580:2018 (single-point drum measurement).
    """
    fz = np.maximum(np.asarray(fz_N, dtype=float), 0.0)
    frr = rrc * fz
    return frr, frr * np.abs(np.asarray(speed_mps, dtype=float))


class ConstantModel(TyreModel):
    name = "constant"

    def __init__(self, rrc: float = DEFAULT_RRC):
        rrc = float(rrc)
        if not (np.isfinite(rrc) and 0.0 <= rrc < 0.2):
            raise InputError(f"rrc must be in [0, 0.2), got {rrc}", source="rrc")
        self.rrc = rrc

    def evaluate(self, fz_N, speed_mps, slip_angle_rad=0.0, camber_rad=0.0) -> TyreResult:
        fz, v, _, _ = check_inputs(fz_N, speed_mps, slip_angle_rad, camber_rad)
        frr, loss = constant_rolling_resistance(fz, v, self.rrc)
        z = np.zeros_like(fz)
        rrc = np.where(fz > 0, self.rrc, 0.0)
        return TyreResult(frr, z, z.copy(), loss, rrc)

    def fast(self):
        rrc = self.rrc

        def fast_constant(fz_N, speed_mps, slip_angle_rad=0.0, camber_rad=0.0):
            if not (fz_N == fz_N and speed_mps == speed_mps):
                check_floats(fz_N, speed_mps, slip_angle_rad, camber_rad)
            if fz_N <= 0.0:
                return 0.0, 0.0, 0.0, 0.0
            frr = rrc * fz_N
            return frr, 0.0, 0.0, frr * (speed_mps if speed_mps >= 0.0 else -speed_mps)

        return fast_constant

    @property
    def rrc_iso(self) -> float:
        return self.rrc

    rrc_iso_N = rrc_iso

    def describe(self) -> dict:
        return {"model": self.name, "rrc": self.rrc}
