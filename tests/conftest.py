import os
import subprocess
import sys

import pytest

# Every figure a test writes through mjroll.output.save_figure has its layout checked
# (mjroll.figure_layout: nothing cut off, no legend over the data or a title), also in the
# CLI subprocesses, which inherit the environment.
os.environ.setdefault("MJROLL_CHECK_FIGURES", "1")


@pytest.fixture
def run_cli():
    """Run ``mjroll ARGS`` as the command line does, in this process (a subprocess costs
    seconds of imports): stdout and stderr captured, the exit status of ``mjroll.cli.main``
    (or of argparse's exit); return a CompletedProcess. An exception escaping ``main`` is
    what a user would see as a traceback, and fails the test. Tests of what only a separate
    process shows (signals, start-up, the installed script) use :func:`run_cli_process`."""
    import contextlib
    import io

    from mjroll.cli import main

    def _run(*args, cwd=None, timeout=600):
        argv = [str(a) for a in args]
        out, err = io.StringIO(), io.StringIO()
        here = os.getcwd()
        try:
            if cwd is not None:
                os.chdir(cwd)
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    status = main(argv)
                except SystemExit as exc:   # argparse's --help, --version, usage errors
                    status = exc.code if isinstance(exc.code, int) else (
                        0 if exc.code is None else 1)
        finally:
            os.chdir(here)
        return subprocess.CompletedProcess(["mjroll", *argv], status, out.getvalue(),
                                           err.getvalue())

    return _run


@pytest.fixture
def run_cli_process():
    """Run ``python -m mjroll ARGS`` in a subprocess; return the CompletedProcess."""

    def _run(*args, cwd=None, timeout=600):
        return subprocess.run([sys.executable, "-m", "mjroll", *map(str, args)],
                              capture_output=True, text=True, cwd=cwd, timeout=timeout)

    return _run
