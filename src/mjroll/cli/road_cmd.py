"""``mjroll road show ROUTE`` and ``mjroll road profile``: inspect roads, generate roughness.

``show`` prints what a run on the route would meet: length, curvature, grade and bank
figures, the speed trace and its grip check (exit 2 when the trace exceeds the grip), and
the IRI and ISO 8608 class of each wheel track of the surface. ``profile`` writes an
ISO 8608 random two-track profile as CSV or OpenCRG.
"""

from __future__ import annotations

import math
from pathlib import Path

from mjroll.cli.common import (
    add_plot_option,
    add_route_options,
    bounded_number,
    plot_file,
    print_json,
    report_written,
    route_option_values,
    seed_number,
)
from mjroll.errors import InputError


def register(sub) -> None:
    from mjroll.road import EXAMPLES

    p = sub.add_parser("road", help="inspect routes and road surfaces, generate roughness",
                       description="Routes (CSV, GPX, OpenCRG) and road roughness (ISO 8608).")
    rsub = p.add_subparsers(dest="road_command", metavar="ACTION")
    rsub.required = True

    show = rsub.add_parser(
        "show", help="figures of a route: geometry, speed trace, grip, roughness and IRI",
        description="Print a route's figures. The speed comes from --cycle, --speed-limit-kmh, "
        "or the route itself (speed column, GPS times, speed_limit_kmh column). Exit 2 when "
        "the speed trace needs more grip than --mu.")
    show.add_argument("route", metavar="ROUTE",
                      help=f"route file (.csv, .gpx, .crg) or example ({', '.join(EXAMPLES)})")
    add_route_options(show, mu_note="; beyond it exit 2")
    show.add_argument("--json", action="store_true", help="print JSON only")
    add_plot_option(show, "the route", "runs/road_ROUTE.png")
    show.set_defaults(func=run_show)

    prof = rsub.add_parser(
        "profile", help="write an ISO 8608 random two-track road profile (CSV or OpenCRG)",
        description="Generate left and right wheel-track profiles of an ISO 8608 class "
        "(sum of sinusoids, seeded, isotropic coherence between the tracks).")
    from mjroll.cli.common import road_class

    prof.add_argument("--class", dest="road_class", required=True, metavar="A-H",
                      type=road_class, help="ISO 8608 road class")
    prof.add_argument("--length-m", type=bounded_number(1e6, "m", low=0.0), required=True,
                      metavar="M", help="profile length")
    prof.add_argument("--seed", type=seed_number, default=1,
                      help="random seed, 0..2^63-1 (default 1)")
    prof.add_argument("--track-m", type=bounded_number(5.0, "m", low=0.0), default=1.6,
                      metavar="M", help="distance between the tracks (default 1.6)")
    prof.add_argument("--dx-m", type=bounded_number(0.5, "m", low=0.0), default=0.05,
                      metavar="M", help="sample spacing (default 0.05)")
    prof.add_argument("--coherence", choices=("isotropic", "independent", "identical"),
                      default="isotropic", help="left/right coherence model")
    prof.add_argument("--out", required=True, metavar="FILE",
                      help="output file: .csv (two tracks) or .crg (OpenCRG LRFI)")
    prof.add_argument("--json", action="store_true", help="print the summary as JSON only")
    prof.set_defaults(func=run_profile)


def _road(args):
    """The route of the arguments with the surface the options ask for, and the options'
    values (:func:`mjroll.cli.common.route_option_values`)."""
    from mjroll.road import load_route, prepare_route

    route = load_route(args.route)
    opts = route_option_values(args, route)
    return prepare_route(route, roughness=opts["roughness"], seed=opts["seed"],
                         surface=opts["surface"], track_m=opts["track_m"],
                         iri_m_per_km=opts["iri_m_per_km"]), opts


def _clean(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_clean(v) for v in obj]
    return obj


def run_show(args) -> int:
    from mjroll.output import save_figure
    from mjroll.road.iri import surface_report
    from mjroll.road.plot import plot_route
    from mjroll.road.route import check_grip, route_cycle

    from mjroll.road.route import MU_DRY

    figure = None
    if args.plot is not None:
        figure = plot_file(args) or default_plot(args)
    route, opts = _road(args)
    st = route.stats()
    cycle = None
    grip = None
    has_speed = (opts["cycle"] or opts["speed_limit_kmh"] or route.speed_mps is not None
                 or route.speed_limit_mps is not None)
    if has_speed:
        cycle = route_cycle(route, opts["cycle"], speed_limit_kmh=opts["speed_limit_kmh"],
                            a_lat_mps2=opts["a_lat_mps2"])
        grip = check_grip(route, cycle, MU_DRY if opts["mu"] is None else opts["mu"])
    elif args.mu is not None:
        raise InputError("sets the grip check of a speed trace, and the route has none (give "
                         "--cycle or --speed-limit-kmh)", source="--mu")
    surface = (surface_report(route.surface, opts["track_m"]) if route.surface is not None
               else None)
    if figure is not None:
        save_figure(figure, plot_route(route, cycle, surface))
    if args.json:
        out = {"route": st.to_dict(), "source": route.source}
        if cycle is not None:
            cs = cycle.stats()
            out["speed_trace"] = {"name": cycle.name, **cs.to_dict()}
            out["grip"] = grip.to_dict()
        if surface is not None:
            out["surface"] = {"source": route.surface.source, "tracks": surface}
        print_json(_clean(out))
        return 0
    print(f"{route.name}  ({route.source})")
    print(f"  length            {st.length_m:10.1f} m")
    rmin = f"{st.min_radius_m:.1f} m at s = {st.min_radius_at_m:.0f} m" \
        if math.isfinite(st.min_radius_m) else "straight"
    print(f"  min radius        {rmin}")
    print(f"  curved            {st.curved_share:10.1%} of the length (radius < 1000 m); "
          f"heading change {st.heading_change_deg_per_km:.0f} deg/km")
    print(f"  grade             {st.min_grade_pct:+.1f} .. {st.max_grade_pct:+.1f} %; "
          f"climb {abs(st.elevation_gain_m):.1f} m, descent {abs(st.elevation_loss_m):.1f} m")
    print(f"  cross slope       {st.min_bank_pct:+.1f} .. {st.max_bank_pct:+.1f} % (left up +)")
    if cycle is not None:
        cs = cycle.stats()
        print(f"  speed trace       {cycle.name}: {cs.duration_s:.0f} s, {cs.distance_m:.0f} m, "
              f"mean {cs.mean_speed_kmh:.1f} km/h, max {cs.max_speed_kmh:.1f} km/h")
        print(f"  grip              max mu needed {grip.max_mu_required:.2f} of {grip.mu:.2f} "
              f"at s = {grip.at_s_m:.0f} m ({grip.speed_mps * 3.6:.0f} km/h)")
    else:
        print("  speed trace       none (give --cycle or --speed-limit-kmh)")
    if surface is not None:
        print(f"  surface           {route.surface.source}")
        for r in surface:
            iri = (f"{r['iri_m_per_km']:.2f} m/km" if r["iri_m_per_km"] is not None
                   else r.get("iri_note", "n/a"))
            cls = (f"ISO 8608 class {r['iso8608_class']} (Gd(n0) {r['gd0_m3'] * 1e6:.0f}e-6 "
                   f"m^3)" if r["gd0_m3"] is not None else "too short for an ISO 8608 fit")
            print(f"    {r['track']:<5} track    IRI {iri}, {cls}, rms {r['rms_mm']:.1f} mm")
    else:
        print("  surface           smooth")
    if figure is not None:
        report_written([figure])
    return 0


def default_plot(args):
    """``runs/road_ROUTE[_options-hash].png``: named by what the figure shows (the route,
    its speed trace and its surface)."""
    from mjroll.cli import locations as loc
    from mjroll.output import FIGURE_SUFFIXES, check_output_file
    from mjroll.road.route import A_LAT_COMFORT_MPS2

    stem, inputs = loc.route_subject(args.route)
    tags = []
    if args.cycle is not None:
        tags.append(loc.cycle_subject(args.cycle)[0])
        inputs["speed_cycle"] = loc.cycle_subject(args.cycle)[1]
    if args.speed_limit_kmh is not None:
        tags.append(f"limit{loc.num(args.speed_limit_kmh)}kmh")
    if args.roughness:
        tags.append(f"iso{loc.slug(args.roughness)}")
    if args.surface:
        tags.append(loc.slug(Path(args.surface).stem))
    if args.iri is not None:
        tags.append(f"iri{loc.num(args.iri)}")
    inputs.update({
        "speed_limit_kmh": args.speed_limit_kmh, "roughness": args.roughness,
        "seed": args.seed if args.roughness and args.seed != 1 else None,
        "surface": loc.file_input(args.surface), "iri_m_per_km": args.iri,
        "a_lat_mps2": args.a_lat if args.a_lat != A_LAT_COMFORT_MPS2 else None,
        "track_m": args.track_m if args.track_m != 1.6 else None})
    ident = loc.identity("road show", ["road", stem, *tags], inputs)
    path = loc.RUNS_DIR / f"{loc.default_name(ident, ('route',))}.png"
    return check_output_file(path, "--plot", FIGURE_SUFFIXES)


def run_profile(args) -> int:
    from mjroll.road.crg import write_crg
    from mjroll.road.iri import surface_report
    from mjroll.road.roughness import iso8608_profiles, write_profiles_csv

    from mjroll.output import check_output_file

    out = check_output_file(args.out, "--out", (".csv", ".crg"))
    prof = iso8608_profiles(args.road_class, args.length_m, seed=args.seed,
                            track_m=args.track_m, dx_m=args.dx_m, coherence=args.coherence)
    if out.suffix.lower() == ".csv":
        write_profiles_csv(out, prof)
    else:
        write_crg(out, prof, comment=f"mjroll road profile: {prof.source}")
    rep = surface_report(prof, args.track_m)
    if args.json:
        print_json(_clean({"file": str(out), "source": prof.source, "tracks": rep}))
        return 0
    print(prof.source)
    for r in rep:
        iri = (f"{r['iri_m_per_km']:.2f} m/km" if r["iri_m_per_km"] is not None
               else r.get("iri_note", "n/a"))
        print(f"  {r['track']:<5} track: IRI {iri}, rms {r['rms_mm']:.1f} mm")
    report_written([out])
    return 0
