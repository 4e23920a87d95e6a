"""``mjroll kinematics``: parallel wheel travel of the multibody SUV (body fixed)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from mjroll.errors import InputError

MAX_TOE_DEG = 5.0
MAX_CAMBER_DEG = 10.0
MAX_TRAVEL_MM = 120.0


def _number(limit: float, unit: str, low: float | None = None):
    lo = -limit if low is None else low

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(v) or not lo <= v <= limit or (low is not None and v == low):
            raise argparse.ArgumentTypeError(f"{text} {unit} is outside {lo:g}..{limit:g} {unit}")
        return v
    return parse


def register(sub) -> None:
    p = sub.add_parser(
        "kinematics", help="wheel-travel kinematics of the multibody SUV (toe, camber, ...)",
        description="Parallel wheel travel of both axles with the body fixed: toe, camber, "
        "track change, wheel-centre shift, motion ratio and wheel rate per corner over "
        "+-TRAVEL; caster, kingpin, trail and scrub at ride height. Writes kinematics.csv, "
        "kinematics.png and summary.json into --out (default runs/kinematics). Angles in "
        "degrees (toe-in positive, camber negative when the top leans inboard).")
    toe = _number(MAX_TOE_DEG, "deg")
    camber = _number(MAX_CAMBER_DEG, "deg")
    p.add_argument("--travel-mm", type=_number(MAX_TRAVEL_MM, "mm", low=0.0), default=80.0,
                   metavar="MM", help="wheel travel each way from ride height (default 80)")
    p.add_argument("--toe", type=toe, metavar="DEG", help="static toe, both axles")
    p.add_argument("--camber", type=camber, metavar="DEG", help="static camber, both axles")
    p.add_argument("--toe-front", type=toe, metavar="DEG", help="front toe (overrides --toe)")
    p.add_argument("--toe-rear", type=toe, metavar="DEG", help="rear toe (overrides --toe)")
    p.add_argument("--camber-front", type=camber, metavar="DEG",
                   help="front camber (overrides --camber)")
    p.add_argument("--camber-rear", type=camber, metavar="DEG",
                   help="rear camber (overrides --camber)")
    p.add_argument("--out", metavar="DIR", help="output directory (default runs/kinematics)")
    p.add_argument("--json", action="store_true",
                   help="print the ride-height values, bump steer and camber gain as JSON only")
    p.set_defaults(func=run)


def _alignment(args):
    from mjroll.vehicle import Alignment

    def pick(specific, both):
        v = specific if specific is not None else both
        return 0.0 if v is None else v

    return Alignment.from_deg(
        toe_front_deg=pick(args.toe_front, args.toe), toe_rear_deg=pick(args.toe_rear, args.toe),
        camber_front_deg=pick(args.camber_front, args.camber),
        camber_rear_deg=pick(args.camber_rear, args.camber))


def run(args) -> int:
    from mjroll.multibody.kinematics import kinematics_report, write_kinematics

    out = Path(args.out) if args.out else Path("runs") / "kinematics"
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a directory", source="--out")
    report = kinematics_report(_alignment(args), travel_m=args.travel_mm / 1e3)
    paths = write_kinematics(report, out)
    summary = report["summary"]
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"parallel wheel travel +-{args.travel_mm:g} mm, body fixed")
    print("corner   toe   camber  caster  kingpin  bump steer  camber gain  MR     wheel rate")
    print("         deg   deg     deg     deg      deg/mm      deg/mm              N/m")
    for c, r in summary["corners"].items():
        print(f"{c:6s} {r['toe_deg']:+6.3f} {r['camber_deg']:+6.3f} {r['caster_deg']:+6.2f} "
              f"{r['kingpin_deg']:+7.2f}  {r['bump_steer_deg_per_mm']:+9.5f}  "
              f"{r['camber_gain_deg_per_mm']:+10.5f}  {r['motion_ratio']:.3f}  "
              f"{r['wheel_rate_N_per_m']:9.0f}")
    for p in paths:
        print(f"wrote {p}")
    return 0
