"""Memory of a route and its road tables: what the longest route and the largest surface a
run accepts cost (the limits of docs/errors.md).

    .venv/bin/python benchmarks/bench_road_memory.py [--smooth-km 200] [--rough-km 20]

Each case runs in a fresh process (its peak resident memory is its own) and reports the
growth of the peak over the process's imports: a smooth, gently curved route of
``--smooth-km`` (stations every 0.5 m) and a straight route of ``--rough-km`` with an ISO 8608
class C surface (two tracks at 0.05 m), each as the route and then with its
:class:`mjroll.road.lookup.RoadLookup` (the tables a multibody run builds once).
"""

from __future__ import annotations

import argparse
import subprocess
import sys

CASE = """
import resource
from mjroll.road import prepare_route
from mjroll.road.lookup import RoadLookup
from mjroll.road.route import route_from_rows

def peak():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
base = peak()
km, rough = {km}, {rough}
rt = route_from_rows("r", [0.0, km * 1e3], curvature_1pm=[0.0, 0.0 if rough else 1e-3])
if rough:
    rt = prepare_route(rt, roughness="C")
after_route = peak() - base
RoadLookup(rt, contact_length_m=0.2)
print(f"{{after_route:.0f}} {{peak() - base:.0f}}")
"""


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--smooth-km", type=float, default=200.0)
    ap.add_argument("--rough-km", type=float, default=20.0)
    args = ap.parse_args()
    for label, km, rough in (("smooth", args.smooth_km, False),
                             ("ISO 8608 class C", args.rough_km, True)):
        out = subprocess.run([sys.executable, "-c", CASE.format(km=km, rough=rough)],
                             capture_output=True, text=True, check=True).stdout.split()
        route_mb, total_mb = (float(x) for x in out)
        print(f"{label:>17}, {km:g} km: route {route_mb:.0f} MB, with its road tables "
              f"{total_mb:.0f} MB ({total_mb / km:.1f} MB per km)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
