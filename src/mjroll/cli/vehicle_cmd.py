"""``mjroll vehicle show [--vehicle FILE] [--json]``: the vehicle definition in effect."""

from __future__ import annotations

from mjroll.cli.common import print_json
from mjroll.vehicle import load_vehicle


def register(sub) -> None:
    p = sub.add_parser("vehicle", help="show the vehicle definition in effect",
                       description="Show the vehicle definition (the built-in SUV of Davari "
                       "et al. 2017, or a TOML file) with its derived figures.")
    vsub = p.add_subparsers(dest="vehicle_command", metavar="ACTION")
    vsub.required = True
    show = vsub.add_parser(
        "show", help="print the vehicle (TOML, or JSON with --json)",
        description="Print the vehicle in effect as a TOML file (a starting point for your "
        "own: every key, with the built-in values where FILE leaves them out), then its "
        "derived figures: wheelbase, static axle loads, load transfer, and the limits a "
        "cycle is checked against (traction and braking from the tyre's friction, power and "
        "torque from [powertrain]). FILE is validated exactly as every other command "
        "validates it: a bad key ends with one line naming the file and the key, exit 2.")
    show.add_argument("--vehicle", metavar="FILE", help="vehicle TOML file (default: built-in)")
    show.add_argument("--json", action="store_true", help="print JSON only")
    show.set_defaults(func=run_show)


def _limits(v) -> dict:
    from mjroll import feasibility
    from mjroll.run import make_tyre

    _, tyre = make_tyre(v)
    return feasibility.vehicle_limits(v, mu=feasibility.tyre_mu(tyre),
                                      rrc=feasibility.tyre_rrc(tyre)).to_dict()


def run_show(args) -> int:
    v = load_vehicle(args.vehicle)
    limits = _limits(v)
    if args.json:
        print_json({**v.to_dict(), "source": v.source, "derived": v.derived(),
                          "limits": limits})
        return 0
    print(f"# vehicle: {v.source}")
    print(v.to_toml().rstrip())
    print()
    print("# derived (g = 9.81 m/s^2)")
    for k, val in v.derived().items():
        print(f"# {k} = {val:.6g}")
    print("# limits a cycle is checked against (mjroll.feasibility; at standstill)")
    for k, val in limits.items():
        print(f"# {k} = {val:.6g}" if isinstance(val, float) else f"# {k} = {val}")
    return 0
