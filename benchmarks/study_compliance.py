"""What the compliant suspension changes (issue 12): dynamic toe and camber and the rolling loss
against the conventional approach, compliant against rigid, with and without static
alignment, on NEDC, FTP-75, HWFET, WLTC and US06 (multibody model, EBM tyre).

    .venv/bin/python benchmarks/study_compliance.py [--workers 2] [--out runs/study_compliance]
        [--toe 0.2] [--camber -1.0] [--cycles nedc,ftp75,hwfet,wltc,us06] [--thermal off]

The tyres run in their operating condition (``--thermal off``, the paper's assumption and
the conventional approach's, which has no thermal model), so that "vs conventional"
compares like with like and the suspension is the only difference; ``--thermal cold``
(the run's default, a cold start at the cycle's regulatory temperature) or ``warm`` runs
the study with the thermal model.

Writes ``study.json`` and ``study.md`` (the tables of docs/multibody_sim.md) into --out and
prints them. Dynamic toe and camber are the left wheels' (the right ones mirror them),
measured relative to the body (toe) and the road (camber) at 10 Hz over the whole cycle,
minus the static setting: range (max - min) and RMS. Progress goes to stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np


def one(job):
    from mjroll.run import run_cycle
    from mjroll.vehicle import Alignment

    cycle, suspension, toe, camber, thermal = job
    al = Alignment.from_deg(toe_front_deg=toe, toe_rear_deg=toe, camber_front_deg=camber,
                            camber_rear_deg=camber)
    t0 = time.perf_counter()
    r = run_cycle(cycle, "multibody", alignment=al, options={"suspension": suspension},
                  thermal=thermal)
    ts, s = r.timeseries, r.summary
    moving = ts["speed_mps"].to_numpy() > 0.5
    out = {"cycle": cycle, "suspension": suspension, "toe_deg": toe, "camber_deg": camber,
           "thermal_mode": s.get("thermal_mode"),
           "rolling_loss_kJ": s["rolling_loss_J"] / 1e3,
           "conventional_kJ": s["rolling_loss_conventional_J"] / 1e3,
           "rel_diff_pct": 100 * s["rolling_loss_rel_diff"],
           "residual_pct": 100 * s["energy_balance_residual_rel"],
           "closure_mm": 1e3 * s["loop_closure_max_m"],
           "real_time_factor": s["real_time_factor"], "wall_s": time.perf_counter() - t0}
    for c in ("FL", "RL"):
        for q, static in (("toe", toe), ("camber", camber)):
            x = ts[f"{q}_{c}_deg"].to_numpy()[moving] - static
            out[f"{q}_{c}_range_deg"] = float(x.max() - x.min()) if x.size else 0.0
            out[f"{q}_{c}_rms_deg"] = float(np.sqrt(np.mean(x * x))) if x.size else 0.0
            out[f"{q}_{c}_min_deg"] = float(x.min()) if x.size else 0.0
            out[f"{q}_{c}_max_deg"] = float(x.max()) if x.size else 0.0
    return out


def tables(rows: list[dict]) -> str:
    lines = ["| cycle | suspension | static toe/camber [deg] | loss [kJ] | vs conventional | "
             "toe FL range / RMS [deg] | toe RL range / RMS | camber FL range / RMS | "
             "camber RL range / RMS | residual | closure [mm] |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['cycle']} | {r['suspension']} | {r['toe_deg']:+.1f} / {r['camber_deg']:+.1f} "
            f"| {r['rolling_loss_kJ']:.1f} | {r['rel_diff_pct']:+.3f} % "
            f"| {r['toe_FL_range_deg']:.3f} / {r['toe_FL_rms_deg']:.3f} "
            f"| {r['toe_RL_range_deg']:.3f} / {r['toe_RL_rms_deg']:.3f} "
            f"| {r['camber_FL_range_deg']:.3f} / {r['camber_FL_rms_deg']:.3f} "
            f"| {r['camber_RL_range_deg']:.3f} / {r['camber_RL_rms_deg']:.3f} "
            f"| {r['residual_pct']:.4f} % | {r['closure_mm']:.4f} |")
    # the compliant car against the rigid one, per cycle and alignment
    lines += ["", "| cycle | static toe/camber [deg] | loss compliant vs rigid | "
              "vs conventional: rigid -> compliant |", "|---|---|---|---|"]
    by = {(r["cycle"], r["toe_deg"], r["camber_deg"], r["suspension"]): r for r in rows}
    for (cyc, toe, cam, susp), r in by.items():
        if susp != "compliant" or (cyc, toe, cam, "rigid") not in by:
            continue
        g = by[(cyc, toe, cam, "rigid")]
        lines.append(f"| {cyc} | {toe:+.1f} / {cam:+.1f} | "
                     f"{100 * (r['rolling_loss_kJ'] / g['rolling_loss_kJ'] - 1):+.3f} % | "
                     f"{g['rel_diff_pct']:+.3f} % -> {r['rel_diff_pct']:+.3f} % |")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/study_compliance")
    ap.add_argument("--toe", type=float, default=0.2)
    ap.add_argument("--camber", type=float, default=-1.0)
    ap.add_argument("--cycles", default="nedc,ftp75,hwfet,wltc,us06")
    ap.add_argument("--thermal", default="off", choices=("off", "cold", "warm"))
    a = ap.parse_args()
    jobs = [(c, s, t, k, a.thermal) for c in a.cycles.split(",") for (t, k) in ((0.0, 0.0),
                                                                     (a.toe, a.camber))
            for s in ("compliant", "rigid")]
    rows = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=a.workers) as pool:
        for i, r in enumerate(pool.map(one, jobs), 1):
            rows.append(r)
            print(f"[{i}/{len(jobs)}] {r['cycle']} {r['suspension']} toe {r['toe_deg']:+.1f} "
                  f"camber {r['camber_deg']:+.1f}: {r['rel_diff_pct']:+.3f} % "
                  f"({r['wall_s']:.0f} s, {time.perf_counter() - t0:.0f} s in all)",
                  file=sys.stderr, flush=True)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "study.json").write_text(json.dumps(rows, indent=2))
    md = tables(rows)
    (out / "study.md").write_text(md)
    print(md)


if __name__ == "__main__":
    main()
