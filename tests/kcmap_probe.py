"""Runs the K&C-map vehicle and the multibody car on a short trace (toe 0.2 deg, camber
-1 deg, warm tyres) with the default SUV (through ``mjroll compare``'s ladder, the
half-cars with them) and with a vehicle file, and saves the figures of both for
``tests/test_kcmap.py``.

``python tests/kcmap_probe.py OUT.json [VEHICLE.toml]``, in the mode of the process: the
test runs it with ``MJROLL_PURE_PYTHON=1`` (the kernels interpreted, the reference:
``benchmarks/bench_kcmap.py --bitwise`` holds the compiled step to it bit for bit, and
``tests/test_compare.py`` runs the compiled step). The maps come from the cache the calling test filled.
"""

import json
import sys

import numpy as np

from mjroll import compiled
from mjroll.cycles import Cycle
from mjroll.kcmap_validation import FTP_ALIGNMENT, figures
from mjroll.run import run_cycle


def trace() -> Cycle:
    """Rest, 0 to 30 km/h in 4 s, 1 s at speed, a stop in 3 s, rest."""
    return Cycle("probe", np.array([0.0, 0.5, 4.5, 5.5, 8.5, 9.0]),
                 np.array([0.0, 0.0, 30.0, 30.0, 0.0, 0.0]) / 3.6)


def main(out_path: str, vehicle: str | None = None) -> None:
    from mjroll.compare import compare

    out = {"interpreted": compiled.INTERPRETED}
    for name, veh in (("base", None), ("vehicle", vehicle)):
        if name == "vehicle" and vehicle is None:
            continue
        if name == "base":
            # the default car through mjroll compare's ladder (its rows for the test)
            cmp = compare(trace(), alignment=FTP_ALIGNMENT, thermal="warm")
            runs = cmp["runs"]
            out["ladder"] = cmp["rows"]
        else:
            runs = {m: run_cycle(trace(), m, vehicle=veh, alignment=FTP_ALIGNMENT,
                                 thermal="warm") for m in ("kcmap", "multibody")}
        f = figures(runs["kcmap"], runs["multibody"])
        s = runs["kcmap"].summary
        ts = {m: runs[m].timeseries for m in runs}
        out[name] = {
            "figures": {k: v for k, v in f.items() if not k.startswith(("wall", "cpu",
                                                                         "speed_ratio"))},
            "kcmap_key": s["kcmap_key"], "model": s["model"],
            "audit_J": s["energy_audit_J"],
            "residual_rel": s["energy_balance_residual_rel"],
            "toe_FL_range_deg": {m: float(np.ptp(ts[m]["toe_FL_deg"])) for m in ts},
            "fz_FL_range_N": {m: float(np.ptp(ts[m]["fz_FL_N"])) for m in ts},
        }
    with open(out_path, "w") as fh:
        json.dump(out, fh, default=float)


if __name__ == "__main__":
    main(*sys.argv[1:])
