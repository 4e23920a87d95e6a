"""``mjroll paper``: the paper's figures regenerated, and its findings checked (REPORT.md).

Runs the paper's study (Davari, Jerrelind, Stensson Trigell 2017) as a sweep
(:mod:`mjroll.sweep`): NEDC, FTP-75 and HWFET, toe 0/0.25/0.5 deg x camber 0/-0.5/-1 deg on
both axles, with every vehicle model of the pair (half-car, multibody) that ``mjroll.run``
registers, and the vehicle's tyre model (the EBM reconstruction), the tyres in their
operating condition as the paper assumes; and a cold-start study (NEDC, FTP-75, HWFET, WLTC,
US06 from a soak at 23, 14 and -7 degC, :func:`cold_start_specs`, ``cold_start.csv``). ``quick`` reduces the grid
to toe 0/0.5 x camber 0/-1 and the ambients to 23 and -7 degC, and the multibody model to
what its findings need (:data:`QUICK_MULTIBODY_GRID_CYCLES`, :data:`QUICK_MULTIBODY_COLD_CYCLES`).
Then it draws the figures mjroll models and writes ``REPORT.md``:
each finding of the paper (listed in ``docs/references.md``) beside this
project's number for each model, the criterion used, and whether it holds.

Every number in the report is computed here from the sweep's results; the paper's own
numbers (7 %, 12 %) are the only constants, quoted as the paper states them.
"""

from __future__ import annotations

import dataclasses
import itertools
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from mjroll import sweep
from mjroll.figures import DYNAMIC_ALIGNMENT_MODELS
from mjroll.resources import package_version

PAPER_CYCLES = ("nedc", "ftp75", "hwfet")
PAPER_MODELS = ("halfcar", "multibody")
FULL_TOE_DEG = (0.0, 0.25, 0.5)
FULL_CAMBER_DEG = (0.0, -0.5, -1.0)
QUICK_TOE_DEG = (0.0, 0.5)
QUICK_CAMBER_DEG = (0.0, -1.0)
# ``quick`` keeps every finding for both models; the multibody model (whose run costs about
# 300 times a half-car run's) does on it what the findings need: the alignment-free run of
# every cycle (the cycle ordering, the figures of each cycle, the load transfer of the
# cold-start table), the alignment grid on NEDC (toe against camber, Fig. 14, the largest
# difference) and the cold starts on FTP-75 (its bags and the warm-up figure). The half-car
# runs the whole quick grid.
QUICK_MULTIBODY_GRID_CYCLES = ("nedc",)
QUICK_MULTIBODY_COLD_CYCLES = ("ftp75",)
# ... from a soak at the cycle's regulatory temperature only (23 degC; the half-car runs
# both quick ambients): a multibody FTP-75 is the quick report's longest run
QUICK_MULTIBODY_COLD_AMBIENTS_C = (23.0,)

#: wall seconds of drawing the figures and writing the report after the runs, both models
#: (``--quick``: 46 files, 34 s after the last run at load average 6 on 2 cores, from the
#: progress lines of ``mjroll paper --quick``; the whole study draws about as many): part of
#: the duration ``mjroll paper`` states before it starts
FIGURES_S = 30.0

# The paper's figures (abstract, Sec. 4, conclusions) that the report checks against.
PAPER_MAX_DIFF_REL = 0.07            # "up to 7 % difference ... proposed vs conventional"
PAPER_LOAD_SENSITIVITY_REL = 0.12    # "a maximum difference of about 12 % in rolling resistance"
# A finding "holds" numerically when this project's number is within this factor of the
# paper's: the EBM is a reconstruction, so the same magnitude is what can be asked for.
MAGNITUDE_FACTOR = 2.0


# ---------------------------------------------------------------------------------------
# The study
# ---------------------------------------------------------------------------------------

def paper_specs(models: list[str], quick: bool = False) -> list[sweep.RunSpec]:
    """The paper's grid for ``models``, with the tyres in their operating condition (the
    paper's assumption: ``thermal="off"``); the alignment-free runs keep their time series
    (Figs. 3, 8-12 are drawn from them)."""
    toe = QUICK_TOE_DEG if quick else FULL_TOE_DEG
    camber = QUICK_CAMBER_DEG if quick else FULL_CAMBER_DEG
    specs = sweep.expand_grid(list(PAPER_CYCLES), models, list(toe), list(camber),
                              thermal=["off"])
    if quick:
        specs = [s for s in specs if s.model != "multibody" or s.is_reference
                 or _cycle_key(s.cycle) in QUICK_MULTIBODY_GRID_CYCLES]
    return [dataclasses.replace(s, keep_timeseries=True) if s.is_reference else s
            for s in specs]


# The cold-start study: the type-approval cycles from a soak at the WLTP's 23 degC,
# its 14 degC (ATCT) and the -7 degC tests, zero alignment. Each run reports its own cold
# start and, as counterfactuals, the warm start and the thermal-off (paper) loss.
COLD_CYCLES = ("nedc", "ftp75", "hwfet", "wltc3b", "us06")
COLD_AMBIENTS_C = (23.0, 14.0, -7.0)
QUICK_COLD_AMBIENTS_C = (23.0, -7.0)


def cold_start_specs(models: list[str], quick: bool = False) -> list[sweep.RunSpec]:
    """The cold-start grid; the FTP-75 runs keep their time series (the warm-up figure)."""
    amb = QUICK_COLD_AMBIENTS_C if quick else COLD_AMBIENTS_C
    specs = sweep.expand_grid(list(COLD_CYCLES), models, [0.0], [0.0], thermal=["cold"],
                              ambient_c=list(amb))
    if quick:
        specs = [s for s in specs if s.model != "multibody"
                 or (_cycle_key(s.cycle) in QUICK_MULTIBODY_COLD_CYCLES
                     and s.ambient_c in QUICK_MULTIBODY_COLD_AMBIENTS_C)]
    return [dataclasses.replace(s, keep_timeseries=True) if s.cycle == "ftp75" else s
            for s in specs]


def cold_start_table(results: pd.DataFrame, models: list[str]) -> pd.DataFrame:
    """One row per cold-start run: the penalties against the warm start, thermal off and
    the conventional approach, the split by cause, FTP-75 bag by bag; and, from the paper
    grid (thermal off), the same cycle's load-transfer effect (reference run against the
    conventional) and toe effect (largest toe alone against the reference)."""
    ok = results[results["status"] == "ok"]
    cold = ok[(ok["thermal"] == "cold") & np.isclose(ok["toe_front_deg"], 0.0)
              & np.isclose(ok["camber_front_deg"], 0.0)]
    off = ok[ok["thermal"] == "off"]
    rows = []
    for r in cold.itertuples():
        if r.model not in models:
            continue
        d = r._asdict()
        extra = d["rolling_loss_cold_J"] - d["rolling_loss_thermal_off_J"]
        row = {"model": r.model, "cycle": _cycle_key(r.cycle), "ambient_degC": r.ambient_degC,
               "cold_vs_warm_rel": d["cold_start_penalty_rel"],
               "cold_vs_thermal_off_rel": d["cold_vs_thermal_off_rel"],
               "warm_vs_thermal_off_rel": (d["rolling_loss_warm_J"]
                                           / d["rolling_loss_thermal_off_J"] - 1.0),
               "cold_vs_conventional_rel": d["cold_vs_conventional_rel"],
               "temperature_share": (d["cold_extra_by_cause_temperature_J"] / extra
                                     if extra else np.nan)}
        for bag in ("bag_1", "bag_2", "bag_3"):
            row[f"{bag}_cold_vs_warm_rel"] = d.get(f"cold_start_penalty_by_phase_{bag}_rel",
                                                   np.nan)
        same = off[(off["model"] == r.model) & (off["cycle"] == r.cycle)]
        ref = _at(same, 0.0, 0.0)
        row["load_transfer_rel"] = (float(ref["rolling_loss_rel_diff"].iloc[0])
                                    if len(ref) else np.nan)
        toes = sorted(t for t in same["toe_front_deg"].unique() if t > 0)
        if toes and len(ref):
            toe_run = _at(same, toes[-1], 0.0)
            row["toe_deg"] = toes[-1]
            row["toe_rel"] = (float(toe_run["rel_change_vs_reference"].iloc[0])
                              if len(toe_run) else np.nan)
        else:
            row["toe_deg"], row["toe_rel"] = np.nan, np.nan
        rows.append(row)
    table = pd.DataFrame(rows)
    if table.empty:
        return table
    order = {c: i for i, c in enumerate(COLD_CYCLES)}
    table["_o"] = table["cycle"].map(order)
    return (table.sort_values(["model", "_o", "ambient_degC"], ascending=[True, True, False])
            .drop(columns="_o").reset_index(drop=True))


def render_cold_start(table: pd.DataFrame, models: list[str]) -> list[str]:
    """The report's cold-start section (every number from ``table``)."""
    lines = ["## Tyre temperature: cold starts", "",
             ("The paper assumes tyres in their operating condition (constant pressure); the "
              "findings above keep that assumption (`thermal = off`). Type-approval tests "
              "start from a soak. Below, each cycle from a soak at the ambient shown (tyres "
              "inflated to 210 kPa at it), with the tyre thermal model (docs/thermal.md): the "
              "rolling loss against the same run warm-started (the ISO 28580 warm-up state), "
              "against the tyre model at its operating condition throughout (thermal off) "
              "and against the conventional approach; the share of the cold start's extra "
              "loss (over thermal off) due to the tyre temperature (the rest: the inflation "
              "pressure); for comparison, the paper's effects on the same cycle with thermal "
              "off: load transfer (reference run against conventional) and toe (the largest "
              "toe alone against the reference)."), "",
             ("Figures: `figures/cold_start_by_cause.png` (every cold-start run's difference "
              "from the conventional approach as a stacked bar: dynamic loads and alignment, "
              "tyre temperature, inflation pressure); for FTP-75 at each ambient the tyres' "
              "warm-up (`figures/cold_start_MODEL_ftp75_AMBIENTC.png`) and its loss by cause "
              "(`..._by_cause.png`)."), ""]
    if table.empty:
        return lines + ["No cold-start run finished.", ""]
    for m in models:
        t = table[table["model"] == m]
        if t.empty:
            continue
        lines += [f"**{m}**", "",
                  "| cycle | ambient | cold vs warm | cold vs thermal off | warm vs thermal off "
                  "| cold vs conventional | temperature share | load transfer | toe |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in t.itertuples():
            toe = (f"{_pct(r.toe_rel)} ({r.toe_deg:g} deg)" if np.isfinite(r.toe_rel)
                   else "n/a")
            lines.append(
                f"| {r.cycle} | {r.ambient_degC:g} degC | {_pct(r.cold_vs_warm_rel)} | "
                f"{_pct(r.cold_vs_thermal_off_rel)} | {_pct(r.warm_vs_thermal_off_rel)} | "
                f"{_pct(r.cold_vs_conventional_rel)} | {100 * r.temperature_share:.0f} % | "
                f"{_pct(r.load_transfer_rel)} | {toe} |")
        ftp = t[t["cycle"] == "ftp75"]
        if len(ftp):
            lines += ["", "FTP-75 bag by bag, cold against warm start: " + "; ".join(
                f"{r.ambient_degC:g} degC: bag 1 {_pct(r.bag_1_cold_vs_warm_rel)}, bag 2 "
                f"{_pct(r.bag_2_cold_vs_warm_rel)}, bag 3 {_pct(r.bag_3_cold_vs_warm_rel)}"
                for r in ftp.itertuples()) + " (the trace has no 10 min soak before bag 3).",
                ""]
        lines.append("")
    return lines


# ---------------------------------------------------------------------------------------
# How far the findings move: sensitivity studies (mjroll.sensitivity, docs/sensitivity.md)
# ---------------------------------------------------------------------------------------

SENSITIVITY_CYCLE = "nedc"
#: (label, model, method, samples, thermal mode, quick samples or None: not in --quick).
#: The paper's findings hold the tyres at their operating condition (thermal off): their
#: studies vary what acts then (the alignment, the body, the ISO coefficient); the cold-start
#: study the whole default table. --quick screens the half-car with Morris and keeps the ISO
#: coefficient at the vehicle's (each of its values is a tyre table of about 10 s to build,
#: once per machine), and leaves the multibody screening to the full report.
SENSITIVITY_STUDIES = (
    ("halfcar_thermal_off", "halfcar", "sobol", 64, "off", ("morris", 4)),
    ("halfcar_cold_start", "halfcar", "sobol", 32, "cold", ("morris", 4)),
    ("multibody_thermal_off", "multibody", "morris", 4, "off", None),
    # the K&C-map vehicle (--model kcmap) runs fast enough for the Sobol' indices the
    # multibody car can only be screened for
    ("kcmap_thermal_off", "kcmap", "sobol", 64, "off", None),
)
#: What acts with the thermal model off (the rest of the default table does not).
_THERMAL_OFF_KINDS = ("toe_", "camber_", "body.", "tyre.params.", "suspension.")


def sensitivity_studies(models: list[str], quick: bool = False) -> dict:
    """The report's sensitivity studies (:data:`SENSITIVITY_STUDIES`) of ``models``:
    label -> :class:`mjroll.sensitivity.Study`."""
    from mjroll import sensitivity as se

    out = {}
    for label, model, method, n, thermal, quick_as in SENSITIVITY_STUDIES:
        if model not in models or (quick and quick_as is None):
            continue
        if quick:
            method, n = quick_as
        params = se.default_table(model)
        if thermal == "off":
            params = [p for p in params if p.name.startswith(_THERMAL_OFF_KINDS)]
        if quick:
            params = [p for p in params if not p.quantum]
        out[label] = se.Study(method, model, params, samples=n, cycle=SENSITIVITY_CYCLE,
                              thermal={"mode": thermal})
    return out


#: The report's rows: (finding, study label, output).
SENSITIVITY_ROWS = (
    ("1. proposed vs conventional (thermal off)", "halfcar_thermal_off", "rolling_loss_rel_diff"),
    ("1. proposed vs conventional (thermal off)", "multibody_thermal_off",
     "rolling_loss_rel_diff"),
    ("4. toe effect (thermal off)", "halfcar_thermal_off", "toe_effect_rel"),
    ("4. toe effect (thermal off)", "multibody_thermal_off", "toe_effect_rel"),
    ("rolling loss (thermal off)", "halfcar_thermal_off", "rolling_loss_J"),
    ("rolling loss (thermal off)", "multibody_thermal_off", "rolling_loss_J"),
    ("1. proposed vs conventional (thermal off)", "kcmap_thermal_off", "rolling_loss_rel_diff"),
    ("4. toe effect (thermal off)", "kcmap_thermal_off", "toe_effect_rel"),
    ("rolling loss (thermal off)", "kcmap_thermal_off", "rolling_loss_J"),
    ("cold start against thermal off", "halfcar_cold_start", "cold_vs_thermal_off_rel"),
    ("cold start against warm start", "halfcar_cold_start", "cold_start_penalty_rel"),
    ("4. toe effect (cold start)", "halfcar_cold_start", "toe_effect_rel"),
    ("rolling loss (cold start)", "halfcar_cold_start", "rolling_loss_J"),
)


def sensitivity_rows(results: dict) -> list[dict]:
    """One row per (finding, study) of :data:`SENSITIVITY_ROWS` whose study ran: the band
    (5, 50, 95 %) and the two strongest drivers with their index."""
    from mjroll.sensitivity import OUTPUTS

    rows = []
    for finding, label, output in SENSITIVITY_ROWS:
        r = results.get(label)
        if r is None or r.failed or output not in r.outputs:
            continue
        st = r.study
        key = "ST" if st.method == "sobol" else "mu_star"
        by = {x["parameter"]: x for x in r.indices[output]}
        o = OUTPUTS[output]
        rows.append({
            "finding": finding, "study": label, "model": st.model, "method": st.method,
            "samples": st.samples, "output": output, "unit": o.shown_unit or o.unit,
            "scale": o.scale, **{k: r.outputs[output][k] for k in ("p5", "p50", "p95")},
            "drivers": [{"parameter": d, key: by[d][key]} for d in r.drivers[output]],
            "index": key})
    return rows


def render_sensitivity(rows: list[dict], studies: dict, quick: bool) -> list[str]:
    """The report's section on how far the findings move (every number from ``rows``)."""
    lines = ["## How far the findings move over the inputs' ranges", "",
             ("Each finding above is one number from one set of inputs. Below, the same "
              f"quantity over the default parameter table's ranges ({SENSITIVITY_CYCLE}, "
              "docs/sensitivity.md: production alignment windows, the vehicle's mass and CG "
              "from curb to loaded, the EU label's rolling-resistance classes, the "
              "regulatory ambient range, the cold inflation, the tyre's heat transfer, the "
              "rear bushing): its median and 5-95 % band, and its two strongest drivers by "
              "the total Sobol' index ST (a share of the variance) or Morris's mu* (the "
              "change over the parameter's range). With the tyres at their operating "
              "condition (thermal off, the paper's assumption) only the alignment, the body "
              "and the ISO coefficient act; the cold-start study varies the whole table.")]
    if quick:
        lines += ["", ("`--quick`: Morris screenings of the half-car (4 trajectories), the ISO "
                       "coefficient held at the vehicle's; the full report adds Sobol' "
                       "indices and the multibody screening.")]
    lines += ["", "| finding | model, study | median | 5-95 % | two strongest drivers |",
              "|---|---|---|---|---|"]
    for r in rows:
        k, u = r["scale"], r["unit"]
        drivers = ", ".join(f"`{d['parameter']}` ({r['index'].replace('_star', '*')} "
                            f"{d[r['index']] * (1 if r['index'] == 'ST' else k):.3g}"
                            f"{'' if r['index'] == 'ST' else ' ' + u})" for d in r["drivers"])
        n = "N" if r["method"] == "sobol" else "r"
        lines.append(f"| {r['finding']} | {r['model']}, {r['method']} ({n} = {r['samples']}) | "
                     f"{r['p50'] * k:.4g} {u} | {r['p5'] * k:.4g} .. {r['p95'] * k:.4g} {u} | "
                     f"{drivers or 'none varies it'} |")
    if not rows:
        lines.append("| (no study finished) | | | | |")
    lines += ["", "The studies' parameters: " + "; ".join(
        f"{label}: {', '.join(f'`{p.name}`' for p in st.params)}"
        for label, st in studies.items()) + ". Their runs, samples, indices and figures are in "
        "`sensitivity/`.", ""]
    return lines


def _cycle_dynamics(cycle: str) -> dict:
    """How dynamic a cycle is: RMS and mean |acceleration| while moving [m/s^2]."""
    from mjroll.cycles import load_cycle

    cyc = load_cycle(cycle)
    a = np.diff(cyc.speed_mps) / np.diff(cyc.time_s)
    moving = (cyc.speed_mps[1:] + cyc.speed_mps[:-1]) > 0
    a = a[moving]
    return {"accel_rms_mps2": float(np.sqrt(np.mean(a**2))),
            "accel_abs_mean_mps2": float(np.mean(np.abs(a)))}


# ---------------------------------------------------------------------------------------
# Findings (pure functions of the results table, so they are tested on their own)
# ---------------------------------------------------------------------------------------

@dataclasses.dataclass
class Verdict:
    """This project's number for one finding and one model, and whether the finding holds."""

    value: str                 # the number(s), as shown in the report
    holds: bool | None         # None: cannot be judged (runs missing)
    detail: str = ""           # the numbers behind the verdict

    def __post_init__(self):
        if self.holds is not None:
            self.holds = bool(self.holds)  # numpy bools are not JSON

    @property
    def word(self) -> str:
        return {True: "holds", False: "does not hold", None: "not available"}[self.holds]


def _judge(value: float, target: float, text: str, detail: str = "") -> Verdict:
    """A magnitude verdict; a NaN value (a summary key the runs lack) is not judged."""
    if value is None or not np.isfinite(value):
        return Verdict("n/a", None, "the finished runs lack this number (older records?)")
    ratio = f"; {abs(value) / target:.2f} x the paper's {100 * target:g} %"
    return Verdict(text + ratio, _within_magnitude(value, target), detail)


@dataclasses.dataclass
class Finding:
    key: str
    paper: str                 # the paper's statement
    criterion: str             # how this project judges it
    verdicts: dict[str, Verdict]
    why: str = ""              # explanation, written from the verdicts


def _ok(results: pd.DataFrame, model: str) -> pd.DataFrame:
    return results[(results["status"] == "ok") & (results["model"] == model)]


def _cycle_key(name: str) -> str:
    from mjroll.cycles import builtin_name

    return builtin_name(str(name)) or str(name).lower()


def _at(rows: pd.DataFrame, toe: float, camber: float) -> pd.DataFrame:
    return rows[np.isclose(rows["toe_front_deg"], toe) & np.isclose(rows["camber_front_deg"],
                                                                    camber)]


def _pct(x: float) -> str:
    """A relative number in per cent: two decimals, or two significant digits below 0.1 %."""
    if x is None or not np.isfinite(x):
        return "n/a"
    p = 100.0 * float(x)
    return f"{p:+.2f} %" if abs(p) >= 0.1 or p == 0 else f"{p:+.2g} %"


def _within_magnitude(x: float, target: float) -> bool:
    return target / MAGNITUDE_FACTOR <= abs(x) <= target * MAGNITUDE_FACTOR


def finding_max_difference(results: pd.DataFrame, models: list[str]) -> Finding:
    verdicts = {}
    for m in models:
        rows = _ok(results, m)
        if rows.empty:
            verdicts[m] = Verdict("n/a", None)
            continue
        d = rows["rolling_loss_rel_diff"].astype(float)
        i = d.abs().idxmax()
        best = rows.loc[i]
        per_cycle = ", ".join(f"{c}: {_pct(g['rolling_loss_rel_diff'].abs().max())}"
                              for c, g in rows.groupby("cycle", sort=False))
        verdicts[m] = _judge(
            float(d.loc[i]), PAPER_MAX_DIFF_REL,
            f"max {_pct(d.loc[i])} ({best['cycle']}, toe {best['toe_front_deg']:g} deg, "
            f"camber {best['camber_front_deg']:g} deg)",
            f"largest |difference| per cycle: {per_cycle}")
    return Finding(
        "max_difference",
        "Up to 7 % difference in the rolling loss between the proposed approach (dynamic "
        "loads + wheel alignment) and the conventional one (speed-only rolling resistance at "
        "static loads, zero alignment), depending on chassis settings and cycle.",
        f"largest |(proposed - conventional) / conventional| over the grid within a factor "
        f"{MAGNITUDE_FACTOR:g} of 7 %", verdicts)


def finding_load_sensitivity(results: pd.DataFrame, models: list[str]) -> Finding:
    col = "rolling_resistance_change_max_rel"
    verdicts = {}
    for m in models:
        rows = _ok(results, m)
        if rows.empty or col not in rows:
            verdicts[m] = Verdict("n/a", None)
            continue
        vals = rows[col].astype(float)
        peak = float(vals.max()) if vals.notna().all() else np.nan
        ref = _at(rows, 0.0, 0.0)
        ref_peak = float(ref[col].astype(float).max()) if len(ref) else np.nan
        verdicts[m] = _judge(
            peak, PAPER_LOAD_SENSITIVITY_REL,
            f"max {100 * peak:.1f} % over the grid ({100 * ref_peak:.1f} % without alignment)",
            "max over the axles and the moving samples of |F_r / F_r,conventional - 1|")
    return Finding(
        "load_sensitivity",
        "About 12 % maximum difference in rolling resistance due to the tyre's load "
        "sensitivity (depending on the wheel alignment).",
        f"largest instantaneous axle rolling-resistance change against the conventional "
        f"(paper's Figs. 9-12) within a factor {MAGNITUDE_FACTOR:g} of 12 %", verdicts)


def finding_dynamics(results: pd.DataFrame, models: list[str],
                     dynamics: dict[str, dict]) -> Finding:
    verdicts = {}
    for m in models:
        ref = _at(_ok(results, m), 0.0, 0.0)
        signed = {str(r.cycle): float(r.rolling_loss_rel_diff) for r in ref.itertuples()}
        diffs = {c: abs(v) for c, v in signed.items()}
        if len(diffs) < 2:
            verdicts[m] = Verdict("n/a", None)
            continue
        ftp = [c for c in diffs if _cycle_key(c) == "ftp75"]
        smallest = min(diffs, key=diffs.get)
        ftp_smallest = bool(ftp) and smallest == ftp[0]
        dyn = {c: dynamics.get(_cycle_key(c), {}).get("accel_rms_mps2", np.nan) for c in diffs}
        by_dyn = sorted(diffs, key=lambda c: dyn[c])
        monotone = all(diffs[a] >= diffs[b] for a, b in itertools.pairwise(by_dyn))
        verdicts[m] = Verdict(
            ", ".join(f"{c}: {_pct(signed[c])}" for c in signed),
            ftp_smallest and monotone,
            f"smallest: {smallest}; FTP smallest: {'yes' if ftp_smallest else 'no'}; "
            "ordered by RMS acceleration ("
            + ", ".join(f"{c} {dyn[c]:.2f} m/s2" for c in by_dyn)
            + f"), the difference {'falls' if monotone else 'does not fall'} monotonically")
    return Finding(
        "dynamics",
        "The more dynamic the cycle, the smaller the difference between the two approaches; "
        "FTP shows the smallest difference in the reference case (no alignment).",
        "reference case: |difference| smallest for FTP-75 and falling with the cycle's RMS "
        "acceleration", verdicts)


def finding_toe_camber(results: pd.DataFrame, models: list[str]) -> Finding:
    verdicts = {}
    for m in models:
        rows = _ok(results, m)
        toes = sorted(t for t in rows["toe_front_deg"].unique() if t > 0)
        cambers = sorted(c for c in rows["camber_front_deg"].unique() if c < 0)
        if rows.empty or not toes or not cambers:
            verdicts[m] = Verdict("n/a", None)
            continue
        tmax, cmax = toes[-1], cambers[0]
        toe_eff, cam_eff, interaction, reduced, pairs = [], [], [], 0, 0
        for cyc, g in rows.groupby("cycle", sort=False):
            t_only = _at(g, tmax, 0.0)["rel_change_vs_reference"]
            c_only = _at(g, 0.0, cmax)["rel_change_vs_reference"]
            t_c = _at(g, tmax, cmax)["rel_change_vs_reference"]
            if len(t_only) and len(c_only):
                toe_eff.append((cyc, float(t_only.iloc[0])))
                cam_eff.append((cyc, float(c_only.iloc[0])))
                if len(t_c):
                    # what camber adds on top of toe beyond its effect alone
                    interaction.append((cyc, float(t_c.iloc[0] - t_only.iloc[0]
                                                   - c_only.iloc[0])))
            for t in toes:
                alone = _at(g, t, 0.0)["rolling_loss_J"]
                for c in cambers:
                    both = _at(g, t, c)["rolling_loss_J"]
                    if len(alone) and len(both):
                        pairs += 1
                        reduced += float(both.iloc[0]) < float(alone.iloc[0])
        toe_dominates = bool(toe_eff) and all(abs(a[1]) > abs(b[1])
                                              for a, b in zip(toe_eff, cam_eff))
        verdicts[m] = Verdict(
            f"toe {tmax:g} deg: " + ", ".join(f"{c} {_pct(v)}" for c, v in toe_eff)
            + f"; camber {cmax:g} deg: " + ", ".join(f"{c} {_pct(v)}" for c, v in cam_eff)
            + f"; toe+negative camber below toe alone in {reduced} of {pairs} combinations",
            toe_dominates and reduced > 0,
            f"toe dominates in every cycle: {'yes' if toe_dominates else 'no'}; "
            f"camber reduces the toe loss somewhere: {'yes' if reduced else 'no'}; "
            f"toe {tmax:g} deg with camber {cmax:g} deg changes the loss by "
            + ", ".join(f"{c} {_pct(v)}" for c, v in interaction)
            + " beyond the sum of the two alone")
    return Finding(
        "toe_camber",
        "Toe contributes far more than camber; a negative camber combined with toe-in can "
        "reduce the loss compared with the same toe alone.",
        "the largest toe alone changes the loss more than the largest camber alone in every "
        "cycle, and at least one toe + negative-camber run loses less than the same toe alone",
        verdicts)


def finding_front_axle(results: pd.DataFrame, models: list[str]) -> Finding:
    verdicts = {}
    for m in models:
        ref = _at(_ok(results, m), 0.0, 0.0)
        nedc = ref[[_cycle_key(c) == "nedc" for c in ref["cycle"]]]
        if nedc.empty:
            verdicts[m] = Verdict("n/a", None)
            continue
        r = nedc.iloc[0]
        front = float(r["rolling_loss_by_wheel_FL_J"] + r["rolling_loss_by_wheel_FR_J"])
        share = front / float(r["rolling_loss_J"])
        verdicts[m] = Verdict(f"front share {100 * share:.1f} %", share > 0.5,
                              f"front {front / 1e3:.1f} kJ of {r['rolling_loss_J'] / 1e3:.1f} kJ")
    return Finding(
        "front_axle",
        "In NEDC the front axle carries the larger share of the rolling resistance.",
        "NEDC, no alignment: front-axle share of the rolling loss above 50 %", verdicts)


def finding_ranges(results: pd.DataFrame, models: list[str]) -> Finding:
    toe = sorted(results["toe_front_deg"].unique())
    camber = sorted(results["camber_front_deg"].unique())
    text = (f"toe {', '.join(f'{t:g}' for t in toe)} deg; camber "
            f"{', '.join(f'{c:g}' for c in camber)} deg (both axles)")
    in_range = max(abs(t) for t in toe) <= 0.5 and max(abs(c) for c in camber) <= 2.0
    return Finding(
        "ranges",
        "Alignment ranges studied: toe up to 0.5 deg, camber about 1-2 deg (and up to "
        "-0.5 deg in Fig. 15's combinations).",
        "the grid stays within the paper's ranges",
        {m: Verdict(text, in_range) for m in models})


def tyre_load_exponent(vehicle=None, speed_mps: float = 50 / 3.6) -> float:
    """The tyre model's load exponent d ln F_r / d ln F_z at the static front wheel load.

    1 for a load-proportional rolling resistance (constant RRC); MF6.1's QSY7 plays this
    role, typically 0.85-0.9 (docs/tyre_models.md). Central difference, +-5 % load.
    """
    from mjroll.run import make_tyre
    from mjroll.vehicle import load_vehicle

    veh = load_vehicle(vehicle)
    _, tyre = make_tyre(veh)
    fz = veh.static_wheel_loads_N()["FL"]
    lo, hi = (float(tyre.evaluate(f, speed_mps, 0.0, 0.0).rolling_resistance_N)
              for f in (0.95 * fz, 1.05 * fz))
    return float(np.log(hi / lo) / np.log(1.05 / 0.95))


def all_findings(results: pd.DataFrame, models: list[str], dynamics: dict,
                 load_exponent: float | None = None) -> list[Finding]:
    findings = [
        finding_max_difference(results, models),
        finding_load_sensitivity(results, models),
        finding_dynamics(results, models, dynamics),
        finding_toe_camber(results, models),
        finding_front_axle(results, models),
        finding_ranges(results, models),
    ]
    for f in findings:
        f.why = explain(f, load_exponent)
    return findings


def explain(f: Finding, load_exponent: float | None = None) -> str:
    """Why a finding holds or not, from the verdicts (mechanisms of the models used)."""
    failed = [m for m, v in f.verdicts.items() if v.holds is False]
    held = [m for m, v in f.verdicts.items() if v.holds]
    if not failed:
        if not held:
            return "Not judged: the runs it needs did not finish (see the results table)."
        return ("Holds for " + ", ".join(held) + ". " + _MECHANISM.get(f.key, "")).strip()
    text = ("Does not hold for " + ", ".join(failed)
            + (f" (holds for {', '.join(held)})" if held else "") + ". ")
    text += " ".join(t for t in (_WHY_NOT.get(f.key), _MECHANISM.get(f.key)) if t)
    if f.key in ("dynamics", "load_sensitivity") and load_exponent is not None:
        text += (f" The tyre model's load exponent d ln F_r / d ln F_z at the static front "
                 f"wheel load and 50 km/h is {load_exponent:.3f} (1 = load-proportional).")
    return text.strip()


_MECHANISM = {
    "max_difference": (
        "The difference is the sum of two effects: the load transfer (cancels to first order "
        "over a cycle, see finding 3) and the static toe/camber (a steady extra slip loss on "
        "every wheel, which therefore dominates). In this "
        "project's EBM reconstruction the toe loss is a brush-model slip loss, roughly "
        "F_y tan(alpha); its size relative to the calibrated hysteresis loss (ISO 28580 RRC) "
        "sets this number."),
    "load_sensitivity": (
        "The instantaneous change is set by the load transfer m a h / L (353 N per m/s^2) "
        "relative to the axle load, and by the tyre's load exponent: a load-proportional tyre "
        "would show exactly the relative load change."),
    "dynamics": (
        "To first order the load transfer cannot change a cycle's loss: it moves m a h / L "
        "between the axles while the total load m g stays, so with a rolling resistance "
        "proportional to the load the total is unchanged at every instant, and even per "
        "axle the extra loss power RRC (m h / L) a v integrates to RRC (m h / L) "
        "delta(v^2 / 2) = 0 over a "
        "cycle that starts and ends at rest. What remains is second order: the tyre's load "
        "curvature (for F_r ~ F_z^n about n (n - 1) / 2 (dF_z / F_z)^2, with dF_z / F_z a "
        "few per cent), the speed dependence of the RRC and the pitch transients. So the "
        "reference-case differences are tiny, and their order across cycles is not a "
        "robust measure of how dynamic a cycle is."),
    "toe_camber": (
        "Toe enters as a slip angle, giving a lateral force and a sliding/damping loss that "
        "grows with the square of the angle; camber enters through the tread-line load "
        "redistribution and camber thrust, a much weaker loss mechanism in brush theory "
        "(docs/ebm.md, section 6). Whether camber can offset toe depends on the sign of the "
        "camber thrust against the toe's lateral force on each wheel."),
    "front_axle": (
        "The static front axle load is m g l_r / L = 10 085 N against 8 907 N rear; braking "
        "moves further load to the front, accelerating moves it back."),
    "ranges": "",
}

_WHY_NOT = {
    "max_difference": (
        "The paper's EBM is not public; this project's EBM is a reconstruction from brush "
        "theory calibrated to an ISO 28580 rolling resistance coefficient, so its toe- and "
        "camber-induced losses need not match the original's in size."),
    "load_sensitivity": (
        "The reconstruction's load sensitivity (its rolling resistance against load) and "
        "the vehicle model's load transfer decide this; the paper's tyre data do not fix the "
        "load exponent."),
    "dynamics": "",
    "toe_camber": (
        "In this reconstruction the combination costs more than the two alone (the "
        "interaction in the numbers below): with toe-in and negative camber the camber "
        "thrust of each wheel points inboard, the same way as its toe-in slip force, so the "
        "lateral bristle deflection and the sliding grow. The paper explains its reduction "
        "by camber correcting the contact pressure distribution and carcass deflection "
        "(Davari et al. 2017), an effect a brush model of rigid tread lines on a ring "
        "does not represent."),
    "front_axle": (
        "The vehicle model's load distribution or the tyre model's load exponent put more "
        "of the loss on the rear axle."),
    "ranges": "",
}


# ---------------------------------------------------------------------------------------
# Figures and the report
# ---------------------------------------------------------------------------------------

def _read_run(sweep_dir: Path, spec: sweep.RunSpec):
    """The stored RunResult of a run that kept its time series (None if it has none)."""
    import json

    from mjroll.run import RunResult

    rdir = sweep.run_dir(sweep_dir, spec)
    ts_path, summary_path = rdir / "timeseries.parquet", rdir / "summary.json"
    if not (ts_path.is_file() and summary_path.is_file()):
        return None
    from mjroll.vehicle import load_vehicle

    return RunResult(json.loads(summary_path.read_text()), pd.read_parquet(ts_path),
                     load_vehicle(spec.vehicle))


def _tyre_figures(out: Path) -> list[str]:
    """Figs. 5 and 6: the maps of the vehicle's tyre model (``mjroll tyre map``)."""
    from mjroll.run import make_tyre
    from mjroll.tyre import maps
    from mjroll.vehicle import default_vehicle

    _, tyre = make_tyre(default_vehicle())
    return [str(p) for p in maps.write_maps(out, tyre)]


def write_figures(out: Path, sweep_dir: Path, specs: list[sweep.RunSpec],
                  results: pd.DataFrame, models: list[str]) -> tuple[list[str], list[str]]:
    """Every figure mjroll models; returns (paths written, notes on figures not drawn)."""
    from mjroll.cycles import load_cycle, plot_traces
    from mjroll.figures import fig03_dynamic_alignment, run_figures
    from mjroll.output import save_figure
    from mjroll.sweep_figures import write_sweep_figures

    written, missing = [], []
    fig_dir = out / "figures"
    path = fig_dir / "fig02_driving_cycles.png"
    save_figure(path, plot_traces([load_cycle(c) for c in PAPER_CYCLES]))
    written.append(str(path))

    written += _tyre_figures(fig_dir)

    for spec in specs:
        if not spec.is_reference:
            continue
        result = _read_run(sweep_dir, spec)
        if result is None:
            continue
        sub = fig_dir / f"{spec.model}_{_cycle_key(spec.cycle)}"
        written += [str(p) for p in run_figures(result, sub)
                    if p.name != "fig03_dynamic_alignment.png"]
        if spec.model in DYNAMIC_ALIGNMENT_MODELS and _cycle_key(spec.cycle) == "nedc":
            path = fig_dir / f"fig03_dynamic_alignment_{spec.model}_nedc.png"
            save_figure(path, fig03_dynamic_alignment(result))
            written.append(str(path))
    if not any(m in DYNAMIC_ALIGNMENT_MODELS for m in models):
        missing.append("Fig. 3 (dynamic toe and camber): needs a model with a suspension "
                       f"({' or '.join(DYNAMIC_ALIGNMENT_MODELS)}); the half-car has static "
                       "alignment by construction")
    written += write_sweep_figures(results, sweep_dir, fig_dir)
    return written, missing


def _cold_start_figures(out: Path, sweep_dir: Path, specs, everything: pd.DataFrame) -> list[str]:
    """The cold start's own figures: every cold-start run against thermal off and the
    conventional approach by cause (``cold_start_by_cause.png``), and for each run that
    kept its series (FTP-75 at each ambient) the tyres' warm-up and its loss by cause."""
    from mjroll.figures import fig_thermal_split, fig_tyre_thermal
    from mjroll.output import save_figure
    from mjroll.sweep_figures import fig_thermal_split as sweep_thermal_split

    written = []
    cold = everything[everything["thermal"] != "off"] if "thermal" in everything else everything
    if len(cold):
        path = out / "figures" / "cold_start_by_cause.png"
        save_figure(path, sweep_thermal_split(cold))
        written.append(str(path))
    for spec in specs:
        result = _read_run(sweep_dir, spec)
        if result is None or "tread_temp_FL_degC" not in result.timeseries:
            continue
        stem = f"cold_start_{spec.model}_{_cycle_key(spec.cycle)}_{spec.ambient_c:g}C"
        for suffix, make in (("", fig_tyre_thermal), ("_by_cause", fig_thermal_split)):
            path = out / "figures" / f"{stem}{suffix}.png"
            save_figure(path, make(result))
            written.append(str(path))
    return written


def _band_cells(rows: list[dict]) -> dict[str, str]:
    """Per finding key (``max_difference``, ``toe_camber``) the band text of its studies."""
    keys = {"1.": "max_difference", "4.": "toe_camber"}
    out: dict[str, list[str]] = {}
    for r in rows:
        key = keys.get(r["finding"][:2])
        if key is None or "cold start" in r["finding"]:
            continue
        k, u = r["scale"], r["unit"]
        drivers = ", ".join(f"`{d['parameter']}`" for d in r["drivers"])
        out.setdefault(key, []).append(
            f"{r['model']}: {r['p50'] * k:.3g} {u} ({r['p5'] * k:.3g} .. {r['p95'] * k:.3g} "
            f"{u}), driven by {drivers or 'nothing varied'}")
    return {k: "; ".join(v) for k, v in out.items()}


def render_report(findings: list[Finding], models: list[str], meta: dict,
                  figures: list[str], missing: list[str], out: Path,
                  cold_lines: list[str] | None = None, sens_lines=(), sens_rows=()) -> str:
    lines = [
        "# mjroll against Davari, Jerrelind and Stensson Trigell (2017)",
        "",
        (f"Generated by `mjroll paper{' --quick' if meta['quick'] else ''}` (mjroll "
        f"{package_version()}) in {meta['wall_time_s']:.0f} s; the runs took "
        f"{meta['run_time_s']:.0f} s of compute in all (some may be from an earlier, "
        f"interrupted call). Cycles: {', '.join(PAPER_CYCLES)}; "
        f"vehicle models: {', '.join(models) or 'none'}; tyre model: "
        f"{meta['tyre_models']}; {meta['n_runs']} runs ({meta['n_failed']} failed). "
        "Every number below is computed from `sweep/results.csv`; a finding *holds* when "
        "the criterion in its row is met. The findings and the paper's figures are at the "
        "tyres' operating condition, as the paper has them (thermal off; the reference "
        "levels are defined in docs/glossary.md); the cold starts have their own section "
        "and figures below."),
        "",
    ]
    if meta["quick"]:
        mb = ("; the multibody model runs the alignment grid on "
              + ", ".join(QUICK_MULTIBODY_GRID_CYCLES) + " only (the other cycles "
              "without alignment) and its cold starts on "
              + ", ".join(QUICK_MULTIBODY_COLD_CYCLES) + " at "
              + " and ".join(f"{a:g}" for a in QUICK_MULTIBODY_COLD_AMBIENTS_C)
              + " degC only: its findings are judged on those") if "multibody" in models else ""
        lines += [("`--quick`: toe " + "/".join(f"{t:g}" for t in QUICK_TOE_DEG) + " deg x "
                   "camber " + "/".join(f"{c:g}" for c in QUICK_CAMBER_DEG) + " deg, cold "
                   "starts at " + " and ".join(f"{a:g}" for a in QUICK_COLD_AMBIENTS_C)
                   + f" degC{mb}. `mjroll paper` runs the whole grid."), ""]
    if meta.get("absent_models"):
        lines += [(f"Not run: {', '.join(meta['absent_models'])} (not registered in "
                  "`mjroll.run.MODELS` in this installation)."), ""]
    bands = _band_cells(list(sens_rows))
    band_col = bool(bands)
    lines += ["## Findings", "",
              "| # | the paper | criterion | " + " | ".join(models) + " |"
              + (" over the inputs' ranges: median (5-95 %), strongest drivers |"
                 if band_col else ""),
              "|---|---|---|" + "---|" * (len(models) + band_col)]
    for i, f in enumerate(findings, 1):
        cells = [f.paper, f.criterion] + [f"{v.value} (**{v.word}**)"
                                          for v in (f.verdicts[m] for m in models)]
        if band_col:
            cells.append(bands.get(f.key, "-"))
        lines.append(f"| {i} | " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    lines += ["", "## Why", ""]
    for i, f in enumerate(findings, 1):
        details = "; ".join(f"{m}: {v.detail}" for m, v in f.verdicts.items() if v.detail)
        lines += [f"{i}. {f.why}" + (f" ({details}.)" if details else ""), ""]
    lines += [
        "## What differs from the paper, whatever the verdicts",
        "",
        ("- The tyre model is this project's reconstruction of the EBM (docs/ebm.md): the "
        "paper's EBM equations are not public, so absolute losses and the size of the toe and "
        "camber effects are the reconstruction's, not the paper's."),
        ("- The half-car follows the paper (Eqs. 1-5, Table 3); the multibody car adds "
        "unsprung masses, tyre compliance, suspension kinematics (dynamic toe/camber) and a "
        "driver, so its numbers differ from the half-car's by design."),
        ("- The multibody car stands in for the paper's ADAMS model: a production-class SUV "
        "(McPherson front, double-wishbone rear) with rubber bushings, compliant tie rods "
        "and steering, anti-roll bars and a lateral controller, its kinematics and "
        "compliance measured on a virtual K&C rig against published ranges (docs/kc.md). "
        "With static toe and camber its tyres' side forces deflect the bushings, so the "
        "rolling toe exceeds the static setting (docs/findings.md); the rigid-joint variant "
        "(`--suspension rigid`) shows what the compliance adds."),
        ("- The K&C-map vehicle (`--model kcmap`, docs/kcmap.md) is a rigid body on four "
        "wheels whose suspension is the multibody car's kinematics and compliance as maps "
        "measured on that rig; it leaves out the linkages' inertia, the bushings' dynamics "
        "and the large-travel couplings."),
        ("- The paper's Fig. 15 is read here two ways (against the alignment-free run, and "
        "against the conventional approach); both are drawn."),
        "",
    ]
    lines += list(cold_lines or [])
    lines += list(sens_lines)
    lines += ["## Figures", ""]
    images = [p for p in figures if Path(p).suffix.lower() in (".png", ".svg", ".pdf")]
    data = [p for p in figures if p not in images]
    lines += [f"- `{os.path.relpath(p, out)}`" for p in images]
    if missing:
        lines += ["", "Not drawn:", ""] + [f"- {m}" for m in missing]
    lines += ["", "## Data", "",
              "- `sweep/results.csv`, `sweep/results.parquet`: one row per run (the numbers "
              "above)", "- `findings.json`: the verdicts and the numbers behind them"]
    lines += [f"- `{os.path.relpath(p, out)}`: the data of a figure" for p in data]
    if cold_lines:
        lines += ["- `cold_start.csv`: the cold-start table above"]
    if sens_rows:
        lines += ["- `sensitivity/LABEL/`: each sensitivity study's `samples.parquet`, "
                  "`indices.csv`, `summary.json` (its runs in `sensitivity/sweep/`)"]
    return "\n".join(lines) + "\n"


#: CPU seconds of building one EBM tyre table (``benchmarks/bench_compile.py``: 3.3 s at
#: load average 5; ``docs/sensitivity.md``: about 10 s on a busier machine)
TYRE_TABLE_S = 5.0


def _sensitivity_expected_s(plans, workers: int | None) -> float:
    """The expected wall time of the sensitivity studies' runs on local ``workers`` [s]:
    one sweep per vehicle model (as :func:`mjroll.sensitivity.run_studies` runs them), and
    the tyre tables of their varied ISO coefficients that are not on disk yet."""
    from mjroll.run import make_tyre
    from mjroll.tyre import fast

    by_model: dict = {}
    for pl in plans:
        for s in pl.specs:
            by_model.setdefault(s.model, {})[s.key] = s
    total, tyres = 0.0, {}
    for specs in by_model.values():
        specs = list(specs.values())
        total += sweep.expected_wall_s(specs, workers or sweep.default_workers(specs))
        for s in specs:
            if s.vehicle_obj is not None:
                tyres.setdefault(repr(s.vehicle_obj.tyre.params), s.vehicle_obj)
    missing = 0
    for vehicle in tyres.values() if len(tyres) > 1 else ():
        _, tyre = make_tyre(vehicle)
        if hasattr(tyre, "table"):
            path = fast._cache_file((repr(tyre.params), tyre.eta_ref, fast.TableGrid()))
            missing += path is None or not path.is_file()
    return total + missing * TYRE_TABLE_S / max(1, min(workers or os.cpu_count() or 1,
                                                       missing or 1))


def make_paper(out_dir: str | os.PathLike, *, quick: bool = False, workers: int | None = None,
               scheduler: str | None = None,
               progress: Callable[[int, int, int], None] | None = None,
               log: Callable[[str], None] | None = None, force: bool = False,
               progress_for: Callable[[str], Any] | None = None,
               models: list[str] | None = None) -> dict:
    """Run the study into ``out_dir/sweep`` and the sensitivity studies into
    ``out_dir/sensitivity`` (:func:`sensitivity_studies`; ``progress_for(label)`` makes their
    progress reporters), write figures and ``out_dir/REPORT.md``, with the vehicle models
    ``models`` (default :data:`PAPER_MODELS`; e.g. the K&C-map vehicle, ``kcmap``, in place
    of the multibody car).

    Returns a dict: report path, figures, findings (model -> verdict), counts.
    """
    from mjroll.errors import InputError
    from mjroll.output import transaction

    t0 = time.perf_counter()
    out = Path(out_dir)
    known = sweep.available_models()
    if models is None:
        # the paper's models: one this installation does not register is reported as not run
        models = [m for m in PAPER_MODELS if m in known]
        absent = [m for m in PAPER_MODELS if m not in known]
    else:
        # models asked for by name: each must be registered
        wanted = [str(m).lower() for m in models]
        if not wanted:
            raise InputError("no vehicle model given", source="--model")
        for m in wanted:
            if m not in known or m == "conventional":
                raise InputError(f"unknown vehicle model {m!r} for the paper's study (known: "
                                 f"{', '.join(k for k in known if k != 'conventional')})",
                                 source="--model")
        models = wanted
        absent = []
    specs = paper_specs(models, quick=quick)
    cold_specs = cold_start_specs(models, quick=quick)
    sweep_dir = out / "sweep"
    from mjroll import sensitivity as se

    # planned first: the duration the paper's sweep states covers the studies too
    studies = sensitivity_studies(models, quick=quick)
    plans = [se.plan(st) for st in studies.values()]
    res = sweep.run_sweep(specs + cold_specs, sweep_dir, workers=workers, scheduler=scheduler,
                          progress=progress, log=log, force=force,
                          then_what="the sensitivity studies, the figures and REPORT.md",
                          then_s=0.0 if scheduler else
                          _sensitivity_expected_s(plans, workers) + FIGURES_S)
    sens_dir = out / "sensitivity"
    sens = dict(zip(studies, se.run_studies(plans, sens_dir / "sweep", workers=workers,
                                            scheduler=scheduler, progress_for=progress_for,
                                            log=log, force=force)))
    n_sens_failed = sum(len(r.failed) for r in sens.values())
    everything = res.results
    results = everything[everything["thermal"] == "off"].reset_index(drop=True)
    dynamics = {_cycle_key(c): _cycle_dynamics(c) for c in PAPER_CYCLES}
    load_exponent = tyre_load_exponent()
    findings = all_findings(results, models, dynamics, load_exponent)
    with transaction():   # figures, tables, REPORT.md and findings.json appear together
        figures, missing = write_figures(out, sweep_dir, specs, results, models)
        figures += _cold_start_figures(out, sweep_dir, cold_specs, everything)
        cold_table = cold_start_table(everything, models)
        for label, r in sens.items():
            if not r.failed:
                figures += [str(p) for p in se.write_study(r, sens_dir / label)
                            if p.suffix == ".png"]
        sens_rows = sensitivity_rows(sens)
        outcome = _write_report(out, findings, models, res, results, everything, figures,
                                missing, quick, t0, absent, load_exponent, dynamics, cold_table,
                                sens_lines=render_sensitivity(sens_rows, studies, quick),
                                sens_rows=sens_rows, n_sens_failed=n_sens_failed)
    return outcome


def _write_report(out, findings, models, res, results, everything, figures, missing, quick, t0,
                  absent, load_exponent, dynamics, cold_table, sens_lines=(), sens_rows=(),
                  n_sens_failed=0) -> dict:
    from mjroll.output import write_csv, write_json, write_text

    write_csv(out / "cold_start.csv", cold_table)
    tyres = sorted({str(t) for t in results.get("tyre_model", pd.Series()).dropna()})
    meta = {"quick": quick, "wall_time_s": time.perf_counter() - t0, "n_runs": res.n_runs,
            "n_failed": res.n_failed, "absent_models": absent,
            "run_time_s": float(pd.to_numeric(everything["wall_time_s"], errors="coerce").sum())
            if "wall_time_s" in everything else 0.0,
            "tyre_models": ", ".join(tyres) or "n/a", "tyre_load_exponent": load_exponent}
    report = out / "REPORT.md"
    meta["n_sensitivity_failed"] = n_sens_failed
    write_text(report, render_report(findings, models, meta, figures, missing, out,
                                     cold_lines=render_cold_start(cold_table, models),
                                     sens_lines=sens_lines, sens_rows=sens_rows))
    outcome = {
        "report": str(report), "figures": figures, "not_drawn": missing, **meta,
        "findings": {f.key: {m: {"value": v.value, "holds": v.holds}
                             for m, v in f.verdicts.items()} for f in findings},
        "cycle_dynamics": dynamics,
        "sensitivity": list(sens_rows),
        "cold_start": [{k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                        for k, v in row.items()} for row in cold_table.to_dict("records")],
    }
    write_json(out / "findings.json", outcome)
    return outcome
