"""What the tyre thermal model (mjroll.tyre.thermal) adds to a run: half-car and multibody.

    .venv/bin/python benchmarks/bench_thermal.py [--cycles nedc ftp75] [--repeat 21]
        [--multibody] [--mb-cycle nedc] [--mb-repeat 3] [--fresh-loads] [--first N]

Goal: a run with the thermal model (a cold start, the default) takes at most
5 % more time than the same run with ``thermal="off"``.

Each model runs ``--repeat`` pairs (off, cold) that alternate, so the load of the shared
machine hits both alike, after one untimed pair (the first run of a process fills the
caches of the tyre tables and calibrations, for both modes alike). Each run's CPU time of
this process (``time.process_time``: robust to the other jobs of a shared machine; the runs
are single-threaded) is taken. The OVERHEAD is the ratio of the minima (the least
disturbed run of each mode), minus 1; the ratio of the medians and the median of the
pairs' ratios (each pair ran back to back) are printed beside it. The
thermal code's own time (``summary["thermal_wall_time_s"]``: the model's integration of
the run and its counterfactual, the time-series columns and ``run.thermal_outcomes``)
is printed as a share of the off run.

``--first``: also the first half-car run of a fresh process per mode (imports, tables and
caches included: what a single ``mjroll run`` pays), one subprocess per mode and repeat.
``--breakdown N``: also N cold runs per cycle with the thermal code's parts timed (wall
clock, min over the runs; each part includes its wrapper's microsecond).
``--fresh-loads``: forget the loads' part the thermal model keeps between runs
(``thermal._LOADS``: what a sweep over vehicles, whose loads differ run to run, pays)
before each cold run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time


def cpu(fn):
    t0 = time.process_time()
    out = fn()
    return time.process_time() - t0, out


def pairs(run, repeat: int, before_cold=None):
    """(off CPU times, cold CPU times, thermal code's own times, last cold summary)."""
    run("off")
    run("cold")
    off, cold, own = [], [], []
    s = None
    for _ in range(repeat):
        t_off, _ = cpu(lambda: run("off"))
        if before_cold is not None:
            before_cold()
        t_cold, r = cpu(lambda: run("cold"))
        off.append(t_off)
        cold.append(t_cold)
        s = r.summary
        own.append(s["thermal_wall_time_s"])
    return off, cold, own, s


def report(label: str, off, cold, own, s) -> dict:
    r_min = min(cold) / min(off) - 1.0
    r_med = statistics.median(cold) / statistics.median(off) - 1.0
    r_pair = statistics.median(c / o for c, o in zip(cold, off)) - 1.0
    share = min(own) / min(off)
    print(f"{label}: CPU per run, min of {len(off)}: thermal off {min(off) * 1e3:.1f} ms, "
          f"cold start {min(cold) * 1e3:.1f} ms: OVERHEAD {r_min * 100:+.1f} % "
          f"(goal <= 5 %; medians {statistics.median(off) * 1e3:.1f} / "
          f"{statistics.median(cold) * 1e3:.1f} ms: {r_med * 100:+.1f} %; median of the "
          f"pairs' ratios {r_pair * 100:+.1f} %); thermal code's own time "
          f"{min(own) * 1e3:.2f} ms = {share * 100:.1f} % of the off run")
    print(f"  cold start {s['rolling_loss_J'] / 1e3:.1f} kJ, warm "
          f"{s['rolling_loss_warm_J'] / 1e3:.1f} kJ, thermal off "
          f"{s['rolling_loss_thermal_off_J'] / 1e3:.1f} kJ")
    return {"min_ratio": r_min, "median_ratio": r_med, "pair_ratio": r_pair,
            "own_share": share}


def hook_timer() -> dict:
    """Accumulate the time of MultibodyThermal's methods that the loop calls (wall clock:
    a CPU clock's read costs more than the shortest of them)."""
    from mjroll.tyre import thermal as tm

    acc = {"update": 0.0, "sample": 0.0, "columns": 0.0}
    for name in acc:
        fn = getattr(tm.MultibodyThermal, name)

        def timed(self, *a, _fn=fn, _name=name, **k):
            t0 = time.perf_counter()
            try:
                return _fn(self, *a, **k)
            finally:
                acc[_name] += time.perf_counter() - t0

        setattr(tm.MultibodyThermal, name, timed)
    return acc


def breakdown(cycle: str, runs: int) -> None:
    """Min over ``runs`` cold half-car runs of the time in each part of the thermal code."""
    import functools

    import mjroll.run as run_mod
    from mjroll.tyre import thermal as tm
    from mjroll.tyre.thermal import conditions, grid, physics, series, wheel

    acc: dict = {}
    saved = []

    def wrap(mod, name, label):
        fn = getattr(mod, name)
        saved.append((mod, name, fn))

        @functools.wraps(fn)
        def timed(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                acc[label] = acc.get(label, 0.0) + time.perf_counter() - t0
        setattr(mod, name, timed)

    for name, label in (("integrate_modes", "integrate_modes"), ("_grid_sums", "  grid part"),
                        ("_chains", "  steps (loop and bookkeeping)"),
                        ("series_columns", "columns"),
                        ("cumulative_loss_J", "  cumulative_loss_J"),
                        ("state_summary", "state summary"), ("heat_balance", "heat balance")):
        # the package re-exports its modules' functions, which import each other's: timed
        # wherever a caller looks it up (each binding calls the function itself, once)
        for mod in (tm, physics, conditions, wheel, grid, series):
            if name in vars(mod):
                wrap(mod, name, label)
    wrap(run_mod, "thermal_outcomes", "thermal_outcomes (counterfactual summary)")
    per: dict = {}
    try:
        for i in range(runs + 2):
            acc.clear()
            r = run_mod.run_cycle(cycle, "halfcar", thermal="cold")
            if i < 2:
                continue
            acc["    of it the step loop"] = tm._LOOP_WALL_S[0]
            acc["own time (summary)"] = r.summary["thermal_wall_time_s"]
            for k, v in acc.items():
                per.setdefault(k, []).append(v)
    finally:
        for mod, name, fn in saved:
            setattr(mod, name, fn)
    print(f"half-car {cycle}, cold start, the thermal code's parts (min of {runs} runs):")
    order = ["integrate_modes", "  grid part", "  steps (loop and bookkeeping)",
             "    of it the step loop", "columns", "state summary", "heat balance",
             "thermal_outcomes (counterfactual summary)", "  cumulative_loss_J",
             "own time (summary)"]
    for k in order + [k for k in per if k not in order]:
        if k in per:
            print(f"  {k:45s} {min(per[k]) * 1e3:6.3f} ms")


_FIRST = """
import time, sys
t0 = time.process_time()
from mjroll.run import run_cycle
r = run_cycle(sys.argv[1], "halfcar", thermal=sys.argv[2])
print(time.process_time() - t0)
"""


def first_runs(cycle: str, repeat: int) -> None:
    times = {"off": [], "cold": []}
    for _ in range(repeat):
        for mode in times:
            out = subprocess.run([sys.executable, "-c", _FIRST, cycle, mode], check=True,
                                 capture_output=True, text=True).stdout
            times[mode].append(float(out.split()[-1]))
    off, cold = min(times["off"]), min(times["cold"])
    print(f"half-car {cycle}, first run of a fresh process (imports and caches included), "
          f"CPU min of {repeat}: off {off:.3f} s, cold {cold:.3f} s: OVERHEAD "
          f"{(cold / off - 1) * 100:+.1f} %")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", nargs="*", default=["nedc", "ftp75"])
    ap.add_argument("--repeat", type=int, default=21)
    ap.add_argument("--multibody", action="store_true")
    ap.add_argument("--mb-cycle", default="nedc")
    ap.add_argument("--mb-repeat", type=int, default=3)
    ap.add_argument("--first", type=int, default=0, metavar="N",
                    help="also N fresh-process first runs per mode (half-car, first cycle)")
    ap.add_argument("--breakdown", type=int, default=0, metavar="N",
                    help="also N cold runs per cycle with the thermal code's parts timed")
    ap.add_argument("--fresh-loads", action="store_true",
                    help="forget the thermal model's kept loads' part before each cold run")
    ap.add_argument("--json", action="store_true", help="also print the ratios as JSON")
    args = ap.parse_args()

    from mjroll.run import run_cycle

    load = os.getloadavg()
    print(f"machine: {os.cpu_count()} cores, load average {load[0]:.2f} at the start")
    out = {}
    forget = None
    if args.fresh_loads:
        from mjroll.tyre import thermal as tm

        forget = tm._LOADS.clear
    for cycle in args.cycles:
        res = pairs(lambda mode, c=cycle: run_cycle(c, "halfcar", thermal=mode), args.repeat,
                    forget)
        out[f"halfcar_{cycle}"] = report(f"half-car {cycle}", *res)
    if args.multibody:
        cycle = args.mb_cycle
        hook = hook_timer()
        res = pairs(lambda mode: run_cycle(cycle, "multibody", thermal=mode), args.mb_repeat)
        out[f"multibody_{cycle}"] = report(f"multibody {cycle}", *res)
        # the hook's own time inside the loop (per cold run): robust where the whole runs'
        # ratio is not (a few runs of 10 s on a shared machine)
        per_run = {k: v / (args.mb_repeat + 1) for k, v in hook.items()}
        inside = sum(per_run.values())
        print(f"  thermal hook inside the loop per cold run: {inside * 1e3:.1f} ms = "
              f"{inside / min(res[0]) * 100:.2f} % of the off run (" + ", ".join(
                  f"{k} {v * 1e3:.1f} ms" for k, v in per_run.items()) + ")")
        out[f"multibody_{cycle}"]["hook_share"] = inside / min(res[0])
    for cycle in args.cycles if args.breakdown else ():
        breakdown(cycle, args.breakdown)
    if args.first:
        first_runs((args.cycles or ["ftp75"])[0], args.first)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
