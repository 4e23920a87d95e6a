"""OpenCRG road surfaces (ASAM OpenCRG 1.2, "curved regular grid"): reader and writer.

An OpenCRG file (``*.crg``) is a sequence of sections, each opened by a line ``$KEYWORD``
and closed by a line starting with ``$``; ``*`` at the start of a line and ``!`` anywhere
start comments (ASAM OpenCRG specification, "Data file structure", "Comments"):

* ``$CT``: comment text, mandatory and first;
* ``$ROAD_CRG`` (also spelt ``$CRG_ROAD``): ``KEY = value`` road parameters, mandatory with
  data; ``REFERENCE_LINE_INCREMENT`` (the distance between cross sections) is mandatory,
  the rest optional (start/end u, x, y, phi, z, slope, banking; lateral borders and
  increment ``LONG_SECTION_V_RIGHT``/``_LEFT``/``_INCREMENT``);
* ``$KD_Definition``: the data format (``#:LRFI`` text of 10-character reals, 8 per 80-byte
  record; ``#:LDFI`` 20-character doubles, 4 per record; ``#:KRBI``/``#:KDBI`` big-endian
  binary reals/doubles, records filled successively, the default) and the channels
  (``D:reference line phi,rad`` heading, ``D:reference line slope,m/m``, ``D:reference line
  banking,m/m``, ``D:long section at v = X,m`` or ``D:long section N,m``; ``U:`` virtual
  channels are ignored);
* ``$ROAD_CRG_OPTS``, ``$ROAD_CRG_MODS``: evaluation options and modifiers; ``$ROAD_CRG_FILE``:
  the data in another file (followed, relative to this file, then to the working folder);
* the data, last, after a line of ``$$$$``: one row per cross section, channels in the order
  defined; a text value starting with ``*`` is missing (NaN).

Semantics (as the OpenCRG tools read them): the heading and slope channels hold ``nu - 1``
values, one per interval, in rows 2..nu (row 1's is unused); banking holds ``nu`` values.
The reference line is the polyline ``x_{i+1} = x_i + du cos(phi_i)`` from the start point
(with an end point given, forward and backward integrations are blended linearly, as the
specification recommends against drift); its height ``z_{i+1} = z_i + du s_i``. The road
height at (u, v) is ``z_ref(u) + b(u) v + z_grid(u, v)``, v positive to the left. Missing
grid values at the borders of a cross section take the nearest valid value (the default
``GRID_NAN_MODE = 2``, "keep last"); a cross section with a gap inside its valid values, or
with none, is bad input.

mjroll turns a CRG file into a :class:`~mjroll.road.route.Route` whose stations are the
cross sections (heading, grade, bank from the reference line) and whose surface is the grid
resampled to even lateral spacing (the smallest of the file's). Modifiers that scale
(``SCALE_Z_GRID``, ``SCALE_SLOPE``, ``SCALE_BANKING``) and the NaN modes are applied; those
that only re-position the road (``REFPOINT_*``, ``REFLINE_OFFSET_*``) are not needed (mjroll
places a route at its own origin) and are ignored; options are ignored.

:func:`write_crg` writes road profiles (for instance generated ISO 8608 tracks) as an LRFI
file on a straight reference line, so that other tools can drive them.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mjroll.errors import InputError
from mjroll.output import atomic_path

#: Grid heights beyond this [m] are not a road's (above any height on Earth).
MAX_GRID_Z_M = 10_000.0
#: The most values a CRG file's data may hold: the surface's bound
#: (:data:`mjroll.road.roughness.MAX_SURFACE_VALUES`) plus its reference-line channels.
MAX_CRG_VALUES = 3_000_000

FORMATS = {"LRFI": ("text", 10, 8), "LDFI": ("text", 20, 4), "KRBI": ("binary", 4, 20),
           "KDBI": ("binary", 8, 10)}
_SECTIONS = {"CT", "ROAD_CRG", "CRG_ROAD", "KD_DEFINITION", "ROAD_CRG_OPTS", "ROAD_CRG_MODS",
             "ROAD_CRG_FILE"}


@dataclass
class CrgData:
    """The contents of an OpenCRG file (SI units; u along, v across, left positive)."""

    path: str
    comment: list[str]
    head: dict[str, float]
    u_m: np.ndarray               # cross-section positions along the reference line
    v_m: np.ndarray               # long-section positions (increasing)
    z_m: np.ndarray               # grid (nu, nv), NaNs filled
    x_m: np.ndarray               # reference line
    y_m: np.ndarray
    phi_rad: np.ndarray           # heading per interval (nu - 1)
    slope: np.ndarray             # per interval (nu - 1)
    banking: np.ndarray           # per cross section (nu)
    z_ref_m: np.ndarray           # reference line height (nu)
    mods: dict[str, float] = field(default_factory=dict)
    filled: int = 0               # missing grid values filled at the borders


def _strip(line: str) -> str:
    if line.startswith("*"):
        return ""
    return line.split("!", 1)[0].rstrip()


def _float(text: str, src: str, where: str) -> float:
    try:
        return float(text.strip().replace("D", "E").replace("d", "e"))
    except ValueError:
        raise InputError(f"{text.strip()!r} is not a number", source=src, where=where) from None


def read_crg(path: str | Path, _depth: int = 0) -> CrgData:
    """Read an OpenCRG file (text or binary). Problems raise :class:`InputError` naming the
    file and the line (or the cross section)."""
    path = Path(path)
    src = str(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read CRG file: {exc.strerror or exc}", source=src) from None
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]     # a UTF-8 byte-order mark before $CT (a text editor's)
    # the header is text; the data (text or binary) follow the line of $$$$
    m = re.search(rb"^\$\$\$\$[^\n]*\n?", raw, re.MULTILINE)
    header_bytes = raw if m is None else raw[:m.start()]
    data_bytes = b"" if m is None else raw[m.end():]
    try:
        header = header_bytes.decode("latin-1").splitlines()
    except UnicodeDecodeError:  # pragma: no cover - latin-1 decodes anything
        raise InputError("the header is not text", source=src) from None

    sections: dict[str, list[tuple[int, str]]] = {}
    order: list[str] = []
    current = None
    for no, line in enumerate(header, 1):
        if line.startswith("$"):
            key = _strip(line[1:]).strip().upper()
            if key in _SECTIONS:
                current = "ROAD_CRG" if key == "CRG_ROAD" else key
                if current in sections:
                    raise InputError(f"section ${key} appears twice", source=src,
                                     where=f"line {no}")
                sections[current] = []
                order.append(current)
            elif key in ("", ) or key.startswith("!") or set(key) <= {"$"}:
                current = None
            else:
                raise InputError(f"unknown section ${key}", source=src, where=f"line {no}")
            continue
        if current is not None:
            sections[current].append((no, line))
    if not order or order[0] != "CT":
        raise InputError("missing $CT section (an OpenCRG file must start with its comment "
                         "block)", source=src, where="line 1")

    if "ROAD_CRG_FILE" in sections and m is None:
        if _depth > 3:
            raise InputError("$ROAD_CRG_FILE references nest too deep", source=src)
        return _referenced(path, sections, _depth)

    if "ROAD_CRG" not in sections:
        raise InputError("missing $ROAD_CRG section (road parameters)", source=src)
    if "KD_DEFINITION" not in sections:
        raise InputError("missing $KD_Definition section (data format and channels)",
                         source=src)
    if m is None:
        raise InputError("no data section (a line of $$$$ followed by the data)", source=src)

    head = _key_values(sections["ROAD_CRG"], src)
    mods = _key_values(sections.get("ROAD_CRG_MODS", []), src)
    if "REFERENCE_LINE_INCREMENT" not in head:
        raise InputError("$ROAD_CRG has no REFERENCE_LINE_INCREMENT (the mandatory distance "
                         "between cross sections)", source=src)
    du = head["REFERENCE_LINE_INCREMENT"]
    if not (math.isfinite(du) and du > 0.0):
        raise InputError(f"REFERENCE_LINE_INCREMENT must be positive, got {du:g}", source=src)

    fmt, channels = _definition(sections["KD_DEFINITION"], src)
    nch = len(channels)
    kind, width, per_record = FORMATS[fmt]
    header_lines = len(header) + 2     # 1-based line of the first data record
    if kind == "text":
        values, rows_lines = _text_data(data_bytes, width, per_record, nch, src, header_lines)
    else:
        values = _binary_data(data_bytes, width, nch, src)
        rows_lines = None
        # the last 80-byte record is padded with NaNs: drop rows that are padding only
        while values.shape[0] > 2 and np.all(np.isnan(values[-1])):
            values = values[:-1]
    nu = values.shape[0]
    if "REFERENCE_LINE_END_U" in head:
        expect = int(round((head["REFERENCE_LINE_END_U"] - head.get("REFERENCE_LINE_START_U", 0.0))
                           / du)) + 1
        if nu != expect:
            raise InputError(f"{nu} cross sections, REFERENCE_LINE_START_U/END_U/INCREMENT "
                             f"give {expect}", source=src)
    if nu < 2:
        raise InputError(f"{nu} cross section(s); a road needs at least two", source=src)

    def where(i):
        return rows_lines[i] if rows_lines else f"cross section {i + 1}"

    # --- reference line channels --------------------------------------------------------
    kinds = [c[0] for c in channels]
    pbeg = head.get("REFERENCE_LINE_START_PHI", 0.0)
    if "phi" in kinds:
        phi = values[1:, kinds.index("phi")].copy()
        _no_nan(phi, "reference line phi", src, lambda i: where(i + 1))
    else:
        pend = head.get("REFERENCE_LINE_END_PHI", pbeg)
        if abs(math.remainder(pend - pbeg, 2 * math.pi)) > 1e-6:
            raise InputError("REFERENCE_LINE_END_PHI differs from the start's but there is no "
                             "phi channel for the curve", source=src)
        phi = np.full(nu - 1, pbeg)
    if "slope" in kinds:
        slope = values[1:, kinds.index("slope")].copy()
        _no_nan(slope, "reference line slope", src, lambda i: where(i + 1))
    else:
        s0 = head.get("REFERENCE_LINE_START_S", 0.0)
        s1 = head.get("REFERENCE_LINE_END_S", s0)
        slope = np.linspace(s0, s1, nu - 1) if nu > 2 else np.array([s0])
    if "banking" in kinds:
        bank = values[:, kinds.index("banking")].copy()
        _no_nan(bank, "reference line banking", src, where)
    else:
        b0 = head.get("REFERENCE_LINE_START_B", 0.0)
        bank = np.linspace(b0, head.get("REFERENCE_LINE_END_B", b0), nu)
    if "SCALE_SLOPE" in mods:
        slope = slope * mods["SCALE_SLOPE"]
    if "SCALE_BANKING" in mods:
        bank = bank * mods["SCALE_BANKING"]
    _check_reference_line(phi, slope, bank, du, nu, src, where)

    # --- grid -----------------------------------------------------------------------------
    grid_idx = [i for i, c in enumerate(channels) if c[0] == "section"]
    if not grid_idx:
        raise InputError("no long section channels (D:long section ...,m): no road surface",
                         source=src)
    v = np.array([_section_v(channels[i], head, len(grid_idx), src) for i in grid_idx])
    order_v = np.argsort(v)
    v = v[order_v]
    if np.any(np.diff(v) <= 0.0):
        raise InputError("two long sections at the same v", source=src)
    z = values[:, np.array(grid_idx)[order_v]]
    if "SCALE_Z_GRID" in mods:
        z = z * mods["SCALE_Z_GRID"]
    _check_grid(z, src, where)
    nan_mode = int(mods.get("GRID_NAN_MODE", 2))
    nan_off = mods.get("GRID_NAN_OFFSET", 0.0)
    z, filled = _fill_nans(z, nan_mode, nan_off, src, where)

    # --- reference line position ----------------------------------------------------------
    x0 = head.get("REFERENCE_LINE_START_X", 0.0)
    y0 = head.get("REFERENCE_LINE_START_Y", 0.0)
    fx = x0 + np.concatenate(([0.0], np.cumsum(du * np.cos(phi))))
    fy = y0 + np.concatenate(([0.0], np.cumsum(du * np.sin(phi))))
    if "REFERENCE_LINE_END_X" in head and "REFERENCE_LINE_END_Y" in head:
        bx = head["REFERENCE_LINE_END_X"] - np.concatenate(
            (np.cumsum((du * np.cos(phi))[::-1])[::-1], [0.0]))
        by = head["REFERENCE_LINE_END_Y"] - np.concatenate(
            (np.cumsum((du * np.sin(phi))[::-1])[::-1], [0.0]))
        w = np.linspace(0.0, 1.0, nu)
        fx = (1.0 - w) * fx + w * bx
        fy = (1.0 - w) * fy + w * by
    zref = head.get("REFERENCE_LINE_START_Z", 0.0) + np.concatenate(
        ([0.0], np.cumsum(du * slope)))
    u0 = head.get("REFERENCE_LINE_START_U", 0.0)
    comment = [ln for _, ln in sections["CT"]]
    return CrgData(path=src, comment=comment, head=head, u_m=u0 + du * np.arange(nu), v_m=v,
                   z_m=z, x_m=fx, y_m=fy, phi_rad=phi, slope=slope, banking=bank,
                   z_ref_m=zref, mods=mods, filled=filled)


def _referenced(path: Path, sections, depth) -> CrgData:
    parts = []
    for _, line in sections["ROAD_CRG_FILE"]:
        t = _strip(line).strip()
        if t:
            parts.append(t)
    name = "".join(parts)
    if not name:
        raise InputError("$ROAD_CRG_FILE names no file", source=str(path))
    if name.startswith("$"):
        var, _, rest = name[1:].partition("/")
        name = os.environ.get(var, "") + ("/" + rest if rest else "")
    target = Path(name)
    if not target.is_absolute():
        near = path.parent / target
        target = near if near.exists() else target
    try:
        data = read_crg(target, depth + 1)
    except InputError as exc:
        raise InputError(f"$ROAD_CRG_FILE {name}: {exc}", source=str(path)) from None
    mods = _key_values(sections.get("ROAD_CRG_MODS", []), str(path))
    if "SCALE_Z_GRID" in mods:
        data.z_m = data.z_m * mods["SCALE_Z_GRID"]
    data.path = f"{path} -> {data.path}"
    return data


def _key_values(lines, src) -> dict[str, float]:
    out: dict[str, float] = {}
    for no, line in lines:
        t = _strip(line).strip()
        if not t:
            continue
        if "=" not in t:
            raise InputError(f"expected KEY = value, got {t!r}", source=src, where=f"line {no}")
        k, _, v = t.partition("=")
        out[k.strip().upper()] = _float(v, src, f"line {no}")
    return out


def _definition(lines, src):
    fmt = "KRBI"
    channels = []
    for no, line in lines:
        t = _strip(line).strip()
        if not t:
            continue
        if t.startswith("#:"):
            fmt = t[2:].strip().upper()
            if fmt not in FORMATS:
                raise InputError(f"unknown data format #:{fmt} (LRFI, LDFI, KRBI, KDBI)",
                                 source=src, where=f"line {no}")
            continue
        if t.upper().startswith("U:"):
            continue
        if not t.upper().startswith("D:"):
            raise InputError(f"unexpected line {t!r} in $KD_Definition", source=src,
                             where=f"line {no}")
        name, _, unit = t[2:].partition(",")
        name = " ".join(name.lower().split())
        unit = unit.split(",")[0].strip().lower()
        where = f"line {no}"
        if name == "reference line phi":
            kind = "phi"
            _unit(unit, "rad", name, src, where)
        elif name == "reference line slope":
            kind = "slope"
            _unit(unit, "m/m", name, src, where)
        elif name == "reference line banking":
            kind = "banking"
            _unit(unit, "m/m", name, src, where)
        elif name.startswith("long section"):
            kind = "section"
            if unit != "m":
                raise InputError(f"long section in {unit!r}: mjroll reads elevation grids (m) "
                                 "only", source=src, where=where)
        else:
            raise InputError(f"unknown channel {t[2:]!r}", source=src, where=where)
        channels.append((kind, name, where))
    if not channels:
        raise InputError("$KD_Definition defines no channels", source=src)
    if len({c[0] for c in channels if c[0] != "section"}) != \
            sum(1 for c in channels if c[0] != "section"):
        raise InputError("a reference line channel is defined twice", source=src)
    return fmt, channels


def _unit(unit, expected, name, src, where):
    if unit != expected:
        raise InputError(f"{name} in {unit!r}, expected {expected}", source=src, where=where)


def _section_v(channel, head, count, src) -> float:
    _, name, where = channel
    mt = re.match(r"long section at v\s*=\s*(\S+)$", name)
    if mt:
        return _float(mt.group(1), src, where)
    mn = re.match(r"long section\s+(\d+)$", name)
    if not mn:
        raise InputError(f"cannot read the position of {name!r}", source=src, where=where)
    right = head.get("LONG_SECTION_V_RIGHT")
    left = head.get("LONG_SECTION_V_LEFT")
    inc = head.get("LONG_SECTION_V_INCREMENT")
    if inc is None and right is not None and left is not None and count > 1:
        inc = (left - right) / (count - 1)
    if inc is None:
        raise InputError(f"{name!r} needs LONG_SECTION_V_INCREMENT (or both borders) in "
                         "$ROAD_CRG", source=src, where=where)
    if right is None and left is None:
        right = -0.5 * (count - 1) * inc     # a road symmetric about its reference line
    elif right is None:
        right = left - (count - 1) * inc
    elif left is not None and abs(right + (count - 1) * inc - left) > 1e-6 * max(1.0, abs(left)):
        raise InputError(f"LONG_SECTION_V_RIGHT/LEFT/INCREMENT give "
                         f"{round((left - right) / inc) + 1} long sections, the channels "
                         f"{count}", source=src, where=where)
    return right + (int(mn.group(1)) - 1) * inc


def _text_data(data: bytes, width, per_record, nch, src, first_line):
    lines = data.decode("latin-1").splitlines()
    recs_per_row = -(-nch // per_record)
    # each row starts a new record (a record starting with "*" is a missing value, not a
    # comment: there are no comments in the data)
    recs = [(first_line + i, ln) for i, ln in enumerate(lines) if ln.strip()]
    if len(recs) * per_record > MAX_CRG_VALUES + per_record * recs_per_row:
        raise InputError(f"the data hold {len(recs):,} records; mjroll reads CRG files of up "
                         f"to {MAX_CRG_VALUES:,} values", source=src)
    if len(recs) % recs_per_row:
        raise InputError(f"{len(recs)} data records is not a whole number of rows of "
                         f"{recs_per_row} record(s) ({nch} channels)", source=src,
                         where=f"line {recs[-1][0]}" if recs else None)
    rows = []
    labels = []
    for r in range(0, len(recs), recs_per_row):
        vals = []
        for k in range(recs_per_row):
            no, ln = recs[r + k]
            n_here = min(per_record, nch - k * per_record)
            for f in range(n_here):
                cell = ln[f * width:(f + 1) * width]
                if not cell.strip():
                    raise InputError(f"record has fewer than {n_here} values of {width} "
                                     "characters", source=src, where=f"line {no}")
                vals.append(math.nan if cell.strip().startswith("*")
                            else _float(cell, src, f"line {no}"))
        rows.append(vals)
        labels.append(f"line {recs[r][0]}")
    if not rows:
        raise InputError("the data section is empty", source=src)
    return np.array(rows, dtype=float), labels


def _binary_data(data: bytes, width, nch, src):
    n = len(data) // width
    nu = n // nch
    if nu < 1:
        raise InputError(f"binary data hold {n} values, fewer than one row of {nch}",
                         source=src)
    if nu * nch > MAX_CRG_VALUES:
        raise InputError(f"the data hold {nu * nch:,} values; mjroll reads CRG files of up "
                         f"to {MAX_CRG_VALUES:,}", source=src)
    code = ">f4" if width == 4 else ">f8"
    with np.errstate(invalid="ignore", over="ignore"):   # NaN patterns are missing values
        arr = np.frombuffer(data[:nu * nch * width], dtype=code).astype(float)
    return arr.reshape(nu, nch)


def _check_reference_line(phi, slope, bank, du, nu, src, where) -> None:
    """The reference line's plausibility (:mod:`mjroll.road.route`'s limits): length, heading
    change per metre (curvature), slope and banking, each naming its cross section."""
    from mjroll.road.route import MAX_BANK, MAX_CURVATURE_1PM, MAX_GRADE, MAX_ROUTE_LENGTH_M

    length = du * (nu - 1)
    if length > MAX_ROUTE_LENGTH_M:
        raise InputError(f"{nu} cross sections {du:g} m apart make a road of "
                         f"{length / 1000:.6g} km; mjroll drives routes up to "
                         f"{MAX_ROUTE_LENGTH_M / 1000:g} km", source=src)
    if phi.size > 1:
        turn = np.abs(np.remainder(np.diff(phi) + math.pi, 2.0 * math.pi) - math.pi) / du
        if float(turn.max()) > MAX_CURVATURE_1PM:
            i = int(np.argmax(turn))
            raise InputError(f"the reference line turns {math.degrees(turn[i] * du):.4g} deg in "
                             f"{du:g} m (radius {1.0 / turn[i]:.3g} m), tighter than a car can "
                             f"turn (radius {1 / MAX_CURVATURE_1PM:g} m)", source=src,
                             where=where(i + 2))
    for name, a, limit, first in (("slope", slope, MAX_GRADE, 1),
                                  ("banking", bank, MAX_BANK, 0)):
        bad = np.flatnonzero(np.abs(a) > limit)
        if bad.size:
            i = int(bad[0])
            raise InputError(f"reference line {name} {100 * a[i]:+.4g} % is beyond "
                             f"{100 * limit:g} % (a typo, or a unit other than m/m?)",
                             source=src, where=where(i + first))


def _check_grid(z, src, where) -> None:
    """Grid heights: NaN is a missing value (filled at the borders); an infinite or
    implausibly large height is bad data, naming its cross section."""
    bad = np.flatnonzero(np.any(np.isinf(z) | (np.abs(np.nan_to_num(z)) > MAX_GRID_Z_M),
                                axis=1))
    if bad.size:
        i = int(bad[0])
        row = z[i][np.isinf(z[i]) | (np.abs(np.nan_to_num(z[i])) > MAX_GRID_Z_M)]
        raise InputError(f"a grid height of {row[0]:g} m (beyond +-{MAX_GRID_Z_M:g} m): not a "
                         "road surface (a unit, or data that are not a CRG grid?)", source=src,
                         where=where(i))


def _no_nan(a, name, src, where):
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise InputError(f"{name} is missing", source=src, where=where(int(bad[0])))


def _fill_nans(z, mode, offset, src, where):
    z = z.copy()
    filled = 0
    for i in range(z.shape[0]):
        ok = np.isfinite(z[i])
        if not ok.any():
            raise InputError("every value of this cross section is missing", source=src,
                             where=where(i))
        r = int(np.argmax(ok))
        left = z.shape[1] - 1 - int(np.argmax(ok[::-1]))
        if not ok[r:left + 1].all():
            raise InputError("a value inside the cross section is missing (only its borders "
                             "may be)", source=src, where=where(i))
        nmiss = z.shape[1] - (left - r + 1)
        if nmiss:
            filled += nmiss
            if mode == 0:
                raise InputError("missing border values with GRID_NAN_MODE = 0 (keep NaN): "
                                 "the road has holes", source=src, where=where(i))
            base_r = z[i, r] if mode == 2 else 0.0
            base_l = z[i, left] if mode == 2 else 0.0
            z[i, :r] = base_r + offset
            z[i, left + 1:] = base_l + offset
    return z, filled


# --- route -----------------------------------------------------------------------------------
def crg_surface(data: CrgData):
    """The grid as :class:`~mjroll.road.roughness.TrackProfiles` on route distance, resampled
    to even lateral spacing (the smallest of the file's)."""
    from mjroll.road.roughness import TrackProfiles

    from mjroll.road.roughness import MAX_SURFACE_VALUES

    v = data.v_m
    if v.size > 2:
        dv = float(np.min(np.diff(v)))
        nv = int(round((v[-1] - v[0]) / dv)) + 1
        if nv * data.u_m.size > MAX_SURFACE_VALUES:
            raise InputError(f"the grid's long sections, {v[0]:g} to {v[-1]:g} m at least "
                             f"{dv:g} m apart, would make {nv * data.u_m.size:,} heights on an "
                             f"even spacing; mjroll keeps surfaces of up to "
                             f"{MAX_SURFACE_VALUES:,}", source=data.path)
        vv = np.linspace(v[0], v[-1], nv)
        if vv.size != v.size or np.max(np.abs(vv - v)) > 1e-9:
            z = np.stack([np.interp(vv, v, row) for row in data.z_m])
        else:
            z = data.z_m
    else:
        vv, z = v, data.z_m
    du = float(data.u_m[1] - data.u_m[0])
    return TrackProfiles(0.0, du, vv, z, name=Path(data.path).name,
                         source=f"OpenCRG grid {data.path}")


def read_crg_route(path: str | Path, name: str | None = None):
    """A :class:`~mjroll.road.route.Route` from an OpenCRG file: the reference line with its
    heading, slope and banking, and the grid as the surface."""
    from dataclasses import replace

    from mjroll.road.route import Route

    d = read_crg(path)
    du = float(d.u_m[1] - d.u_m[0])
    # station headings: mean of the adjacent intervals' (circular), the end intervals' at ends
    p = np.unwrap(d.phi_rad)
    theta = np.concatenate(([p[0]], 0.5 * (p[:-1] + p[1:]), [p[-1]]))
    grade = np.concatenate(([d.slope[0]], 0.5 * (d.slope[:-1] + d.slope[1:]), [d.slope[-1]]))
    route = Route.from_heading(name or Path(path).stem, theta, ds_m=du, grade=grade,
                               bank=d.banking, x0_m=float(d.x_m[0]), y0_m=float(d.y_m[0]),
                               surface=crg_surface(d), elevation0_m=float(d.z_ref_m[0]),
                               source=str(path))
    # the file's own reference line (positions and heights) rather than re-integrated ones
    return replace(route, x_m=d.x_m, y_m=d.y_m, z_m=d.z_ref_m - d.z_ref_m[0])


# --- writer ----------------------------------------------------------------------------------
def _field10(v: float) -> str:
    if math.isnan(v):
        return "*missing*".rjust(10)
    s = f"{v:10.7f}"
    if len(s) > 10:
        s = f"{v:10.3E}"
    return s


def write_crg(path: str | Path, profiles, comment: str = "") -> None:
    """Write ``profiles`` (TrackProfiles) as an OpenCRG LRFI file on a straight reference line
    along x, one long section per track (``D:long section at v = ...``), atomically."""
    v = profiles.v_m
    lines = ["$CT", *(comment.splitlines() or ["road profiles written by mjroll"]), "$"]
    lines += ["$ROAD_CRG",
              f"REFERENCE_LINE_START_U   = {profiles.s0_m:.6f}",
              f"REFERENCE_LINE_END_U     = {profiles.end_m:.6f}",
              f"REFERENCE_LINE_INCREMENT = {profiles.ds_m:.6f}",
              f"LONG_SECTION_V_RIGHT     = {v[0]:.6f}",
              f"LONG_SECTION_V_LEFT      = {v[-1]:.6f}",
              "$",
              "$KD_Definition",
              "#:LRFI"]
    lines += [f"D:long section at v = {vk:.3f},m" for vk in v]
    lines += ["$", "$" * 80]
    per = 8
    for row in profiles.z_m:
        vals = [_field10(float(x)) for x in row]
        for k in range(0, len(vals), per):
            lines.append("".join(vals[k:k + per]))
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n", encoding="latin-1")
