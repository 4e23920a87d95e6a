"""The rolling-toe study: what the compliant suspension adds to the rolling loss, across the
production band of the rear axle's lateral force compliance steer.

A static toe-in and a negative camber make each tyre push inboard while the car rolls;
through the bushings that side force steers the wheels, so the car rolls with another toe
than the one set at rest (docs/findings.md, "The multibody SUV: compliant against rigid
suspension"). The rear axle's share of it scales with its lateral force compliance steer
(toe-in of a wheel per kN of inboard force at its contact patch, K&C rig,
:mod:`mjroll.multibody.kc`). :func:`compliance_study` measures it:

* the cases (:func:`study_cases`): the default car and variants of it whose rear lateral
  compliance steer spans the production band (0.01-0.05 deg/kN, docs/kc.md), set by the
  elastic elements that set it (:data:`CASE_ELEMENTS`), each measured on the K&C rig
  with every other K&C figure beside it (which moved, and how far);
* per case and cycle (NEDC, FTP-75, HWFET; :data:`CYCLES`): the compliant car and the
  rigid-joint car, static toe 0.2 deg and camber -1 deg on both axles, the EBM tyre in its
  operating condition (``thermal off``, as the conventional approach it is compared with);
  the rigid-joint car is the default car's rigid variant for every case (the cases differ
  only in rubber, which the rigid-joint car has none of; their rear coils, sized for each
  compliant car's wheel rate, differ from the default car's by less than 0.2 %);
* per case and cycle: the rear lateral compliance steer from the rig
  (``rear_lateral_steer_deg_per_kN``), the extra rear toe while rolling (the mean rear toe
  while moving, compliant minus rigid, ``rear_toe_extra_deg``) and
  ``rolling_toe_extra_loss_rel`` = compliant loss / rigid loss - 1.

``quick=True`` runs the cases on the NEDC alone (:data:`QUICK_CYCLES`). The runs go to
worker processes (:class:`mjroll.workers.WorkerPool`); the results do not depend on their
number or order.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field, replace

import numpy as np

STATIC_TOE_DEG = 0.2
STATIC_CAMBER_DEG = -1.0
CYCLES = ("nedc", "ftp75", "hwfet")
QUICK_CYCLES = ("nedc",)
MOVING_SPEED_MPS = 0.5   # "while rolling": the samples above this speed

# What sets the rear lateral compliance steer (docs/kc.md): the rear lower arm's two
# bushings along their axis (the arm's pivot axis runs 20 deg off the car's axis, so an
# inboard force at the ball joint slides the arm along it, forward and inboard, ahead of
# the toe link). The cases scale both axial rates by one factor, in the vehicle file's terms
# ([suspension.bushings.<axle>.<NAME>] keys); factor 1 is the default car.
CASE_ELEMENTS = (("rear", "LCA_F", "axial_N_per_m"), ("rear", "LCA_B", "axial_N_per_m"))
CASE_FACTORS = (0.75, 1.0, 1.3, 1.8)

# A K&C figure "moved" with the case when it changed by more than this share of the default
# car's value (and by more than the floor of FIGURE_FLOORS, for figures near zero).
MOVED_REL = 0.05
FIGURE_FLOORS = {"lateral_toe_in_opposed_deg_per_kN": 0.002, "traction_steer_toe_in_deg_per_kN":
                 0.002, "force_anti_brake_geometric_pct": 1.0}


@dataclass(frozen=True)
class Case:
    """One variant of the car: ``name``, the factor ``value`` on the elements of
    :data:`CASE_ELEMENTS`, their ``rates`` [N/m] and the vehicle."""

    name: str
    value: float
    rates: tuple
    vehicle: object = field(repr=False)
    default: bool = False


def study_cases(factors=CASE_FACTORS, vehicle=None) -> list[Case]:
    """The default car (``vehicle``, default the built-in SUV: factor 1, always among the
    cases) and one variant per other factor of :data:`CASE_ELEMENTS`' rates."""
    from mjroll.multibody import hardpoints as hp
    from mjroll.vehicle import _BUSHING_KEYS, load_vehicle

    base = load_vehicle(vehicle)
    current = dict(((a, n, k), v) for a, n, k, v in base.suspension.bushings)
    rates0 = [current.get((a, n, k), getattr(hp.BUSHINGS[a][n], _BUSHING_KEYS[a][n][k]))
              for a, n, k in CASE_ELEMENTS]
    cases = []
    for f in sorted({float(x) for x in factors} | {1.0}):
        rates = tuple(f * r for r in rates0)
        label = (f"rear lower-arm bushings axial x{f:g} ("
                 + " / ".join(f"{r / 1e6:.3g}" for r in rates) + " kN/mm)")
        if f == 1.0:
            cases.append(Case(label + ", default", f, rates, base, default=True))
            continue
        b = dict(current)
        for key, r in zip(CASE_ELEMENTS, rates):
            b[key] = r
        susp = replace(base.suspension, bushings=tuple(
            (a, n, k, x) for (a, n, k), x in sorted(b.items())))
        cases.append(Case(label, f, rates, replace(base, suspension=susp)))
    return cases


# --- the tasks (run in worker processes: top-level functions of plain arguments) ------------
def rig_task(vehicle, full: bool = True) -> dict:
    """The K&C rig's figures of ``vehicle``'s compliant suspension (report units, per
    axle): every test (``full``) or the lateral force compliance steer alone."""
    from mjroll.multibody import kc

    if not full:
        f = kc.lateral_steer_understeer_rad_per_N("compliant", vehicle.suspension.overrides())
        return {a: {"lateral_steer_understeer_deg_per_kN": math.degrees(v) * 1e3}
                for a, v in f.items()}
    res = kc.run_tests("compliant", vehicle.suspension.overrides(), vehicle.driven_axle,
                       vehicle.suspension.steering_ratio)
    return kc.human_figures(res["figures"])


def run_task(cycle, vehicle, suspension: str, model: str = "multibody") -> dict:
    """One run of ``model`` (the multibody car or the K&C-map vehicle derived from it;
    static toe 0.2 deg, camber -1 deg, thermal off): the rolling loss and the mean toe of
    each axle while moving [deg]."""
    from mjroll.run import run_cycle
    from mjroll.vehicle import Alignment

    al = Alignment.from_deg(toe_front_deg=STATIC_TOE_DEG, toe_rear_deg=STATIC_TOE_DEG,
                            camber_front_deg=STATIC_CAMBER_DEG,
                            camber_rear_deg=STATIC_CAMBER_DEG)
    t0 = time.perf_counter()
    r = run_cycle(cycle, model, vehicle=vehicle, alignment=al,
                  options={"suspension": suspension}, thermal="off")
    ts, s = r.timeseries, r.summary
    moving = ts["speed_mps"].to_numpy() > MOVING_SPEED_MPS
    out = {"rolling_loss_J": s["rolling_loss_J"],
           "rolling_loss_conventional_J": s["rolling_loss_conventional_J"],
           "energy_balance_residual_rel": s["energy_balance_residual_rel"],
           # the K&C-map vehicle has no loop to close
           "loop_closure_max_m": s.get("loop_closure_max_m", 0.0),
           "wall_s": time.perf_counter() - t0}
    for axle, (left, right) in (("front", ("FL", "FR")), ("rear", ("RL", "RR"))):
        toe = 0.5 * (ts[f"toe_{left}_deg"].to_numpy() + ts[f"toe_{right}_deg"].to_numpy())
        out[f"{axle}_toe_mean_deg"] = float(np.mean(toe[moving]))
        # the inboard side force of a wheel (+y on the left wheel is outboard)
        fy = 0.5 * (-ts[f"lateral_force_{left}_N"].to_numpy()
                    + ts[f"lateral_force_{right}_N"].to_numpy())
        out[f"{axle}_inboard_force_mean_N"] = float(np.mean(fy[moving]))
    # the dynamic toe (relative to the body) and camber (to the road) of the left wheels,
    # minus the static setting, while moving: range and RMS (the right ones mirror them)
    for c in ("FL", "RL"):
        for q, static in (("toe", STATIC_TOE_DEG), ("camber", STATIC_CAMBER_DEG)):
            x = ts[f"{q}_{c}_deg"].to_numpy()[moving] - static
            out[f"{q}_{c}_range_deg"] = float(x.max() - x.min())
            out[f"{q}_{c}_rms_deg"] = float(np.sqrt(np.mean(x * x)))
    return out


def _task(kind: str, *args):
    """The workers' entry: ``("rig", vehicle)`` or ``("run", cycle, vehicle, suspension,
    model)``."""
    return rig_task(*args) if kind == "rig" else run_task(*args)


def _run_tasks(tasks: list[tuple], workers: int, progress=None, weights=None,
               model: str = "multibody") -> list:
    """Every task's result, in the order of ``tasks`` (in this process when ``workers`` is
    1 or less)."""
    from mjroll.errors import MjrollError

    weights = weights or [1.0] * len(tasks)
    total = float(sum(weights))
    done = 0.0
    results: list = [None] * len(tasks)
    if workers <= 1:
        for i, t in enumerate(tasks):
            results[i] = _task(*t)
            done += weights[i]
            if progress is not None:
                progress(done / total)
        return results
    from mjroll.workers import WorkerDied, WorkerPool

    # between results, a progress line every few seconds (the runs take minutes)
    tick = None if progress is None else (lambda: progress(done / total))
    with WorkerPool(min(workers, len(tasks)), init_args=((model,),)) as pool:
        try:
            for i, ok, value in pool.imap_unordered(_task, list(range(len(tasks))),
                                                    args=lambda i: tasks[i], tick=tick):
                if not ok:
                    if isinstance(value, MjrollError):
                        raise value
                    raise MjrollError(f"a run of the study failed: {value}")
                results[i] = value
                done += weights[i]
                if progress is not None:
                    progress(done / total)
        except WorkerDied as exc:
            raise MjrollError(f"the study's worker processes cannot start: {exc}") from None
    return results


def moved_figures(figures: dict, base: dict) -> dict:
    """The K&C figures (report units, per axle) that differ from ``base`` by more than
    :data:`MOVED_REL` of it (and the floor of :data:`FIGURE_FLOORS`): ``{"axle figure":
    [base, value]}``."""
    out = {}
    for axle in ("front", "rear"):
        for k, v0 in base[axle].items():
            v = figures[axle].get(k)
            if v is None:
                continue
            if abs(v - v0) > max(MOVED_REL * abs(v0), FIGURE_FLOORS.get(k, 0.0)):
                out[f"{axle} {k}"] = [v0, v]
    return out


def compliance_study(*, quick: bool = False, cycles=None, factors=None, vehicle=None,
                     workers: int | None = None, progress=None,
                     full_rig: bool = True, model: str = "multibody") -> dict:
    """Run the study (module docstring) and return its figures (JSON-ready).

    Parameters
    ----------
    quick : the NEDC alone (:data:`QUICK_CYCLES`) instead of :data:`CYCLES`.
    cycles : the cycles (built-in names or :class:`mjroll.cycles.Cycle`), overriding both.
    factors : the factors on :data:`CASE_ELEMENTS`' rates (:func:`study_cases`; None:
        :data:`CASE_FACTORS`).
    vehicle : the default car (TOML path, Vehicle or None: the built-in SUV).
    workers : local worker processes (None: one per CPU; 1: run in this process).
    progress : ``progress(fraction)`` over the whole study, or None.
    full_rig : every K&C test per case (and the figures that moved), or the lateral force
        compliance steer alone (a quicker check).
    model : the vehicle model that drives the cycles: ``"multibody"`` or ``"kcmap"`` (the
        K&C-map vehicle, its maps derived from each case's compliant and rigid-joint car).

    Returns ``{"cases": [...], "rows": [...], "band": {...}, ...}``: per case its rig
    figures and the figures that moved; per case and cycle a row with
    ``rear_lateral_steer_deg_per_kN``, ``rear_toe_extra_deg`` and
    ``rolling_toe_extra_loss_rel``; per cycle the band the finding spans.
    """
    from mjroll.run import resolve_cycle

    cases = study_cases(CASE_FACTORS if factors is None else factors, vehicle)
    cyc_list = [resolve_cycle(c) for c in (cycles or (QUICK_CYCLES if quick else CYCLES))]
    base = next(c for c in cases if c.default)
    tasks, weights = [], []
    for case in cases:
        tasks.append(("rig", case.vehicle, full_rig))
        weights.append(60.0 if full_rig else 10.0)   # as many seconds of a cycle
    for cyc in cyc_list:
        dur = float(cyc.duration_s)
        tasks.append(("run", cyc, base.vehicle, "rigid", model))
        weights.append(dur)
        for case in cases:
            tasks.append(("run", cyc, case.vehicle, "compliant", model))
            weights.append(dur)
    # the long runs first, so that the workers finish together
    order = sorted(range(len(tasks)), key=lambda i: -weights[i])
    n = workers if workers is not None else (os.cpu_count() or 1)
    if model == "kcmap" and n > 1:
        from mjroll.kcmap.sim import kernel_warmup
        from mjroll.sweep import prebuild_suspensions

        warm = kernel_warmup()     # once here, not in every worker at once
        if warm is not None:
            warm.wait()
        prebuild_suspensions([(t[2], t[3]) for t in tasks if t[0] == "run"], n)
    res_sorted = _run_tasks([tasks[i] for i in order], n, progress,
                            [weights[i] for i in order], model)
    results = [None] * len(tasks)
    for i, r in zip(order, res_sorted):
        results[i] = r
    rigs = results[:len(cases)]
    runs = iter(results[len(cases):])
    base_rig = rigs[cases.index(base)]
    out_cases = []
    for case, rig in zip(cases, rigs):
        out_cases.append({
            "case": case.name, "default": case.default, "factor": case.value,
            "rates_N_per_m": {f"{a} {n} {k}": r for (a, n, k), r in
                              zip(CASE_ELEMENTS, case.rates)},
            "rear_lateral_steer_deg_per_kN": rig["rear"]["lateral_steer_understeer_deg_per_kN"],
            "rig": rig, "moved": moved_figures(rig, base_rig) if full_rig else None})
    rows = []
    for cyc in cyc_list:
        rigid = next(runs)
        for case, c in zip(cases, out_cases):
            comp = next(runs)
            rows.append({
                "case": case.name, "cycle": cyc.name, "default": case.default,
                "factor": case.value,
                "rear_lateral_steer_deg_per_kN": c["rear_lateral_steer_deg_per_kN"],
                "rear_toe_extra_deg": comp["rear_toe_mean_deg"] - rigid["rear_toe_mean_deg"],
                "front_toe_extra_deg": comp["front_toe_mean_deg"] - rigid["front_toe_mean_deg"],
                "rear_toe_mean_compliant_deg": comp["rear_toe_mean_deg"],
                "rear_toe_mean_rigid_deg": rigid["rear_toe_mean_deg"],
                "rear_inboard_force_mean_N": comp["rear_inboard_force_mean_N"],
                "rolling_loss_compliant_kJ": comp["rolling_loss_J"] / 1e3,
                "rolling_loss_rigid_kJ": rigid["rolling_loss_J"] / 1e3,
                "rolling_toe_extra_loss_rel": (comp["rolling_loss_J"] / rigid["rolling_loss_J"]
                                               - 1.0),
                "vs_conventional_compliant_rel": (comp["rolling_loss_J"]
                                                  / comp["rolling_loss_conventional_J"] - 1.0),
                "vs_conventional_rigid_rel": (rigid["rolling_loss_J"]
                                              / rigid["rolling_loss_conventional_J"] - 1.0),
                "energy_residual_rel": comp["energy_balance_residual_rel"],
                "loop_closure_max_mm": comp["loop_closure_max_m"] * 1e3,
                **{f"{k}_{name}": run[k] for name, run in (("compliant", comp),
                                                           ("rigid", rigid))
                   for k in run if k.endswith(("_range_deg", "_rms_deg"))},
            })
    band = {}
    for cyc in cyc_list:
        rs = [r for r in rows if r["cycle"] == cyc.name]
        x = np.array([r["rear_lateral_steer_deg_per_kN"] for r in rs])
        y = np.array([r["rolling_toe_extra_loss_rel"] for r in rs])
        slope, icpt = np.polyfit(x, y, 1) if len(rs) > 1 else (math.nan, math.nan)
        band[cyc.name] = {
            "rear_lateral_steer_deg_per_kN": [float(x.min()), float(x.max())],
            "rolling_toe_extra_loss_rel": [float(y.min()), float(y.max())],
            "default": next(r["rolling_toe_extra_loss_rel"] for r in rs if r["default"]),
            "slope_rel_per_deg_per_kN": float(slope), "at_zero_rel": float(icpt)}
    return {
        "study": "rolling toe: compliant against rigid-joint suspension",
        "model": model,
        "static_alignment_deg": {"toe": STATIC_TOE_DEG, "camber": STATIC_CAMBER_DEG,
                                 "axles": "both"},
        "tyre": "vehicle's (EBM), thermal off (operating condition)",
        "quick": bool(quick), "cycles": [c.name for c in cyc_list],
        "cycle_durations_s": {c.name: float(c.duration_s) for c in cyc_list},
        "elements": [f"{a} {n} {k}" for a, n, k in CASE_ELEMENTS],
        "conventions": "toe-in +; rear_lateral_steer_deg_per_kN: rear axle's lateral force "
                       "compliance steer (parallel test, understeer +, K&C rig); "
                       "rear_toe_extra_deg: mean rear toe while moving (> 0.5 m/s), "
                       "compliant minus rigid-joint car; rolling_toe_extra_loss_rel: "
                       "compliant / rigid-joint rolling loss - 1",
        "cases": out_cases, "rows": rows, "band": band,
    }


# --- outputs -------------------------------------------------------------------------------
PRODUCTION_BAND_DEG_PER_KN = (0.01, 0.05)   # docs/kc.md: rear lateral force compliance steer


def study_frame(result: dict):
    """The study's table: one row per case and cycle."""
    import pandas as pd

    return pd.DataFrame(result["rows"])


def study_figure(result: dict):
    """The finding against the rear lateral compliance steer: the extra rolling loss of the
    compliant car (left) and the extra rear toe it rolls with (right), per cycle."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True)
    lo, hi = PRODUCTION_BAND_DEG_PER_KN
    for ax in (ax1, ax2):
        ax.axvspan(lo, hi, color="0.92", zorder=0,
                   label=f"production band {lo:g}-{hi:g} deg/kN")
    for i, cyc in enumerate(result["cycles"]):
        rs = sorted((r for r in result["rows"] if r["cycle"] == cyc),
                    key=lambda r: r["rear_lateral_steer_deg_per_kN"])
        x = [r["rear_lateral_steer_deg_per_kN"] for r in rs]
        color = f"C{i}"
        ax1.plot(x, [100 * r["rolling_toe_extra_loss_rel"] for r in rs], "o-", color=color,
                 label=cyc.upper())
        ax2.plot(x, [r["rear_toe_extra_deg"] for r in rs], "o-", color=color,
                 label=cyc.upper())
        d = next(r for r in rs if r["default"])
        for ax, y in ((ax1, 100 * d["rolling_toe_extra_loss_rel"]), (ax2, d["rear_toe_extra_deg"])):
            ax.plot([d["rear_lateral_steer_deg_per_kN"]], [y], "s", ms=10, mfc="none",
                    color=color, label="the default car" if i == 0 else None)
    ax1.set_ylabel("rolling loss, compliant / rigid-joint car - 1 [%]")
    ax1.set_title("extra rolling loss from the rolling toe")
    ax2.set_ylabel("mean rear toe-in while rolling, compliant - rigid [deg]")
    ax2.set_title("extra rear toe-in while rolling")
    ys = {ax1: [100 * r["rolling_toe_extra_loss_rel"] for r in result["rows"]],
          ax2: [r["rear_toe_extra_deg"] for r in result["rows"]]}
    xmax = max([hi] + [r["rear_lateral_steer_deg_per_kN"] for r in result["rows"]])
    for ax in (ax1, ax2):
        ax.set_xlabel("rear lateral force compliance steer (K&C rig, understeer +) [deg/kN]")
        ax.grid(alpha=0.3)
        ax.set_xlim(0.0, 1.1 * xmax)
        ax.set_ylim(min(0.0, 1.2 * min(ys[ax])), 1.3 * max(max(ys[ax]), 1e-9))
    # one legend for both panels, below them: the band spans most of each axes' width
    handles, labels = ax1.get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="outside lower center", ncol=len(labels))
    al = result["static_alignment_deg"]
    who = ("the K&C-map vehicle of the compliant SUV" if result.get("model") == "kcmap"
           else "the compliant SUV")
    fig.suptitle(f"Rolling toe of {who}: static toe {al['toe']:g} deg, camber "
                 f"{al['camber']:g} deg (both axles), EBM tyre in its operating condition")
    return fig


def write_compliance_study(result: dict, out_dir) -> list:
    """``compliance.csv``, ``compliance.png`` and ``summary.json`` into ``out_dir`` (each
    atomically; inside :func:`mjroll.output.transaction` they appear together)."""
    from mjroll.output import write_table_figure_summary

    return write_table_figure_summary(out_dir, "compliance", study_frame(result),
                                      study_figure(result), result)
