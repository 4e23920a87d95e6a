"""``mjroll kinematics``: parallel wheel travel of the multibody SUV (body fixed)."""

from __future__ import annotations

from mjroll.cli.common import (
    add_alignment_options,
    alignment_from_args,
    bounded_number,
    out_dir,
    print_json,
    report_written,
)

MAX_TRAVEL_MM = 120.0
DEFAULT_TRAVEL_MM = 80.0


def register(sub) -> None:
    p = sub.add_parser(
        "kinematics", help="wheel-travel kinematics of the multibody SUV (toe, camber, ...)",
        description="Parallel wheel travel of both axles with the body fixed: toe, camber, "
        "track change, wheel-centre shift, motion ratio and wheel rate per corner over "
        "+-TRAVEL; caster, kingpin, trail, scrub, roll-centre height, side-view swing arm and "
        "anti-dive/anti-lift/anti-squat at ride height. Writes kinematics.csv, "
        "kinematics.png, summary.json and inputs.json into --out (default "
        "runs/kinematics, with the options that differ from the defaults and a hash of the "
        "inputs). Angles in degrees (toe-in positive, camber negative when the top leans "
        "inboard); bump steer and camber gain in deg/m of wheel travel, as in mjroll kc.")
    p.add_argument("--travel-mm", type=bounded_number(MAX_TRAVEL_MM, "mm", low=0.0),
                   default=DEFAULT_TRAVEL_MM,
                   metavar="MM", help="wheel travel each way from ride height (default 80)")
    add_alignment_options(p)
    p.add_argument("--out", metavar="DIR", help="output directory (default runs/kinematics...)")
    p.add_argument("--force", action="store_true",
                   help="replace a result of other inputs in --out")
    p.add_argument("--json", action="store_true",
                   help="print the ride-height values, bump steer and camber gain as JSON only")
    p.set_defaults(func=run)


RESULT_FILES = ("kinematics.csv", "kinematics.png", "summary.json")


def identity(args) -> dict:
    from mjroll.cli import locations as loc

    travel = args.travel_mm if args.travel_mm != DEFAULT_TRAVEL_MM else None
    return loc.identity("kinematics",
                        ["kinematics", travel and f"travel{loc.num(travel)}mm",
                         *loc.alignment_tags(args)],
                        {"travel_mm": travel, **loc.alignment_inputs(args)})


def run(args) -> int:
    from mjroll.cli import locations as loc
    from mjroll.multibody.kinematics import kinematics_report, write_kinematics
    from mjroll.output import transaction

    ident = identity(args)
    out = out_dir(args.out, loc.default_dir(ident))
    earlier = loc.claim(out, ident, RESULT_FILES, args.force)
    report = kinematics_report(alignment_from_args(args), travel_m=args.travel_mm / 1e3)
    with transaction():   # the files together, or none
        paths = list(write_kinematics(report, out))
        paths.append(loc.commit(out, ident, paths, earlier))
    summary = report["summary"]
    if args.json:
        print_json(summary)
        return 0
    print(f"parallel wheel travel +-{args.travel_mm:g} mm, body fixed")
    print("corner   toe   camber  caster  kingpin  bump steer  camber gain  MR     wheel rate")
    print("         deg   deg     deg     deg      deg/m       deg/m               N/m")
    for c, r in summary["corners"].items():
        print(f"{c:6s} {r['toe_deg']:+z6.3f} {r['camber_deg']:+z6.3f} {r['caster_deg']:+z6.2f} "
              f"{r['kingpin_deg']:+z7.2f}  {r['bump_steer_deg_per_m']:+z9.3f}  "
              f"{r['camber_gain_deg_per_m']:+z10.3f}  {r['motion_ratio']:.3f}  "
              f"{r['wheel_rate_N_per_m']:9.0f}")
    print("corner  trail  scrub  roll centre  SVSA   anti-dive/lift  anti-lift/squat")
    print("        mm     mm     mm           m      braking %       traction %")
    for c, r in summary["corners"].items():
        brake = r.get("anti_dive_pct", r.get("anti_lift_brake_pct", 0.0))
        drive = r.get("anti_lift_traction_pct", r.get("anti_squat_pct", 0.0))
        print(f"{c:6s} {r['trail_mm']:+z6.1f} {r['scrub_radius_mm']:+z6.1f} "
              f"{r['roll_centre_height_mm']:8.1f}    {r['side_view_swing_arm_mm'] / 1e3:6.2f}  "
              f"{brake:+z9.1f}       {drive:+z9.1f}")
    print(f"(braking at a {summary['brake_front_share']:.0%} front brake share, traction on the "
          f"{summary['driven_axle']} axle; the rear trail/scrub are of its virtual axis)")
    report_written(paths)
    return 0
