"""``mjroll compare CYCLE``: the ladder of vehicle models on one cycle, side by side with
their costs: the paper's half-car, a half-car reduced from the multibody model, the K&C-map
vehicle and the multibody model."""

from __future__ import annotations

import json

from mjroll.cli.common import (
    add_alignment_options,
    alignment_from_args,
    default_out_dir,
    make_progress,
    out_dir,
)


def register(sub) -> None:
    p = sub.add_parser(
        "compare", help="the ladder of vehicle models (half-cars, K&C map, multibody) on one "
        "cycle, with their costs",
        description="Run the paper's half-car, a half-car reduced from the multibody model, "
        "the K&C-map vehicle (the multibody car's suspension as K&C maps, docs/kcmap.md) and "
        "the multibody model on CYCLE; each model's distance from the multibody car (rolling "
        "loss, axle and wheel loads, toe, pitch, heave) and its cost (wall time and ratio to "
        "the multibody run); write comparison.csv, comparison.json and comparison.png into "
        "--out (default runs/CYCLE_compare), all three or none. Angles in degrees. Exit "
        "status 2 for bad input, 3 when a simulation fails.")
    p.add_argument("cycle", metavar="CYCLE", help="built-in cycle name or CSV path")
    p.add_argument("--out", metavar="DIR", help="output directory")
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


def run(args) -> int:
    from mjroll.compare import LADDER, compare, write_comparison
    from mjroll.errors import InputError
    from mjroll.output import transaction

    ladder = LADDER
    if args.ladder is not None:
        ladder = tuple(m.strip() for m in args.ladder.split(",") if m.strip())
        bad = [m for m in ladder if m not in LADDER]
        if bad or not ladder:
            raise InputError(f"{', '.join(bad) or 'empty'}: not a rung (known: "
                             f"{', '.join(LADDER)})", source="--ladder")
    out = out_dir(args.out, default_out_dir(args.cycle, "compare"))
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
        paths = write_comparison(result, out)
    if args.json:
        print(json.dumps({"cycle": result["cycle"], "models": result["rows"]}, indent=2))
        return 0
    print(f"{result['cycle']}: the ladder of vehicle models against the multibody car")
    print(f"  {'model':<17}{'loss kJ':>10}{'vs MB':>9}{'RMS dFz front N':>17}"
          f"{'RMS dFz rear N':>16}{'wheel dFz':>10}{'RMS dtoe deg':>14}"
          f"{'RMS dpitch deg':>16}{'wall s':>9}{'cost':>8}")
    for r in result["rows"]:
        print(f"  {r['model']:<17}{r['rolling_loss_J'] / 1e3:10.2f}"
              f"{r['rolling_loss_rel_diff_to_multibody']:+9.3%}"
              f"{r['rms_front_axle_load_diff_N']:17.1f}{r['rms_rear_axle_load_diff_N']:16.1f}"
              f"{r['rms_wheel_load_diff_max_rel']:10.2%}{r['rms_toe_diff_max_deg']:14.4f}"
              f"{r['rms_pitch_diff_rad'] * 57.29577951308232:16.4f}{r['wall_time_s']:9.2f}"
              f"{r['cost_rel_to_multibody']:8.3f}")
    maps = ("" if result["kcmap_maps_s"] is None else
            f"; the K&C maps took {result['kcmap_maps_s']:.2f} s to derive or read before "
            "their run")
    print(f"  (wheel dFz: the largest wheel's RMS load difference over its static load; cost: "
          f"wall time over the multibody run's{maps})")
    print(f"  wrote {paths[0]}, {paths[2].name} and {paths[1].name}")
    return 0

