"""``mjroll cycles [NAME_OR_PATH ...] [--json] [--plot [FILE]]``: cycle statistics."""

from __future__ import annotations

from mjroll import cycles as cyc
from mjroll.cli.common import add_plot_option, plot_file, print_json, report_written
from mjroll.output import save_figure


def register(sub) -> None:
    p = sub.add_parser("cycles", help="statistics (and plots) of driving cycles",
                       description="Print the statistics of the built-in driving cycles, or of "
                       "the named ones (built-in names or CSV paths), and whether the vehicle "
                       "can drive each (traction, braking, power and torque against the "
                       "trace's demand: mjroll.feasibility).")
    p.add_argument("cycles", nargs="*", metavar="NAME_OR_PATH",
                   help=f"built-in cycle ({cyc.cycle_names_text()}) or CSV file; "
                   "default: every built-in cycle")
    p.add_argument("--vehicle", metavar="FILE",
                   help="vehicle TOML file the traces are checked against (default: built-in)")
    p.add_argument("--json", action="store_true", help="print a JSON list only")
    add_plot_option(p, "the speed trace(s)", "runs/cycles_NAMES.png")
    p.set_defaults(func=run)


def run(args) -> int:
    from mjroll import feasibility
    from mjroll.run import make_tyre
    from mjroll.vehicle import load_vehicle

    names = args.cycles or list(cyc.BUILTIN_CYCLES)
    figure = None
    if args.plot is not None:
        figure = plot_file(args) or default_plot(args.cycles)
    loaded = [cyc.load_cycle(n) for n in names]
    vehicle = load_vehicle(args.vehicle)
    _, tyre = make_tyre(vehicle)
    mu, rrc = feasibility.tyre_mu(tyre), feasibility.tyre_rrc(tyre)
    checks = [feasibility.check_trace(c, vehicle, mu=mu, rrc=rrc) for c in loaded]
    stats = [c.stats() for c in loaded]
    if figure is not None:
        save_figure(figure, cyc.plot_traces(loaded))
    if args.json:
        out = []
        for s, f in zip(stats, checks):
            first = f.first()
            out.append({**s.to_dict(), "drivable": f.ok,
                        "first_violation": None if first is None else {
                            "time_s": first.time_s, "kind": first.kind,
                            "message": first.message}})
        print_json(out)
        return 0
    head = (f"{'cycle':<12} {'duration s':>10} {'distance m':>11} {'mean km/h':>9} "
            f"{'max km/h':>8} {'max acc m/s2':>12} {'max dec m/s2':>12}  drivable")
    print(head)
    for s, f in zip(stats, checks):
        print(f"{s.name:<12} {s.duration_s:>10.0f} {s.distance_m:>11.1f} {s.mean_speed_kmh:>9.2f} "
              f"{s.max_speed_kmh:>8.2f} {s.max_accel_mps2:>12.3f} {s.max_decel_mps2:>12.3f}  "
              f"{'yes' if f.ok else 'NO'}")
    for s, f in zip(stats, checks):
        first = f.first()
        if first is not None:
            print(f"  {s.name}: not drivable by {vehicle.name}: at t = {first.time_s:g} s "
                  f"{first.message}")
    if figure is not None:
        report_written([figure])
    return 0


def default_plot(names: list[str]):
    """``runs/cycles_all.png`` for the built-in set, else the cycles' names (a file's stem
    and a hash of its content): the traces are all the figure depends on."""
    from mjroll.cli import locations as loc
    from mjroll.output import FIGURE_SUFFIXES, check_output_file

    subjects = [loc.cycle_subject(n) for n in names] if names else []
    inputs = {"cycles": [i for _, i in subjects]} if subjects else {}
    ident = loc.identity("cycles", ["cycles", *([s for s, _ in subjects] or ["all"])], inputs)
    files = any("cycle_sha256" in i for _, i in subjects)
    name = loc.default_name(ident, () if files else ("cycles",))
    return check_output_file(loc.RUNS_DIR / f"{name}.png", "--plot", FIGURE_SUFFIXES)
