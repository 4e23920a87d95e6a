"""Routes: a road's centre line by distance, with curvature, heading, grade, cross slope,
elevation and world coordinates, its surface, and the speed a driver holds on it.

A :class:`Route` is tabulated on a uniform grid of stations ``s_i = i ds`` (route distance
from the start, m). Between stations:

* curvature ``kappa`` [1/m, positive turning left, ISO 8855] is linear (clothoids), so the
  heading ``theta`` (from the world x axis, counter-clockwise) is quadratic and exact;
* ``x, y`` integrate ``(cos theta, sin theta)`` (Simpson's rule per interval; for a
  heading given directly, as from a GPS track, the interval's mean heading);
* grade ``g = dz/ds`` [m/m] is linear, the elevation quadratic (exact integral);
* cross slope (bank) ``b = dz/dl`` [m/m] is linear; ``l`` is the lateral offset from the
  centre line, positive to the left, and ``b > 0`` means the left edge is higher (OpenCRG's
  banking convention). A curve banked towards its inside has ``b`` of the opposite sign of
  ``kappa``.

The road surface height at route distance ``s`` and lateral offset ``l`` is::

    z(s, l) = z_c(s) + b(s) l + r(s, l)

with ``z_c`` the centre-line height in the world frame (elevation minus the elevation at
the start, so the route starts at ``z = 0``) and ``r`` the roughness (a
:class:`~mjroll.road.roughness.TrackProfiles`, raw; the tyre sees its enveloped form through
:class:`~mjroll.road.lookup.RoadLookup`). The world frame has its origin at the route start;
x is the start heading's direction unless the source gives one (GPX: east-north-up; CRG:
the file's x/y).

Beyond the ends the road continues straight with its end heading, grade and bank.

Speed: a route may carry a speed by distance (``speed_mps``, from a CSV column or a GPS
track's time stamps) or a legal limit (``speed_limit_mps``, piecewise constant). The driver's
speed profile from a limit (:func:`speed_profile`) is the classic forward/backward pass: the
target is ``min(limit, sqrt(a_lat / |kappa|))``, then a forward pass limits acceleration
(``v_{i+1}^2 <= v_i^2 + 2 a_acc ds``) and a backward pass deceleration (``v_i^2 <=
v_{i+1}^2 + 2 a_dec ds``); the trip starts and ends at rest. :func:`route_cycle` turns a
speed by distance into a time-based :class:`~mjroll.cycles.Cycle` (the driver follows time
traces), or checks that a given cycle fits on the route.

Grip (:func:`check_grip`): at every point of the trace, the friction the tyres must supply
relative to the load on the (banked, sloped) road is::

    a_y = v^2 kappa,  phi = atan(b),  gamma = atan(g)
    mu_req = sqrt((a_x + G sin gamma)^2 + (a_y cos phi + G cos gamma sin phi)^2)
             / (G cos phi cos gamma - a_y sin phi)

(``G`` gravity, ``a_x`` the trace's acceleration; the weight's share along the grade and the
bank's across it are forces the tyres hold as much as the acceleration's: a car standing on
a grade ``g`` needs ``mu = g``). The axles' shares (a front-driven car's climb) are
:func:`mjroll.feasibility.check_trace`'s. ``mu_req > mu`` is bad input: the error
names the place, the speed, the radius and by how much the grip is exceeded.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from mjroll.cycles import MAX_DURATION_S
from mjroll.errors import InputError

G_MPS2 = 9.81
DS_DEFAULT_M = 0.5          # station spacing of routes
KMH_PER_MPS = 3.6
MPS_PER_MPH = 0.44704

#: Plausibility limits of route inputs: beyond them the value is a typo, not a road.
MAX_CURVATURE_1PM = 0.25    # radius 4 m: tighter than a car's turning circle
MAX_GRADE = 0.40            # the steepest public streets are about 35-37 %
MAX_BANK = 1.0              # 45 deg; banked ovals reach 31 deg (60 %)
MAX_SPEED_MPS = 400.0 / KMH_PER_MPS
#: The longest route [m]: its stations every 0.5 m and the run's road tables take about
#: 1.4 MB per km (284 MB for a smooth 200 km route, benchmarks/bench_road_memory.py); a
#: phone's log of a two-hour motorway drive is about this long.
MAX_ROUTE_LENGTH_M = 200_000.0

#: Defaults of the driver's speed profile from a limit.
#: Comfort lateral acceleration 2.0 m/s^2: between the AASHTO Green Book's design side
#: friction on open roads (f = 0.14 at 80 km/h, 0.12 at 100 km/h, i.e. 1.2-1.4 m/s^2 on top
#: of superelevation) and the 3-4 m/s^2 ordinary drivers use at low speed; a parameter.
A_LAT_COMFORT_MPS2 = 2.0
#: Longitudinal limits: the regulatory cycles' largest accelerations and decelerations
#: (WLTC 3b: +1.67 / -1.50 m/s^2, NEDC +1.04 / -1.39; cycles/SOURCES.md).
A_ACCEL_MPS2 = 1.0
A_DECEL_MPS2 = 1.5
#: Tyre-road friction for the grip check: dry asphalt, peak 0.8-0.9 (Wong, Theory of Ground
#: Vehicles, 4th ed. 2008, Table 1.3).
MU_DRY = 0.9

SPEED_COLUMNS = {"speed_kmh": 1.0 / KMH_PER_MPS, "speed_mps": 1.0, "speed_mph": MPS_PER_MPH}
ROUTE_COLUMNS = ("distance_m", "curvature_1pm", "grade_pct", "elevation_m", "bank_pct",
                 "speed_limit_kmh", *SPEED_COLUMNS)


@dataclass(frozen=True)
class RouteStats:
    """Figures of a route (SI, with the human units in the names where they are not SI)."""

    name: str
    length_m: float
    min_radius_m: float
    min_radius_at_m: float
    max_abs_curvature_1pm: float
    curved_share: float            # share of the length with radius < 1000 m
    heading_change_deg_per_km: float
    max_grade_pct: float
    min_grade_pct: float
    elevation_gain_m: float
    elevation_loss_m: float
    max_bank_pct: float
    min_bank_pct: float
    max_speed_kmh: float | None = None
    mean_speed_kmh: float | None = None

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True, eq=False)
class Route:
    """A road's centre line on a uniform grid of stations (module docstring).

    Arrays (one value per station ``s_i = i ds_m``): ``curvature_1pm``, ``heading_rad``,
    ``x_m``, ``y_m``, ``z_m`` (world height of the centre line, 0 at the start),
    ``grade`` (dz/ds), ``bank`` (dz/dl, left edge up positive); optional ``speed_mps`` and
    ``speed_limit_mps``. ``surface`` is the roughness (or None: smooth); ``cycle`` the
    time-based speed trace recorded with the route (a GPS track's). ``elevation0_m`` is
    the elevation of the start (z_m + elevation0_m is the elevation). ``rows`` maps route
    distance to the input's lines for messages: ``(s_m array, line-label list)``.
    """

    name: str
    ds_m: float
    curvature_1pm: np.ndarray
    heading_rad: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray
    grade: np.ndarray
    bank: np.ndarray
    speed_mps: np.ndarray | None = None
    speed_limit_mps: np.ndarray | None = None
    surface: object | None = None
    cycle: object | None = field(default=None, repr=False)
    elevation0_m: float = 0.0
    source: str = ""
    rows: tuple | None = field(default=None, repr=False)
    untimed_at: str | None = None   # a GPS track's first point without a time stamp

    def __post_init__(self):
        n = np.asarray(self.curvature_1pm).size
        if n < 2:
            raise ValueError("a route needs at least two stations")
        for name in ("curvature_1pm", "heading_rad", "x_m", "y_m", "z_m", "grade", "bank",
                     "speed_mps", "speed_limit_mps"):
            a = getattr(self, name)
            if a is None:
                continue
            a = np.ascontiguousarray(a, dtype=float)
            if a.shape != (n,) or not np.all(np.isfinite(a)):
                raise ValueError(f"route {name} must be {n} finite values")
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    # --- construction ------------------------------------------------------------------------
    @classmethod
    def from_curvature(cls, name: str, curvature_1pm, *, ds_m: float = DS_DEFAULT_M,
                       grade=0.0, bank=0.0, x0_m: float = 0.0, y0_m: float = 0.0,
                       heading0_rad: float = 0.0, **kw) -> "Route":
        """A route from curvature on the station grid (heading and x, y integrated)."""
        k = np.asarray(curvature_1pm, dtype=float)
        h = float(ds_m)
        theta = heading0_rad + np.concatenate(([0.0], np.cumsum(0.5 * h * (k[1:] + k[:-1]))))
        mid = theta[:-1] + 0.5 * h * k[:-1] + h * (k[1:] - k[:-1]) / 8.0
        return cls._with_positions(name, h, k, theta, mid, grade, bank, x0_m, y0_m, **kw)

    @classmethod
    def from_heading(cls, name: str, heading_rad, *, ds_m: float = DS_DEFAULT_M,
                     grade=0.0, bank=0.0, x0_m: float = 0.0, y0_m: float = 0.0,
                     **kw) -> "Route":
        """A route from the heading on the station grid (curvature its derivative)."""
        theta = np.unwrap(np.asarray(heading_rad, dtype=float))
        h = float(ds_m)
        k = np.gradient(theta, h)
        mid = 0.5 * (theta[:-1] + theta[1:])
        return cls._with_positions(name, h, k, theta, mid, grade, bank, x0_m, y0_m, **kw)

    @classmethod
    def _with_positions(cls, name, h, k, theta, mid, grade, bank, x0, y0, **kw):
        n = k.size
        dx = h / 6.0 * (np.cos(theta[:-1]) + 4.0 * np.cos(mid) + np.cos(theta[1:]))
        dy = h / 6.0 * (np.sin(theta[:-1]) + 4.0 * np.sin(mid) + np.sin(theta[1:]))
        x = x0 + np.concatenate(([0.0], np.cumsum(dx)))
        y = y0 + np.concatenate(([0.0], np.cumsum(dy)))
        g = np.broadcast_to(np.asarray(grade, dtype=float), (n,)).copy()
        b = np.broadcast_to(np.asarray(bank, dtype=float), (n,)).copy()
        z = np.concatenate(([0.0], np.cumsum(0.5 * h * (g[1:] + g[:-1]))))
        return cls(name=name, ds_m=h, curvature_1pm=k, heading_rad=theta, x_m=x, y_m=y, z_m=z,
                   grade=g, bank=b, **kw)

    def with_surface(self, surface) -> "Route":
        """This route with the roughness ``surface`` (a TrackProfiles, route distances)."""
        return replace(self, surface=surface)

    def with_speed(self, speed_mps=None, speed_limit_mps=None) -> "Route":
        return replace(self, speed_mps=speed_mps, speed_limit_mps=speed_limit_mps)

    def head(self, length_m: float) -> "Route":
        """The first ``length_m`` of this route (all of it if it is shorter): its stations'
        arrays cut, without a surface, a recorded trace or the input's line labels."""
        n = min(self.n, int(math.floor(length_m / self.ds_m + 1e-9)) + 1)
        cut = {f.name: getattr(self, f.name)[:n] for f in fields(self)
               if isinstance(getattr(self, f.name), np.ndarray)}
        return replace(self, **cut, surface=None, cycle=None, rows=None)

    # --- the grid ----------------------------------------------------------------------------
    @property
    def n(self) -> int:
        return self.curvature_1pm.size

    @property
    def length_m(self) -> float:
        return self.ds_m * (self.n - 1)

    @property
    def s_m(self) -> np.ndarray:
        return self.ds_m * np.arange(self.n)

    def _locate(self, s_m):
        """Station index ``i``, offset ``t = s - s_i`` and the mask of distances on the route
        (beyond the ends ``i`` is the end station and the road runs straight on)."""
        s = np.asarray(s_m, dtype=float)
        i = np.clip(np.floor(s / self.ds_m).astype(int), 0, self.n - 2)
        after = s > self.length_m
        i = np.where(after, self.n - 1, i)
        return i, s - i * self.ds_m, (s >= 0.0) & ~after

    def _lin(self, a, s_m):
        out = np.interp(np.asarray(s_m, dtype=float), self.s_m, a)
        return float(out) if out.ndim == 0 else out

    @staticmethod
    def _out(a):
        return float(a) if np.ndim(a) == 0 else a

    # --- evaluation (vectorised) -------------------------------------------------------------
    def curvature_at(self, s_m):
        """Curvature [1/m] at route distance(s) ``s_m`` (linear; 0 beyond the ends)."""
        s = np.asarray(s_m, dtype=float)
        out = np.where((s < 0.0) | (s > self.length_m), 0.0,
                       np.interp(s, self.s_m, self.curvature_1pm))
        return self._out(out)

    def grade_at(self, s_m):
        """Grade dz/ds [m/m] (linear; end values held)."""
        return self._lin(self.grade, s_m)

    def bank_at(self, s_m):
        """Cross slope dz/dl [m/m], left edge up positive (linear; end values held)."""
        return self._lin(self.bank, s_m)

    def heading_at(self, s_m):
        """Heading [rad] from the world x axis, counter-clockwise (quadratic in s, exact for
        the linear curvature)."""
        i, t, inside = self._locate(s_m)
        j = np.minimum(i + 1, self.n - 1)
        k0 = self.curvature_1pm[i]
        dk = self.curvature_1pm[j] - k0
        out = self.heading_rad[i] + np.where(inside, k0 * t + dk * t * t / (2 * self.ds_m), 0.0)
        return self._out(out)

    def centre_z_at(self, s_m):
        """World height [m] of the centre line (the elevation less the start's)."""
        i, t, inside = self._locate(s_m)
        j = np.minimum(i + 1, self.n - 1)
        g0 = self.grade[i]
        out = self.z_m[i] + g0 * t + np.where(inside, (self.grade[j] - g0) * t * t
                                              / (2 * self.ds_m), 0.0)
        return self._out(out)

    def elevation_at(self, s_m):
        """Elevation [m] of the centre line."""
        return self.centre_z_at(s_m) + self.elevation0_m

    def xy_at(self, s_m):
        """World position (x, y) [m] of the centre line: the station's osculating circle to
        second order (the error, of order kappa' ds^3 / 6, is micrometres at 0.5 m)."""
        i, t, inside = self._locate(s_m)
        th = self.heading_rad[i]
        k = np.where(inside, self.curvature_1pm[i], 0.0)
        c, sn = np.cos(th), np.sin(th)
        x = self.x_m[i] + c * t - sn * k * t * t / 2.0
        y = self.y_m[i] + sn * t + c * k * t * t / 2.0
        return self._out(x), self._out(y)

    def position_at(self, s_m, l_m=0.0, roughness: bool = True):
        """World position (x, y, z) [m] of the road surface at distance ``s_m`` and lateral
        offset ``l_m`` (left positive): centre line + bank + raw roughness."""
        s = np.asarray(s_m, dtype=float)
        l = np.asarray(l_m, dtype=float)
        x, y = self.xy_at(s)
        th = self.heading_at(s)
        z = self.centre_z_at(s) + self.bank_at(s) * l
        if roughness and self.surface is not None:
            z = z + self.surface.height_at(s, l)
        return x - l * np.sin(th), y + l * np.cos(th), z

    def speed_at(self, s_m):
        """The route's own speed [m/s] at distance(s) ``s_m`` (None without one)."""
        return None if self.speed_mps is None else self._lin(self.speed_mps, s_m)

    def row_at(self, s_m: float) -> str | None:
        """The input's line (or point) label nearest before route distance ``s_m``."""
        if not self.rows:
            return None
        s_rows, labels = self.rows
        i = int(np.clip(np.searchsorted(s_rows, s_m, side="right") - 1, 0, len(labels) - 1))
        return labels[i]

    def where(self, s_m: float) -> str:
        """``"line 57, s = 1234.5 m"`` (or just the distance) for messages."""
        row = self.row_at(s_m)
        return f"{row}, s = {s_m:.1f} m" if row else f"s = {s_m:.1f} m"

    # --- figures -----------------------------------------------------------------------------
    def stats(self) -> RouteStats:
        k = np.abs(self.curvature_1pm)
        i = int(np.argmax(k))
        dz = np.diff(self.z_m)
        vmax = vmean = None
        if self.speed_mps is not None:
            vmax = float(self.speed_mps.max()) * KMH_PER_MPS
            t = _travel_times(self.speed_mps, self.ds_m)
            vmean = self.length_m / t[-1] * KMH_PER_MPS if np.isfinite(t[-1]) else None
        return RouteStats(
            name=self.name, length_m=self.length_m,
            min_radius_m=float(1.0 / k[i]) if k[i] > 0 else math.inf,
            min_radius_at_m=float(i * self.ds_m),
            max_abs_curvature_1pm=float(k[i]),
            curved_share=float(np.mean(k > 1e-3)),
            heading_change_deg_per_km=float(np.sum(np.abs(np.diff(self.heading_rad))))
            * 180.0 / math.pi / max(self.length_m, 1e-9) * 1000.0,
            max_grade_pct=100.0 * float(self.grade.max()),
            min_grade_pct=100.0 * float(self.grade.min()),
            elevation_gain_m=float(dz[dz > 0].sum()), elevation_loss_m=float(-dz[dz < 0].sum()),
            max_bank_pct=100.0 * float(self.bank.max()), min_bank_pct=100.0 * float(self.bank.min()),
            max_speed_kmh=vmax, mean_speed_kmh=vmean)


# --- stations from rows ---------------------------------------------------------------------
def route_from_rows(name: str, distance_m, *, curvature_1pm=None, grade=None,
                    elevation_m=None, bank=None, speed_mps=None, speed_limit_mps=None,
                    ds_m: float = DS_DEFAULT_M, source: str = "", labels=None) -> Route:
    """A route from values at (not necessarily even) distances: curvature, grade, bank and
    speed linear between them; an elevation profile is interpolated by a shape-preserving
    cubic (PCHIP), so the grade is continuous and does not overshoot; a speed limit holds
    from its row to the next. Distances are shifted so that the route starts at 0."""
    d = np.asarray(distance_m, dtype=float)
    s_rows = d - d[0]
    length = float(s_rows[-1])
    if not length <= MAX_ROUTE_LENGTH_M:
        raise InputError(f"a route of {length / 1000:.6g} km; mjroll drives routes up to "
                         f"{MAX_ROUTE_LENGTH_M / 1000:g} km", source=source or name)
    n = int(math.floor(length / ds_m + 1e-9)) + 1
    s = ds_m * np.arange(n)

    def lin(v, default=0.0):
        return np.full(n, default) if v is None else np.interp(s, s_rows, np.asarray(v, float))

    if elevation_m is not None:
        from scipy.interpolate import PchipInterpolator
        p = PchipInterpolator(s_rows, np.asarray(elevation_m, dtype=float))
        g = p.derivative()(s)
        elev0 = float(elevation_m[0])
    else:
        g = lin(grade)
        elev0 = 0.0
    limit = None
    if speed_limit_mps is not None:
        idx = np.clip(np.searchsorted(s_rows, s, side="right") - 1, 0, len(s_rows) - 1)
        limit = np.asarray(speed_limit_mps, dtype=float)[idx]
    route = Route.from_curvature(
        name, lin(curvature_1pm), ds_m=ds_m, grade=g, bank=lin(bank),
        speed_mps=None if speed_mps is None else lin(speed_mps), speed_limit_mps=limit,
        elevation0_m=elev0, source=source,
        rows=(s_rows, list(labels)) if labels is not None else None)
    if elevation_m is not None:
        # the route's z is the PCHIP itself (not the integral of its sampled derivative)
        from scipy.interpolate import PchipInterpolator
        z = PchipInterpolator(s_rows, np.asarray(elevation_m, dtype=float))(s) - elev0
        route = replace(route, z_m=z)
    return route


def read_route_csv(path: str | Path, name: str | None = None, ds_m: float = DS_DEFAULT_M) -> Route:
    """Read a route CSV (``docs/roads.md``): ``distance_m`` and any of ``curvature_1pm``,
    ``grade_pct`` or ``elevation_m`` (not both), ``bank_pct``, one speed column
    (``speed_kmh``/``speed_mps``/``speed_mph``) and ``speed_limit_kmh``. Lines starting with
    ``#`` are comments. Every problem raises :class:`InputError` naming the file and line."""
    path = Path(path)
    src = str(path)
    try:
        # utf-8-sig: a byte-order mark (what spreadsheet programs write) is not a column
        with open(path, newline="", encoding="utf-8-sig") as fh:
            lines = fh.read().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise InputError(f"cannot read route file: {reason}", source=src) from None
    content = [(i + 1, ln) for i, ln in enumerate(lines)
               if ln.strip() and not ln.lstrip().startswith("#")]
    if not content:
        raise InputError("no header line (expected distance_m and route columns)", source=src)
    header_line, header_text = content[0]
    header = [h.strip() for h in next(csv.reader([header_text]))]
    where_h = f"line {header_line}"
    unknown = [h for h in header if h not in ROUTE_COLUMNS]
    if unknown:
        raise InputError(f"unknown column {unknown[0]!r} (known: {', '.join(ROUTE_COLUMNS)})",
                         source=src, where=where_h)
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        raise InputError(f"column {dup[0]!r} appears twice", source=src, where=where_h)
    if "distance_m" not in header:
        raise InputError(f"no 'distance_m' column in header {header}", source=src, where=where_h)
    if "grade_pct" in header and "elevation_m" in header:
        raise InputError("both grade_pct and elevation_m: give one of them", source=src,
                         where=where_h)
    speeds = [h for h in header if h in SPEED_COLUMNS]
    if len(speeds) > 1:
        raise InputError(f"more than one speed column: {', '.join(speeds)}", source=src,
                         where=where_h)
    if len(header) < 2:
        raise InputError("only a distance_m column: nothing describes the road", source=src,
                         where=where_h)
    cols: dict[str, list[float]] = {h: [] for h in header}
    labels: list[str] = []
    for line_no, text in content[1:]:
        cells = next(csv.reader([text]))
        where = f"line {line_no}"
        if len(cells) != len(header):
            raise InputError(f"{len(cells)} cells, the header has {len(header)}", source=src,
                             where=where)
        for h, cell in zip(header, cells):
            cell = cell.strip()
            try:
                x = float(cell)
            except ValueError:
                raise InputError(f"{h} {cell!r} is not a number", source=src,
                                 where=where) from None
            if not math.isfinite(x):
                raise InputError(f"{h} is {'NaN' if math.isnan(x) else 'infinite'}", source=src,
                                 where=where)
            _check_value(h, x, src, where)
            cols[h].append(x)
        d = cols["distance_m"]
        if len(d) > 1 and d[-1] <= d[-2]:
            raise InputError(f"distance_m {d[-1]:g} is not after the previous {d[-2]:g} "
                             "(distances must increase)", source=src, where=where)
        if d[-1] - d[0] > MAX_ROUTE_LENGTH_M:
            raise InputError(f"distance_m {d[-1]:g} makes the route {(d[-1] - d[0]) / 1000:.6g} "
                             f"km long; mjroll drives routes up to "
                             f"{MAX_ROUTE_LENGTH_M / 1000:g} km", source=src, where=where)
        if "elevation_m" in cols and len(d) > 1:
            # an elevation step between rows is a grade: the same limit as grade_pct
            z = cols["elevation_m"]
            g = (z[-1] - z[-2]) / (d[-1] - d[-2])
            if abs(g) > MAX_GRADE:
                raise InputError(f"elevation_m {z[-1]:g} after {z[-2]:g} over "
                                 f"{d[-1] - d[-2]:g} m is a grade of {100 * g:+.4g} %, beyond "
                                 f"{100 * MAX_GRADE:g} % (a typo?)", source=src, where=where)
        labels.append(where)
    if len(labels) < 2:
        raise InputError(f"{len(labels)} data row(s); a route needs at least two", source=src)
    d = cols["distance_m"]
    if d[-1] - d[0] < 2 * ds_m:
        raise InputError(f"route of {d[-1] - d[0]:g} m is too short", source=src)

    def col(h, f=1.0):
        return None if h not in cols else np.asarray(cols[h]) * f

    speed = None
    if speeds:
        speed = col(speeds[0], SPEED_COLUMNS[speeds[0]])
    return route_from_rows(
        name or path.stem, d, curvature_1pm=col("curvature_1pm"), grade=col("grade_pct", 0.01),
        elevation_m=col("elevation_m"), bank=col("bank_pct", 0.01), speed_mps=speed,
        speed_limit_mps=col("speed_limit_kmh", 1.0 / KMH_PER_MPS), ds_m=ds_m, source=src,
        labels=labels)


def _check_value(col: str, x: float, src: str, where: str) -> None:
    if col == "curvature_1pm" and abs(x) > MAX_CURVATURE_1PM:
        raise InputError(f"curvature {x:g} 1/m (radius {1 / abs(x):.1f} m) is tighter than a "
                         f"car can turn (radius {1 / MAX_CURVATURE_1PM:g} m)", source=src,
                         where=where)
    if col == "grade_pct" and abs(x) > 100 * MAX_GRADE:
        raise InputError(f"grade {x:g} % is beyond {100 * MAX_GRADE:g} % (a typo?)", source=src,
                         where=where)
    if col == "bank_pct" and abs(x) > 100 * MAX_BANK:
        raise InputError(f"cross slope {x:g} % is beyond {100 * MAX_BANK:g} % (a typo?)",
                         source=src, where=where)
    if col in SPEED_COLUMNS or col == "speed_limit_kmh":
        f = SPEED_COLUMNS.get(col, 1.0 / KMH_PER_MPS)
        if x < 0.0:
            raise InputError(f"negative speed {x:g} in {col}", source=src, where=where)
        if x * f > MAX_SPEED_MPS:
            raise InputError(f"{col} {x:g} is beyond {MAX_SPEED_MPS * KMH_PER_MPS:g} km/h",
                             source=src, where=where)
    if col == "speed_limit_kmh" and x == 0.0:
        raise InputError("a speed limit of 0 stops the car for good", source=src, where=where)


# --- speed -----------------------------------------------------------------------------------
def speed_profile(route: Route, limit_mps=None, *, a_lat_mps2: float = A_LAT_COMFORT_MPS2,
                  a_accel_mps2: float = A_ACCEL_MPS2, a_decel_mps2: float = A_DECEL_MPS2,
                  start_at_rest: bool = True, stop_at_end: bool = True) -> np.ndarray:
    """The driver's speed [m/s] at every station from a legal limit (scalar or by station;
    default the route's ``speed_limit_mps``) and comfort accelerations (module docstring)."""
    if limit_mps is None:
        limit_mps = route.speed_limit_mps
    if limit_mps is None:
        raise InputError("no speed limit: the route has no speed_limit_kmh column and none "
                         "was given", source=route.source or route.name)
    for name, a in (("a_lat_mps2", a_lat_mps2), ("a_accel_mps2", a_accel_mps2),
                    ("a_decel_mps2", a_decel_mps2)):
        if not (math.isfinite(a) and a > 0.0):
            raise InputError(f"must be positive, got {a!r}", source=name)
    v = np.broadcast_to(np.asarray(limit_mps, dtype=float), (route.n,)).copy()
    if np.any(v <= 0.0) or not np.all(np.isfinite(v)):
        raise InputError("speed limits must be positive and finite", source="speed limit")
    k = np.abs(route.curvature_1pm)
    with np.errstate(divide="ignore"):
        v = np.minimum(v, np.sqrt(a_lat_mps2 / np.maximum(k, 1e-12)))
    if start_at_rest:
        v[0] = 0.0
    if stop_at_end:
        v[-1] = 0.0
    h = route.ds_m
    for i in range(1, v.size):
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2.0 * a_accel_mps2 * h))
    for i in range(v.size - 2, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2.0 * a_decel_mps2 * h))
    return v


def _travel_times(v: np.ndarray, ds_m: float) -> np.ndarray:
    """Time [s] at each station, driving ``v`` by distance: ``dt = 2 ds / (v_i + v_{i+1})``
    (exact for an acceleration constant over each interval)."""
    vs = v[1:] + v[:-1]
    with np.errstate(divide="ignore"):
        dt = np.where(vs > 0.0, 2.0 * ds_m / vs, np.inf)
    return np.concatenate(([0.0], np.cumsum(dt)))


def cycle_from_speed(route: Route, speed_mps, name: str | None = None):
    """The time-based :class:`~mjroll.cycles.Cycle` of driving ``speed_mps`` (by station)
    along the route. Zero speed over a whole interval is bad input (the car never gets
    past it)."""
    from mjroll.cycles import Cycle

    v = np.asarray(speed_mps, dtype=float)
    bad = np.flatnonzero(v[1:] + v[:-1] <= 0.0)
    if bad.size:
        s = bad[0] * route.ds_m
        raise InputError(f"the speed is 0 from s = {s:.1f} m to {s + route.ds_m:.1f} m: the "
                         "car never gets past it", source=route.source or route.name,
                         where=route.row_at(s))
    t = _travel_times(v, route.ds_m)
    if t[-1] > MAX_DURATION_S:
        raise InputError(f"the speed trace takes {t[-1] / 3600:.4g} h to drive the "
                         f"{route.length_m / 1000:.4g} km (mean {route.length_m / t[-1] * 3.6:.3g}"
                         f" km/h); mjroll runs traces up to {MAX_DURATION_S:g} s "
                         f"({MAX_DURATION_S / 3600:.1f} h)", source=route.source or route.name)
    return Cycle(name or f"{route.name} (route speed)", t, v,
                 source=f"speed by distance along {route.source or route.name}")


#: What a user can give when a route has no speed of its own (the command line's options).
SPEED_REMEDY = "give a cycle or a speed limit (--cycle, --speed-limit-kmh)"


def route_cycle(route: Route, cycle=None, *, speed_limit_kmh: float | None = None,
                a_lat_mps2: float = A_LAT_COMFORT_MPS2, a_accel_mps2: float = A_ACCEL_MPS2,
                a_decel_mps2: float = A_DECEL_MPS2, remedy: str = SPEED_REMEDY):
    """The speed trace to drive ``route`` with, as a time-based Cycle.

    One of: ``cycle`` (a Cycle, built-in name or CSV path; mapped onto the route by distance
    travelled, which must not exceed the route's length); a speed limit given here (km/h)
    with the comfort accelerations; else the route's own speed (a ``speed_kmh`` column, a
    GPS track's time stamps) or its ``speed_limit_kmh`` column. Both a cycle and a limit is
    bad input (one would be ignored). ``remedy`` ends the message of a route without a
    speed (what the caller's user can give instead).
    """
    src = route.source or route.name
    if cycle is not None and speed_limit_kmh is not None:
        raise InputError("the speed comes from a cycle or from a speed limit: give one",
                         source="speed limit")
    if cycle is not None:
        from mjroll.cycles import load_cycle
        c = load_cycle(cycle)
        if c.distance_m > route.length_m + 1e-6:
            raise InputError(f"cycle {c.name} covers {c.distance_m:.0f} m, the route only "
                             f"{route.length_m:.0f} m", source=src)
        return c
    if speed_limit_kmh is not None:
        if not (math.isfinite(speed_limit_kmh) and speed_limit_kmh > 0.0):
            raise InputError(f"must be positive, got {speed_limit_kmh!r}", source="speed limit")
        v = speed_profile(route, speed_limit_kmh / KMH_PER_MPS, a_lat_mps2=a_lat_mps2,
                          a_accel_mps2=a_accel_mps2, a_decel_mps2=a_decel_mps2)
        return cycle_from_speed(route, v, f"{route.name} (limit {speed_limit_kmh:g} km/h)")
    if route.speed_mps is not None:
        if route.cycle is not None:
            return route.cycle
        return cycle_from_speed(route, route.speed_mps)
    if route.speed_limit_mps is not None:
        v = speed_profile(route, a_lat_mps2=a_lat_mps2, a_accel_mps2=a_accel_mps2,
                          a_decel_mps2=a_decel_mps2)
        return cycle_from_speed(route, v, f"{route.name} (speed limits)")
    if route.untimed_at:
        raise InputError(f"no time stamp (<time>), so no speed trace of the track's own: "
                         f"{remedy}", source=src, where=route.untimed_at)
    raise InputError(f"no speed for the route (no speed_kmh or speed_limit_kmh column, no "
                     f"GPS times): {remedy}", source=src)


# --- grip ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GripCheck:
    """Largest friction demand of a trace on a route, and where it is."""

    mu: float
    max_mu_required: float
    at_s_m: float
    at_time_s: float
    speed_mps: float
    curvature_1pm: float
    lateral_mps2: float
    exceeded_m: float          # route length over which the demand exceeds mu

    @property
    def ok(self) -> bool:
        return self.max_mu_required <= self.mu

    def to_dict(self) -> dict:
        return {**self.__dict__, "ok": self.ok}


def grip_demand(route: Route, cycle, rate_hz: float = 10.0):
    """Friction demand ``mu_req`` along a time-based trace mapped onto the route by its
    distance (module docstring). Returns ``(t_s, s_m, v_mps, mu_req, a_y)`` arrays."""
    from mjroll.timeseries import fine_grid

    t = fine_grid(cycle.time_s, rate_hz)
    v = np.asarray(cycle.speed_at(t), dtype=float)
    ax = np.asarray(cycle.accel_at(t), dtype=float)
    s = np.asarray(cycle.distance_at(t), dtype=float)
    k = route.curvature_at(s)
    phi = np.arctan(route.bank_at(s))
    gam = np.arctan(route.grade_at(s))
    ay = v * v * k
    lon = ax + G_MPS2 * np.sin(gam)
    lat = ay * np.cos(phi) + G_MPS2 * np.cos(gam) * np.sin(phi)
    normal = G_MPS2 * np.cos(phi) * np.cos(gam) - ay * np.sin(phi)
    mu = np.sqrt(lon * lon + lat * lat) / np.maximum(normal, 1e-9)
    return t, s, v, mu, ay


def check_grip(route: Route, cycle, mu: float = MU_DRY, *, raise_error: bool = True) -> GripCheck:
    """The largest friction demand of ``cycle`` on ``route``; beyond ``mu`` an InputError
    (one line: where, speed, radius, demand against grip and by how much) unless
    ``raise_error`` is False."""
    if not (math.isfinite(mu) and 0.0 < mu <= 3.0):
        raise InputError(f"friction coefficient must be in (0, 3], got {mu!r}", source="mu")
    t, s, v, need, ay = grip_demand(route, cycle)
    i = int(np.argmax(need))
    over = need > mu
    # length of road over which the trace exceeds the grip (distance travelled meanwhile)
    exceeded = float(np.sum(np.diff(s)[over[1:] & over[:-1]])) if over.any() else 0.0
    res = GripCheck(mu=float(mu), max_mu_required=float(need[i]), at_s_m=float(s[i]),
                    at_time_s=float(t[i]), speed_mps=float(v[i]),
                    curvature_1pm=float(route.curvature_at(s[i])), lateral_mps2=float(ay[i]),
                    exceeded_m=exceeded)
    if raise_error and not res.ok:
        k = abs(res.curvature_1pm)
        radius = f"radius {1 / k:.0f} m" if k > 1e-6 else "straight"
        grade = float(route.grade_at(res.at_s_m))
        if abs(grade) >= 0.005:
            radius += f", grade {100 * grade:+.0f} %"
        ncurves = int(np.sum(np.diff(over.astype(int)) == 1) + (1 if over[0] else 0))
        raise InputError(
            f"{route.where(res.at_s_m)} (t = {res.at_time_s:.1f} s): {res.speed_mps * 3.6:.1f} "
            f"km/h on {radius} needs mu {res.max_mu_required:.2f} "
            f"(lateral {abs(res.lateral_mps2):.1f} m/s^2), the tyres hold {mu:.2f}: "
            f"{res.max_mu_required / mu - 1:+.0%}; {ncurves} stretch(es), {exceeded:.0f} m "
            f"beyond the grip of {cycle.name}", source=route.source or route.name)
    return res
