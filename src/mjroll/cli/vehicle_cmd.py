"""``mjroll vehicle show [--vehicle FILE] [--json]``: the vehicle definition in effect."""

from __future__ import annotations

import json

from mjroll.vehicle import load_vehicle


def register(sub) -> None:
    p = sub.add_parser("vehicle", help="show the vehicle definition in effect",
                       description="Show the vehicle definition (the built-in SUV of Davari "
                       "et al. 2017, or a TOML file) with its derived figures.")
    vsub = p.add_subparsers(dest="vehicle_command", metavar="ACTION")
    vsub.required = True
    show = vsub.add_parser("show", help="print the vehicle (TOML, or JSON with --json)")
    show.add_argument("--vehicle", metavar="FILE", help="vehicle TOML file (default: built-in)")
    show.add_argument("--json", action="store_true", help="print JSON only")
    show.set_defaults(func=run_show)


def run_show(args) -> int:
    v = load_vehicle(args.vehicle)
    if args.json:
        print(json.dumps({**v.to_dict(), "source": v.source, "derived": v.derived()}, indent=2))
        return 0
    print(f"# vehicle: {v.source}")
    print(v.to_toml().rstrip())
    print()
    print("# derived (g = 9.81 m/s^2)")
    for k, val in v.derived().items():
        print(f"# {k} = {val:.6g}")
    return 0
