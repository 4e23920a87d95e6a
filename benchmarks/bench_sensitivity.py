"""Speed of ``mjroll study sensitivity`` on the half-car: the README's two-parameter study
(toe on both axles 0-0.5 deg, ambient -7..30 degC, NEDC, Sobol' N = 512: 3 072 distinct
runs with the zero-toe partners) from a fresh folder, timed whole (the command as a user
runs it, worker start-up, planning, the records, the indices and figures included), and
where a half-car run's time goes.

    .venv/bin/python benchmarks/bench_sensitivity.py                  # 1 study, 2 workers
    .venv/bin/python benchmarks/bench_sensitivity.py --repeat 2 --samples 512
    .venv/bin/python benchmarks/bench_sensitivity.py --profile 200    # a run's parts

Each timing prints the wall time, the CPU time of the command and its workers (so the
machine's other load shows as wall beyond CPU / 2) and the load average before and after;
the machine is shared: compare runs of one sitting. The budget: at most 3 min on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

STUDY = ["study", "sensitivity", "--model", "halfcar", "--cycle", "nedc", "--vary",
         "toe_deg=0:0.5", "--vary", "ambient_c=-7:30", "--method", "sobol"]


def time_study(samples: int, workers: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench_sens_") as tmp:
        out = Path(tmp) / "study"
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "mjroll", *STUDY, "--samples",
                               str(samples), "--workers", str(workers), "--out", str(out),
                               "--quiet"], capture_output=True, text=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0:
            raise SystemExit(f"study failed ({proc.returncode}): {proc.stderr.strip()}")
        runs = sum(1 for _ in (out / "sweep" / "runs").iterdir())
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu, "runs": runs, "load_before": load0,
            "load_after": os.getloadavg()[0]}


def profile_runs(n: int) -> None:
    """Where a half-car NEDC run of the study goes, measured part by part (CPU time, the
    minimum of repeated calls, without a profiler's overhead), and a run with what the runs
    share kept against recomputed."""
    import numpy as np

    from mjroll import halfcar, run
    from mjroll import sensitivity as se
    from mjroll.cycles import load_cycle
    from mjroll.tyre import thermal as tm
    from mjroll.tyre.base import evaluate_tyre
    from mjroll.vehicle import Alignment, default_vehicle

    study = se.Study("sobol", "halfcar", [se.parse_vary("toe_deg=0:0.5"),
                                          se.parse_vary("ambient_c=-7:30")],
                     samples=64, cycle="nedc")
    specs = se.plan(study).specs[:n]
    se.run_sample(specs[0])                      # the first: the tyre table and the caches

    def best(fn, repeat=15):
        out = []
        for _ in range(repeat):
            t0 = time.process_time()
            fn()
            out.append(time.process_time() - t0)
        return min(out)

    veh = default_vehicle()
    _, tyre = run.make_tyre(veh)
    cyc = load_cycle("nedc")
    t, x, _ = halfcar.simulate_states(cyc.time_s, cyc.speed_mps, veh, 10.0)
    v = np.interp(t, cyc.time_s, cyc.speed_mps)
    ff, fr = halfcar.axle_loads_N(x, veh)
    fz = np.vstack([0.5 * ff, 0.5 * fr])
    al = Alignment.from_deg(0.25, 0.25)
    alpha = np.array([[al.tyre_angles_rad("FL")[0]], [al.tyre_angles_rad("RL")[0]]])
    res = evaluate_tyre(tyre, fz, v[None, :], alpha, 0.0)
    p_rr = res.rolling_resistance_N * v * np.cos(alpha)
    cond = tm.ThermalConditions(ambient_c=10.0).resolved("nedc")
    other = tm.counterfactual(cond)
    whole = best(lambda: se.run_sample(specs[1]), 7)
    parts = {
        "EBM table lookup (2 wheels x 11 801 samples)":
            best(lambda: evaluate_tyre(tyre, fz, v[None, :], alpha, 0.0)),
        "thermal integration (integrate_modes, the run and its other start)":
            best(lambda: tm.integrate_modes(t, p_rr, res.loss_power_W - p_rr, v, fz,
                                            [cond, other], tm.iso_heat_W(tyre),
                                            tyre.pressure_exponent, full=[True, False],
                                            distinct=True)),
        "conventional reference, computed (kept: 0)":
            best(lambda: (run._CONVENTIONAL.clear(),
                          run.conventional_reference(cyc, veh, tyre))),
        "half-car states, computed (kept: a copy)":
            best(lambda: halfcar.simulate_states(cyc.time_s, cyc.speed_mps, veh, 10.0)),
    }
    print(f"a half-car NEDC run of the study (toe 0-0.5 deg, cold start): {whole * 1e3:.1f} ms "
          "of CPU (min of 7)")
    for label, dt in parts.items():
        print(f"  {label:<68} {dt * 1e3:6.2f} ms  {100 * dt / whole:5.1f} %")
    _shared_against_not(specs)


def _shared_against_not(specs, blocks: int = 5) -> None:
    """A run's time with what the runs share kept (the conventional reference, the trace's
    states, a mirrored wheel pair evaluated once) against recomputed every run, alternated in
    blocks in one process (CPU time per run; the minimum block and the median)."""
    import statistics

    from mjroll import halfcar, run
    from mjroll import sensitivity as se

    _, tyre = run.make_tyre(specs[0].vehicle_obj)
    per = max(1, len(specs) // blocks)
    times = {"shared": [], "recomputed": []}
    for b in range(blocks):
        chunk = specs[b * per:(b + 1) * per]
        for mode in ("shared", "recomputed"):
            t0 = time.process_time()
            for s in chunk:
                if mode == "recomputed":
                    run._CONVENTIONAL.clear()
                    halfcar._STATES.clear()
                    tyre.mirror_symmetric_fast = False
                se.run_sample(s)
            if mode == "recomputed":
                del tyre.mirror_symmetric_fast
            times[mode].append((time.process_time() - t0) / len(chunk))
    for mode, ts in times.items():
        print(f"  {mode:>10}: {min(ts) * 1e3:6.2f} ms a run (min of {blocks} blocks), median "
              f"{statistics.median(ts) * 1e3:6.2f} ms")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=512)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--profile", type=int, default=0, metavar="RUNS",
                    help="profile this many runs in one process instead")
    args = ap.parse_args()
    if args.profile:
        profile_runs(args.profile)
        return 0
    for i in range(args.repeat):
        r = time_study(args.samples, args.workers)
        print(f"study {i + 1}: N = {args.samples}, {r['runs']} runs, {args.workers} workers: "
              f"wall {r['wall_s']:.1f} s, CPU {r['cpu_s']:.1f} s ({r['cpu_s'] / r['runs'] * 1e3:.1f}"
              f" ms a run), load average {r['load_before']:.2f} -> {r['load_after']:.2f}",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
