"""EBM: a reconstruction of the Extended Brush tyre Model (Davari et al. 2017) from brush theory.

The model's equations, parameters and marching solver live in :mod:`mjroll.tyre.ebm_solver`
(documented equation by equation in ``docs/ebm.md``; its names are importable from here too);
this module is the tyre model built on them, :class:`EBMModel`, with its calibration.

The marching solver is the reference ("full") model; it costs about 1 ms per point, so
:meth:`EBMModel.evaluate_fast` and :meth:`EBMModel.fast` use a table built from it
(:mod:`mjroll.tyre.fast`). Alternatives with the same interface: ``constant``, ``j2452``,
``mf61``.
"""

from __future__ import annotations

from dataclasses import asdict

from mjroll.errors import InputError
from mjroll.tyre.base import (
    ISO_LOAD_N,
    ISO_SPEED_MPS,
    TyreModel,
    TyreResult,
    check_inputs,
    rrc_from,
)
from mjroll.tyre.ebm_solver import (  # noqa: F401  (the solver's names, importable from here)
    BREAKDOWN,
    CONTACT_LENGTH_REF_M,
    CORNERING_COEFF_REF_PER_DEG,
    TABLE5_CY_NS_PER_M2,
    TABLE5_CZ_NS_PER_M2,
    TABLE5_KY_N_PER_M2,
    TABLE5_KZ_N_PER_M2,
    TREAD_WIDTH_M,
    EBMParams,
    centre_deflection_m,
    ebm_forces,
    line_offsets_m,
)
from mjroll.tyre.fast import EBMTable

class EBMModel(TyreModel):
    """The reconstructed Extended Brush tyre Model (see module docstring, docs/ebm.md)."""

    name = "ebm"
    has_contact_mechanics = True
    #: evaluate_fast (the table) is mirror-symmetric exactly: the loss and F_rr are even and
    #: F_y, M_z odd in (alpha, gamma), since the table stores alpha >= 0 and flips the signs
    #: (mjroll.tyre.fast); the half-car uses it to evaluate one wheel of a mirrored pair
    mirror_symmetric_fast = True

    def __init__(self, **params):
        try:
            self.params = EBMParams(**params)
        except TypeError as exc:
            raise InputError(f"unknown EBM parameter ({exc})", source="ebm") from None
        self.params.validate()
        self.eta_ref = (self.params.eta_ref if self.params.eta_ref is not None
                        else self._calibrate())
        self._table = None

    def _calibrate(self) -> float:
        """eta_ref such that RRC(ISO load, 80 km/h, 0, 0) = rrc_iso_target (secant; RRC is
        affine in eta_ref up to the tiny clipped zone)."""
        def rrc(eta):
            r = ebm_forces(ISO_LOAD_N, ISO_SPEED_MPS, 0.0, 0.0, self.params, eta)
            return float(r["loss_W"] / (ISO_LOAD_N * ISO_SPEED_MPS))

        target = self.params.rrc_iso_target
        e0, e1 = 0.0, 0.05
        r0, r1 = rrc(e0), rrc(e1)
        if r0 >= target:
            raise InputError(
                f"viscous loss alone gives RRC {r0:.4f} >= target {target:.4f} at ISO conditions",
                source="ebm.rrc_iso_target")
        for _ in range(6):
            e2 = e1 + (target - r1) * (e1 - e0) / (r1 - r0)
            e0, r0, e1, r1 = e1, r1, e2, rrc(e2)
            if abs(r1 - target) < 1e-9:
                break
        self._rrc_iso = r1       # the full solver at ISO conditions with this eta_ref
        return float(e1)

    @property
    def rrc_iso(self) -> float:
        """Rolling-loss coefficient at ISO 28580 conditions (the calibration's last solve,
        else one full solve, kept) [-]."""
        if getattr(self, "_rrc_iso", None) is None:
            self._rrc_iso = TyreModel.rrc_iso.fget(self)
        return self._rrc_iso

    rrc_iso_N = rrc_iso

    def evaluate(self, fz_N, speed_mps, slip_angle_rad=0.0, camber_rad=0.0) -> TyreResult:
        """Full marching solver (about 1 ms per point; see :meth:`evaluate_fast`)."""
        fz, v, a, g = check_inputs(fz_N, speed_mps, slip_angle_rad, camber_rad)
        r = ebm_forces(fz, v, a, g, self.params, self.eta_ref)
        loss = r["loss_W"]
        res = TyreResult(
            rolling_resistance_N=r["frr_N"], lateral_force_N=r["fy_N"],
            aligning_moment_Nm=r["mz_Nm"], loss_power_W=loss,
            rrc=rrc_from(loss, fz, v, r["frr_N"]),
            loss_breakdown_W={k: r[k] for k in BREAKDOWN},
            contact_half_length_m=r["half_length_m"],
            extra={"deflection_m": r["deflection_m"], "power_in_W": r["power_in_W"],
                   "fz_check_N": r["fz_check_N"]},
        )
        return res

    def table(self):
        if self._table is None:
            self._table = EBMTable.build(self)
        return self._table

    def evaluate_fast(self, fz_N, speed_mps, slip_angle_rad=0.0, camber_rad=0.0) -> TyreResult:
        """Vectorised table evaluation (for long time series; agrees with
        :meth:`evaluate` within 0.5 % of the loss over the operating range)."""
        return self.table().evaluate(fz_N, speed_mps, slip_angle_rad, camber_rad)

    def fast(self):
        return self.table().fast()

    def describe(self) -> dict:
        d = {"model": self.name, **asdict(self.params)}
        d["eta_ref"] = self.eta_ref
        return d
