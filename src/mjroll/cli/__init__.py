"""The ``mjroll`` command line: a thin layer over the library.

Each sub-command lives in its own module here and exposes ``register(subparsers)``, which
adds its parser and sets ``func`` (called with the parsed arguments, returns an exit
status). The physics modules never import this package.

Errors: an :class:`mjroll.errors.MjrollError` (bad input, failed simulation) becomes one
line on stderr and its exit status (2 for bad input, 3 for a failed or physically impossible
simulation); argparse's own usage errors exit 2. Ctrl-C exits 130 and SIGTERM 143, each
with one line, after the same clean-up (no temporary file is left). docs/errors.md lists
them all.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import signal
import sys

from mjroll.resources import package_version
from mjroll.errors import MjrollError, Terminated

# Sub-command modules, in the order ``mjroll --help`` lists them.
COMMANDS = [
    "mjroll.cli.cycles_cmd",
    "mjroll.cli.road_cmd",
    "mjroll.cli.tyre_cmd",
    "mjroll.cli.vehicle_cmd",
    "mjroll.cli.run_cmd",
    "mjroll.cli.sweep_cmd",
    "mjroll.cli.paper_cmd",
    "mjroll.cli.kinematics_cmd",
    "mjroll.cli.kc_cmd",
    "mjroll.cli.compare_cmd",
    "mjroll.cli.study_cmd",
]


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (not usage + message)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="mjroll",
        description="Tyre rolling losses over driving cycles: half-car and MuJoCo multibody.",
    )
    parser.add_argument("--version", action="version", version=f"mjroll {package_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(name).register(sub)
    return parser


def _raise_terminated(signum, frame):
    raise Terminated()


@contextlib.contextmanager
def _sigterm_as_exception():
    """SIGTERM raises :class:`Terminated` in the main thread for the block's duration."""
    try:
        old = signal.signal(signal.SIGTERM, _raise_terminated)
    except (ValueError, OSError):   # not the main thread: leave the signal alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with _sigterm_as_exception():
            return int(args.func(args) or 0)
    except MjrollError as exc:
        print(f"mjroll: error: {exc}", file=sys.stderr)
        return exc.exit_status
    except Terminated as exc:
        print(f"mjroll: terminated (SIGTERM){_detail(exc)}", file=sys.stderr)
        return Terminated.exit_status
    except KeyboardInterrupt as exc:
        print(f"mjroll: interrupted{_detail(exc)}", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


def _detail(exc: BaseException) -> str:
    """A command's own words on what an interruption kept (a sweep's finished runs); else
    what holds for every command: its outputs appear together or not at all."""
    if exc.args and isinstance(exc.args[0], str):
        return f"; {exc.args[0]}"
    return "; nothing was written"
