"""Atomic output: every file mjroll writes appears whole or not at all, and the files of one
result appear together or not at all.

Each writer writes to a temporary file in the destination's directory and renames it
into place (``os.replace`` is atomic on POSIX and Windows), so a crash or Ctrl-C never
leaves a half-written file behind.

A result made of several files (a run's ``summary.json``, ``timeseries.parquet`` and
figures; a sweep's tables and figures) is written inside :func:`transaction`: the writers
then leave their finished temporary files in place, and only the end of the block renames
them all (with SIGINT and SIGTERM held back for those few renames). An exception, Ctrl-C or
SIGTERM inside the block removes the temporary files and the directories the block created,
so the output folder is as it was.

:func:`check_output_dir` and :func:`check_output_file` check an output location before any
work starts (every command calls them on its ``--out``, ``--plot`` and ``--rerun``
locations): a location that cannot be written is bad input, named with its option.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import tempfile
import threading
from pathlib import Path
from typing import Any, Iterator

from mjroll.errors import InputError

# Hidden names of the temporary files and probes (so that a listing of an output folder
# shows them for what they are if a process is killed with SIGKILL mid-write).
_TMP_PREFIX = "."
_PROBE_PREFIX = ".mjroll-probe-"


# --- checking output locations before the work --------------------------------------------
def _existing_ancestor(path: Path) -> Path:
    """The nearest ancestor of ``path`` (or ``path``) that exists as a file system entry."""
    p = path
    while not os.path.lexists(p) and p != p.parent:
        p = p.parent
    return p


def _probe(directory: Path, source: str, what: str) -> None:
    """Create and remove a hidden directory in ``directory``: the only sure test that it
    takes new entries (permissions, read-only file systems, /proc, quotas)."""
    try:
        os.rmdir(tempfile.mkdtemp(prefix=_PROBE_PREFIX, dir=directory))
    except OSError as exc:
        raise InputError(f"cannot {what} in {directory} ({exc.strerror or exc})",
                         source=source) from None


def check_output_dir(path: str | os.PathLike, option: str = "--out") -> Path:
    """Check that ``path`` is (or can be created as) a directory mjroll can write into.

    Nothing is created. Raises :class:`~mjroll.errors.InputError` naming ``option`` and the
    path: a file in the way (the path itself or one of its parents), or a directory that
    does not take new entries (read-only, no permission, a pseudo file system).
    """
    p = Path(path)
    source = f"{option} {p}"
    if p.exists():
        if not p.is_dir():
            raise InputError("exists and is not a directory", source=source)
        _probe(p, source, "write")
        return p
    anc = _existing_ancestor(p.parent)
    if not anc.is_dir():
        raise InputError(f"{anc} is not a directory", source=source)
    _probe(anc, source, "create a directory")
    return p


def check_output_file(path: str | os.PathLike, option: str,
                      suffixes: tuple[str, ...] | None = None) -> Path:
    """Check that a file can be written at ``path`` (its folder is checked as by
    :func:`check_output_dir`); ``suffixes`` (lower case, with the dot) are the accepted
    endings. Nothing is created."""
    p = Path(path)
    source = f"{option} {p}"
    if p.is_dir():
        raise InputError("is a directory, expected a file name", source=source)
    if suffixes and p.suffix.lower() not in suffixes:
        endings = ", ".join(suffixes[:-1]) + (" or " if len(suffixes) > 1 else "") + suffixes[-1]
        raise InputError(f"the file name must end in {endings}", source=source)
    parent = p.parent
    if parent.exists():
        if not parent.is_dir():
            raise InputError(f"{parent} is not a directory", source=source)
        _probe(parent, source, "write")
    else:
        anc = _existing_ancestor(parent)
        if not anc.is_dir():
            raise InputError(f"{anc} is not a directory", source=source)
        _probe(anc, source, "create a directory")
    return p


# --- transactions ---------------------------------------------------------------------------
class Transaction:
    """Files staged for one result: ``(temporary, final)`` pairs and the directories made."""

    def __init__(self):
        self.staged: list[tuple[Path, Path]] = []
        self.created_dirs: list[Path] = []
        self.removals: list[Path] = []    # files of a replaced result, gone at the commit

    def stage(self, tmp: Path, final: Path) -> None:
        for i, (old_tmp, old_final) in enumerate(self.staged):
            if old_final == final:   # written twice: the later version wins
                _unlink(old_tmp)
                del self.staged[i]
                break
        self.staged.append((tmp, final))

    def remove(self, path: Path) -> None:
        """Remove ``path`` when the transaction commits (unless a staged file replaces it)."""
        self.removals.append(Path(path))

    @property
    def paths(self) -> list[Path]:
        return [final for _, final in self.staged]

    def commit(self) -> None:
        with _signals_held():
            try:
                for tmp, final in self.staged:
                    os.replace(tmp, final)
            except BaseException:
                self.abort()
                raise
            finals = set(self.paths)
            for p in self.removals:
                if p not in finals:
                    _unlink(p)
            self.staged, self.removals = [], []

    def abort(self) -> None:
        with _signals_held():   # a second Ctrl-C must not cut the clean-up short
            for tmp, _ in self.staged:
                _unlink(tmp)
            self.staged, self.removals = [], []
            for d in reversed(self.created_dirs):   # deepest first; only if still empty
                try:
                    d.rmdir()
                except OSError:
                    pass
            self.created_dirs = []


_ACTIVE: list[Transaction] = []


@contextlib.contextmanager
def transaction() -> Iterator[Transaction]:
    """Files written by this module inside the block appear together at its end, or none.

    A nested block joins the outer one (its files appear when the outer block ends).
    """
    if _ACTIVE:
        yield _ACTIVE[-1]
        return
    tr = Transaction()
    _ACTIVE.append(tr)
    try:
        yield tr
    except BaseException:
        tr.abort()
        raise
    else:
        tr.commit()
    finally:
        _ACTIVE.pop()


def current_transaction() -> Transaction:
    """The transaction the caller is inside (a RuntimeError outside one)."""
    if not _ACTIVE:
        raise RuntimeError("not inside mjroll.output.transaction()")
    return _ACTIVE[-1]


@contextlib.contextmanager
def _signals_held():
    """Hold SIGINT and SIGTERM back (delivered at the end of the block): the renames of a
    commit are not cut in two. A no-op off the main thread or without POSIX signal masks."""
    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not \
            threading.main_thread():
        yield
        return
    held = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _unlink(p: Path) -> None:
    try:
        p.unlink()
    except FileNotFoundError:
        pass


def make_dirs(directory: str | os.PathLike) -> Path:
    """``mkdir -p``; inside a transaction the directories it creates are removed again if
    the transaction is aborted."""
    d = Path(directory)
    missing = []
    p = d
    while not p.exists() and p != p.parent:
        missing.append(p)
        p = p.parent
    for m in reversed(missing):
        try:
            m.mkdir()
        except FileExistsError:
            continue
        if _ACTIVE:
            _ACTIVE[-1].created_dirs.append(m)
    return d


# --- writers ----------------------------------------------------------------------------------
@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` if the block succeeds
    (inside a :func:`transaction`: when the transaction ends)."""
    path = Path(path)
    make_dirs(path.parent)
    fd, tmp = tempfile.mkstemp(
        prefix=f"{_TMP_PREFIX}{path.name}.",
        suffix=suffix if suffix is not None else path.suffix + ".tmp", dir=path.parent,
    )
    os.close(fd)
    # mkstemp creates the file 0600; a result file should get the usual permissions.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    tmp_path: Path | None = Path(tmp)
    try:
        yield tmp_path
        if _ACTIVE:
            _ACTIVE[-1].stage(tmp_path, path)
            tmp_path = None
        else:
            os.replace(tmp_path, path)
            tmp_path = None
    finally:
        if tmp_path is not None:
            _unlink(tmp_path)


def write_text(path: str | os.PathLike, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


# --- JSON ---------------------------------------------------------------------------------------
#: Significant digits of the floats mjroll writes as JSON (files and ``--json``). A double
#: prints with up to 17, and arithmetic leaves an ulp or two of noise in the last ones
#: (120.00000000000001 s, 91.24980480000002 km/h); 15 digits drop it and keep 1e-15 of
#: the value, so a number read back from a file agrees with the computed one to far better
#: than any test or model asks. Rounding twice gives the same number: a value read back
#: and written again (a resumed sweep's record) does not change.
JSON_DIGITS = 15


def rounded(obj: Any, digits: int = JSON_DIGITS) -> Any:
    """``obj`` with every float rounded to ``digits`` significant digits (and -0.0 made
    0.0), through dicts, lists and tuples (tuples become lists); other values unchanged."""
    if isinstance(obj, float):
        if obj == 0.0:
            return 0.0
        if not math.isfinite(obj):
            return obj
        return float(f"{obj:.{digits}g}")
    if isinstance(obj, dict):
        return {k: rounded(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [rounded(v, digits) for v in obj]
    return obj


def json_text(obj: Any) -> str:
    """The JSON text mjroll writes and prints: indented, floats :func:`rounded`, no NaN or
    infinity (a ValueError: a result must not carry one)."""
    return json.dumps(rounded(obj), indent=2, allow_nan=False)


def write_json(path: str | os.PathLike, obj: Any) -> None:
    write_text(path, json_text(obj) + "\n")


def write_parquet(path: str | os.PathLike, frame) -> None:
    """Write a pandas DataFrame as Parquet (pyarrow), atomically."""
    with atomic_path(path, suffix=".parquet.tmp") as tmp:
        frame.to_parquet(tmp, engine="pyarrow", index=False)


def write_csv(path: str | os.PathLike, frame) -> None:
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False)


FIGURE_DPI = 150
#: What ``--plot FILE`` accepts.
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
_FIGURES: list[tuple[Path | None, list]] = []


@contextlib.contextmanager
def figures_as(file: str | os.PathLike | None = None) -> Iterator[list]:
    """Collect the paths :func:`save_figure` writes inside the block (the list yielded).

    With ``file``, a figure the code names ``DIR/NAME.png`` is written instead as
    ``<file's folder>/<file's stem>_NAME<file's suffix>`` in that format: ``--plot
    out.pdf`` of a command that draws several figures gives ``out_fig08_body_dynamics.pdf``
    and so on, without the figure code knowing of the option.
    """
    entry = (None if file is None else Path(file), [])
    _FIGURES.append(entry)
    try:
        yield entry[1]
    finally:
        _FIGURES.remove(entry)


def save_figure(path: str | os.PathLike, fig) -> Path:
    """Save a matplotlib figure atomically (the format follows ``path``'s suffix; inside
    :func:`figures_as` its file decides); returns the path written. With
    ``MJROLL_CHECK_FIGURES`` set, its layout is checked first
    (:func:`mjroll.figure_layout.check_figure`: nothing cut off, nothing covered)."""
    path = Path(path)
    from mjroll.figure_layout import check_enabled, check_figure

    if check_enabled():
        check_figure(fig, path.name, dpi=FIGURE_DPI)
    if _FIGURES:
        file, written = _FIGURES[-1]
        if file is not None:
            path = file.with_name(f"{file.stem}_{path.stem}{file.suffix}")
        written.append(path)
    with atomic_path(path, suffix=path.suffix) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", dpi=FIGURE_DPI)
    return path


def write_table_figure_summary(out_dir: str | os.PathLike, stem: str, frame, fig,
                               summary: dict) -> list:
    """The three files of an analysis (``STEM.csv`` from ``frame``, ``STEM.png`` from the
    matplotlib ``fig``, which is closed, and ``summary.json``) into ``out_dir``; returns
    their paths. Each is written atomically; inside a :func:`transaction` they appear
    together."""
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    paths = [out / f"{stem}.csv", out / f"{stem}.png", out / "summary.json"]
    write_csv(paths[0], frame)
    try:
        save_figure(paths[1], fig)
    finally:
        plt.close(fig)
    write_json(paths[2], summary)
    return paths
