"""Common pieces of the tyre models: the result type, input checks, the model base class.

Every model maps arrays (broadcast together) of vertical load ``fz_N`` [N], speed
``speed_mps`` [m/s], slip angle ``slip_angle_rad`` [rad] and camber ``camber_rad`` [rad] to a
:class:`TyreResult`. Sign conventions (tyre frame, x along the wheel heading, y left, z up):
``slip_angle_rad > 0`` when the heading points to the left of the travel direction (then
F_y > 0); ``camber_rad > 0`` when the wheel's top leans to +y (camber thrust to +y).
A wheel off the ground (Fz <= 0) gives zeros; standstill gives zero loss; NaN raises.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from mjroll.errors import InputError

#: Tyre 235/75 R15 of the paper (Table 5): unloaded radius 0.1905 m rim + 0.75 x 0.235 m.
UNLOADED_RADIUS_M = 0.367
SECTION_WIDTH_M = 0.235
#: Radial (vertical) stiffness of the whole tyre, the vehicle models' radial spring: chosen,
#: typical of a 235/75 R15 light-truck tyre at nominal pressure (200-300 kN/m). The paper's
#: 1117 kN/m is a brush-model parameter, not a whole-tyre radial stiffness (docs/ebm.md,
#: "Reading Table 5"; docs/references.md).
VERTICAL_STIFFNESS_NPM = 250e3
VERTICAL_DAMPING_NSPM = 300.0  # chosen, small (a tyre's own damping)
#: ISO 28580 test conditions for this size: load index 105 (925 kg, standard load tyre),
#: 80 % of it, 80 km/h, 210 kPa (standard pressure).
LOAD_INDEX_KG = 925.0
ISO_LOAD_N = 0.8 * LOAD_INDEX_KG * 9.81
ISO_SPEED_MPS = 80.0 / 3.6
ISO_PRESSURE_PA = 210e3
#: The paper's vehicle: static wheel loads front / rear (vehicle.md).
STATIC_LOAD_FRONT_N = 5043.0
STATIC_LOAD_REAR_N = 4453.0


@dataclass
class TyreResult:
    """Steady-state tyre outputs (arrays broadcast from the inputs).

    rolling_resistance_N: force opposing the rolling, >= 0 [N]
    lateral_force_N: road force on the tyre along the tyre's y axis [N]
    aligning_moment_Nm: moment about the tyre's z axis [N m]
    loss_power_W: dissipated power, >= 0 [W]
    rrc: rolling-loss coefficient, loss_power / (Fz V) (alignment losses included) [-]
    loss_breakdown_W: power by mechanism (name -> array), or None
    contact_half_length_m: half-length of the contact patch, or None
    """

    rolling_resistance_N: np.ndarray
    lateral_force_N: np.ndarray
    aligning_moment_Nm: np.ndarray
    loss_power_W: np.ndarray
    rrc: np.ndarray
    loss_breakdown_W: dict[str, np.ndarray] | None = None
    contact_half_length_m: np.ndarray | None = None
    extra: dict[str, np.ndarray] = field(default_factory=dict)


def check_inputs(fz_N, speed_mps, slip_angle_rad=0.0, camber_rad=0.0):
    """Broadcast the four inputs to float arrays; NaN/inf raise :class:`InputError`."""
    names = ("fz_N", "speed_mps", "slip_angle_rad", "camber_rad")
    try:
        arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in
                                       (fz_N, speed_mps, slip_angle_rad, camber_rad)))
    except ValueError as exc:
        raise InputError(f"tyre inputs do not broadcast together ({exc})") from None
    out = []
    for name, arr in zip(names, arrays):
        if not np.all(np.isfinite(arr)):
            raise InputError("not a finite number (NaN or inf)", source=name)
        out.append(np.array(arr, dtype=float))
    return out


def check_floats(fz_N, speed_mps, slip_angle_rad, camber_rad):
    """Scalar version of :func:`check_inputs` for the fast paths (raises ValueError on NaN)."""
    if not (math.isfinite(fz_N) and math.isfinite(speed_mps) and math.isfinite(slip_angle_rad)
            and math.isfinite(camber_rad)):
        raise InputError(
            f"tyre input not finite: fz_N={fz_N}, speed_mps={speed_mps}, "
            f"slip_angle_rad={slip_angle_rad}, camber_rad={camber_rad}")


def rrc_from(loss_W, fz_N, speed_mps, frr_N):
    """loss / (Fz V) where V > 0; F_rr / Fz at standstill; 0 for a lifted wheel."""
    v = np.abs(speed_mps)
    with np.errstate(divide="ignore", invalid="ignore"):
        rrc = np.where(v > 0, loss_W / (fz_N * v), frr_N / fz_N)
    return np.where(fz_N > 0, rrc, 0.0)


FastFn = Callable[[float, float, float, float], tuple[float, float, float, float]]


#: Pressure exponent of the rolling resistance, F_rr ~ p^beta, for a model that has no
#: pressure input of its own: -0.4, the typical exponent of SAE J2452 fits (Grover, SAE
#: 980251, 1998), which the shipped MF6.1 file's QSY8 carries too. Used by the
#: thermal model (mjroll.tyre.thermal) to turn the inflation pressure into a multiplier.
DEFAULT_PRESSURE_EXPONENT = -0.4


class TyreModel:
    """Base class: subclasses implement :meth:`evaluate` and :meth:`fast`."""

    name = "base"
    has_contact_mechanics = False
    #: beta in F_rr ~ p^beta (the model's own where it has one, see DEFAULT_PRESSURE_EXPONENT)
    pressure_exponent = DEFAULT_PRESSURE_EXPONENT

    def evaluate(self, fz_N, speed_mps, slip_angle_rad=0.0, camber_rad=0.0) -> TyreResult:
        raise NotImplementedError

    def evaluate_fast(self, fz_N, speed_mps, slip_angle_rad=0.0, camber_rad=0.0) -> TyreResult:
        """Vectorised evaluation for long time series (same as :meth:`evaluate` unless a
        model has a slow full form; the EBM uses its precomputed table here)."""
        return self.evaluate(fz_N, speed_mps, slip_angle_rad, camber_rad)

    def fast(self) -> FastFn:
        """Plain-float function ``(fz_N, speed_mps, slip_angle_rad, camber_rad) ->
        (frr_N, fy_N, mz_Nm, loss_W)`` for per-step use (<= 5 us a call)."""
        raise NotImplementedError

    @property
    def rrc_iso(self) -> float:
        """Rolling-loss coefficient at ISO 28580 conditions (80 km/h, 80 % of the
        load-index load, zero alignment) [-]."""
        res = self.evaluate(ISO_LOAD_N, ISO_SPEED_MPS, 0.0, 0.0)
        return float(res.rrc)

    # The interface note spells it ``rrc_iso_N``; it is the same dimensionless coefficient.
    rrc_iso_N = rrc_iso

    def describe(self) -> dict:
        """Parameters of the model (for summaries, JSON-serialisable)."""
        return {"model": self.name}


def zeros_result(shape, with_breakdown: tuple[str, ...] | None = None,
                 with_contact: bool = False) -> TyreResult:
    z = np.zeros(shape)
    return TyreResult(
        z.copy(), z.copy(), z.copy(), z.copy(), z.copy(),
        {k: z.copy() for k in with_breakdown} if with_breakdown else None,
        z.copy() if with_contact else None,
    )


def evaluate_tyre(tyre, fz_N, speed_mps, slip_angle_rad, camber_rad, exact: bool = False):
    """Vectorised tyre evaluation for long series: the model's ``evaluate_fast`` (the EBM's
    precomputed table, within 0.5 % of the full model) unless ``exact``."""
    fn = tyre.evaluate if exact else getattr(tyre, "evaluate_fast", tyre.evaluate)
    return fn(fz_N, speed_mps, slip_angle_rad, camber_rad)
