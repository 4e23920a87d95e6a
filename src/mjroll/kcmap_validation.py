"""The K&C-map vehicle (:mod:`mjroll.kcmap`) against the multibody car: the same run with
both, the figures that say how far apart they are, and the targets they are held to.

:func:`run_pair` drives one run kind (a cycle, a route, a rough route) with both models and
the same inputs; :func:`figures` measures the distance (rolling loss, drive work, toe,
wheel loads, path following) and the cost (wall and CPU time of each run and their ratio);
:data:`TARGETS` are the bounds of docs/kcmap.md. ``benchmarks/bench_kcmap.py`` runs the
three kinds of the documentation; the tests run short cuts of them with looser bounds.
"""

from __future__ import annotations

import math

import numpy as np

from mjroll.vehicle import CORNERS

#: the run kinds of the validation: what each drives, and the bounds the K&C-map vehicle
#: keeps to against the multibody car there (docs/kcmap.md)
TARGETS = {
    "ftp75": {"what": "FTP-75, static toe 0.2 deg and camber -1 deg on both axles",
              "rolling_loss_rel": 1e-3, "toe_rms_deg": 0.003, "wheel_load_rms_rel": 0.01},
    "rural": {"what": "the rural route (curves, grades, bank), its driver profile",
              "rolling_loss_rel": 5e-3, "lateral_offset_max_rel": 0.1},
    "iso-c": {"what": "the ISO 8608 class C example road (iso-c, 400 m) at a 50 km/h limit",
              "drive_work_rel": 1e-2},
}
#: the alignment of the FTP-75 case, rad
FTP_ALIGNMENT = {"toe_front_rad": math.radians(0.2), "toe_rear_rad": math.radians(0.2),
                 "camber_front_rad": math.radians(-1.0), "camber_rear_rad": math.radians(-1.0)}
MODELS = ("kcmap", "multibody")
#: the speed limit of the ISO class C case (the example road has no speed of its own), km/h
ISO_C_SPEED_LIMIT_KMH = 50.0


def run_pair(kind: str, *, cycle=None, vehicle=None, options=None, thermal=None,
             models=MODELS) -> dict:
    """Run kind ``kind`` (a key of :data:`TARGETS`, or ``"cycle"`` with ``cycle`` given)
    with each of ``models``; returns ``{model: RunResult}`` (the multibody run last, so
    the K&C-map run does not find its own kernels warm from the other's)."""
    from mjroll.road import prepare_route
    from mjroll.run import run_cycle, run_route

    out = {}
    for model in models:
        opts = dict(options or {})
        if kind in ("rural", "iso-c"):
            out[model] = run_route(prepare_route(kind), model, options=opts, vehicle=vehicle,
                                   thermal=thermal, speed_limit_kmh=ISO_C_SPEED_LIMIT_KMH
                                   if kind == "iso-c" else None)
        else:
            cyc = cycle if cycle is not None else "ftp75"
            al = FTP_ALIGNMENT if kind == "ftp75" or cycle is not None else None
            out[model] = run_cycle(cyc, model, vehicle=vehicle, alignment=al, options=opts,
                                   thermal=thermal)
    return out


def _rms(a) -> float:
    a = np.asarray(a, dtype=float)
    return float(np.sqrt(np.mean(a * a))) if a.size else 0.0


def figures(kc, mb, static_loads_N: dict | None = None) -> dict:
    """How far the K&C-map run ``kc`` is from the multibody run ``mb`` (two
    :class:`mjroll.run.RunResult` of the same inputs, on the same time grid): the relative
    differences of the rolling loss and the drive work; per wheel the RMS differences of the
    toe [deg] and of the wheel load (over its static load), the largest of the four; the
    path following of each; the cost of each run and their ratio."""
    a, b = kc.timeseries, mb.timeseries
    if len(a) != len(b) or not np.allclose(a["time_s"], b["time_s"]):
        raise ValueError("the two runs are not on one time grid")
    sa, sb = kc.summary, mb.summary
    if static_loads_N is None:
        from mjroll.vehicle import load_vehicle

        static_loads_N = load_vehicle(None).static_wheel_loads_N()
    toe = {c: _rms(a[f"toe_{c}_deg"] - b[f"toe_{c}_deg"]) for c in CORNERS}
    load = {c: _rms(a[f"fz_{c}_N"] - b[f"fz_{c}_N"]) / static_loads_N[c] for c in CORNERS}
    wa = sa["energy_audit_J"]["drive_work_J"]
    wb = sb["energy_audit_J"]["drive_work_J"]
    out = {
        "rolling_loss_J": {"kcmap": sa["rolling_loss_J"], "multibody": sb["rolling_loss_J"]},
        "rolling_loss_rel": sa["rolling_loss_J"] / sb["rolling_loss_J"] - 1.0,
        "drive_work_J": {"kcmap": wa, "multibody": wb},
        "drive_work_rel": wa / wb - 1.0 if wb else 0.0,
        "toe_rms_deg": max(toe.values()), "toe_rms_by_wheel_deg": toe,
        "wheel_load_rms_rel": max(load.values()), "wheel_load_rms_by_wheel_rel": load,
        "energy_residual_rel": {"kcmap": sa["energy_balance_residual_rel"],
                                "multibody": sb["energy_balance_residual_rel"]},
        "wall_time_s": {"kcmap": sa["wall_time_s"], "multibody": sb["wall_time_s"]},
        "cpu_time_s": {"kcmap": sa["cpu_time_s"], "multibody": sb["cpu_time_s"]},
        "speed_ratio_wall": sb["wall_time_s"] / sa["wall_time_s"],
        "speed_ratio_cpu": sb["cpu_time_s"] / sa["cpu_time_s"],
    }
    if "lateral_offset_max_m" in sa:
        out["lateral_offset_max_m"] = {"kcmap": sa["lateral_offset_max_m"],
                                       "multibody": sb["lateral_offset_max_m"]}
        out["lateral_offset_rms_m"] = {"kcmap": sa["lateral_offset_rms_m"],
                                       "multibody": sb["lateral_offset_rms_m"]}
        out["lateral_offset_max_rel"] = (sa["lateral_offset_max_m"]
                                         / sb["lateral_offset_max_m"] - 1.0)
    return out


def verdicts(kind: str, figs: dict) -> dict:
    """Each target of :data:`TARGETS` ``kind``: ``{name: (value, bound, met)}`` (a relative
    difference is met in magnitude; the path following when the K&C-map vehicle's largest
    lateral offset is at most the bound above the multibody car's)."""
    out = {}
    for name, bound in TARGETS[kind].items():
        if name == "what":
            continue
        value = figs[name]
        met = value <= bound if name == "lateral_offset_max_rel" else abs(value) <= bound
        out[name] = (value, bound, bool(met))
    return out
