"""``mjroll sweep``: a grid of runs on local worker processes or a Dask cluster."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from mjroll.cli.common import (
    PROGRESS_INTERVAL_S,
    _fmt_s,
    print_json,
    report_written,
    wants_progress,
)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def register(sub) -> None:
    p = sub.add_parser(
        "sweep", help="run a grid of cycles x models x alignments in parallel",
        description="Run every combination of cycle, model, tyre model, vehicle, tyre "
        "thermal mode, ambient temperature, toe and camber (toe and camber on both axles), "
        "on local worker processes or on a Dask "
        "distributed cluster. Each run's record is written as soon as it finishes; a "
        "repeated command skips the runs already finished with identical inputs. Writes "
        "results.csv, results.parquet and the paper's Figs. 13-15 into DIR. Exit status 1 "
        "when a run failed (its error is in results.csv), 2 for bad input.")
    p.add_argument("--cycles", default="nedc,ftp75,hwfet", metavar="LIST",
                   help="built-in cycle names or CSV paths, comma-separated "
                   "(default: nedc,ftp75,hwfet)")
    p.add_argument("--toe", default="0", metavar="DEG,...",
                   help="toe-in angles in degrees, comma-separated (default: 0)")
    p.add_argument("--camber", default="0", metavar="DEG,...",
                   help="camber angles in degrees, comma-separated (default: 0)")
    p.add_argument("--model", default="halfcar", metavar="LIST",
                   help="vehicle models, comma-separated (default: halfcar)")
    p.add_argument("--tyre-model", default=None, metavar="LIST",
                   help="tyre models, comma-separated (default: the vehicle's)")
    p.add_argument("--vehicle", default=None, metavar="FILE[,FILE]",
                   help="vehicle TOML file(s) (default: the built-in SUV)")
    p.add_argument("--thermal", default="cold", metavar="LIST",
                   help="tyre thermal modes, comma-separated: cold (soaked at the ambient), "
                   "warm (ISO 28580 warm-up state), off (the paper's constant operating "
                   "condition) (default: cold)")
    p.add_argument("--ambient-c", default=None, metavar="DEGC,...",
                   help="ambient temperatures in degC, comma-separated (an axis; default: "
                   "each cycle's regulatory test temperature)")
    p.add_argument("--out", required=True, metavar="DIR", help="sweep directory")
    p.add_argument("--keep-timeseries", action="store_true",
                   help="also keep each run's summary.json and timeseries.parquet")
    p.add_argument("--no-figures", action="store_true", help="do not draw Figs. 13-15")
    add_executor_options(p)
    p.set_defaults(func=run)


def add_executor_options(p) -> None:
    """Where and how the runs execute, and what is printed (shared with ``mjroll paper``)."""
    from mjroll.sweep import DASK_CONNECT_TIMEOUT_S

    p.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                   help="local worker processes (default: one per CPU; 1 runs in-process)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the Dask distributed scheduler at ADDRESS (tcp://host:port); "
                   f"gives up after {DASK_CONNECT_TIMEOUT_S:g} s without a connection")
    p.add_argument("--force", action="store_true", help="re-run the runs already finished too")
    p.add_argument("--quiet", action="store_true", help="no progress and no messages")
    p.add_argument("--json", action="store_true", help="print the outcome as JSON only")


def reporters(args, command: str):
    """``(log, progress)`` callbacks for the sweep engine: messages on stderr unless
    ``--quiet``/``--json``; progress as a bar on a terminal, as a line every few seconds
    into a log file or pipe."""
    quiet = args.quiet or args.json
    log = None if quiet else (lambda message: print(f"mjroll {command}: {message}",
                                                    file=sys.stderr))
    return log, (ProgressBar(label=f"mjroll {command}") if wants_progress(args) else None)


class ProgressBar:
    """Sweep progress on stderr: on a terminal a bar redrawn in place; otherwise a line at
    most every :data:`~mjroll.cli.common.PROGRESS_INTERVAL_S` seconds and at the end.

    The time left is estimated from the cost of each kind of run (:func:`mjroll.sweep.
    estimated_cost_s`: simulated seconds x model), rescaled per model by the median ratio of
    the compute its finished runs took to their estimate (a model not seen yet keeps its
    estimate), divided by the parallelism seen so far, less the time the runs in flight
    have worked since the last result; so cheap half-car runs do not promise that the
    multibody runs after them are quick, and the estimate counts down between results.
    """

    def __init__(self, stream=None, width: int = 30, tty: bool | None = None,
                 label: str = "mjroll sweep", clock=None):
        self.stream = stream or sys.stderr
        self.width = width
        self.tty = self.stream.isatty() if tty is None else tty
        self.label = label
        self.clock = clock or time.monotonic
        self.start = self.clock()
        self.last_line = self.start
        self.workers = 1
        self.cost = {}          # spec key -> estimated compute, s
        self.model_of = {}
        self.done_keys = set()
        self.ratios = {}        # model -> [compute taken / estimate] of its finished runs
        self.compute_done = 0.0
        self.last_result = None  # clock time of the last finished run
        self.last = None        # the last (done, total, failed) shown

    def plan(self, specs, workers: int = 1) -> None:
        from mjroll.sweep import estimated_cost_s

        self.workers = max(1, int(workers))
        self.cost = {s.key: estimated_cost_s(s) for s in specs}
        self.model_of = {s.key: s.model for s in specs}

    def record(self, spec, outcome) -> None:
        self.done_keys.add(spec.key)
        self.last_result = self.clock()
        wall = (outcome.get("summary") or {}).get("wall_time_s")
        if isinstance(wall, (int, float)) and self.cost.get(spec.key, 0.0) > 0:
            self.ratios.setdefault(spec.model, []).append(float(wall) / self.cost[spec.key])
            self.compute_done += float(wall)

    def eta_s(self, done: int, total: int) -> float | None:
        elapsed = self.clock() - self.start
        if not 0 < done < total or elapsed <= 0:
            return None
        if not self.cost:
            return elapsed / done * (total - done)
        import statistics

        # the machine's speed by model (a median: a worker's first run also imports)
        ratio = {m: statistics.median(r) for m, r in self.ratios.items()}
        left = sum(c * ratio.get(self.model_of[k], 1.0)
                   for k, c in self.cost.items() if k not in self.done_keys)
        parallel = min(max(self.compute_done / elapsed, 1.0), self.workers) \
            if self.compute_done else self.workers
        since = self.clock() - self.last_result if self.last_result is not None else 0.0
        return max(left / parallel - since, 0.0)

    def text(self, done: int, total: int, failed: int) -> str:
        elapsed = self.clock() - self.start
        eta = self.eta_s(done, total)
        left = f", about {_fmt_s(eta)} left" if eta is not None else ""
        fail = f", {failed} failed" if failed else ""
        return f"{done}/{total} runs{fail}, {_fmt_s(elapsed)}{left}"

    def tick(self) -> None:
        """Between results (about once a second): a line into a log if one is due, or the
        elapsed time refreshed on a terminal."""
        if self.last is not None and (self.tty or self.clock() - self.last_line
                                      >= PROGRESS_INTERVAL_S):
            self(*self.last, _tick=True)

    def __call__(self, done: int, total: int, failed: int, _tick: bool = False) -> None:
        self.last = (done, total, failed)
        if self.tty:
            frac = done / total if total else 1.0
            filled = round(frac * self.width)
            self.stream.write(f"\r[{'#' * filled}{'.' * (self.width - filled)}] "
                              f"{self.text(done, total, failed)}   ")
            if done == total:
                self.stream.write("\n")
            self.stream.flush()
            return
        now = self.clock()
        if done == total or ((done or _tick) and now - self.last_line >= PROGRESS_INTERVAL_S):
            self.last_line = now
            print(f"{self.label}: {self.text(done, total, failed)}", file=self.stream,
                  flush=True)


def build_specs(args) -> list:
    from mjroll import sweep  # numpy/pandas only when the command runs

    cycles = sweep.parse_list(args.cycles, "--cycles")
    models = sweep.parse_list(args.model, "--model")
    tyres = sweep.parse_list(args.tyre_model, "--tyre-model") if args.tyre_model else [None]
    vehicles = sweep.parse_list(args.vehicle, "--vehicle") if args.vehicle else [None]
    toe = sweep.parse_angles(args.toe, "--toe", sweep.TOE_LIMIT_DEG)
    camber = sweep.parse_angles(args.camber, "--camber", sweep.CAMBER_LIMIT_DEG)
    thermal = sweep.parse_thermal_modes(args.thermal, "--thermal")
    ambient = (sweep.parse_temperatures(args.ambient_c, "--ambient-c")
               if args.ambient_c is not None else [None])
    if ambient != [None] and thermal == ["off"]:
        from mjroll.errors import InputError

        raise InputError("the ambient temperature has no effect with --thermal off",
                         source="--ambient-c")
    return sweep.expand_grid(cycles, models, toe, camber, tyre_models=tyres,
                             vehicles=vehicles, keep_timeseries=args.keep_timeseries,
                             thermal=thermal, ambient_c=ambient)


def interrupted(exc: KeyboardInterrupt, sweep_dir) -> KeyboardInterrupt:
    """The same interruption, saying what it kept (the command's one line on stderr)."""
    from pathlib import Path

    n = sum(1 for _ in Path(sweep_dir).glob("runs/*/run.json"))
    if not n:
        return type(exc)("no run had finished; nothing was written")
    return type(exc)(f"{n} finished run{'s are' if n != 1 else ' is'} kept in {sweep_dir}; "
                     "the same command resumes")


def run(args) -> int:
    from mjroll import sweep
    from mjroll.output import transaction

    if args.scheduler:
        sweep.check_scheduler_address(args.scheduler)
    sweep.prepare_out_dir(args.out)
    specs = build_specs(args)
    log, progress = reporters(args, "sweep")
    earlier_grid = grid_keys(args.out)
    if log:
        where = f"Dask scheduler {args.scheduler}" if args.scheduler else "local workers"
        log(f"{len(specs)} run{'s' if len(specs) != 1 else ''} on {where}, into {args.out}")
    try:
        result = sweep.run_sweep(specs, args.out, workers=args.workers,
                                 scheduler=args.scheduler, progress=progress, log=log,
                                 force=args.force)
    except KeyboardInterrupt as exc:
        raise interrupted(exc, args.out) from None
    figures = []
    if not args.no_figures:
        from mjroll.sweep_figures import write_sweep_figures

        with transaction():   # the figures appear together
            figures = write_sweep_figures(result.results, args.out)
    outcome = dict(result.to_dict(), figures=figures)
    note_grid_change(log, args.out, earlier_grid)
    if args.json:
        print_json(outcome)
    elif not args.quiet:
        print(f"{result.n_runs} runs: {result.n_ran} ran, {result.n_skipped} skipped "
              f"(finished before), {result.n_failed} failed")
        for f in result.failed:
            print(f"  failed {f['key']}: {f['error']}", file=sys.stderr)
        out = Path(args.out)
        report_written([out / "results.csv", out / "results.parquet", out / "sweep.json",
                        *figures])
    return 1 if result.n_failed else 0


def grid_keys(sweep_dir) -> set | None:
    """The run keys of the grid a sweep folder's tables are of (``sweep.json``), or None."""
    try:
        doc = json.loads((Path(sweep_dir) / "sweep.json").read_text(encoding="utf-8"))
        return {row["key"] for row in doc["grid"]}
    except (OSError, ValueError, KeyError, TypeError):
        return None


def note_grid_change(log, sweep_dir, before: set | None) -> None:
    """Say so when the folder's tables and figures were of another grid: every run stays
    in ``runs/`` under its key (nothing is lost), the tables now show this grid."""
    after = grid_keys(sweep_dir)
    if log is None or before is None or after is None or before == after:
        return
    def runs(n):
        return f"{n} run{'s' if n != 1 else ''}"

    log(f"{sweep_dir} held the tables and figures of another grid ({runs(len(before))}); "
        f"they now show this grid's {runs(len(after))}, and every run of both stays in "
        f"{Path(sweep_dir) / 'runs'} (the earlier command again redraws its tables)")

