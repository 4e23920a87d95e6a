"""``mjroll study sensitivity``: global sensitivity and uncertainty of the rolling loss over
sourced parameter ranges (Sobol' indices or a Morris screening), on the sweep engine."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from mjroll.cli.common import (
    add_alignment_options,
    add_thermal_options,
    alignment_from_args,
    bounded_number,
    print_json,
    report_written,
    thermal_from_args,
)


def _int_at_least(low: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"must be at least {low}, got {v}")
        return v
    return parse


def register_sensitivity(ssub) -> None:
    """Add ``study sensitivity`` to the ``study`` sub-commands ``ssub``."""
    from mjroll.cli.sweep_cmd import add_executor_options
    from mjroll.run import MODELS
    from mjroll.sensitivity import DEFAULT_SAMPLES, SAMPLES_LIMITS

    models = sorted(m for m in MODELS if m != "conventional")
    p = ssub.add_parser(
        "sensitivity", help="global sensitivity of the rolling loss over sourced parameter "
        "ranges (Sobol' indices, Morris screening)",
        description="Draw the inputs of many runs from their ranges (the default parameter "
        "table, every range with its published source: --list, docs/sensitivity.md; or the "
        "ranges of --vary), run them on local worker processes or a Dask cluster (every run "
        "kept under the key of its inputs in DIR/sweep, so a repeated or larger study "
        "resumes), and report per output the 5-50-95 %% band and the sensitivity indices: "
        "Sobol' S1 and ST with bootstrap 95 %% intervals (N (2D + 2) design rows for D "
        "parameters) or Morris mu* and sigma (r trajectories of D + 1 runs). Everything "
        "not varied is as `mjroll run` takes it (the options below set it), so a study's "
        "run is the `mjroll run` of the same values. Writes samples.parquet, indices.csv, "
        "indices.png, outputs.png, summary.json and inputs.json into DIR. Exit status 1 "
        "when a run failed (the others are kept; the same command retries it), 2 for bad "
        "input.")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--cycle", metavar="NAME_OR_PATH",
                     help="the cycle (built-in name or CSV file)")
    src.add_argument("--route", metavar="ROUTE",
                     help="a route (file or example) driven with its own speed profile, or "
                     "--route-cycle's trace; adds the road's roughness (iri_m_per_km) to "
                     "the default table")
    p.add_argument("--model", default="halfcar", choices=models,
                   help="vehicle model (default halfcar)")
    p.add_argument("--method", default="sobol", choices=("sobol", "morris"),
                   help="sobol: first-order and total indices (default); morris: a screening "
                   "of every parameter at a few runs each")
    lo_s, hi_s = SAMPLES_LIMITS["sobol"]
    p.add_argument("--samples", type=_int_at_least(2), metavar="N",
                   help=f"Sobol' base sample N, a power of 2 in {lo_s}..{hi_s} (default "
                   f"{DEFAULT_SAMPLES['sobol']}), or Morris trajectories r in "
                   f"{SAMPLES_LIMITS['morris'][0]}..{SAMPLES_LIMITS['morris'][1]} (default "
                   f"{DEFAULT_SAMPLES['morris']})")
    p.add_argument("--seed", type=_int_at_least(0), default=1,
                   help="seed of the design (the scrambled Sobol' sequence, the Morris "
                   "trajectories) and of the bootstrap (default 1)")
    p.add_argument("--vary", action="append", metavar="NAME=LOW:HIGH",
                   help="vary NAME uniformly over LOW..HIGH (repeatable); without it, the "
                   "default table of --model. NAME: a parameter of --list, toe_deg or "
                   "camber_deg (both axles), or any key of the vehicle file by its path "
                   "(axle.front.stiffness_N_per_m)")
    p.add_argument("--list", action="store_true",
                   help="print the default parameter table of --model (with --route: of a "
                   "route study) and exit")
    g = p.add_argument_group("held fixed", "what is not varied, as `mjroll run` takes it")
    add_alignment_options(g)
    add_thermal_options(g)
    g.add_argument("--vehicle", metavar="FILE", help="vehicle TOML file (default: built-in SUV)")
    g.add_argument("--tyre-model", metavar="NAME",
                   help="tyre model (ebm, constant, j2452, mf61; default: the vehicle's)")
    g.add_argument("--suspension", choices=("compliant", "rigid"), default=None,
                   help="multibody suspension variant (default: the vehicle's)")
    r = p.add_argument_group("routes", "with --route: its speed trace and surface")
    r.add_argument("--route-cycle", metavar="NAME_OR_PATH",
                   help="drive this cycle's speed trace along the route (mapped by distance)")
    r.add_argument("--speed-limit-kmh", type=bounded_number(400.0, "km/h", low=0.0),
                   metavar="V", help="legal limit: the driver's speed profile follows it")
    r.add_argument("--roughness", metavar="A-H",
                   help="an ISO 8608 surface of this class (seed 1) on the route; a varied "
                   "iri_m_per_km scales it (default class C when the IRI is varied)")
    r.add_argument("--surface", metavar="FILE",
                   help="this surface on the route (two-track CSV or OpenCRG grid)")
    p.add_argument("--out", metavar="DIR",
                   help="study folder (default runs/study_sensitivity_SUBJECT_MODEL_METHOD"
                   "-HASH, named by every input but --samples: a larger study of the same "
                   "inputs resumes the smaller one's runs)")
    add_executor_options(p)
    p.set_defaults(func=run)


def build_study(args):
    """The :class:`mjroll.sensitivity.Study` of the arguments (everything checked)."""
    from mjroll import sensitivity as se
    from mjroll.errors import InputError

    route = args.route
    if not route:
        for flag, val in (("--route-cycle", args.route_cycle),
                          ("--speed-limit-kmh", args.speed_limit_kmh),
                          ("--roughness", args.roughness), ("--surface", args.surface)):
            if val is not None:
                raise InputError("applies to a route study (--route)", source=flag)
    if not (args.cycle or route):
        raise InputError("give the study's subject: --cycle NAME_OR_PATH or --route ROUTE",
                         source="--cycle")
    tyre = (args.tyre_model or _vehicle_tyre(args.vehicle)).lower()
    if args.vary:
        params = [se.parse_vary(v) for v in args.vary]
    else:
        params = se.default_table(args.model, route=bool(route), tyre_model=tyre)
    thermal = thermal_from_args(args)
    al = alignment_from_args(args).to_deg_dict()
    for p in params:
        if p.name in se.ALIGNMENT_NAMES:
            what = p.name.split("_")[0]
            fixed = [getattr(args, n) for n in (what, f"{what}_front", f"{what}_rear")]
            if any(v is not None for v in fixed):
                raise InputError(f"{p.name} is varied; do not fix {what} with --{what} too",
                                 source=f"--{what}")
    samples = args.samples or se.DEFAULT_SAMPLES[args.method]
    th = {"mode": thermal.mode}
    if thermal.enabled:
        th.update({"ambient_c": thermal.ambient_c, "tyre_start_c": thermal.tyre_start_c})
        if args.set_pressure_kpa is not None:
            th["set_pressure_kPa"] = thermal.set_pressure_kPa
    route_options = {}
    if route:
        route_options = {"roughness": args.roughness, "seed": 1, "surface": args.surface,
                         "track_m": 1.6, "cycle": args.route_cycle,
                         "speed_limit_kmh": args.speed_limit_kmh}
    study = se.Study(method=args.method, model=args.model, params=params, samples=samples,
                     seed=args.seed, cycle=args.cycle, route=route,
                     route_options=route_options,
                     vehicle=str(Path(args.vehicle).resolve()) if args.vehicle else None,
                     tyre_model=args.tyre_model, suspension=args.suspension, thermal=th,
                     alignment_deg={k: v + 0.0 for k, v in al.items()})
    if route:
        _check_route(study)
    return study


def _vehicle_tyre(path) -> str:
    from mjroll.vehicle import load_vehicle

    return load_vehicle(path).tyre.model


def _check_route(study) -> None:
    """The route, its surface and its speed trace read (bad files named) and the model's
    limits on it (the half-car drives no curves) checked before any work."""
    from mjroll.road import prepare_route
    from mjroll.run import check_route_model

    o = study.route_options
    rt = prepare_route(study.route, roughness=o.get("roughness"), surface=o.get("surface"))
    check_route_model(rt, study.model)


def identity(args, study) -> dict:
    from mjroll.cli import locations as loc

    if study.route:
        stem, inputs = loc.route_subject(study.route)
    else:
        stem, inputs = loc.cycle_subject(study.cycle)
    doc = study.to_dict()
    doc.pop("samples")
    doc.pop("rows")
    doc["vehicle"] = loc.file_input(args.vehicle)
    if args.surface:
        doc["route_options"] = dict(doc["route_options"], surface=loc.file_input(args.surface))
    inputs.update(doc)
    tags = [study.model, study.method, *loc.alignment_tags(args), *loc.vehicle_tags(args),
            *loc.thermal_tags(args)]
    if args.vary:
        tags.append("vary-" + "-".join(loc.slug(p.name.split(".")[-1]) for p in study.params))
    return loc.identity("study sensitivity", ["study_sensitivity", stem, *tags], inputs)


def list_table(args) -> int:
    from mjroll import sensitivity as se

    tyre = (args.tyre_model or _vehicle_tyre(args.vehicle)).lower()
    table = se.default_table(args.model, route=bool(args.route), tyre_model=tyre)
    if args.json:
        print_json([p.to_dict() for p in table])
        return 0
    print(f"default parameters of a {args.model} study"
          f"{' on a route' if args.route else ''} (uniform; sources: docs/sensitivity.md)")
    width = max(len(p.name) for p in table)
    for p in table:
        print(f"  {p.name:<{width}}  {p.low:>10.5g} .. {p.high:<10.5g} {p.unit:<10}  {p.source}")
    return 0


def run(args) -> int:
    from mjroll import sensitivity as se
    from mjroll.cli import locations as loc
    from mjroll.cli.common import out_dir
    from mjroll.cli.sweep_cmd import interrupted, reporters
    from mjroll.output import transaction
    from mjroll.sweep import check_scheduler_address

    if args.list:
        return list_table(args)
    study = build_study(args)
    if args.scheduler:
        check_scheduler_address(args.scheduler)
    ident = identity(args, study)
    out = out_dir(args.out, loc.default_dir(ident, ()))
    plan = se.plan(study)
    log, progress = reporters(args, "study sensitivity")
    if log:
        toe = " (and a zero-toe partner per sample for the toe effect)" \
            if se.needs_toe_partner(study) else ""
        log(f"{study.method}, {len(study.params)} parameters, {len(plan.keys)} design rows"
            f"{toe}: {len(plan.specs)} distinct runs of {study.model} on "
            f"{study.cycle or study.route}, into {out}")
    earlier = _earlier(out)
    try:
        result = se.run_study(study, out, workers=args.workers, scheduler=args.scheduler,
                              progress=progress, log=log, force=args.force, the_plan=plan)
    except KeyboardInterrupt as exc:
        raise interrupted(exc, out / "sweep") from None
    if result.failed:
        for f in result.failed:
            print(f"mjroll study sensitivity: run {f['key']} failed: {f['error']}",
                  file=sys.stderr)
        print(f"mjroll study sensitivity: {len(result.failed)} of {result.runs['distinct']} "
              "runs failed: no indices without them (the finished runs are kept in "
              f"{out / 'sweep'}; the same command retries the failed ones)", file=sys.stderr)
        return 1
    with transaction():
        paths = se.write_study(result, out)
        paths.append(loc.commit(out, ident, paths, None))
    if log and earlier is not None and earlier != ident["inputs"]:
        log(f"{out} held the tables of another study; they now show this one's (every run "
            f"of both stays in {out / 'sweep'})")
    if args.json:
        print_json(result.summary())
        return 0
    print_result(result)
    report_written(paths)
    return 0


def _earlier(out: Path) -> dict | None:
    try:
        doc = json.loads((out / "inputs.json").read_text(encoding="utf-8"))
        return doc.get("inputs")
    except (OSError, ValueError, AttributeError):
        return None


def print_result(result) -> None:
    from mjroll.sensitivity import OUTPUTS, subject_name

    st = result.study
    r = result.runs
    print(f"{st.method} study of {st.model} on {subject_name(st)}: {len(st.params)} "
          f"parameters, N = {st.samples}, {r['design_rows']} design rows, {r['distinct']} "
          f"distinct runs ({r['ran']} ran, {r['skipped']} finished before)")
    key = "ST" if st.method == "sobol" else "mu_star"
    for name, band in result.outputs.items():
        o = OUTPUTS[name]
        u = o.shown_unit or o.unit
        print(f"  {o.label} [{u}]: median {band['p50'] * o.scale:.4g}, 5-95 % "
              f"{band['p5'] * o.scale:.4g} .. {band['p95'] * o.scale:.4g}")
        rows = sorted(result.indices[name], key=lambda x: -abs(x[key]))
        for row in rows[:3]:
            if st.method == "sobol":
                print(f"      {row['parameter']:<44} ST {row['ST']:6.3f} +- "
                      f"{row['ST_conf']:.3f}   S1 {row['S1']:6.3f} +- {row['S1_conf']:.3f}")
            else:
                print(f"      {row['parameter']:<44} mu* {row['mu_star'] * o.scale:10.4g} "
                      f"+- {row['mu_star_conf'] * o.scale:.3g} {u}   sigma "
                      f"{row['sigma'] * o.scale:.3g}")
