"""Tyre-model speed: per-call cost of each model's plain-float fast path (the multibody
callback calls it 4x per physics step) and throughput of the vectorised paths.

    /tmp/venv/bin/python benchmarks/bench_tyre.py [--n 50000]

Goal: fast path <= 5 us per wheel per call (>= 200 000 evaluations per second);
vectorised EBM table ~1e5 points in well under 0.1 s.
"""

from __future__ import annotations

import argparse
import math
import random
import time

import numpy as np

from mjroll.tyre import MODEL_NAMES, get_model


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=50000, help="calls per fast-path timing")
    args = ap.parse_args()
    rnd = random.Random(1)
    d = math.pi / 180
    pts = [(rnd.uniform(1000, 10000), rnd.uniform(0, 140 / 3.6), rnd.uniform(-2, 2) * d,
            rnd.uniform(-3, 3) * d) for _ in range(args.n)]
    print("CPU time per call (process_time; the machine is shared)")
    print(f"{'model':<10} {'fast us/call':>12} {'fast evals/s':>13} {'vector 1e5 s':>13}")
    for name in MODEL_NAMES:
        m = get_model(name)
        t = time.perf_counter()
        f = m.fast()
        setup = time.perf_counter() - t
        # CPU time of this process (the machine is shared: wall time includes waiting)
        best = math.inf
        for _ in range(3):
            t = time.process_time()
            for p in pts:
                f(*p)
            best = min(best, time.process_time() - t)
        us = best / len(pts) * 1e6
        arr = [np.array(c) for c in zip(*pts)]
        n = 100000
        big = [np.resize(a, n) for a in arr]
        t = time.process_time()
        m.evaluate_fast(*big)
        vec = time.process_time() - t
        print(f"{name:<10} {us:12.2f} {1e6 / us:13.0f} {vec:13.4f}"
              + (f"   (fast() setup {setup:.2f} s)" if setup > 0.05 else ""))
    m = get_model("ebm")
    arr = [np.array(c[:2000]) for c in zip(*pts)]
    t = time.process_time()
    m.evaluate(*arr)
    full = (time.process_time() - t) / 2000
    print(f"ebm full marching solver: {full * 1e6:.1f} us per point ({1 / full:.0f} evals/s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
