"""``mjroll run CYCLE ...``: one vehicle model over one cycle, against the conventional approach."""

from __future__ import annotations

from pathlib import Path

from mjroll.cli.common import (
    add_alignment_options,
    add_route_options,
    add_thermal_options,
    alignment_from_args,
    bounded_number,
    add_plot_option,
    make_progress,
    out_dir,
    plot_file,
    print_json,
    report_written,
    route_option_values,
    thermal_from_args,
)


def register(sub) -> None:
    from mjroll.cycles import cycle_names_text
    from mjroll.run import DEFAULT_MODEL, MAX_RATE_HZ, MODELS
    from mjroll.multibody.sim import DEFAULT_TIMESTEP_S as MB_STEP_S
    from mjroll.road import EXAMPLES as ROAD_EXAMPLES

    p = sub.add_parser(
        "run", help="simulate one cycle and compare with the conventional rolling loss",
        description="Drive a vehicle model through a cycle; write summary.json, "
        "timeseries.parquet and inputs.json into --out, all files of the run together or "
        "none. The default folder is named by the run's inputs: runs/CYCLE_MODEL when "
        "every option is at its default, else the options that differ and a hash of all "
        "inputs (runs/ftp75_halfcar_toe0.25-3924b624); a folder holding the result of "
        "other inputs is not replaced without --force. Angles in degrees (toe-in positive, "
        "camber negative when the top leans inboard). Exit status 2 for bad input, 3 when "
        "the simulation fails or the trace is physically impossible for the vehicle "
        "(docs/errors.md).")
    p.add_argument("cycle", metavar="CYCLE|ROUTE",
                   help=f"built-in cycle ({cycle_names_text()}; outputs are named by the "
                   "first name), "
                   "the path of a CSV file with time_s and speed_kmh|speed_mps|speed_mph, or "
                   f"a route (docs/roads.md): a route CSV (distance_m, ...), a GPX track, an "
                   f"OpenCRG file or an example ({', '.join(ROAD_EXAMPLES)})")
    p.add_argument("--model", default=DEFAULT_MODEL, choices=sorted(MODELS),
                   help=f"vehicle model (default {DEFAULT_MODEL})")
    add_alignment_options(p)
    add_thermal_options(p)
    p.add_argument("--tyre-model", metavar="NAME",
                   help="tyre model (ebm, constant, j2452, mf61; default: the vehicle's)")
    p.add_argument("--vehicle", metavar="FILE", help="vehicle TOML file (default: built-in SUV)")
    p.add_argument("--suspension", choices=("compliant", "rigid"), default=None,
                   help="multibody suspension variant (default: the vehicle's, compliant)")
    p.add_argument("--out", metavar="DIR",
                   help="output directory (default: runs/, named by the inputs)")
    p.add_argument("--force", action="store_true",
                   help="replace a result of other inputs in --out")
    p.add_argument("--rate", type=bounded_number(MAX_RATE_HZ, "Hz", low=0.0), metavar="HZ",
                   help="time-series sample rate (default 10 Hz; the multibody model "
                   f"samples at whole multiples of its {MB_STEP_S * 1e3:g} ms step, at most "
                   f"{1.0 / MB_STEP_S:g} Hz)")
    p.add_argument("--allow-infeasible", action="store_true",
                   help="run on through samples the vehicle cannot follow (traction, power, "
                   "wheel lift-off, pitch) and flag them (column 'infeasible', summary "
                   "'infeasible_samples') instead of stopping with exit status 3")
    p.add_argument("--json", action="store_true", help="print the summary as JSON only")
    add_plot_option(p, "the paper's figures 3, 8-13 and the tyres' warm-up for this run",
                    "as PNG into --out")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    g = p.add_argument_group(
        "routes", "when the argument is a route: the speed trace (one of --cycle, "
        "--speed-limit-kmh, or the route's own speed), its grip check, the surface")
    add_route_options(g, cycle_dest="route_cycle",
                      mu_note="; beyond it exit 2 unless --allow-infeasible")
    g.add_argument("--envelope", choices=("tandem", "average", "point"), default=None,
                   help="the tyre's enveloping of the roughness (default tandem: MF-Swift's "
                   "tandem elliptical cam)")
    from mjroll.cli.record_opts import add_rerun_options
    add_rerun_options(p)
    p.set_defaults(func=run)


def identity(args, route: bool) -> dict:
    """What makes this run's result (:mod:`mjroll.cli.locations`)."""
    from mjroll.cli import locations as loc

    stem, inputs = loc.subject(args.cycle, route)
    inputs["model"] = args.model
    inputs.update(loc.alignment_inputs(args))
    inputs.update({
        "suspension": args.suspension, "tyre_model": args.tyre_model,
        "vehicle": loc.file_input(args.vehicle), "thermal": "off" if args.thermal == "off" else None,
        "warm_start": args.warm_start, "tyre_start_c": args.tyre_start_c,
        "set_pressure_kPa": args.set_pressure_kpa,
        "ambient_c": args.ambient_c, "rate_hz": args.rate,
        "allow_infeasible": args.allow_infeasible})
    tags = loc.alignment_tags(args) + loc.vehicle_tags(args) + loc.thermal_tags(args)
    # a route's options; a cycle with --roughness, --surface or --mu is driven on a road too
    if route or args.roughness or args.surface or args.mu is not None:
        from mjroll.road.route import A_LAT_COMFORT_MPS2, MU_DRY

        speed = None
        if args.route_cycle is not None:
            speed = loc.cycle_subject(args.route_cycle)[1]
            tags.append(loc.cycle_subject(args.route_cycle)[0])
        inputs.update({
            "speed_cycle": speed, "speed_limit_kmh": args.speed_limit_kmh,
            "a_lat_mps2": args.a_lat if args.a_lat != A_LAT_COMFORT_MPS2 else None,
            "mu": args.mu if args.mu != MU_DRY else None, "roughness": args.roughness,
            "seed": args.seed if args.roughness and args.seed != 1 else None,
            "surface": loc.file_input(args.surface), "iri_m_per_km": args.iri,
            "track_m": args.track_m if args.track_m != 1.6 else None,
            "envelope": args.envelope})
        if args.speed_limit_kmh is not None:
            tags.append(f"limit{loc.num(args.speed_limit_kmh)}kmh")
        if args.roughness:
            tags.append(f"iso{loc.slug(args.roughness)}")
        if args.surface:
            tags.append(loc.slug(Path(args.surface).stem))
        if args.iri is not None:
            tags.append(f"iri{loc.num(args.iri)}")
    return loc.identity("run", [stem, args.model, *tags], inputs)


#: A run's main files: a folder holding them is a run's result.
RESULT_FILES = ("summary.json", "timeseries.parquet")


def run(args) -> int:
    from mjroll.cli import locations as loc
    from mjroll.cli.record_opts import finish_rerun, prepare_rerun, report_rerun
    from mjroll.errors import InputError
    from mjroll.output import figures_as, transaction
    from mjroll.road import is_route
    from mjroll.run import run_cycle, write_outputs

    route = is_route(args.cycle)
    ident = identity(args, route)
    out = out_dir(args.out, loc.default_dir(ident, ("cycle", "route", "model")))
    earlier = loc.claim(out, ident, RESULT_FILES, args.force)
    figure_file = plot_file(args)
    thermal = thermal_from_args(args)
    options = {"allow_infeasible": bool(args.allow_infeasible)}
    if args.rate is not None:
        options["rate_hz"] = args.rate
    if args.suspension:
        options["suspension"] = args.suspension
    progress = make_progress(args, f"run {args.cycle} ({args.model})")
    if progress is not None:
        options["progress"] = progress
    rerun_ctx = prepare_rerun(args, options)
    common = dict(vehicle=args.vehicle, tyre_model=args.tyre_model,
                  alignment=alignment_from_args(args), options=options, thermal=thermal)
    if route:
        from mjroll.road import load_route, prepare_route
        from mjroll.run import run_route

        rt = load_route(args.cycle)
        ro = route_option_values(args, rt, cycle_dest="route_cycle",
                                 surface_needed_for=("--track-m", "--envelope", "--iri"))
        rt = prepare_route(rt, roughness=ro["roughness"], seed=ro["seed"],
                           surface=ro["surface"], track_m=ro["track_m"],
                           iri_m_per_km=ro["iri_m_per_km"])
        if args.envelope:
            options["envelope"] = args.envelope
        result = run_route(rt, args.model, cycle=ro["cycle"],
                           speed_limit_kmh=ro["speed_limit_kmh"], a_lat_mps2=ro["a_lat_mps2"],
                           mu=ro["mu"], **common)
    else:
        for flag, val in (("--cycle", args.route_cycle),
                          ("--speed-limit-kmh", args.speed_limit_kmh)):
            if val is not None:
                raise InputError(f"applies to a route, and {args.cycle!r} is a cycle",
                                 source=flag)
        ro = route_option_values(args, None, cycle_dest="route_cycle",
                                 surface_needed_for=("--track-m", "--envelope", "--iri"))
        if ro["roughness"] or ro["surface"] or ro["mu"] is not None:
            # the cycle on a straight road of its length, with that surface and grip
            from mjroll.run import run_cycle_on_road

            if args.envelope:
                options["envelope"] = args.envelope
            result = run_cycle_on_road(args.cycle, args.model, roughness=ro["roughness"],
                                       seed=ro["seed"], surface=ro["surface"],
                                       track_m=ro["track_m"], mu=ro["mu"],
                                       iri_m_per_km=ro["iri_m_per_km"], **common)
        else:
            result = run_cycle(args.cycle, args.model, **common)
    if progress is not None:
        progress.done()
    figs = []
    # Every file of the run appears together at the end of the block, or none does.
    with transaction():
        if args.plot is not None:
            from mjroll.figures import run_figures

            with figures_as(figure_file) as figs:
                run_figures(result, out)   # Fig. 3 (multibody), 8-13, the tyres' own
        stats = finish_rerun(rerun_ctx, result, args, report=False)
        paths = write_outputs(result, out)
        written = [paths["summary"], paths["timeseries"]]
        written.append(loc.commit(out, ident, written + figs, earlier))
    s = result.summary
    if args.json:
        print_json(s)
        return 0
    print(f"{s['cycle']}  model {s['model']}  tyre {s['tyre_model']}  "
          f"toe {s['toe_front_deg']:+.2f}/{s['toe_rear_deg']:+.2f} deg  "
          f"camber {s['camber_front_deg']:+.2f}/{s['camber_rear_deg']:+.2f} deg (front/rear)")
    print(f"  distance {s['distance_m']:.0f} m in {s['duration_s']:.0f} s")
    if s.get("cycle_road"):
        print(f"  road              {s['cycle_road']}")
    if s.get("route_length_m") is not None and "lateral_offset_max_m" in s:
        print(f"  route             {s['route']} ({s['route_length_m']:.0f} m, surface "
              f"{s.get('route_surface', 'smooth')}): lateral offset max "
              f"{s['lateral_offset_max_m']:.2f} m, rms {s['lateral_offset_rms_m']:.2f} m; "
              f"heading error max {s['heading_error_max_deg']:.1f} deg; grip mu "
              f"{s['route_grip_mu_required_max']:.2f} of {s['route_grip_mu']:.2f}")
    mech = s.get("energy_by_mechanism_J")
    if mech:
        parts = [(k[:-2].replace("_", " "), v) for k, v in mech.items()
                 if k not in ("residual_J",) and abs(v) >= 0.5]
        print("  drive work by mechanism (kJ): " + ", ".join(
            f"{name} {v / 1e3:.2f}" for name, v in parts))
    from mjroll.figures import thermal_label

    print(f"  rolling loss      {s['rolling_loss_J'] / 1e3:10.1f} kJ  (mean RRC "
          f"{s['mean_rrc']:.5f}, front share {s['rolling_loss_front_share']:.1%})"
          + (f"; tyres: {thermal_label(s)}" if s.get("thermal_mode", "off") != "off" else ""))
    cause = s["rolling_loss_vs_conventional_by_cause_J"]
    conv = s["rolling_loss_conventional_J"]
    split = ""
    if s.get("rolling_loss_cold_J") is not None and conv:
        split = (f"loads and alignment {cause['loads_and_alignment'] / conv:+.2%} + tyre "
                 f"temperature {cause['temperature'] / conv:+.2%} + inflation pressure "
                 f"{cause['pressure'] / conv:+.2%}")
    print(f"  conventional      {conv / 1e3:10.1f} kJ  difference "
          f"{s['rolling_loss_rel_diff']:+.2%}" + (f" = {split}" if split else ""))
    if s.get("rolling_loss_cold_J") is not None:
        print(f"  reference levels  cold start {s['rolling_loss_cold_J'] / 1e3:.1f} kJ, warm start "
              f"{s['rolling_loss_warm_J'] / 1e3:.1f} kJ, thermal off "
              f"{s['rolling_loss_thermal_off_J'] / 1e3:.1f} kJ (docs/glossary.md)")
        cold = s["cold_extra_by_cause_J"]
        print(f"  cold start        {s['cold_start_penalty_rel']:+.2%} against the warm start, "
              f"{s['cold_vs_thermal_off_rel']:+.2%} against thermal off (tyre temperature "
              f"{cold['temperature'] / 1e3:+.1f} kJ, inflation pressure "
              f"{cold['pressure'] / 1e3:+.1f} kJ)")
        end = s["tread_temp_end_degC"]
        print(f"  tyre state at end tread {min(end.values()):.1f}-{max(end.values()):.1f} degC, "
              f"pressure {min(s['inflation_pressure_end_kPa'].values()):.0f}-"
              f"{max(s['inflation_pressure_end_kPa'].values()):.0f} kPa")
    else:
        print("  tyres             thermal off: at their operating condition throughout "
              "(the paper's assumption)")
    print(f"  speed error       max {s['speed_error_max_kmh']:.3f} km/h, "
          f"rms {s['speed_error_rms_kmh']:.3f} km/h;  wall time {s['wall_time_s']:.2f} s")
    if s.get("infeasible_samples"):
        print(f"  INFEASIBLE        {s['infeasible_samples']} of {len(result.timeseries)} "
              f"samples from t = {s['infeasible_first_time_s']:.2f} s "
              f"({', '.join(s['infeasible_causes'])}): the numbers there are not a car's")
    report_written(written + figs)
    report_rerun(stats, args)
    return 0
