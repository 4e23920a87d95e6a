"""``--rerun FILE.rrd [--rerun-rate HZ] [--rerun-exaggerate K]`` for ``mjroll run``.

Kept here (not in ``run_cmd.py``) so the run command needs three one-line hooks::

    add_rerun_options(parser)                       # in register()
    rerun_ctx = prepare_rerun(args, options)        # before run_cycle (checks the options,
                                                    # puts a FrameSampler in options)
    finish_rerun(rerun_ctx, result, args)           # after write_outputs
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from mjroll.errors import InputError

MAX_RERUN_RATE_HZ = 1000.0
MAX_EXAGGERATE = 1000.0


def _positive(limit: float, unit: str):
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(v) or not 0.0 < v <= limit:
            raise argparse.ArgumentTypeError(f"{text}{unit} is outside 0..{limit:g}{unit}")
        return v
    return parse


def add_rerun_options(parser) -> None:
    from mjroll.record import DEFAULT_RATE_HZ

    g = parser.add_argument_group("Rerun recording")
    g.add_argument("--rerun", metavar="FILE.rrd",
                   help="also save a Rerun recording (open it with the viewer installed "
                   f"with mjroll: {rerun_command()} FILE.rrd)")
    g.add_argument("--rerun-rate", type=_positive(MAX_RERUN_RATE_HZ, " Hz"), metavar="HZ",
                   default=DEFAULT_RATE_HZ,
                   help=f"3D frame rate of the recording (default {DEFAULT_RATE_HZ:g} Hz)")
    g.add_argument("--rerun-exaggerate", type=_positive(MAX_EXAGGERATE, ""), metavar="K",
                   default=1.0,
                   help="draw toe and camber K times larger in the 3D view (default 1)")


def prepare_rerun(args, options: dict):
    """Check ``--rerun`` before the run starts; put a frame sampler into ``options``."""
    path = getattr(args, "rerun", None)
    if not path:
        return None
    from mjroll.record import FrameSampler

    from mjroll.output import check_output_file

    # Fail before the run, not after it (nothing is created until the run's outputs are).
    p = check_output_file(path, "--rerun", (".rrd",))
    sampler = FrameSampler(args.rerun_rate)
    options["frame_sampler"] = sampler
    return {"path": p, "sampler": sampler, "rate_hz": args.rerun_rate,
            "exaggerate": args.rerun_exaggerate}


def finish_rerun(ctx, result, args=None, report: bool = True):
    """Write the recording of a finished run; one line on stderr unless ``--json`` (or
    ``report`` is false: then :func:`report_rerun` prints it, after a transaction)."""
    if ctx is None:
        return None
    from mjroll.record import record_from_result

    sampler = ctx["sampler"]
    frames = sampler.frames() if len(sampler) else None
    try:
        stats = record_from_result(ctx["path"], result, frames=frames, rate_hz=ctx["rate_hz"],
                                   exaggerate=ctx["exaggerate"])
    except OSError as exc:
        raise InputError(f"cannot write the recording: {exc.strerror or exc}",
                         source=str(ctx["path"])) from None
    if report:
        report_rerun(stats, args)
    return stats


def report_rerun(stats, args=None) -> None:
    """The ``wrote`` line of a recording, on stdout like every command's (not with
    ``--json``), with the command that opens it."""
    if stats is not None and (args is None or not getattr(args, "json", False)):
        print(f"wrote {stats.path} ({stats.file_size_bytes / 1e6:.1f} MB, {stats.n_frames} "
              f"frames); open it with: {rerun_command()} {stats.path}")


def rerun_command() -> str:
    """How to start the viewer from here: ``rerun`` if it is on PATH (an activated virtual
    environment), else the one installed beside this Python (``.venv/bin/rerun`` after the
    README's install, relative to the working directory when it is below it)."""
    import shutil

    if shutil.which("rerun"):
        return "rerun"
    beside = Path(sys.executable).parent / "rerun"
    if not beside.exists():
        return "rerun"
    try:
        return str(beside.relative_to(Path.cwd()))
    except ValueError:
        return str(beside)
