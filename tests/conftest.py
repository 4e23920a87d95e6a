import subprocess
import sys

import pytest


@pytest.fixture
def run_cli():
    """Run ``python -m mjroll ARGS`` in a subprocess; return the CompletedProcess."""

    def _run(*args, cwd=None, timeout=600):
        return subprocess.run([sys.executable, "-m", "mjroll", *map(str, args)],
                              capture_output=True, text=True, cwd=cwd, timeout=timeout)

    return _run
