"""Where a command's results go, and the rule that keeps one result from replacing another.

Default locations are named by what makes a result different: a readable stem (the cycle
or route, the model, then the options that differ from the defaults: alignment, suspension,
tyre thermal mode, ambient, tyre model, vehicle file, ...) and, when anything differs from
the defaults, a short hash of all the inputs (files by their content)::

    runs/ftp75_halfcar                                (every option at its default)
    runs/ftp75_halfcar_toe0.25_camber-0.5-3f9c01a2    (toe and camber set)

so two runs that differ never share a folder, and the same inputs find the same folder
again. Every result folder holds ``inputs.json`` (the command and its inputs, the files of
the result). A folder that holds a result of other inputs, or a result whose inputs are not
recorded, is not replaced unless ``--force`` is given; the check runs before any work, and
a replaced result's files that the new one does not write again are removed with the same
commit (so a folder never mixes two results). The same inputs again replace the result in
place (the same numbers: runs are deterministic).
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

from mjroll.errors import InputError

#: The folder default locations are in (relative to the working directory).
RUNS_DIR = Path("runs")
#: The record of a result's inputs, in its folder.
INPUTS_NAME = "inputs.json"
#: Hex digits of the inputs' hash in a default location (32 bits: a collision among a
#: user's results is a one-in-a-billion chance per pair).
HASH_DIGITS = 8


def file_digest(path) -> str | None:
    """SHA-256 (hex, first 16 digits) of a file's bytes; None if it cannot be read (the
    command's own reader then reports the file)."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except OSError:
        return None


def slug(text: str) -> str:
    """``text`` as a piece of a file name: lower case, runs of other characters as ``_``."""
    return re.sub(r"[^a-z0-9.+-]+", "_", str(text).strip().lower()).strip("_") or "x"


def num(x: float) -> str:
    """A number in a file name: ``0.25``, ``-0.5``, ``10`` (no ``-0``)."""
    return f"{float(x) + 0.0:g}"


def cycle_subject(text: str) -> tuple[str, dict]:
    """The stem and the inputs of a cycle argument: a built-in cycle by its canonical name
    (``ftp-75`` is ``ftp75``), a file by its stem and its content."""
    from mjroll.cycles import builtin_name

    name = builtin_name(str(text))
    if name is not None:
        return name, {"cycle": name}
    return slug(Path(text).stem), {"cycle_file": Path(text).name,
                                   "cycle_sha256": file_digest(text)}


def route_subject(text: str) -> tuple[str, dict]:
    """The stem and the inputs of a route argument: a shipped example by name, a file by
    its stem and content."""
    from mjroll.road import EXAMPLES

    key = str(text).strip().lower()
    if key in EXAMPLES and not Path(text).exists():
        return key, {"route": key}
    return slug(Path(text).stem), {"route_file": Path(text).name,
                                   "route_sha256": file_digest(text)}


def subject(text: str, route: bool) -> tuple[str, dict]:
    return route_subject(text) if route else cycle_subject(text)


def file_input(path) -> dict | None:
    """A file option's inputs entry (its name and content), or None when not given."""
    if path is None:
        return None
    return {"file": Path(path).name, "sha256": file_digest(path)}


def alignment_tags(args) -> list[str]:
    """``toe0.25``, ``camber-0.5`` (both axles), or per axle ``toeF0.2``, ``camberR-1``."""
    tags = []
    for what in ("toe", "camber"):
        both = getattr(args, what, None)
        front = getattr(args, f"{what}_front", None)
        rear = getattr(args, f"{what}_rear", None)
        f = front if front is not None else both
        r = rear if rear is not None else both
        if f is None and r is None:
            continue
        f, r = f or 0.0, r or 0.0
        if f == r:
            if f != 0.0:
                tags.append(f"{what}{num(f)}")
        else:
            tags += [f"{what}F{num(f)}"] * (f != 0.0) + [f"{what}R{num(r)}"] * (r != 0.0)
    return tags


def alignment_inputs(args) -> dict:
    """The four static angles [deg] as the run gets them (non-zero ones only)."""
    from mjroll.cli.common import alignment_from_args

    return {k: v + 0.0 for k, v in alignment_from_args(args).to_deg_dict().items() if v}


def thermal_tags(args) -> list[str]:
    tags = []
    if getattr(args, "thermal", "on") == "off":
        tags.append("thermal-off")
    if getattr(args, "warm_start", False):
        tags.append("warm")
    if getattr(args, "tyre_start_c", None) is not None:
        tags.append(f"tyre{num(args.tyre_start_c)}C")
    if getattr(args, "ambient_c", None) is not None:
        tags.append(f"amb{num(args.ambient_c)}C")
    if getattr(args, "set_pressure_kpa", None) is not None:
        tags.append(f"p{num(args.set_pressure_kpa)}kPa")
    return tags


def vehicle_tags(args) -> list[str]:
    tags = []
    if getattr(args, "suspension", None):
        tags.append(args.suspension)
    if getattr(args, "tyre_model", None):
        tags.append(slug(args.tyre_model))
    if getattr(args, "vehicle", None):
        tags.append(slug(Path(args.vehicle).stem))
    return tags


def identity(command: str, stem: list[str], inputs: dict) -> dict:
    """What makes a result: ``command``, ``inputs`` with the unset (None or False) entries
    dropped, and the readable ``stem`` of its default name."""
    return {"command": command,
            "inputs": {k: v for k, v in inputs.items() if v is not None and v is not False},
            "stem": [s for s in stem if s]}


def input_hash(ident: dict) -> str:
    text = json.dumps({"command": ident["command"], "inputs": ident["inputs"]},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:HASH_DIGITS]


def default_name(ident: dict, base_keys: tuple[str, ...] = ()) -> str:
    """The stem joined by ``_``, with ``-<hash>`` when an input other than ``base_keys``
    (those the stem names exactly: a built-in cycle, the model) is set."""
    name = "_".join(ident["stem"])
    if any(k not in base_keys for k in ident["inputs"]):
        name += f"-{input_hash(ident)}"
    return name


def default_dir(ident: dict, base_keys: tuple[str, ...] = ()) -> Path:
    return RUNS_DIR / default_name(ident, base_keys)


def default_file(ident: dict, suffix: str, base_keys: tuple[str, ...] = ()) -> Path:
    return RUNS_DIR / (default_name(ident, base_keys) + suffix)


def _record(out: Path) -> dict | None:
    try:
        return json.loads((out / INPUTS_NAME).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _differences(old: dict, new: dict) -> str:
    if old.get("command") != new["command"]:
        return f"of mjroll {old.get('command', '?')}"
    a, b = old.get("inputs", {}), new["inputs"]
    diff = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    def show(d, k):
        return json.dumps(d[k]) if k in d else "unset"

    parts = [f"{k} {show(a, k)} there, {show(b, k)} here" for k in diff[:2]]
    more = f"; {len(diff) - 2} more" if len(diff) > 2 else ""
    return "of other inputs (" + "; ".join(parts) + more + ")"


def claim(out: Path, ident: dict, result_files: tuple[str, ...], force: bool,
          option: str = "--out") -> dict:
    """Check, before any work, that ``out`` may take the result of ``ident``; returns the
    earlier record to hand to :func:`commit` (None if there is none).

    Refused without ``force`` (an :class:`InputError` naming ``option`` and the folder): a
    folder whose ``inputs.json`` is of another command or other inputs, and a folder holding
    any of ``result_files`` (the result's main files) without an ``inputs.json``.
    """
    out = Path(out)
    if not out.is_dir():
        return None
    old = _record(out)
    if old is not None:
        same = old.get("command") == ident["command"] and old.get("inputs") == ident["inputs"]
        if not same and not force:
            raise InputError(f"holds the result {_differences(old, ident)}; give --force to "
                             "replace it, or another folder", source=f"{option} {out}")
        return dict(old, same=same)
    found = [n for n in result_files if (out / n).exists()]
    if found and not force:
        raise InputError(f"holds an earlier result ({found[0]}) whose inputs are not "
                         "recorded; give --force to replace it, or another folder",
                         source=f"{option} {out}")
    return None


def commit(out: Path, ident: dict, written: list, earlier: dict | None) -> Path:
    """Inside the result's transaction: write ``inputs.json`` (the identity and the files
    written) and stage the removal of the files of a replaced result of other inputs that
    were not written again (the same inputs keep them: they are that result's too)."""
    from mjroll.output import current_transaction, write_json

    out = Path(out)
    names = sorted({Path(p).name for p in written if Path(p).parent == out})
    if earlier is not None:
        old_files = [n for n in earlier.get("files", []) if n not in names and "/" not in n]
        if earlier.get("same"):
            names = sorted(set(names) | {n for n in old_files if (out / n).exists()})
        else:
            tr = current_transaction()
            for n in old_files:
                tr.remove(out / n)
    path = out / INPUTS_NAME
    write_json(path, {**{k: v for k, v in ident.items() if k != "stem"}, "files": names})
    return path
