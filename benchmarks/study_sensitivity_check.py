"""The README's sensitivity study against quadrature, and its Sobol' indices' convergence.

The study: ``mjroll study sensitivity --model halfcar --cycle nedc --vary toe_deg=0:0.5
--vary ambient_c=-7:30 --method sobol --samples N`` for N = 64, 128, 256, 512, 1024 into one
folder (each larger N reuses the smaller ones' runs: the Sobol' rows of N are the first of
2N), and the same two-parameter variance decomposition by tensor Gauss-Legendre quadrature
on the real model: every node a :func:`mjroll.run.run_cycle` run (what ``mjroll run``
calls), the toe effect against a run at zero toe per ambient node; no SALib, no design.

    .venv/bin/python benchmarks/study_sensitivity_check.py --out runs/sens_check
    .venv/bin/python benchmarks/study_sensitivity_check.py --samples 64,128 --nodes 4,6,8

Prints markdown tables (docs/sensitivity.md, "Checks").
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def gauss(n, lo, hi):
    x, w = np.polynomial.legendre.leggauss(n)
    return lo + (hi - lo) * (x + 1.0) / 2.0, w / 2.0


def decomposition(f, w1, w2):
    w = np.outer(w1, w2)
    mean = float(np.sum(w * f))
    var = float(np.sum(w * (f - mean) ** 2))
    v1 = float(np.sum(w1 * (f @ w2 - mean) ** 2))
    v2 = float(np.sum(w2 * (w1 @ f - mean) ** 2))
    return {"toe_deg": (v1 / var, 1.0 - v2 / var), "ambient_c": (v2 / var, 1.0 - v1 / var)}


def quadrature(cycle: str, n: int) -> dict:
    from mjroll.run import run_cycle
    from mjroll.vehicle import Alignment

    xt, wt = gauss(n, 0.0, 0.5)
    xa, wa = gauss(n, -7.0, 30.0)

    def loss(t, a):
        return run_cycle(cycle, "halfcar", alignment=Alignment.from_deg(t, t),
                         thermal={"mode": "cold", "ambient_c": a}).summary["rolling_loss_J"]

    f0 = np.array([loss(0.0, a) for a in xa])
    f = np.array([[loss(t, a) for a in xa] for t in xt])
    return {"rolling_loss_J": decomposition(f, wt, wa),
            "toe_effect_rel": decomposition(f / f0[None, :] - 1.0, wt, wa)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycle", default="nedc")
    ap.add_argument("--samples", default="64,128,256,512,1024")
    ap.add_argument("--nodes", default="4,6,8")
    ap.add_argument("--out", default="runs/sens_check")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    from mjroll import sensitivity as se

    params = [se.parse_vary("toe_deg=0:0.5"), se.parse_vary("ambient_c=-7:30")]
    outs = ("rolling_loss_J", "toe_effect_rel")
    quads = {}
    for n in (int(x) for x in args.nodes.split(",")):
        t0 = time.perf_counter()
        quads[n] = quadrature(args.cycle, n)
        print(f"quadrature n = {n}: {n * n + n} runs, {time.perf_counter() - t0:.1f} s",
              file=sys.stderr)
    studies = {}
    for n in (int(x) for x in args.samples.split(",")):
        t0 = time.perf_counter()
        study = se.Study("sobol", "halfcar", params, samples=n, cycle=args.cycle)
        studies[n] = se.run_study(study, args.out, workers=args.workers)
        print(f"study N = {n}: {studies[n].runs}, {time.perf_counter() - t0:.1f} s",
              file=sys.stderr)
    best = max(quads)
    for name in outs:
        print(f"\n{name}: S1 / ST per N, with the 95 % bootstrap half-widths; last rows the "
              "quadrature")
        print("| N | S1 toe | ST toe | S1 ambient | ST ambient |")
        print("|---|---|---|---|---|")
        for n, r in studies.items():
            rows = {x["parameter"]: x for x in r.indices[name]}
            t, a = rows["toe_deg"], rows["ambient_c"]
            print(f"| {n} | {t['S1']:.4f} +- {t['S1_conf']:.3f} | {t['ST']:.4f} +- "
                  f"{t['ST_conf']:.3f} | {a['S1']:.4f} +- {a['S1_conf']:.3f} | "
                  f"{a['ST']:.4f} +- {a['ST_conf']:.3f} |")
        for n, q in quads.items():
            d = q[name]
            print(f"| quadrature, {n} x {n} nodes | {d['toe_deg'][0]:.4f} | {d['toe_deg'][1]:.4f} "
                  f"| {d['ambient_c'][0]:.4f} | {d['ambient_c'][1]:.4f} |")
        largest = max(studies)
        rows = {x["parameter"]: x for x in studies[largest].indices[name]}
        err = max(abs(rows[p][k] - quads[best][name][p][j]) for p in ("toe_deg", "ambient_c")
                  for j, k in enumerate(("S1", "ST")))
        print(f"\nlargest |study (N = {largest}) - quadrature ({best} x {best})|: {err:.4f}")
    r = studies[max(studies)]
    print("\nbands (N = %d, the A and B rows):" % max(studies))
    for name, b in r.outputs.items():
        print(f"  {name}: p5 {b['p5']:.6g}, p50 {b['p50']:.6g}, p95 {b['p95']:.6g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
