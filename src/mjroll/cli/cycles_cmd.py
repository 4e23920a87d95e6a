"""``mjroll cycles [NAME_OR_PATH ...] [--json] [--plot FILE.png]``: cycle statistics."""

from __future__ import annotations

import json
from pathlib import Path

from mjroll import cycles as cyc
from mjroll.errors import InputError
from mjroll.output import save_figure


def register(sub) -> None:
    p = sub.add_parser("cycles", help="statistics (and plots) of driving cycles",
                       description="Print the statistics of the built-in driving cycles, or of "
                       "the named ones (built-in names or CSV paths).")
    p.add_argument("cycles", nargs="*", metavar="NAME_OR_PATH",
                   help=f"built-in cycle ({', '.join(cyc.BUILTIN_CYCLES)}) or CSV file; "
                   "default: every built-in cycle")
    p.add_argument("--json", action="store_true", help="print a JSON list only")
    p.add_argument("--plot", metavar="FILE.png", help="draw the speed trace(s) into FILE.png")
    p.set_defaults(func=run)


def run(args) -> int:
    names = args.cycles or list(cyc.BUILTIN_CYCLES)
    loaded = [cyc.load_cycle(n) for n in names]
    stats = [c.stats() for c in loaded]
    if args.plot:
        path = Path(args.plot)
        if path.suffix.lower() not in (".png", ".pdf", ".svg"):
            raise InputError("the plot file must end in .png, .pdf or .svg", source="--plot")
        save_figure(path, cyc.plot_traces(loaded))
    if args.json:
        print(json.dumps([s.to_dict() for s in stats], indent=2))
        return 0
    head = (f"{'cycle':<12} {'duration s':>10} {'distance m':>11} {'mean km/h':>9} "
            f"{'max km/h':>8} {'max acc m/s2':>12} {'max dec m/s2':>12}")
    print(head)
    for s in stats:
        print(f"{s.name:<12} {s.duration_s:>10.0f} {s.distance_m:>11.1f} {s.mean_speed_kmh:>9.2f} "
              f"{s.max_speed_kmh:>8.2f} {s.max_accel_mps2:>12.3f} {s.max_decel_mps2:>12.3f}")
    if args.plot:
        print(f"wrote {args.plot}")
    return 0
