"""Runs the K&C-map vehicle on a short trace and a short curved route and saves every
number of both runs.

``python tests/kcmap_probe.py OUT.npz``: in the mode of the process (compiled, or
interpreted with ``MJROLL_PURE_PYTHON=1``); ``tests/test_kcmap.py`` compares the files of
the two modes. The maps come from the cache the calling test filled.
"""

import math
import sys

import numpy as np

from mjroll import compiled
from mjroll.cycles import Cycle
from mjroll.road.roughness import roughness_for_route
from mjroll.road.route import route_from_rows
from mjroll.run import run_cycle, run_route

TOE_CAMBER = {"toe_front_rad": math.radians(0.2), "toe_rear_rad": math.radians(0.2),
              "camber_front_rad": math.radians(-1.0), "camber_rear_rad": math.radians(-1.0)}


def trace() -> Cycle:
    return Cycle("probe", np.array([0.0, 1.0, 4.0, 6.0, 8.0, 9.0]),
                 np.array([0.0, 0.0, 6.0, 6.0, 0.0, 0.0]))


def route():
    """A 150 m road of ISO 8608 class B: straight, a clothoid into a 60 m left curve, a
    3 % climb, a bank."""
    rt = route_from_rows("probe road", [0, 40, 70, 150],
                         curvature_1pm=[0, 0, 1 / 60.0, 1 / 60.0], grade=[0, 0, 0.03, 0.03],
                         bank=[0, 0, -0.04, -0.04])
    return rt.with_surface(roughness_for_route(rt, "B", seed=2))


def main(out_path: str) -> None:
    out = {}
    runs = {"cycle": run_cycle(trace(), "kcmap", alignment=TOE_CAMBER, thermal="cold"),
            "route": run_route(route(), "kcmap", speed_limit_kmh=30.0, thermal="off")}
    for name, res in runs.items():
        for col in res.timeseries.columns:
            out[f"{name}_{col}"] = res.timeseries[col].to_numpy(dtype=float)
        for k, v in res.summary["energy_audit_J"].items():
            out[f"{name}_audit_{k}"] = np.array([v])
        out[f"{name}_rolling_loss_J"] = np.array([res.summary["rolling_loss_J"]])
    np.savez(out_path, **out)
    print("interpreted" if compiled.INTERPRETED else "compiled")


if __name__ == "__main__":
    main(sys.argv[1])
