"""``mjroll paper --out DIR [--quick]``: the paper's figures and REPORT.md."""

from __future__ import annotations

from pathlib import Path

from mjroll.cli.common import print_json, report_written
from mjroll.cli.sweep_cmd import (
    add_executor_options,
    grid_keys,
    interrupted,
    note_grid_change,
    reporters,
)


def register(sub) -> None:
    p = sub.add_parser(
        "paper", help="regenerate the paper's figures and check its findings (REPORT.md)",
        description="Run the paper's study (NEDC, FTP-75, HWFET; toe 0/0.25/0.5 deg x camber "
        "0/-0.5/-1 deg) with the half-car and the multibody model as a sweep (resumable), "
        "and sensitivity studies of the findings over sourced parameter ranges "
        "(docs/sensitivity.md), draw the figures mjroll models and write REPORT.md comparing "
        "each of the paper's findings with this project's numbers, its band and its "
        "strongest drivers. Before the runs start it states their number and its expected "
        "duration on stderr (from the runs' costs measured on a 2-core machine; --quick: "
        "1.7 min measured on two idle cores, 3.3 min with other work on them; the whole "
        "study: stated about 17 min for two idle cores, 55 min measured with other work on "
        "them; benchmarks/bench_readme.py "
        "--parts paper [--full]).")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--quick", action="store_true",
                   help="reduced grid (toe 0/0.5 deg x camber 0/-1 deg) for a fast look")
    p.add_argument("--model", default=None, metavar="M1,M2",
                   help="the vehicle models, comma-separated (default halfcar,multibody; "
                   "kcmap: the K&C-map vehicle, docs/kcmap.md)")
    add_executor_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from mjroll import sweep
    from mjroll.output import check_output_dir
    from mjroll.paper import make_paper

    if args.scheduler:
        sweep.check_scheduler_address(args.scheduler)
    check_output_dir(args.out, "--out")
    log, progress = reporters(args, "paper")
    progress_for = None
    if progress is not None:
        from mjroll.cli.sweep_cmd import ProgressBar

        def progress_for(label):
            return ProgressBar(label=f"mjroll paper: sensitivity, {label}")
    sweep_dir = Path(args.out) / "sweep"
    earlier_grid = grid_keys(sweep_dir)
    try:
        outcome = make_paper(args.out, quick=args.quick, workers=args.workers,
                             scheduler=args.scheduler, progress=progress, log=log,
                             force=args.force, progress_for=progress_for,
                             models=None if args.model is None else
                             [m.strip() for m in args.model.split(",") if m.strip()])
    except KeyboardInterrupt as exc:
        raise interrupted(exc, sweep_dir) from None
    note_grid_change(log, sweep_dir, earlier_grid)
    if args.json:
        print_json(outcome)
    elif not args.quiet:
        print(f"{outcome['n_runs']} runs ({outcome['n_failed']} failed), "
              f"{len(outcome['figures'])} figures, report: {outcome['report']}")
        words = {True: "holds", False: "does not hold", None: "n/a"}
        for key, per_model in outcome["findings"].items():
            verdicts = ", ".join(f"{m}: {words[v['holds']]}" for m, v in per_model.items())
            print(f"  {key}: {verdicts}")
        report_written([outcome["report"], Path(args.out) / "findings.json",
                        *outcome["figures"]])
    return 1 if outcome["n_failed"] or outcome.get("n_sensitivity_failed") else 0
