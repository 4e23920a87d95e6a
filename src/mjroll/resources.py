"""Where the packaged data (cycle tables, MJCF files, tyre files) and mjroll's cache live.

A wheel carries ``cycles/``, ``mjcf/`` and ``roads/`` inside the package as ``mjroll/_data/...``
(see ``pyproject.toml``); an editable install or a source checkout reads them from the top
of the repository. Both are tried, in that order.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent


@functools.lru_cache(maxsize=1)
def package_version() -> str:
    """The installed mjroll's version (``0.0.0+unknown`` in a source tree never installed).

    Read on first use (importlib.metadata is most of the cost of importing mjroll, 0.1-0.2
    s) and kept: a run's summary names it, and reading it costs 2 ms a run.
    """
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(__name__.partition(".")[0])   # the distribution is named as the package
    except PackageNotFoundError:
        return "0.0.0+unknown"


def data_dir(name: str) -> Path:
    """Return the directory of packaged data ``name`` (``"cycles"``, ``"mjcf"``, ``"roads"``)."""
    for candidate in (_PACKAGE_DIR / "_data" / name, _PACKAGE_DIR.parent.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"mjroll data directory {name!r} not found (broken install?)")


def data_file(name: str, filename: str) -> Path:
    """Return the path of ``filename`` inside the packaged data directory ``name``."""
    path = data_dir(name) / filename
    if not path.is_file():
        raise FileNotFoundError(f"mjroll data file {name}/{filename} not found (broken install?)")
    return path


_FINGERPRINT: str | None = None


def code_fingerprint() -> str:
    """SHA-256 (hex) of mjroll's own code and data: every file of the installed package
    (``*.py``, the shipped vehicle, tyre, MJCF, cycle and road files), in a fixed order.

    Two processes with the same fingerprint compute the same numbers from the same inputs,
    so a finished sweep run is reused only when the code that made it is the one running
    now (a version number alone does not change while the code is being developed).
    """
    global _FINGERPRINT
    if _FINGERPRINT is None:
        import hashlib

        h = hashlib.sha256()
        roots = [("pkg", _PACKAGE_DIR)]
        if not (_PACKAGE_DIR / "_data").is_dir():  # source tree: the data live beside src/
            roots += [(name, data_dir(name)) for name in ("cycles", "mjcf", "roads")]
        for label, root in roots:
            for path in sorted(root.rglob("*")):
                if path.is_file() and path.suffix not in (".pyc", ".pyo") \
                        and "__pycache__" not in path.parts:
                    h.update(f"{label}/{path.relative_to(root).as_posix()}\0".encode())
                    h.update(path.read_bytes())
        _FINGERPRINT = h.hexdigest()
    return _FINGERPRINT


def cache_root() -> Path | None:
    """mjroll's cache folder: ``$MJROLL_CACHE_DIR``, else ``$XDG_CACHE_HOME/mjroll`` or
    ``~/.cache/mjroll``; None when ``MJROLL_CACHE_DIR`` is set empty (no disk cache)."""
    root = os.environ.get("MJROLL_CACHE_DIR")
    if root == "":
        return None
    if root is None:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        root = os.path.join(base, "mjroll")
    return Path(root)
