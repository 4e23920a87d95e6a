"""Cost of a route run against the same cycle on the flat road: at most 1.5x.

    .venv/bin/python benchmarks/bench_route.py [--cycle nedc] [--repeat 2] [--roughness C]

Drives the multibody SUV through the cycle on the flat straight road (``run_cycle``) and on
a route as long as the cycle (:func:`benchmark_route`: curves of 250 m radius over the
cycle's first 4 km and 700 m after, with clothoids, superelevation and a +-3 % rolling
grade), smooth and with an ISO 8608 surface, interleaved ``--repeat`` times. Prints the
CPU time of this process per run (robust to the other jobs of a shared 2-core machine), the
wall time, and the ratios of the fastest runs. The road is built once per run (its set-up,
the enveloping of the surface included, is inside the timed run).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from mjroll.cycles import load_cycle
from mjroll.road.roughness import roughness_for_route
from mjroll.road.route import route_from_rows
from mjroll.run import run_cycle


def benchmark_route(length_m: float, *, tight_until_m: float = 4000.0):
    """Straights of 300 m, clothoids of 50 m and arcs of 150 m turning left and right
    (R = 250 m up to ``tight_until_m``, 700 m beyond), superelevated 4 % into each curve, on
    a grade of 3 % sin(2 pi s / 1 km)."""
    d, k, b = [0.0], [0.0], [0.0]
    s, sign = 0.0, 1.0
    while s < length_m + 600.0:
        r = 250.0 if s < tight_until_m else 700.0
        for ds, kk, bb in ((300.0, 0.0, 0.0), (50.0, sign / r, -sign * 0.04),
                           (150.0, sign / r, -sign * 0.04), (50.0, 0.0, 0.0)):
            s += ds
            d.append(s)
            k.append(kk)
            b.append(bb)
        sign = -sign
    d = np.array(d)
    g = 0.03 * np.sin(2 * np.pi * d / 1000.0)
    return route_from_rows("benchmark", d, curvature_1pm=k, grade=g, bank=b)


def _timed(cycle, options):
    c0, w0 = time.process_time(), time.perf_counter()
    r = run_cycle(cycle, "multibody", options=dict(options))
    return time.process_time() - c0, time.perf_counter() - w0, r.summary


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cycle", default="nedc")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--roughness", default="C")
    args = ap.parse_args()
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    cyc = load_cycle(args.cycle)
    route = benchmark_route(cyc.distance_m)
    rough = route.with_surface(roughness_for_route(route, args.roughness, seed=1))
    cases = {"flat": {}, "route smooth": {"route": route},
             f"route class {args.roughness}": {"route": rough}}
    from mjroll.cycles import Cycle

    _timed(Cycle("warm-up", cyc.time_s[:20], cyc.speed_mps[:20]), {"route": route})  # kernels
    best = {k: (float("inf"), float("inf")) for k in cases}
    print(f"{args.cycle}: {cyc.distance_m:.0f} m, {cyc.duration_s:.0f} s; load average "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (2 shared cores)")
    for rep in range(args.repeat):
        for name, opts in cases.items():
            cpu, wall, s = _timed(cyc, opts)
            best[name] = (min(best[name][0], cpu), min(best[name][1], wall))
            extra = (f", lateral offset max {s['lateral_offset_max_m']:.2f} m"
                     if "lateral_offset_max_m" in s else "")
            print(f"  [{rep + 1}] {name:<16} cpu {cpu:6.2f} s  wall {wall:6.2f} s  "
                  f"rolling loss {s['rolling_loss_J'] / 1e3:8.1f} kJ  residual "
                  f"{s['energy_balance_residual_rel']:.1e}{extra}", flush=True)
    c0, w0 = best["flat"]
    for name in list(cases)[1:]:
        c, w = best[name]
        print(f"{name}: {c / c0:.2f}x the flat run's CPU time ({w / w0:.2f}x wall), "
              "fastest of each")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
