"""``mjroll kc``: the multibody SUV on a virtual kinematics-and-compliance rig."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from mjroll.cli.common import add_alignment_options, alignment_from_args, out_dir


def register(sub) -> None:
    p = sub.add_parser(
        "kc", help="virtual K&C rig: compliance steer, camber, roll stiffness (body fixed)",
        description="Hold the body and load each tyre through a pad as a K&C rig does: "
        "bounce, roll, braking and traction (+-3 kN), lateral (+-3 kN, parallel and "
        "opposed), aligning moment (+-300 N m), steering. Each load case is the exact "
        "static equilibrium of the MuJoCo model. Writes kc.csv (the curves), kc.png and "
        "summary.json (the figures, the kinematic ride-height figures and the published "
        "ranges with their sources) into --out (default runs/kc). Degrees, millimetres, kN.")
    p.add_argument("--suspension", choices=("compliant", "rigid"), default=None,
                   help="suspension variant (default: the vehicle's, compliant)")
    p.add_argument("--vehicle", metavar="FILE",
                   help="vehicle TOML file: its [suspension] overrides (default: built-in SUV)")
    p.add_argument("--out", metavar="DIR", help="output directory (default runs/kc)")
    p.add_argument("--maps", metavar="FILE.json",
                   help="instead of the K&C report, write the K&C maps of the vehicle in "
                   "effect (what --model kcmap drives: per corner wheel-centre position, "
                   "carrier rotation, toe, camber, spring force and damping against travel "
                   "and rack; compliance matrices; anti-roll bars; masses) as JSON "
                   "(docs/kcmap.md, 'The maps file'); derived on first use, some 15 s, "
                   "then read from the cache")
    g = p.add_argument_group("the maps' static alignment (with --maps: the maps are measured "
                             "on the car with it, as --model kcmap runs with it)")
    add_alignment_options(g)
    p.add_argument("--json", action="store_true",
                   help="print the figures and ranges as JSON only")
    p.set_defaults(func=run)


def run(args) -> int:
    from mjroll.multibody.kc import kc_report, write_kc
    from mjroll.output import transaction
    from mjroll.vehicle import load_vehicle

    veh = load_vehicle(args.vehicle)
    if args.maps:
        return write_map_file(args, veh)
    for flag in ("toe", "camber", "toe_front", "toe_rear", "camber_front", "camber_rear"):
        if getattr(args, flag) is not None:
            from mjroll.errors import InputError

            raise InputError("applies to --maps (the K&C report is of the car at zero "
                             "alignment)", source="--" + flag.replace("_", "-"))
    out = out_dir(args.out, Path("runs") / "kc")
    suspension = args.suspension or veh.suspension.model
    if not args.json:
        print(f"K&C rig: {suspension} suspension ...", file=sys.stderr, flush=True)
    report = kc_report(suspension, veh.suspension.overrides(),
                       brake_front_share=veh.brake_front_share, driven=veh.driven_axle)
    with transaction():   # the three files together, or none
        paths = write_kc(report, out)
    if args.json:
        print(json.dumps({k: v for k, v in report.items() if k != "curves"}, indent=2))
        return 0
    for section in ("kinematics", "compliance"):
        print(f"{section} (front / rear):")
        names = sorted(set(report[section]["front"]) | set(report[section]["rear"]))
        for n in names:
            vals = [report[section][a].get(n) for a in ("front", "rear")]
            if not all(isinstance(v, (int, float)) or v is None for v in vals):
                continue
            cells = ["-" if v is None else f"{v:+.4g}" for v in vals]
            print(f"  {n:40s} {cells[0]:>11} {cells[1]:>11}")
    v = report["vehicle"]
    print(f"roll stiffness front share {v['roll_stiffness_front_share_pct']:.1f} %, roll "
          f"gradient {v['roll_gradient_deg_per_g']:.2f} deg/g, steering ratio "
          f"{v['steering_ratio']:g}:1 (c-factor {v['c_factor_mm_per_rev']:.1f} mm/rev)")
    outside = [r for r in report["ranges"] if r["inside"] is False]
    print(f"published ranges: {sum(r['inside'] is True for r in report['ranges'])} of "
          f"{len(report['ranges'])} met; outside: "
          + (", ".join(f"{r['axle']} {r['figure']} {r['value']:.3g} ({r['kind']} "
                       f"{r['low']:g}..{r['high']:g})" for r in outside) or "none"))
    for p in paths:
        print(f"wrote {p}")
    return 0


def write_map_file(args, veh) -> int:
    """``mjroll kc --maps FILE``: the maps as JSON, and what they predict of the rig."""
    from mjroll.errors import InputError
    from mjroll.kcmap.maps import map_figures, vehicle_maps, write_maps
    from mjroll.output import check_output_file, transaction

    if args.out:
        raise InputError("writes one file, the maps; --out is for the K&C report",
                         source="--maps")
    path = check_output_file(args.maps, "--maps", (".json",))
    if not args.json:
        print("K&C maps: reading the cache or measuring them on the rig (about 15 s) ...",
              file=sys.stderr, flush=True)
    maps = vehicle_maps(veh, args.suspension, alignment_from_args(args))
    with transaction():
        write_maps(maps, path)
    figures = map_figures(maps)
    if args.json:
        print(json.dumps({"maps": str(path), "key": maps.key, "suspension": maps.suspension,
                          "figures": figures}, indent=2))
        return 0
    print(f"K&C maps of the {maps.suspension} suspension (key {maps.key}): "
          f"{len(maps.travel_m)} travels x {len(maps.rack_m)} rack lines, unsprung "
          f"{maps.hub_mass_kg[0] + maps.wheel_mass_kg[0]:.1f} / "
          f"{maps.hub_mass_kg[2] + maps.wheel_mass_kg[2]:.1f} kg (front / rear)")
    deg = 57.29577951308232
    for axle in ("front", "rear"):
        g = figures[axle]
        print(f"  {axle:5s}: wheel rate {g['wheel_rate_Npm'] / 1e3:.2f} N/mm, bump steer "
              f"{g['bump_steer_rad_per_m'] * deg:+.2f} deg/m, camber gain "
              f"{g['camber_gain_rad_per_m'] * deg:+.2f} deg/m, brake steer "
              f"{g['brake_steer_toe_in_rad_per_N'] * deg * 1e3:+.4f} deg/kN, roll stiffness "
              f"{g['roll_stiffness_Nm_per_rad'] / deg:.0f} N m/deg")
    print(f"wrote {path}")
    return 0
