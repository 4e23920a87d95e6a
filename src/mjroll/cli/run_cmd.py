"""``mjroll run CYCLE ...``: one vehicle model over one cycle, against the conventional approach."""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

from mjroll.errors import InputError

# Plausible static alignment ranges; beyond them the input is a typo, not a chassis setting.
MAX_TOE_DEG = 5.0
MAX_CAMBER_DEG = 10.0


def _angle(limit: float):
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(v) or abs(v) > limit:
            raise argparse.ArgumentTypeError(
                f"{text} deg is outside -{limit:g}..{limit:g} deg")
        return v
    return parse


def _rate(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v) or not 0.1 <= v <= 10000.0:
        raise argparse.ArgumentTypeError(f"{text} Hz is outside 0.1..10000 Hz")
    return v


def register(sub) -> None:
    from mjroll.run import DEFAULT_MODEL, MODELS

    p = sub.add_parser(
        "run", help="simulate one cycle and compare with the conventional rolling loss",
        description="Drive a vehicle model through a cycle; write summary.json and "
        "timeseries.parquet into --out (default runs/CYCLE_MODEL). Angles in degrees "
        "(toe-in positive, camber negative when the top leans inboard).")
    p.add_argument("cycle", metavar="CYCLE", help="built-in cycle name or CSV path")
    p.add_argument("--model", default=DEFAULT_MODEL, choices=sorted(MODELS),
                   help=f"vehicle model (default {DEFAULT_MODEL})")
    toe, camber = _angle(MAX_TOE_DEG), _angle(MAX_CAMBER_DEG)
    p.add_argument("--toe", type=toe, metavar="DEG", help="static toe, both axles")
    p.add_argument("--camber", type=camber, metavar="DEG", help="static camber, both axles")
    p.add_argument("--toe-front", type=toe, metavar="DEG", help="front toe (overrides --toe)")
    p.add_argument("--toe-rear", type=toe, metavar="DEG", help="rear toe (overrides --toe)")
    p.add_argument("--camber-front", type=camber, metavar="DEG",
                   help="front camber (overrides --camber)")
    p.add_argument("--camber-rear", type=camber, metavar="DEG",
                   help="rear camber (overrides --camber)")
    p.add_argument("--tyre-model", metavar="NAME",
                   help="tyre model (ebm, constant, j2452, mf61; default: the vehicle's)")
    p.add_argument("--vehicle", metavar="FILE", help="vehicle TOML file (default: built-in SUV)")
    p.add_argument("--out", metavar="DIR", help="output directory (default runs/CYCLE_MODEL)")
    p.add_argument("--rate", type=_rate, metavar="HZ",
                   help="time-series sample rate (default: the model's, 10 Hz)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON only")
    p.add_argument("--plot", action="store_true",
                   help="also write the paper's figures 8-13 for this run (PNG) into --out")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    from mjroll.cli.record_opts import add_rerun_options
    add_rerun_options(p)
    p.set_defaults(func=run)


def alignment_from_args(args):
    from mjroll.vehicle import Alignment

    def pick(specific, both):
        v = specific if specific is not None else both
        return 0.0 if v is None else v

    return Alignment.from_deg(
        toe_front_deg=pick(args.toe_front, args.toe), toe_rear_deg=pick(args.toe_rear, args.toe),
        camber_front_deg=pick(args.camber_front, args.camber),
        camber_rear_deg=pick(args.camber_rear, args.camber))


def default_out_dir(cycle: str, model: str) -> Path:
    stem = Path(cycle).stem if ("/" in cycle or cycle.lower().endswith(".csv")) else cycle
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", stem.lower())
    return Path("runs") / f"{stem}_{model}"


def run(args) -> int:
    from mjroll.run import run_cycle, write_outputs

    out = Path(args.out) if args.out else default_out_dir(args.cycle, args.model)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a directory", source="--out")
    options = {}
    if args.rate is not None:
        options["rate_hz"] = args.rate
    if not args.quiet and not args.json and sys.stderr.isatty():
        options["progress"] = _progress
    from mjroll.cli.record_opts import finish_rerun, prepare_rerun
    rerun_ctx = prepare_rerun(args, options)
    result = run_cycle(args.cycle, args.model, vehicle=args.vehicle, tyre_model=args.tyre_model,
                       alignment=alignment_from_args(args), options=options)
    if options.get("progress"):
        print(file=sys.stderr)
    paths = write_outputs(result, out)
    finish_rerun(rerun_ctx, result, args)
    figs = []
    if args.plot:
        from mjroll.figures import run_figures
        figs = run_figures(result, out)
        from mjroll.multibody.alignment_figure import write_dynamic_alignment_figure
        figs += write_dynamic_alignment_figure(result, out)  # Fig. 3, multibody runs only
    s = result.summary
    if args.json:
        print(json.dumps(s, indent=2))
        return 0
    print(f"{s['cycle']}  model {s['model']}  tyre {s['tyre_model']}  "
          f"toe {s['toe_front_deg']:+.2f}/{s['toe_rear_deg']:+.2f} deg  "
          f"camber {s['camber_front_deg']:+.2f}/{s['camber_rear_deg']:+.2f} deg (front/rear)")
    print(f"  distance {s['distance_m']:.0f} m in {s['duration_s']:.0f} s")
    print(f"  rolling loss      {s['rolling_loss_J'] / 1e3:10.1f} kJ  (mean RRC "
          f"{s['mean_rrc']:.5f}, front share {s['rolling_loss_front_share']:.1%})")
    print(f"  conventional      {s['rolling_loss_conventional_J'] / 1e3:10.1f} kJ  "
          f"difference {s['rolling_loss_rel_diff']:+.2%}")
    print(f"  speed error       max {s['speed_error_max_kmh']:.3f} km/h, "
          f"rms {s['speed_error_rms_kmh']:.3f} km/h;  wall time {s['wall_time_s']:.2f} s")
    print(f"  wrote {paths['summary']} and {paths['timeseries'].name}"
          + (f" and {len(figs)} figures" if figs else ""))
    return 0


def _progress(fraction: float) -> None:
    print(f"\r  {fraction:6.1%}", end="", file=sys.stderr, flush=True)
