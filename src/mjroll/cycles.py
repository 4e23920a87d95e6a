"""Driving cycles: the regulatory speed traces, user traces, and their statistics.

A cycle is a speed trace sampled at the regulation's time points (1 Hz for every built-in
cycle). The regulations define the trace between those points as straight lines, so
:meth:`Cycle.speed_at` interpolates linearly and :meth:`Cycle.accel_at` is the slope of the
segment that contains ``t`` (piecewise constant). Statistics follow the conventions of the
regulatory reference tables (``cycles/SOURCES.md``): distance is the trapezoidal integral of
the speed, which is exact for a piecewise-linear trace; mean speed is distance over
duration, stops included; accelerations are forward differences of the samples.

Built-in cycles (names case-insensitive): ``nedc`` (generated from the ECE R83/R101 modal
table, not shipped as a trace), ``ftp75``, ``udds``, ``hwfet``, ``us06``, ``wltc3b``
(alias ``wltc``). User cycles are CSV files with a ``time_s`` column and one speed column
whose name gives the unit: ``speed_kmh``, ``speed_mps`` or ``speed_mph``; lines starting
with ``#`` are comments.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mjroll.errors import InputError
from mjroll.resources import data_file

KMH_PER_MPS = 3.6
MPS_PER_MPH = 0.44704  # exact: 1 mile = 1609.344 m

# Column name -> factor to m/s. The unit is in the name, so there is no unit guessing.
SPEED_COLUMNS = {"speed_kmh": 1.0 / KMH_PER_MPS, "speed_mps": 1.0, "speed_mph": MPS_PER_MPH}


@dataclass(frozen=True)
class Phase:
    """A named part of a cycle, ``start_s <= t <= end_s`` (e.g. an FTP-75 bag, a WLTC phase)."""

    name: str
    start_s: float
    end_s: float


@dataclass(frozen=True)
class CycleStats:
    """Reference statistics of a cycle (the columns of the table in ``cycles/SOURCES.md``)."""

    name: str
    duration_s: float
    distance_m: float
    mean_speed_kmh: float
    max_speed_kmh: float
    max_accel_mps2: float
    max_decel_mps2: float  # the most negative acceleration (a negative number)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "duration_s": self.duration_s,
            "distance_m": self.distance_m,
            "mean_speed_kmh": self.mean_speed_kmh,
            "max_speed_kmh": self.max_speed_kmh,
            "max_accel_mps2": self.max_accel_mps2,
            "max_decel_mps2": self.max_decel_mps2,
        }


#: The longest trace a run takes [s], 13.9 h: a run keeps its time series in memory, and at
#: the default 10 Hz output this is ``mjroll.run.MAX_SAMPLES`` (500 000 rows, about 0.7 GB).
MAX_DURATION_S = 50_000.0


@dataclass(frozen=True, eq=False)
class Cycle:
    """A speed trace: strictly increasing ``time_s`` [s] and ``speed_mps`` [m/s] >= 0.

    Between the samples the trace is linear (the regulations' definition). Outside
    ``[time_s[0], time_s[-1]]`` the speed is held at the end values and the acceleration is 0.
    """

    name: str
    time_s: np.ndarray
    speed_mps: np.ndarray
    source: str = ""
    phases: tuple[Phase, ...] = field(default=())

    def __post_init__(self):
        t = np.ascontiguousarray(self.time_s, dtype=float)
        v = np.ascontiguousarray(self.speed_mps, dtype=float)
        if t.ndim != 1 or t.shape != v.shape or t.size < 2:
            raise ValueError("a cycle needs matching 1-D time and speed arrays of >= 2 points")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ValueError("cycle time and speed must be finite")
        if np.any(np.diff(t) <= 0.0):
            raise ValueError("cycle time stamps must be strictly increasing")
        if np.any(v < 0.0):
            raise ValueError("cycle speeds must be >= 0")
        t.setflags(write=False)
        v.setflags(write=False)
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "speed_mps", v)
        # Segment slopes, cached: accel_at is called on fine grids by the vehicle models.
        slopes = np.diff(v) / np.diff(t)
        slopes.setflags(write=False)
        object.__setattr__(self, "_slopes", slopes)

    # --- the trace -------------------------------------------------------------------------
    @property
    def start_s(self) -> float:
        return float(self.time_s[0])

    @property
    def end_s(self) -> float:
        return float(self.time_s[-1])

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def distance_m(self) -> float:
        """Trapezoidal integral of the speed: exact for the piecewise-linear trace."""
        t, v = self.time_s, self.speed_mps
        return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)))

    def speed_at(self, t_s):
        """Speed [m/s] at time(s) ``t_s`` [s], linear between samples (vectorised)."""
        out = np.interp(t_s, self.time_s, self.speed_mps)
        return float(out) if np.ndim(out) == 0 else out

    def accel_at(self, t_s):
        """Acceleration [m/s^2] at time(s) ``t_s`` [s]: the slope of the segment holding ``t_s``.

        At a sample point the segment that starts there is used (right-continuous), so a
        step in acceleration takes effect at the sample time. Outside the trace: 0.
        """
        t = np.asarray(t_s, dtype=float)
        idx = np.searchsorted(self.time_s, t, side="right") - 1
        inside = (idx >= 0) & (idx < self._slopes.size)
        a = np.where(inside, self._slopes[np.clip(idx, 0, self._slopes.size - 1)], 0.0)
        return float(a) if a.ndim == 0 else a

    def distance_at(self, t_s):
        """Distance travelled [m] from the start to time(s) ``t_s`` (exact for the trace)."""
        t = np.clip(np.asarray(t_s, dtype=float), self.time_s[0], self.time_s[-1])
        seg = np.concatenate(([0.0], np.cumsum(0.5 * (self.speed_mps[1:] + self.speed_mps[:-1])
                                                * np.diff(self.time_s))))
        idx = np.clip(np.searchsorted(self.time_s, t, side="right") - 1, 0, self._slopes.size - 1)
        dt = t - self.time_s[idx]
        d = seg[idx] + self.speed_mps[idx] * dt + 0.5 * self._slopes[idx] * dt * dt
        return float(d) if d.ndim == 0 else d

    def segment(self, start_s: float, end_s: float, name: str | None = None) -> "Cycle":
        """The part of the trace between ``start_s`` and ``end_s``, re-timed to start at 0.

        The end points are interpolated if they fall between samples, so the piecewise-linear
        trace is reproduced exactly.
        """
        if not (self.start_s <= start_s < end_s <= self.end_s):
            raise InputError(
                f"segment {start_s:g}-{end_s:g} s is outside the cycle "
                f"({self.start_s:g}-{self.end_s:g} s)", source=self.name)
        inner = (self.time_s > start_s) & (self.time_s < end_s)
        t = np.concatenate(([start_s], self.time_s[inner], [end_s]))
        v = self.speed_at(t)
        return Cycle(name or f"{self.name}[{start_s:g}:{end_s:g}]", t - start_s, v,
                     source=self.source)

    # --- statistics ------------------------------------------------------------------------
    def stats(self) -> CycleStats:
        t, v = self.time_s, self.speed_mps
        a = np.diff(v) / np.diff(t)
        duration = self.duration_s
        distance = self.distance_m
        return CycleStats(
            name=self.name,
            duration_s=duration,
            distance_m=distance,
            mean_speed_kmh=distance / duration * KMH_PER_MPS,
            max_speed_kmh=float(v.max()) * KMH_PER_MPS,
            max_accel_mps2=float(max(a.max(), 0.0)),
            max_decel_mps2=float(min(a.min(), 0.0)),
        )

    def phase(self, name: str) -> Phase:
        for p in self.phases:
            if p.name.lower() == name.lower():
                return p
        raise KeyError(name)


# --- built-in cycles ---------------------------------------------------------------------

# name -> (file in cycles/, description, phases as (name, start_s, end_s))
_TRACE_FILES = {
    "ftp75": ("ftp75.csv", "EPA FTP-75 (no soak), 40 CFR 86 App. I",
              (("bag 1", 0, 505), ("bag 2", 505, 1369), ("bag 3", 1369, 1874))),
    "udds": ("udds.csv", "EPA Urban Dynamometer Driving Schedule, 40 CFR 86 App. I",
             (("phase 1", 0, 505), ("phase 2", 505, 1369))),
    "hwfet": ("hwfet.csv", "EPA Highway Fuel Economy Test, 40 CFR 600 App. I", ()),
    "us06": ("us06.csv", "EPA US06 supplemental FTP, 40 CFR 86 App. I", ()),
    "wltc3b": ("wltc_class3b.csv", "WLTC class 3b, UN GTR No. 15 Annex 1",
               (("low", 0, 589), ("medium", 589, 1022), ("high", 1022, 1477),
                ("extra high", 1477, 1800))),
}
_ALIASES = {"wltc": "wltc3b", "wltc_class3b": "wltc3b", "ftp": "ftp75", "ftp-75": "ftp75"}

# Test-cell ambient of each cycle's type-approval test, degC: the set point or the middle of
# the allowed window. NEDC: UN ECE R83 Annex 4a, 20-30 degC (293-303 K); FTP-75, UDDS,
# HWFET, US06: 40 CFR 86.130 and 600.111, 68-86 degF (20-30 degC); WLTC: UN GTR No. 15
# Annex 6, 23 degC (+-5 during the test). A user cycle gets ISO 28580's 25 degC.
REGULATORY_TEMPERATURE_C = {"nedc": 25.0, "ftp75": 25.0, "udds": 25.0, "hwfet": 25.0,
                            "us06": 25.0, "wltc3b": 23.0}
DEFAULT_TEMPERATURE_C = 25.0


def regulatory_temperature_c(cycle) -> float:
    """The regulatory test temperature of a cycle [degC] (a name, a Cycle, or None: 25)."""
    name = getattr(cycle, "name", cycle)
    key = builtin_name(str(name)) if name is not None else None
    return REGULATORY_TEMPERATURE_C.get(key, DEFAULT_TEMPERATURE_C)
BUILTIN_CYCLES = ("nedc", "ftp75", "udds", "hwfet", "us06", "wltc3b")

NEDC_MODAL_TABLE = "nedc_modal_table.csv"
ECE15_REPEATS = 4


def cycle_names_text() -> str:
    """The built-in names with their aliases, for help texts and error messages:
    ``nedc, ftp75 (or ftp, ftp-75), ...`` (any letter case)."""
    parts = []
    for name in BUILTIN_CYCLES:
        also = [a for a, n in _ALIASES.items() if n == name]
        parts.append(f"{name} (or {', '.join(also)})" if also else name)
    return ", ".join(parts)


def builtin_name(name: str) -> str | None:
    """The canonical built-in name for ``name`` (case-insensitive, aliases), or None."""
    key = name.strip().lower()
    key = _ALIASES.get(key, key)
    return key if key in BUILTIN_CYCLES else None


def load_cycle(name_or_path: str | Path) -> Cycle:
    """Load a built-in cycle by name or a user cycle from a CSV file.

    A string that names a built-in cycle (case-insensitive) is that cycle; anything else is
    read as a file path. An unknown name that is not a file raises an
    :class:`~mjroll.errors.InputError` that lists the known names.
    """
    if isinstance(name_or_path, Cycle):
        return name_or_path
    text = str(name_or_path)
    key = builtin_name(text) if not isinstance(name_or_path, Path) else None
    if key is not None:
        return _builtin(key)
    path = Path(text)
    if path.exists() or path.suffix.lower() == ".csv" or "/" in text or "\\" in text:
        return read_cycle_csv(path)
    raise InputError(f"unknown cycle {text!r}; known cycles: {cycle_names_text()}, in any "
                     "letter case (or give the path of a CSV file)")


_CACHE: dict[str, Cycle] = {}


def _builtin(key: str) -> Cycle:
    if key not in _CACHE:
        if key == "nedc":
            _CACHE[key] = nedc()
        else:
            filename, description, phases = _TRACE_FILES[key]
            c = read_cycle_csv(data_file("cycles", filename), name=key)
            _CACHE[key] = Cycle(key, c.time_s, c.speed_mps, source=description,
                                phases=tuple(Phase(n, float(a), float(b)) for n, a, b in phases))
    return _CACHE[key]


def nedc_modal_table() -> list[dict]:
    """The NEDC modal table (UN ECE R83/R101 Annex 4a App. 1 Tables 1-2), one dict per operation."""
    path = data_file("cycles", NEDC_MODAL_TABLE)
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for r in rows:
        out.append({
            "part": r["part"], "op": int(r["op"]), "operation": r["operation"],
            "phase": int(r["phase"]),
            "v_start_kmh": float(r["v_start_kmh"]), "v_end_kmh": float(r["v_end_kmh"]),
            "duration_s": float(r["duration_s"]),
            "t_start_in_part_s": float(r["t_start_in_part_s"]),
            "t_end_in_part_s": float(r["t_end_in_part_s"]),
        })
    return out


def nedc() -> Cycle:
    """The NEDC (ECE-15 four times, then the EUDC; 1180 s), generated from the modal table.

    The operations' end speeds are joined by straight lines and sampled at 1 Hz. Every
    operation starts at the previous one's end speed; ECE-15 operation 22 (a gear change,
    176-178 s) is the one where the speed changes during a gear change (35 -> 32 km/h).
    """
    table = nedc_modal_table()
    knots_t = [0.0]
    knots_v = [0.0]
    phases = []
    offset = 0.0
    parts = [("ECE-15", f"ECE-15 #{i + 1}") for i in range(ECE15_REPEATS)] + [("EUDC", "EUDC")]
    for part, label in parts:
        ops = [r for r in table if r["part"] == part]
        for r in ops:
            if abs(r["v_start_kmh"] - knots_v[-1]) > 1e-9:
                raise ValueError(f"NEDC modal table: {part} op {r['op']} starts at "
                                 f"{r['v_start_kmh']} km/h, previous ends at {knots_v[-1]}")
            knots_t.append(offset + r["t_end_in_part_s"])
            knots_v.append(r["v_end_kmh"])
        end = offset + ops[-1]["t_end_in_part_s"]
        phases.append(Phase(label, offset, end))
        offset = end
    t = np.arange(0.0, offset + 0.5, 1.0)
    v = np.interp(t, knots_t, knots_v) / KMH_PER_MPS
    return Cycle("nedc", t, v, source="NEDC generated from UN ECE R83/R101 Annex 4a App. 1 "
                 "modal tables", phases=tuple(phases))


# --- user CSV files ----------------------------------------------------------------------

def read_cycle_csv(path: str | Path, name: str | None = None) -> Cycle:
    """Read a cycle CSV: ``time_s`` and one of ``speed_kmh``/``speed_mps``/``speed_mph``.

    Lines whose first non-blank character is ``#`` are comments; blank lines are skipped; a
    UTF-8 byte-order mark (what spreadsheet programs write) is accepted. The file is read
    line by line into compact arrays (16 bytes a row), so a long trace costs little memory.
    Every problem raises :class:`~mjroll.errors.InputError` naming the file and line.
    """
    from array import array

    path = Path(path)
    src = str(path)
    times = array("d")
    speeds = array("d")
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            header = None
            for line_no, text in enumerate(fh, start=1):
                text = text.rstrip("\r\n")
                stripped = text.strip()
                if not stripped or stripped.startswith("#"):
                    continue
                if header is None:
                    header, i_t, i_v, col, factor = _cycle_header(text, src, line_no)
                    continue
                t, v = _cycle_row(text, len(header), i_t, i_v, col, src, line_no)
                if times and t <= times[-1]:
                    raise InputError(f"time_s {t:g} is not after the previous {times[-1]:g} "
                                     "(time stamps must be strictly increasing)", source=src,
                                     where=f"line {line_no}")
                if times and t - times[0] > MAX_DURATION_S:
                    raise InputError(f"time_s {t:g} makes the trace {(t - times[0]) / 3600:.4g} h "
                                     f"long; mjroll runs traces up to {MAX_DURATION_S:g} s "
                                     f"({MAX_DURATION_S / 3600:.1f} h)", source=src,
                                     where=f"line {line_no}")
                times.append(t)
                speeds.append(v * factor)
    except UnicodeDecodeError:
        raise InputError("not a text (UTF-8) file", source=src) from None
    except OSError as exc:
        raise InputError(f"cannot read cycle file: {exc.strerror or exc}", source=src) from None
    if header is None:
        raise InputError("no header line (expected time_s and a speed column)", source=src)
    if len(times) < 2:
        raise InputError(f"{len(times)} data row(s); a cycle needs at least two", source=src)
    return Cycle(name or path.stem, np.frombuffer(times, dtype=float).copy(),
                 np.frombuffer(speeds, dtype=float).copy(), source=src)


def _cycle_header(text: str, src: str, line_no: int):
    header = [h.strip() for h in next(csv.reader([text]))]
    where = f"line {line_no}"
    if "time_s" not in header:
        raise InputError(f"no 'time_s' column in header {header}", source=src, where=where)
    speed_cols = [h for h in header if h.lower().startswith("speed")]
    unknown = [h for h in speed_cols if h not in SPEED_COLUMNS]
    if unknown:
        raise InputError(f"unknown speed column {unknown[0]!r} (expected one of "
                         f"{', '.join(SPEED_COLUMNS)})", source=src, where=where)
    if not speed_cols:
        raise InputError(f"no speed column (expected one of {', '.join(SPEED_COLUMNS)})",
                         source=src, where=where)
    if len(speed_cols) > 1:
        raise InputError(f"more than one speed column: {', '.join(speed_cols)}",
                         source=src, where=where)
    col = speed_cols[0]
    return header, header.index("time_s"), header.index(col), col, SPEED_COLUMNS[col]


def _cycle_row(text: str, n_cols: int, i_t: int, i_v: int, col: str, src: str,
               line_no: int) -> tuple[float, float]:
    cells = next(csv.reader([text]))
    where = f"line {line_no}"
    if len(cells) != n_cols:
        raise InputError(f"{len(cells)} cells, the header has {n_cols}", source=src,
                         where=where)
    values = []
    for i, cname in ((i_t, "time_s"), (i_v, col)):
        cell = cells[i].strip()
        try:
            x = float(cell)
        except ValueError:
            raise InputError(f"{cname} {cell!r} is not a number", source=src,
                             where=where) from None
        if math.isnan(x):
            raise InputError(f"{cname} is NaN", source=src, where=where)
        if math.isinf(x):
            raise InputError(f"{cname} is infinite", source=src, where=where)
        values.append(x)
    t, v = values
    if v < 0.0:
        raise InputError(f"negative speed {cells[i_v].strip()} in {col}", source=src,
                         where=where)
    return t, v


# --- figure ------------------------------------------------------------------------------

def plot_traces(cycles: list[Cycle]):
    """The speed traces, one panel per cycle (the paper's Fig. 2 style). Returns a Figure."""
    from matplotlib.figure import Figure

    n = len(cycles)
    fig = Figure(figsize=(8.0, 2.4 * n + 0.4), layout="constrained")
    axes = fig.subplots(n, 1, squeeze=False)[:, 0]
    for ax, c in zip(axes, cycles):
        s = c.stats()
        ax.plot(c.time_s, c.speed_mps * KMH_PER_MPS, color="tab:blue", lw=1.0)
        phases = "; dashed: phase boundaries" if len(c.phases) > 1 else ""
        ax.set_title(f"{c.name.upper()}: {s.duration_s:.0f} s, {s.distance_m / 1000:.2f} km, "
                     f"mean {s.mean_speed_kmh:.1f} km/h{phases}", fontsize=10)
        ax.set_ylabel("speed [km/h]")
        ax.set_xlim(c.start_s, c.end_s)
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.3)
        for p in c.phases[1:]:
            ax.axvline(p.start_s, color="0.6", lw=0.8, ls="--")
    axes[-1].set_xlabel("time [s]")
    return fig
