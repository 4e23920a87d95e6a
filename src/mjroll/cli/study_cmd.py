"""``mjroll study routes``: one speed trace over a flat road, curves, grades and ISO 8608
roughness; the drive work by mechanism and the roughness effect against NCHRP 720.
``mjroll study compliance``: the rolling-toe finding across the rear axle's lateral force
compliance steer."""

from __future__ import annotations

from mjroll.cli.common import (
    bounded_number,
    make_progress,
    out_dir,
    print_json,
    report_written,
    seed_number,
)
from mjroll.cli.sweep_cmd import _positive_int


def register(sub) -> None:
    from mjroll.road import EXAMPLES

    p = sub.add_parser("study", help="studies beyond the cycles (routes: curves, grades, "
                       "roughness; compliance: the rolling toe; sensitivity over sourced parameter ranges)",
                       description="Studies beyond the certification cycles.")
    ssub = p.add_subparsers(dest="study_command", metavar="STUDY")
    ssub.required = True
    r = ssub.add_parser(
        "routes", help="one speed trace on flat, curved, graded and ISO 8608 A-C roads",
        description="Drive the multibody SUV (or --model kcmap, the K&C-map vehicle, "
        "docs/kcmap.md; aero drag on, tyres from a warm start: the "
        "study's own conditions, unlike mjroll run's cold start; docs/glossary.md) with the "
        "route's driver "
        "profile over: the flat straight road, a straight smooth route (a check: the flat "
        "road's figures), the route's curves only, the route as it is, and ISO 8608 classes "
        "A, B and C on the straight route. Writes routes.csv (one row per case: rolling "
        "loss against the conventional approach, the drive work by mechanism, IRI), "
        "routes.png, summary.json (with the roughness fit against NCHRP Report 720) and "
        "inputs.json into --out (default runs/study_routes_ROUTE, with the options that "
        "differ from the defaults and a hash of the inputs). docs/roads.md, 'Study'. The 5 km "
        "rural road: about 1 min of CPU (52 s; 93 s of wall on a 2-core machine at load "
        "average 6; benchmarks/bench_readme.py --parts studies).")
    r.add_argument("--route", metavar="ROUTE", default="rural",
                   help=f"route file (.csv, .gpx, .crg) or example ({', '.join(EXAMPLES)}); "
                   "its own speed profile is the trace (default rural)")
    r.add_argument("--length-m", type=bounded_number(1e6, "m", low=0.0), metavar="M",
                   help="study only the route's first M metres (default: all of it)")
    r.add_argument("--seed", type=seed_number, default=1,
                   help="seed of the ISO 8608 surfaces, 0..2^63-1 (default 1)")
    r.add_argument("--vehicle", metavar="FILE", help="vehicle TOML file (default: built-in SUV)")
    r.add_argument("--model", choices=("multibody", "kcmap"), default="multibody",
                   help="the vehicle model (default multibody; kcmap: the K&C-map vehicle, "
                   "docs/kcmap.md)")
    r.add_argument("--out", metavar="DIR",
                   help="output directory (default runs/study_routes_ROUTE...)")
    r.add_argument("--force", action="store_true",
                   help="replace a result of other inputs in --out")
    r.add_argument("--json", action="store_true", help="print the study's figures as JSON only")
    r.add_argument("--quiet", action="store_true", help="no progress output")
    r.set_defaults(func=run_routes)
    c = ssub.add_parser(
        "compliance", help="the rolling toe: compliant against rigid-joint car across the "
        "rear lateral compliance steer",
        description="Static toe 0.2 deg and camber -1 deg make the tyres push inboard; the "
        "compliant suspension steers under that force, so the car rolls with more toe than "
        "was set. For the default car and variants whose rear lower-arm bushings' axial rates "
        "put the rear lateral force compliance steer across the production band "
        "(0.01-0.05 deg/kN, each measured on the K&C rig), the multibody SUV with the EBM "
        "tyre in its operating condition drives NEDC, FTP-75 and HWFET compliant and on "
        "rigid joints. "
        "Writes compliance.csv (one row per case and cycle), compliance.png and "
        "summary.json (the cases' K&C figures, which moved, the band of the finding) into "
        "--out (default runs/study_compliance). docs/findings.md. About 12 min on 2 "
        "busy cores, 6 min of CPU (--quick: the NEDC alone, 2.3 min of wall and 1.8 min of "
        "CPU at load average 5.5; benchmarks/bench_readme.py --parts studies [--full]).")
    c.add_argument("--quick", action="store_true",
                   help="the NEDC alone instead of NEDC, FTP-75 and HWFET")
    c.add_argument("--model", choices=("multibody", "kcmap"), default="multibody",
                   help="the vehicle model that drives the cycles (default multibody; "
                   "kcmap: the K&C-map vehicle, its maps derived from each case's car, "
                   "docs/kcmap.md)")
    c.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                   help="local worker processes (default: one per CPU; 1 runs in-process)")
    c.add_argument("--out", metavar="DIR",
                   help="output directory (default runs/study_compliance, with --quick "
                   "runs/study_compliance_quick)")
    c.add_argument("--force", action="store_true",
                   help="replace an earlier result of other inputs in --out")
    c.add_argument("--json", action="store_true", help="print the study's figures as JSON only")
    c.add_argument("--quiet", action="store_true", help="no progress output")
    c.set_defaults(func=run_compliance)

    from mjroll.cli.sensitivity_cmd import register_sensitivity

    register_sensitivity(ssub)


RESULT_FILES = ("routes.csv", "routes.png", "summary.json")
COMPLIANCE_FILES = ("compliance.csv", "compliance.png", "summary.json")


def identity(args) -> dict:
    from mjroll.cli import locations as loc

    stem, inputs = loc.route_subject(args.route)
    inputs.update({"length_m": args.length_m, "seed": args.seed if args.seed != 1 else None,
                   "vehicle": loc.file_input(args.vehicle),
                   "model": args.model if args.model != "multibody" else None})
    tags = [args.length_m and f"{loc.num(args.length_m)}m",
            args.model != "multibody" and args.model, *loc.vehicle_tags(args)]
    return loc.identity("study routes", ["study_routes", stem, *tags], inputs)


def _study(args, ident, dir_keys, files, label, compute, write):
    """A study's common frame: its folder (``--out`` or the default named by ``ident``,
    claimed before any work), ``compute(progress)``, and ``write(result, out)``'s files
    with the folder's record, all together or none. Returns the result and the paths."""
    from mjroll.cli import locations as loc
    from mjroll.output import transaction

    out = out_dir(args.out, loc.default_dir(ident, dir_keys))
    earlier = loc.claim(out, ident, files, args.force)
    progress = make_progress(args, label)
    result = compute(progress)
    if progress is not None:
        progress.done()
    with transaction():
        paths = list(write(result, out))
        paths.append(loc.commit(out, ident, paths, earlier))
    return result, paths


def run_routes(args) -> int:
    from mjroll.study import MECHANISMS_SHOWN, route_study, write_route_study

    result, paths = _study(
        args, identity(args), ("route",), RESULT_FILES, f"study routes ({args.route}, {args.model})",
        lambda progress: route_study(args.route, length_m=args.length_m, seed=args.seed,
                                     vehicle=args.vehicle, progress=progress,
                                     model=args.model),
        write_route_study)
    if args.json:
        print_json(result)
        return 0
    tr = result["trace"]
    print(f"trace: {tr['name']}, {tr['duration_s']:.0f} s, {tr['distance_m']:.0f} m, mean "
          f"{tr['mean_speed_kmh']:.1f} km/h; {result['vehicle']}")
    for what in result["conditions"].values():
        print(f"  {what}")
    cases = result["cases"]
    print("rolling loss (conventional: static loads, no alignment; thermal off: the tyres at "
          "their operating condition throughout; docs/glossary.md)")
    # (group, name, unit) per column: the study's warm start, thermal off, and the warm
    # start's extra over thermal off by cause
    heads = (("", "case", ""), ("warm start", "rolling loss", "kJ"),
             ("warm start", "vs conventional", "%"), ("thermal off", "rolling loss", "kJ"),
             ("thermal off", "vs conventional", "%"), ("extra over thermal off", "temperature",
                                                       "kJ"),
             ("extra over thermal off", "pressure", "kJ"), ("", "IRI", "m/km"))
    widths = [9] + [max(len(n), len(u)) + 2 for _, n, u in heads[1:]]
    groups, i = "", 0
    while i < len(heads):
        j = i
        while j + 1 < len(heads) and heads[j + 1][0] == heads[i][0]:
            j += 1
        span = sum(widths[i:j + 1])
        groups += f"{heads[i][0]:^{span}}" if heads[i][0] else " " * span
        i = j + 1
    print(groups.rstrip())
    for k in (1, 2):
        print("".join(f"{h[k]:<{w}}" if i == 0 else f"{h[k]:>{w}}"
                      for i, (h, w) in enumerate(zip(heads, widths))))
    for name, q in cases.items():
        iri = "" if q["iri_m_per_km"] is None else f"{q['iri_m_per_km']:.2f}"
        cells = (f"{q['rolling_loss_kJ']:.1f}", f"{q['vs_conventional_pct']:+.1f}",
                 f"{q['thermal_off_kJ']:.1f}", f"{q['thermal_off_vs_conventional_pct']:+.1f}",
                 f"{q['warm_start_temperature_kJ']:+.1f}", f"{q['warm_start_pressure_kJ']:+.1f}",
                 iri)
        print(f"{name:<{widths[0]}}" + "".join(f"{c:>{w}}" for c, w in zip(cells, widths[1:])))
    print("drive work by mechanism [kJ]")
    width = max(9, max(len(n) for n in cases) + 2)
    label_w = max(len(k[:-2].replace("_", " ")) for k in MECHANISMS_SHOWN) + 4
    print(" " * label_w + "".join(f"{n:>{width}}" for n in cases))
    for k in MECHANISMS_SHOWN:
        print(f"  {k[:-2].replace('_', ' '):<{label_w - 2}}"
              + "".join(f"{q[k[:-2] + '_kJ']:{width}.1f}" for q in cases.values()))
    print(f"  {'drive work (total)':<{label_w - 2}}"
          + "".join(f"{q['drive_work_kJ']:{width}.1f}" for q in cases.values()))
    r = result["roughness"]
    for cls, c in r["classes"].items():
        print(f"class {cls}: IRI {c['iri_m_per_km']:.2f} m/km, drive work "
              f"{c['drive_work_change_pct']:+.2f} % (tyres and dampers "
              f"{c['tyres_and_dampers_pct']:+.2f} %), {c['change_pct_per_iri']:+.2f} % per m/km")
    m = r["marginal_pct_per_iri"]
    print(f"fit {r['fit_pct_per_iri2']:.4f} % IRI^2: marginal +{m['2']:.2f} % per m/km at "
          f"IRI 2, +{m['4']:.2f} % at 4, +{m['8']:.2f} % at 8; NCHRP 720: about "
          f"+{r['nchrp720_fuel_pct_per_iri']:g} % fuel per m/km (passenger cars)")
    report_written(paths)
    return 0


def run_compliance(args) -> int:
    from mjroll.cli import locations as loc
    from mjroll.compliance_study import compliance_study, write_compliance_study

    kc = args.model != "multibody"
    ident = loc.identity("study compliance",
                         ["study_compliance", "quick" if args.quick else "",
                          args.model if kc else ""],
                         {"quick": args.quick, "model": args.model if kc else None})
    result, paths = _study(
        args, ident, (), COMPLIANCE_FILES,
        "study compliance" + (" --quick" if args.quick else "") + (f" ({args.model})"
                                                                    if kc else ""),
        lambda progress: compliance_study(quick=args.quick, workers=args.workers,
                                          progress=progress, model=args.model),
        write_compliance_study)
    if args.json:
        print_json(result)
        return 0
    al = result["static_alignment_deg"]
    print(f"static toe {al['toe']:g} deg, camber {al['camber']:g} deg (both axles); "
          f"{result['tyre']}; cycles: {', '.join(result['cycles'])}; model {result['model']}")
    print(f"{'case':<36} {'rear lat. steer':>15} {'cycle':>7} {'rear toe extra':>15} "
          f"{'loss compliant/rigid':>21}")
    for r in result["rows"]:
        print(f"{r['case']:<36} {r['rear_lateral_steer_deg_per_kN']:10.4f} deg/kN "
              f"{r['cycle']:>7} {r['rear_toe_extra_deg']:+11.4f} deg "
              f"{100 * r['rolling_toe_extra_loss_rel']:+19.3f} %")
    for c in result["cases"]:
        moved = ", ".join(f"{k} {a:.4g} -> {b:.4g}" for k, (a, b) in c["moved"].items())
        if not c["default"]:
            print(f"{c['case']}: K&C figures moved by > 5 %: {moved or 'none'}")
    for cyc, b in result["band"].items():
        lo, hi = b["rolling_toe_extra_loss_rel"]
        print(f"{cyc}: rolling-toe extra loss {100 * lo:+.3f} .. {100 * hi:+.3f} % over "
              f"{b['rear_lateral_steer_deg_per_kN'][0]:.4f}-"
              f"{b['rear_lateral_steer_deg_per_kN'][1]:.4f} deg/kN (default car "
              f"{100 * b['default']:+.3f} %)")
    for p in paths:
        print(f"wrote {p}")
    return 0
