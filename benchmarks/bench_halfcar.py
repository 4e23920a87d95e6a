"""Half-car speed and accuracy.

    /tmp/venv/bin/python benchmarks/bench_halfcar.py [--tyre-model NAME] [--repeat N]

1. Speed: a whole FTP-75 run (half-car, tyre model on 4 wheels, conventional reference,
   summary) after import; goal <= 0.2 s on the 2-core machine. The first call (cold: lazy
   imports of the tyre model, cycle file read) and the median of repeated calls are printed.
2. Accuracy: the states are exact on the grid (zero-order hold of the piecewise-constant
   cycle acceleration); the loss integral is a trapezoid on the output grid. The rolling
   loss at 10, 20 and 100 Hz against 1000 Hz gives the quadrature error of each rate.
"""

from __future__ import annotations

import argparse
import statistics
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tyre-model", default=None, help="default: the vehicle's (ebm)")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()

    t0 = time.perf_counter()
    import pandas  # noqa: F401  (imports are not part of the goal)

    from mjroll import cycles, halfcar, run, tyre  # noqa: F401
    t_import = time.perf_counter() - t0

    tyre_model = args.tyre_model
    try:
        run.make_tyre(run.load_vehicle(None), tyre_model)
    except Exception as exc:  # the vehicle's tyre model may not exist yet in this tree
        print(f"tyre model {tyre_model or 'default'} unavailable ({exc}); using constant")
        tyre_model = "constant"

    t0 = time.perf_counter()
    r = run.run_cycle("ftp75", "halfcar", tyre_model=tyre_model)
    cold = time.perf_counter() - t0
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        run.run_cycle("ftp75", "halfcar", tyre_model=tyre_model)
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    print(f"imports: {t_import:.3f} s")
    print(f"FTP-75 half-car run, tyre {r.summary['tyre_model']}, "
          f"{len(r.timeseries)} samples x 4 wheels + conventional reference:")
    print(f"  first call {cold:.3f} s, median of {args.repeat} {med:.3f} s "
          f"(min {min(times):.3f} s)  goal <= 0.2 s: {'met' if med <= 0.2 else 'NOT met'}")

    # states only (no tyre model)
    c = cycles.load_cycle("ftp75")
    v = run.load_vehicle(None)
    t0 = time.perf_counter()
    for _ in range(args.repeat):
        halfcar.simulate_states(c.time_s, c.speed_mps, v, 10.0)
    print(f"  of which half-car states alone: {(time.perf_counter() - t0) / args.repeat:.4f} s")

    print("quadrature error of the rolling loss (relative to 1000 Hz):")
    print(f"{'cycle':<7} {'1000 Hz loss J':>15} {'10 Hz':>10} {'20 Hz':>10} {'100 Hz':>10}")
    for name in ("nedc", "ftp75", "hwfet"):
        ref = run.run_cycle(name, "halfcar", tyre_model=tyre_model,
                            options={"rate_hz": 1000}).summary["rolling_loss_J"]
        row = []
        for rate in (10, 20, 100):
            e = run.run_cycle(name, "halfcar", tyre_model=tyre_model,
                              options={"rate_hz": rate}).summary["rolling_loss_J"]
            row.append(f"{(e - ref) / ref:+10.1e}")
        print(f"{name:<7} {ref:15.1f} {' '.join(row)}")


if __name__ == "__main__":
    main()
