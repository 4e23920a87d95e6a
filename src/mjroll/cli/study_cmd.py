"""``mjroll study routes``: one speed trace over a flat road, curves, grades and ISO 8608
roughness; the drive work by mechanism and the roughness effect against NCHRP 720."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from mjroll.cli.common import bounded_number, make_progress, out_dir


def register(sub) -> None:
    from mjroll.road import EXAMPLES

    p = sub.add_parser("study", help="studies beyond the cycles (routes: curves, grades, "
                       "roughness)", description="Studies beyond the certification cycles.")
    ssub = p.add_subparsers(dest="study_command", metavar="STUDY")
    ssub.required = True
    r = ssub.add_parser(
        "routes", help="one speed trace on flat, curved, graded and ISO 8608 A-C roads",
        description="Drive the multibody SUV (or --model kcmap, the K&C-map vehicle; aero on, "
        "warm tyres) with the route's driver profile over: the flat straight road, a straight smooth route (a check: the flat "
        "road's figures), the route's curves only, the route as it is, and ISO 8608 classes "
        "A, B and C on the straight route. Writes routes.csv (one row per case: rolling "
        "loss against the conventional approach, the drive work by mechanism, IRI), "
        "routes.png and summary.json (with the roughness fit against NCHRP Report 720) into "
        "--out (default runs/study_routes). docs/roads.md, 'Study'. About 40 s for the "
        "5 km rural road.")
    r.add_argument("--route", metavar="ROUTE", default="rural",
                   help=f"route file (.csv, .gpx, .crg) or example ({', '.join(EXAMPLES)}); "
                   "its own speed profile is the trace (default rural)")
    r.add_argument("--length-m", type=bounded_number(1e6, "m", low=0.0), metavar="M",
                   help="study only the route's first M metres (default: all of it)")
    r.add_argument("--seed", type=int, default=1, help="seed of the ISO 8608 surfaces (default 1)")
    r.add_argument("--vehicle", metavar="FILE", help="vehicle TOML file (default: built-in SUV)")
    r.add_argument("--model", choices=("multibody", "kcmap"), default="multibody",
                   help="the vehicle model (default multibody; kcmap: the K&C-map vehicle, "
                   "docs/kcmap.md)")
    r.add_argument("--out", metavar="DIR", help="output directory (default runs/study_routes)")
    r.add_argument("--json", action="store_true", help="print the study's figures as JSON only")
    r.add_argument("--quiet", action="store_true", help="no progress output")
    r.set_defaults(func=run_routes)


def run_routes(args) -> int:
    from mjroll.output import transaction
    from mjroll.study import MECHANISMS_SHOWN, route_study, write_route_study

    out = out_dir(args.out, Path("runs") / "study_routes")
    progress = make_progress(args, f"study routes ({args.route}, {args.model})")
    result = route_study(args.route, length_m=args.length_m, seed=args.seed,
                         vehicle=args.vehicle, progress=progress, model=args.model)
    if progress is not None:
        progress.done()
    with transaction():
        paths = write_route_study(result, out)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    tr = result["trace"]
    print(f"trace: {tr['name']}, {tr['duration_s']:.0f} s, {tr['distance_m']:.0f} m, mean "
          f"{tr['mean_speed_kmh']:.1f} km/h; {result['vehicle']}")
    shown = [k[:-2] for k in MECHANISMS_SHOWN]
    print(f"{'case':<9} {'loss kJ':>8} {'vs conv.':>9} {'drive kJ':>9} "
          + " ".join(f"{k.replace('_', ' ')[:10]:>10}" for k in shown) + "  IRI m/km")
    for name, q in result["cases"].items():
        iri = "" if q["iri_m_per_km"] is None else f"{q['iri_m_per_km']:.2f}"
        print(f"{name:<9} {q['rolling_loss_kJ']:8.1f} {q['vs_conventional_pct']:+8.1f}% "
              f"{q['drive_work_kJ']:9.1f} " + " ".join(f"{q[k + '_kJ']:10.1f}" for k in shown)
              + f"  {iri}")
    r = result["roughness"]
    for cls, c in r["classes"].items():
        print(f"class {cls}: IRI {c['iri_m_per_km']:.2f} m/km, drive work "
              f"{c['drive_work_change_pct']:+.2f} % (tyres and dampers "
              f"{c['tyres_and_dampers_pct']:+.2f} %), {c['change_pct_per_iri']:+.2f} % per m/km")
    m = r["marginal_pct_per_iri"]
    print(f"fit {r['fit_pct_per_iri2']:.4f} % IRI^2: marginal +{m['2']:.2f} % per m/km at "
          f"IRI 2, +{m['4']:.2f} % at 4, +{m['8']:.2f} % at 8; NCHRP 720: about "
          f"+{r['nchrp720_fuel_pct_per_iri']:g} % fuel per m/km (passenger cars)")
    for p in paths:
        print(f"wrote {p}", file=sys.stderr)
    return 0
