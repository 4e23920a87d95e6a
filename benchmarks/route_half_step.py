"""The route study's class C and straight cases at half the step (2.5 ms): the sinks of the
drive work, to set beside `mjroll study routes` at the default 5 ms (docs/roads.md, "Study").

    .venv/bin/python benchmarks/route_half_step.py

Prints JSON: per case the rolling loss and drive work [kJ] and the energy by mechanism [kJ].
"""

import dataclasses
import json

from mjroll.road import load_route
from mjroll.road.route import route_cycle
from mjroll.run import run_cycle
from mjroll.study import THERMAL, route_cases
from mjroll.vehicle import load_vehicle


def main() -> None:
    base = load_route("rural")
    cases, cyc = route_cases(base, 1), route_cycle(base)
    veh = load_vehicle(None)
    veh = dataclasses.replace(veh, aero=dataclasses.replace(veh.aero, enabled=True))
    out = {}
    for name in ("straight", "iso C"):
        s = run_cycle(cyc, "multibody", vehicle=veh, thermal=THERMAL,
                      options={"route": cases[name], "timestep_s": 0.0025}).summary
        out[name] = {"rolling_loss_kJ": s["rolling_loss_J"] / 1e3,
                     "drive_work_kJ": s["energy_audit_J"]["drive_work_J"] / 1e3,
                     **{k[:-2] + "_kJ": v / 1e3 for k, v in s["energy_by_mechanism_J"].items()}}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
