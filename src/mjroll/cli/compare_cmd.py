"""``mjroll compare CYCLE``: the ladder of vehicle models on one cycle, side by side with
their costs: the paper's half-car, a half-car reduced from the multibody model, the K&C-map
vehicle and the multibody model."""

from __future__ import annotations

from mjroll.cli.common import (
    add_alignment_options,
    alignment_from_args,
    make_progress,
    out_dir,
    print_json,
    report_written,
)


def register(sub) -> None:
    p = sub.add_parser(
        "compare", help="the ladder of vehicle models (half-cars, K&C map, multibody) on one "
        "cycle, with their costs",
        description="Run the paper's half-car, a half-car reduced from the multibody model, "
        "the K&C-map vehicle (the multibody car's suspension as K&C maps, docs/kcmap.md) and "
        "the multibody model on CYCLE; each model's distance from the multibody car (rolling "
        "loss, axle and wheel loads, toe, pitch, heave) and its cost (wall time and ratio to "
        "the multibody run); write comparison.csv, comparison.json, comparison.png and "
        "inputs.json into --out (default: runs/CYCLE_compare, with the options that differ "
        "from the defaults and a hash of the inputs), all or none. Angles in degrees. Exit "
        "status 2 for bad input, 3 when a simulation fails.")
    from mjroll.cycles import cycle_names_text

    p.add_argument("cycle", metavar="CYCLE",
                   help=f"built-in cycle ({cycle_names_text()}) or CSV path")
    p.add_argument("--out", metavar="DIR", help="output directory")
    p.add_argument("--force", action="store_true",
                   help="replace a result of other inputs in --out")
    add_alignment_options(p)
    p.add_argument("--tyre-model", metavar="NAME", help="tyre model (default: the vehicle's)")
    p.add_argument("--vehicle", metavar="FILE", help="vehicle TOML file (default: built-in SUV)")
    p.add_argument("--suspension", choices=("compliant", "rigid"), default=None,
                   help="multibody suspension variant (default: the vehicle's, compliant); "
                   "the reduced half-car and the K&C maps are reduced from it")
    p.add_argument("--ladder", metavar="LIST", default=None,
                   help="the rungs to run, comma-separated, of halfcar_paper, halfcar_reduced, "
                   "kcmap, multibody (default all; the multibody car, the reference, always "
                   "runs)")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON only")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=run)


RESULT_FILES = ("comparison.csv", "comparison.json", "comparison.png")


def _ladder(args) -> tuple:
    from mjroll.compare import LADDER
    from mjroll.errors import InputError

    if args.ladder is None:
        return LADDER
    ladder = tuple(m.strip() for m in args.ladder.split(",") if m.strip())
    bad = [m for m in ladder if m not in LADDER]
    if bad or not ladder:
        raise InputError(f"{', '.join(bad) or 'empty'}: not a rung (known: "
                         f"{', '.join(LADDER)})", source="--ladder")
    return ladder


def identity(args) -> dict:
    from mjroll.cli import locations as loc
    from mjroll.compare import LADDER

    stem, inputs = loc.cycle_subject(args.cycle)
    inputs.update(loc.alignment_inputs(args))
    ladder = _ladder(args)
    inputs.update({"tyre_model": args.tyre_model, "vehicle": loc.file_input(args.vehicle),
                   "suspension": args.suspension,
                   "ladder": None if set(ladder) == set(LADDER) else sorted(ladder)})
    return loc.identity("compare", [stem, "compare", *loc.alignment_tags(args),
                                    *loc.vehicle_tags(args)], inputs)


def run(args) -> int:
    from mjroll.cli import locations as loc
    from mjroll.compare import compare, write_comparison
    from mjroll.output import transaction

    ladder = _ladder(args)
    ident = identity(args)
    out = out_dir(args.out, loc.default_dir(ident, ("cycle",)))
    earlier = loc.claim(out, ident, RESULT_FILES, args.force)
    options = {}
    if args.suspension:
        options["suspension"] = args.suspension
    progress = make_progress(args, f"compare {args.cycle} (multibody run)")
    if progress is not None:
        options["progress"] = progress
    result = compare(args.cycle, vehicle=args.vehicle, tyre_model=args.tyre_model,
                     alignment=alignment_from_args(args), options=options, models=ladder)
    if progress is not None:
        progress.done()
    with transaction():
        paths = list(write_comparison(result, out))
        paths.append(loc.commit(out, ident, paths, earlier))
    if args.json:
        print_json({"cycle": result["cycle"], "tyres": result["tyres"],
                    "models": result["rows"]})
        return 0
    print(f"{result['cycle']}: the ladder of vehicle models against the multibody car "
          f"(tyres: {result['tyres']}); each model's RMS difference from the multibody over "
          "the cycle, on the multibody's time grid, and its cost")
    heads = (("model", ""), ("rolling loss", "kJ"), ("vs multibody", "%"),
             ("front axle load", "RMS diff, N"), ("rear axle load", "RMS diff, N"),
             ("wheel load", "RMS diff, %"), ("toe", "RMS diff, deg"),
             ("pitch", "RMS diff, deg"), ("wall time", "s"), ("cost", "x multibody"))
    widths = (17, 14, 14, 17, 16, 13, 15, 15, 11, 13)
    for k in (0, 1):
        print("  " + "".join(f"{h[k]:<{w}}" if i == 0 else f"{h[k]:>{w}}"
                             for i, (h, w) in enumerate(zip(heads, widths))))
    for r in result["rows"]:
        cells = (f"{r['rolling_loss_J'] / 1e3:.2f}",
                 f"{100 * r['rolling_loss_rel_diff_to_multibody']:+.3f}",
                 f"{r['rms_front_axle_load_diff_N']:.1f}",
                 f"{r['rms_rear_axle_load_diff_N']:.1f}",
                 f"{100 * r['rms_wheel_load_diff_max_rel']:.2f}",
                 f"{r['rms_toe_diff_max_deg']:.4f}",
                 f"{r['rms_pitch_diff_rad'] * 57.29577951308232:.4f}",
                 f"{r['wall_time_s']:.2f}", f"{r['cost_rel_to_multibody']:.3f}")
        print(f"  {r['model']:<{widths[0]}}" + "".join(f"{c:>{w}}"
                                                       for c, w in zip(cells, widths[1:])))
    maps = ("" if result["kcmap_maps_s"] is None else
            f"; the K&C maps took {result['kcmap_maps_s']:.2f} s to derive or read before "
            "their run")
    print(f"  (wheel load: the largest wheel's RMS load difference over its static load; "
          f"cost: wall time over the multibody run's{maps})")
    report_written(paths)
    return 0
