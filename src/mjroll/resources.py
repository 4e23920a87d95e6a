"""Where the packaged data (cycle tables, MJCF files, tyre files) live.

A wheel carries ``cycles/`` and ``mjcf/`` inside the package as ``mjroll/_data/...``
(see ``pyproject.toml``); an editable install or a source checkout reads them from the top
of the repository. Both are tried, in that order.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent


def data_dir(name: str) -> Path:
    """Return the directory of packaged data ``name`` (``"cycles"`` or ``"mjcf"``)."""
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
