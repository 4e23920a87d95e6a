"""``mjroll kc``: the multibody SUV on a virtual kinematics-and-compliance rig."""

from __future__ import annotations

import sys

from mjroll.cli.common import (
    add_alignment_options,
    alignment_from_args,
    out_dir,
    print_json,
    report_written,
)


def register(sub) -> None:
    p = sub.add_parser(
        "kc", help="virtual K&C rig: compliance steer, camber, roll stiffness (body fixed)",
        description="Hold the body and load each tyre through a pad as a K&C rig does: "
        "bounce, roll, braking and traction (+-3 kN), lateral (+-3 kN, parallel and "
        "opposed), aligning moment (+-300 N m), steering. Each load case is the exact "
        "static equilibrium of the MuJoCo model. Writes kc.csv (the curves), kc.png and "
        "summary.json (the figures, the kinematic ride-height figures and the published "
        "ranges with their sources) and inputs.json into --out (default runs/kc, with the "
        "options that differ from the defaults and a hash of the inputs). Degrees, "
        "millimetres, kN; bump steer and camber gain in deg/m of wheel travel.")
    p.add_argument("--suspension", choices=("compliant", "rigid"), default=None,
                   help="suspension variant (default: the vehicle's, compliant)")
    p.add_argument("--vehicle", metavar="FILE",
                   help="vehicle TOML file: its [suspension] overrides (default: built-in SUV)")
    p.add_argument("--out", metavar="DIR", help="output directory (default runs/kc...)")
    p.add_argument("--force", action="store_true",
                   help="replace a result of other inputs in --out")
    p.add_argument("--maps", metavar="FILE.json",
                   help="instead of the K&C report, write the K&C maps of the vehicle in "
                   "effect (what --model kcmap drives: per corner wheel-centre position, "
                   "carrier rotation, toe, camber, spring force and damping against travel "
                   "and rack; compliance matrices; anti-roll bars; masses) as JSON "
                   "(docs/kcmap.md, 'The maps file'); derived on first use, 15-25 s, "
                   "then read from the cache")
    g = p.add_argument_group("the maps' static alignment (with --maps: the maps are measured "
                             "on the car with it, as --model kcmap runs with it)")
    add_alignment_options(g)
    p.add_argument("--json", action="store_true",
                   help="print the figures and ranges as JSON only")
    p.set_defaults(func=run)


RESULT_FILES = ("kc.csv", "kc.png", "summary.json")


def identity(args) -> dict:
    from mjroll.cli import locations as loc

    return loc.identity("kc", ["kc", *loc.vehicle_tags(args)],
                        {"suspension": args.suspension,
                         "vehicle": loc.file_input(args.vehicle)})


def cell(v) -> str:
    """A table cell: a boolean as yes/no, a number to 4 digits (no ``-0``), None as ``-``."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    text = f"{v:+z.4g}"     # z: a value that rounds to zero prints without a minus
    return "0" if text == "+0" else text


def run(args) -> int:
    from mjroll.cli import locations as loc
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
    ident = identity(args)
    out = out_dir(args.out, loc.default_dir(ident))
    earlier = loc.claim(out, ident, RESULT_FILES, args.force)
    suspension = args.suspension or veh.suspension.model
    if not args.json:
        print(f"K&C rig: {suspension} suspension ...", file=sys.stderr, flush=True)
    report = kc_report(suspension, veh.suspension.overrides(),
                       brake_front_share=veh.brake_front_share, driven=veh.driven_axle,
                       steering_ratio=veh.suspension.steering_ratio)
    with transaction():   # the files together, or none
        paths = list(write_kc(report, out))
        paths.append(loc.commit(out, ident, paths, earlier))
    if args.json:
        print_json({k: v for k, v in report.items() if k != "curves"})
        return 0
    for section in ("kinematics", "compliance"):
        print(f"{section} (front / rear):")
        names = sorted(set(report[section]["front"]) | set(report[section]["rear"]))
        for n in names:
            vals = [report[section][a].get(n) for a in ("front", "rear")]
            if not all(isinstance(v, (int, float)) or v is None for v in vals):
                continue
            cells = [cell(v) for v in vals]
            print(f"  {n:40s} {cells[0]:>11} {cells[1]:>11}")
    v = report["vehicle"]
    print(f"roll stiffness front share {v['roll_stiffness_front_share_pct']:.1f} %, roll "
          f"gradient {v['roll_gradient_deg_per_g']:.2f} deg/g, steering ratio "
          f"{v['steering_ratio']:g}:1 (c-factor {v['c_factor_mm_per_rev']:.1f} mm/rev)")
    print("each figure beside its range (kind, source; summary.json has the sources in "
          "full):")
    for r in report["ranges"]:
        unit = r["unit"]
        if unit == "true":
            val, rng, unit = ("-" if r["value"] is None else str(bool(r["value"]))), "true", ""
        else:
            val = "-" if r["value"] is None else f"{r['value']:+.4g}"
            rng = (f">= {r['low']:g}" if r["high"] >= 1e9 else f"{r['low']:g}..{r['high']:g}")
        mark = {True: "in", False: "OUTSIDE", None: "-"}[r["inside"]]
        sec = "kin" if r["section"] == "kinematics" else "K&C"
        print(f"  {sec} {r['axle']:5s} {r['figure']:38s} {val:>9} {rng:>13} {unit:7s} "
              f"{mark:7s} {r['kind']}: {r['cite']}")
    outside = [r for r in report["ranges"] if r["inside"] is False]
    print(f"published ranges: {sum(r['inside'] is True for r in report['ranges'])} of "
          f"{len(report['ranges'])} met" + ("; outside: " + ", ".join(
              f"{r['axle']} {r['figure']}" for r in outside) if outside else ""))
    report_written(paths)
    return 0


def write_map_file(args, veh) -> int:
    """``mjroll kc --maps FILE``: the maps as JSON, and what they predict of the rig."""
    from mjroll.errors import InputError
    from mjroll.kcmap.maps import map_figures, vehicle_maps, write_maps
    from mjroll.output import check_output_file, transaction

    if args.out or args.force:
        raise InputError("writes one file, the maps; --out and --force are for the K&C "
                         "report", source="--maps")
    path = check_output_file(args.maps, "--maps", (".json",))
    if not args.json:
        print("K&C maps: reading the cache or measuring them on the rig (15-25 s) ...",
              file=sys.stderr, flush=True)
    maps = vehicle_maps(veh, args.suspension, alignment_from_args(args))
    with transaction():
        write_maps(maps, path)
    figures = map_figures(maps)
    if args.json:
        print_json({"maps": str(path), "key": maps.key, "suspension": maps.suspension,
                    "figures": figures})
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
