"""GPS tracks (GPX 1.0/1.1, read with gpxpy) as routes with their speed traces.

A logger's or phone's track is a sequence of points (latitude, longitude, elevation, time)
with errors of a few metres horizontally and more vertically; curvature is a second
derivative of position and grade a first derivative of a noisy elevation, so both need
smoothing. The processing, each step with its length scale:

1. Geodetic to local east-north-up: WGS84 ellipsoid (a = 6 378 137 m, f = 1/298.257223563)
   to Earth-centred coordinates, rotated into the tangent plane at the first point; x east,
   y north, all points taken at the first point's height so that the heights do not tilt
   the horizontal geometry; the route's heights are the GPX elevations. The plane's scale
   error is of order (d / R)^2: below 1e-5 within 20 km.
2. Points closer than ``min_spacing_m`` to the last kept one are dropped for the path (a
   car at a standstill makes a cloud of fixes); every point keeps its time for the speed.
3. Path: penalised cubic smoothing splines ``x(p)``, ``y(p)`` over the chord length ``p``
   (scipy ``make_smoothing_spline``), with the penalty chosen for a cut-off wavelength
   ``lambda_xy``: the spline's transfer function on evenly spaced data is ``1 / (1 +
   lam dp (2 pi / lambda)^4)``, so ``lam = (lambda_xy / 2 pi)^4 / dp`` halves the amplitude at
   ``lambda_xy`` and passes longer waves. Noise inflates the chord length, so the fit is
   repeated twice on the smoothed curve's own arc length. The route's stations are the
   smoothed curve's points on an even grid of ``ds``, its heading the curve's direction and
   its curvature the heading's derivative. Like any low-pass filter of this order the
   spline overshoots a step: after a clothoid the curvature rings by a few per cent over a
   wavelength or so (measured in the tests).
4. Elevation: the same spline over arc length with ``lambda_z`` (longer: GPS heights are
   noisier than positions and grades change slowly); grade is its derivative.
5. Speed: each fix's arc length, made non-decreasing, is smoothed over time with a cut-off
   period ``tau_s``; speed is its derivative, clipped at zero, and speeds below
   ``standstill_mps`` are taken as standstill. The result is a time-based
   :class:`~mjroll.cycles.Cycle` on the fixes' time stamps resampled to 1 Hz. At each end
   the data are continued past it before the smoothing (a spline left to itself there
   is straight, so it would carry the mean speed of the first seconds to the first fix):
   mirrored evenly (``s(t0 - u) = s(t0 + u)``, zero speed at the end) where the log
   stands at that end, oddly about the end's fitted position (the speed continues) where
   it moves. Whether an end stands is read from a quadratic least-squares fit of the
   arc length over the ``2 tau_s`` at that end: speed there below ``REST_TEST_MPS``.

Defaults (``lambda_xy`` 120 m, ``lambda_z`` 250 m, ``tau_s`` 4 s) suit a 1 Hz phone track on
public roads; ``tests/test_road_gpx.py`` measures the errors they leave on a track of known
geometry with a realistic GPS error model. A track without time stamps or elevations is bad
input for a route that needs them (``require_time``, ``require_elevation``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mjroll.cycles import MAX_DURATION_S
from mjroll.errors import InputError

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563

LAMBDA_XY_M = 120.0
LAMBDA_Z_M = 250.0
TAU_S = 4.0
MIN_SPACING_M = 2.0
STANDSTILL_MPS = 0.3
#: An end of a log whose fitted speed is below this stands (1 m/s: a GPS fix's error of a few
#: metres over the 8 s fit is a few tenths of a m/s; a car pulling away reaches it in 1 s).
REST_TEST_MPS = 1.0

#: Plausible elevations [m]: the lowest land (the Dead Sea shore, -430 m) to above the highest
#: summit (Everest, 8 849 m); beyond them an <ele> is a logger's error, not a road.
MIN_ELEVATION_M = -500.0
MAX_ELEVATION_M = 9000.0
#: The farthest a fix may lie from the first one [m]: the tangent plane's scale error grows
#: as (d / R)^2 / 2 (R the Earth's radius), 3.1e-5 at 50 km (3 cm per km; a fix's own error
#: is metres).
MAX_RADIUS_M = 50_000.0
#: Slack of the fix-to-fix speed check [m]: two fixes' GPS errors (a few metres each).
GPS_JUMP_SLACK_M = 50.0


def geodetic_to_enu(lat_deg, lon_deg, h_m, lat0_deg: float, lon0_deg: float, h0_m: float):
    """East, north, up [m] of WGS84 points in the tangent plane at (lat0, lon0, h0)."""
    e2 = WGS84_F * (2.0 - WGS84_F)

    def ecef(lat, lon, h):
        lat = np.radians(lat)
        lon = np.radians(lon)
        n = WGS84_A_M / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)
        return ((n + h) * np.cos(lat) * np.cos(lon), (n + h) * np.cos(lat) * np.sin(lon),
                (n * (1.0 - e2) + h) * np.sin(lat))

    x, y, z = ecef(np.asarray(lat_deg, float), np.asarray(lon_deg, float),
                   np.asarray(h_m, float))
    x0, y0, z0 = ecef(lat0_deg, lon0_deg, h0_m)
    dx, dy, dz = x - x0, y - y0, z - z0
    la, lo = math.radians(lat0_deg), math.radians(lon0_deg)
    east = -math.sin(lo) * dx + math.cos(lo) * dy
    north = (-math.sin(la) * math.cos(lo) * dx - math.sin(la) * math.sin(lo) * dy
             + math.cos(la) * dz)
    up = (math.cos(la) * math.cos(lo) * dx + math.cos(la) * math.sin(lo) * dy
          + math.sin(la) * dz)
    return east, north, up


def enu_to_geodetic(east, north, up, lat0_deg: float, lon0_deg: float, h0_m: float):
    """Inverse of :func:`geodetic_to_enu`: WGS84 latitude, longitude [deg] and height [m]
    (Bowring's iteration, converged to well below a millimetre)."""
    e2 = WGS84_F * (2.0 - WGS84_F)
    la, lo = math.radians(lat0_deg), math.radians(lon0_deg)
    n0 = WGS84_A_M / math.sqrt(1.0 - e2 * math.sin(la) ** 2)
    x0 = (n0 + h0_m) * math.cos(la) * math.cos(lo)
    y0 = (n0 + h0_m) * math.cos(la) * math.sin(lo)
    z0 = (n0 * (1.0 - e2) + h0_m) * math.sin(la)
    e, nn, u = (np.asarray(a, dtype=float) for a in (east, north, up))
    x = x0 - math.sin(lo) * e - math.sin(la) * math.cos(lo) * nn + math.cos(la) * math.cos(lo) * u
    y = y0 + math.cos(lo) * e - math.sin(la) * math.sin(lo) * nn + math.cos(la) * math.sin(lo) * u
    z = z0 + math.cos(la) * nn + math.sin(la) * u
    lon = np.arctan2(y, x)
    r = np.hypot(x, y)
    lat = np.arctan2(z, r * (1.0 - e2))
    for _ in range(6):
        n = WGS84_A_M / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)
        h = r / np.cos(lat) - n
        lat = np.arctan2(z, r * (1.0 - e2 * n / (n + h)))
    n = WGS84_A_M / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)
    h = r / np.cos(lat) - n
    return np.degrees(lat), np.degrees(lon), h


def gps_error(t_s, *, sigma_m: float, tau_s: float, white_m: float, seed: int):
    """A GPS position error model along one axis: a first-order Gauss-Markov process
    (standard deviation ``sigma_m``, correlation time ``tau_s``) plus white noise
    ``white_m``, sampled at times ``t_s`` (seeded, deterministic)."""
    rng = np.random.default_rng(seed)
    t = np.asarray(t_s, dtype=float)
    e = np.empty(t.size)
    e[0] = rng.normal(0.0, sigma_m)
    for k in range(1, t.size):
        phi = math.exp(-(t[k] - t[k - 1]) / tau_s)
        e[k] = phi * e[k - 1] + rng.normal(0.0, sigma_m * math.sqrt(1.0 - phi * phi))
    return e + rng.normal(0.0, white_m, t.size)


def write_gpx(path: str | Path, route, cycle, *, lat0_deg: float = 48.0,
              lon0_deg: float = 11.0, h0_m: float = 500.0, rate_hz: float = 1.0,
              noise: dict | None = None, seed: int = 1, name: str | None = None) -> None:
    """Write the GPX track of driving ``cycle`` along ``route`` (fixes at ``rate_hz``),
    placed with the route's origin at (``lat0_deg``, ``lon0_deg``, ``h0_m``), optionally
    with GPS errors ``noise = {"sigma_m", "tau_s", "white_m"}`` horizontally and
    ``{"sigma_z_m", "tau_z_s", "white_z_m"}`` vertically (:func:`gps_error`). Atomic."""
    import datetime as dt

    import gpxpy.gpx

    from mjroll.output import atomic_path

    t = np.arange(cycle.start_s, cycle.end_s + 1e-9, 1.0 / rate_hz)
    s = np.asarray(cycle.distance_at(t), dtype=float)
    x, y, z = route.position_at(s, 0.0, roughness=False)
    z = z + route.elevation0_m
    if noise:
        x = x + gps_error(t, sigma_m=noise["sigma_m"], tau_s=noise["tau_s"],
                          white_m=noise["white_m"], seed=seed)
        y = y + gps_error(t, sigma_m=noise["sigma_m"], tau_s=noise["tau_s"],
                          white_m=noise["white_m"], seed=seed + 1)
        z = z + gps_error(t, sigma_m=noise.get("sigma_z_m", 0.0), tau_s=noise.get("tau_z_s", 1.0),
                          white_m=noise.get("white_z_m", 0.0), seed=seed + 2)
    # horizontal positions on the ellipsoid of the start's height (the tangent plane bent
    # down by d^2 / 2R), heights from the route: the reader's inverse
    lat, lon, _ = enu_to_geodetic(x, y, -(x * x + y * y) / (2.0 * WGS84_A_M), lat0_deg,
                                  lon0_deg, h0_m)
    h = h0_m + (z - route.elevation0_m)
    g = gpxpy.gpx.GPX()
    trk = gpxpy.gpx.GPXTrack(name=name or route.name)
    seg = gpxpy.gpx.GPXTrackSegment()
    start = dt.datetime(2024, 5, 1, 9, 0, 0, tzinfo=dt.timezone.utc)
    for k in range(t.size):
        seg.points.append(gpxpy.gpx.GPXTrackPoint(
            round(float(lat[k]), 8), round(float(lon[k]), 8), elevation=round(float(h[k]), 2),
            time=start + dt.timedelta(seconds=float(t[k] - t[0]))))
    trk.segments.append(seg)
    g.tracks.append(trk)
    with atomic_path(path) as tmp:
        tmp.write_text(g.to_xml(), encoding="utf-8")


def _smooth(p, v, cutoff_m):
    """Penalised cubic smoothing spline of ``v`` over ``p`` with half gain at ``cutoff_m``."""
    from scipy.interpolate import make_smoothing_spline

    dp = max(float(np.mean(np.diff(p))), 1e-6)
    lam = (cutoff_m / (2.0 * math.pi)) ** 4 / dp
    return make_smoothing_spline(p, v, lam=lam)


def _end_speed(t, s, at_start: bool, window_s: float):
    """Speed and position at one end of a log from a quadratic least-squares fit of the arc
    length ``s`` over the ``window_s`` at that end: ``(v [m/s], s [m])``."""
    t_end = t[0] if at_start else t[-1]
    sel = np.abs(t - t_end) <= window_s
    u = t[sel] - t_end
    if u.size < 3:
        sel = slice(0, 3) if at_start else slice(-3, None)
        u = t[sel] - t_end
    c2, c1, c0 = np.polyfit(u, s[sel], 2)
    return float(c1), float(c0)


def smooth_speed(t_s, s_m, t_out_s, tau_s: float = TAU_S):
    """Speed [m/s] at ``t_out_s`` of a log's arc length ``s_m`` [m] at its fixes' times
    ``t_s`` [s] (strictly increasing): the derivative of the smoothing spline of cut-off
    period ``tau_s`` with both ends continued before the fit (module docstring, step 5).
    Returns ``(speed, (start stands, end stands))``."""
    t = np.asarray(t_s, dtype=float)
    s = np.asarray(s_m, dtype=float)
    window = 2.0 * tau_s
    pad = 5.0 * tau_s     # the spline's kernel decays over about tau / 4: 20 kernel lengths
    stands = []
    tp, sp = [t], [s]
    for at_start in (True, False):
        v_end, s_end = _end_speed(t, s, at_start, window)
        rest = abs(v_end) < REST_TEST_MPS
        stands.append(rest)
        t_end = t[0] if at_start else t[-1]
        inside = (t > t_end) & (t <= t_end + pad) if at_start else \
            (t < t_end) & (t >= t_end - pad)
        mt = 2.0 * t_end - t[inside]
        ms = s[inside] if rest else 2.0 * s_end - s[inside]
        if at_start:
            tp.insert(0, mt[::-1])
            sp.insert(0, ms[::-1])
        else:
            tp.append(mt[::-1])
            sp.append(ms[::-1])
    spline = _smooth(np.concatenate(tp), np.concatenate(sp), tau_s)
    return spline.derivative()(np.asarray(t_out_s, dtype=float)), tuple(stands)


def _points(path: Path, src: str, require_time: bool, require_elevation: bool):
    import gpxpy
    import gpxpy.gpx

    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise InputError(f"cannot read GPX file: {reason}", source=src) from None
    try:
        g = gpxpy.parse(text)
    except (gpxpy.gpx.GPXException, ValueError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"not a valid GPX file: {msg}", source=src) from None
    pts = []
    for ti, trk in enumerate(g.tracks, 1):
        for si, seg in enumerate(trk.segments, 1):
            for pi, p in enumerate(seg.points, 1):
                pts.append((p, f"track {ti} segment {si} point {pi}"))
    if not pts:
        for ri, rte in enumerate(g.routes, 1):
            for pi, p in enumerate(rte.points, 1):
                pts.append((p, f"route {ri} point {pi}"))
    if len(pts) < 4:
        raise InputError(f"{len(pts)} track point(s); a route needs at least 4", source=src)
    zoned = None
    for p, where in pts:
        if require_elevation and p.elevation is None:
            raise InputError("no elevation (<ele>): mjroll needs the track's heights for the "
                             "grade", source=src, where=where)
        if require_time and p.time is None:
            raise InputError("no time stamp (<time>): mjroll needs the track's times for the "
                             "speed trace (or give a cycle or a speed limit)", source=src,
                             where=where)
        if not (-90.0 <= p.latitude <= 90.0 and -180.0 <= p.longitude <= 180.0):
            raise InputError(f"latitude/longitude {p.latitude}, {p.longitude} out of range",
                             source=src, where=where)
        e = p.elevation
        if e is not None and not (math.isfinite(e) and MIN_ELEVATION_M <= e <= MAX_ELEVATION_M):
            raise InputError(f"elevation <ele> {e!r} m is not a height on Earth's land "
                             f"({MIN_ELEVATION_M:g} to {MAX_ELEVATION_M:g} m)", source=src,
                             where=where)
        if p.time is not None:
            has_zone = p.time.tzinfo is not None and p.time.utcoffset() is not None
            if zoned is None:
                zoned = (has_zone, where)
            elif has_zone != zoned[0]:
                raise InputError(
                    f"time {p.time.isoformat()} has {'a' if has_zone else 'no'} time zone, "
                    f"{zoned[1]}'s has {'none' if has_zone else 'one'}: the times cannot be "
                    "compared (GPX times are UTC: write them with a Z)", source=src,
                    where=where)
    return pts


def read_gpx(path: str | Path, name: str | None = None, *, ds_m: float = 0.5,
             lambda_xy_m: float = LAMBDA_XY_M, lambda_z_m: float = LAMBDA_Z_M,
             tau_s: float = TAU_S, min_spacing_m: float = MIN_SPACING_M,
             require_time: bool = True, require_elevation: bool = True):
    """A :class:`~mjroll.road.route.Route` (with its recorded speed trace as ``route.cycle``)
    from a GPX track (module docstring for the smoothing). Problems raise
    :class:`InputError` naming the file and the track point."""
    from dataclasses import replace

    from mjroll.cycles import Cycle
    from mjroll.road.route import Route

    path = Path(path)
    src = str(path)
    pts = _points(path, src, require_time, require_elevation)
    lat = np.array([p.latitude for p, _ in pts])
    lon = np.array([p.longitude for p, _ in pts])
    has_ele = all(p.elevation is not None for p, _ in pts)
    ele = np.array([p.elevation if has_ele else 0.0 for p, _ in pts], dtype=float)
    # horizontal geometry at one height (the first fix's), so that the (noisier) heights
    # do not tilt it; the heights enter only the grade
    east, north, _ = geodetic_to_enu(lat, lon, np.full(lat.size, ele[0]), lat[0], lon[0],
                                     ele[0])
    far = np.flatnonzero(np.hypot(east, north) > MAX_RADIUS_M)
    if far.size:
        k = int(far[0])
        raise InputError(f"the fix is {math.hypot(east[k], north[k]) / 1000:.4g} km from the "
                         f"first; mjroll's local plane holds a track within "
                         f"{MAX_RADIUS_M / 1000:g} km of its first fix (scale error (d/R)^2/2, "
                         f"3e-5 there): split the track", source=src, where=pts[k][1])
    times = None
    untimed = next((w for p, w in pts if p.time is None), None)
    if untimed is None:
        t0 = pts[0][0].time
        times = np.array([(p.time - t0).total_seconds() for p, _ in pts])
        back = np.flatnonzero(np.diff(times) < 0.0)
        if back.size:
            k = int(back[0]) + 1
            raise InputError(f"time {pts[k][0].time.isoformat()} is before the previous "
                             "point's (time stamps must not go back)", source=src,
                             where=pts[k][1])
        if times[-1] > MAX_DURATION_S:
            k = int(np.argmax(times > MAX_DURATION_S))
            raise InputError(f"the track lasts {times[-1] / 3600:.4g} h; mjroll runs traces up "
                             f"to {MAX_DURATION_S:g} s ({MAX_DURATION_S / 3600:.1f} h): split "
                             "the track", source=src, where=pts[k][1])
        from mjroll.road.route import MAX_SPEED_MPS

        jump = np.hypot(np.diff(east), np.diff(north))
        dt = np.diff(times)
        bad = np.flatnonzero(jump > MAX_SPEED_MPS * dt + GPS_JUMP_SLACK_M)
        if bad.size:
            k = int(bad[0]) + 1
            raise InputError(f"the fix is {jump[k - 1] / 1000:.4g} km from the previous one "
                             f"{dt[k - 1]:g} s later, faster than "
                             f"{MAX_SPEED_MPS * 3.6:g} km/h: a gap in the log or a GPS "
                             "glitch (split the track there)", source=src, where=pts[k][1])
    # path points: drop fixes within min_spacing of the last kept one
    keep = [0]
    for k in range(1, east.size):
        j = keep[-1]
        if math.hypot(east[k] - east[j], north[k] - north[j]) >= min_spacing_m:
            keep.append(k)
    keep = np.array(keep)
    if keep.size < 4:
        raise InputError(f"the track moves less than {4 * min_spacing_m:g} m: no route",
                         source=src)
    px, py = east[keep], north[keep]
    chord = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(px), np.diff(py)))))
    from mjroll.road.route import MAX_GRADE, MAX_ROUTE_LENGTH_M

    if chord[-1] > MAX_ROUTE_LENGTH_M:
        k = int(keep[np.argmax(chord > MAX_ROUTE_LENGTH_M)])
        raise InputError(f"the track is {chord[-1] / 1000:.4g} km long; mjroll drives routes up "
                         f"to {MAX_ROUTE_LENGTH_M / 1000:g} km: split the track", source=src,
                         where=pts[k][1])
    p = chord
    for _ in range(2):
        sx, sy = _smooth(p, px, lambda_xy_m), _smooth(p, py, lambda_xy_m)
        fine = np.linspace(p[0], p[-1], max(50, int((p[-1] - p[0]) / 0.25)))
        fx, fy = sx(fine), sy(fine)
        arc = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(fx), np.diff(fy)))))
        p = np.interp(p, fine, arc)       # each fix's arc length on the smoothed curve
        sx, sy = _smooth(p, px, lambda_xy_m), _smooth(p, py, lambda_xy_m)
    length = float(p[-1])
    n = int(math.floor(length / ds_m)) + 1
    s = ds_m * np.arange(n)
    dxs, dys = sx.derivative()(s), sy.derivative()(s)
    heading = np.unwrap(np.arctan2(dys, dxs))
    grade = np.zeros(n)
    if has_ele:
        sz = _smooth(p, ele[keep], lambda_z_m)
        grade = sz.derivative()(s)
        zc = sz(s)
    route = Route.from_heading(name or path.stem, heading, ds_m=ds_m, grade=grade,
                               x0_m=float(sx(0.0)), y0_m=float(sy(0.0)),
                               elevation0_m=float(zc[0]) if has_ele else 0.0, source=src,
                               rows=(p, [pts[k][1] for k in keep]), untimed_at=untimed)
    steep = float(np.max(np.abs(grade))) if has_ele else 0.0
    if steep > MAX_GRADE:
        # name the fix that stands out most from the smoothed heights near the steepest grade
        i = int(np.argmax(np.abs(grade)))
        near = np.flatnonzero(np.abs(p - i * ds_m) <= lambda_z_m)
        j = int(near[np.argmax(np.abs(ele[keep][near] - sz(p[near])))])
        raise InputError(f"<ele> {ele[keep][j]:g} m gives the heights (smoothed over "
                         f"{lambda_z_m:g} m) a grade of {100 * grade[i]:+.4g} % at s = "
                         f"{i * ds_m:.0f} m, beyond {100 * MAX_GRADE:g} %: a spike or a jump "
                         "in the logger's heights", source=src, where=pts[keep[j]][1])
    # the smoothed curve's own positions (the heading's integral drifts from them by the
    # small departure of the spline parameter from arc length)
    route = replace(route, x_m=sx(s), y_m=sy(s))
    if has_ele:
        route = replace(route, z_m=zc - zc[0])
    if times is None:
        return route
    # speed: every fix's arc length over time (stationary fixes included)
    s_fix = np.interp(np.arange(east.size), keep, p)
    s_fix = np.maximum.accumulate(s_fix)
    t_uni, idx = np.unique(times, return_index=True)
    s_uni = s_fix[idx]
    if t_uni.size < 4:
        raise InputError("fewer than 4 distinct time stamps: no speed trace", source=src)
    tt = np.arange(0.0, t_uni[-1] + 1e-9, 1.0)
    if tt[-1] < t_uni[-1]:
        tt = np.append(tt, t_uni[-1])
    v, stands = smooth_speed(t_uni, s_uni, tt, tau_s)
    v = np.clip(v, 0.0, None)
    v[v < STANDSTILL_MPS] = 0.0
    if stands[0]:
        v[0] = 0.0
    if stands[1]:
        v[-1] = 0.0
    cyc = Cycle(f"{route.name} (GPS)", tt, v, source=f"GPS time stamps of {src}")
    # the route's speed by distance (for statistics and the grip check by distance)
    d = cyc.distance_at(tt)
    dd, first = np.unique(d, return_index=True)
    v_by_s = np.interp(s, dd, v[first])
    return replace(route, speed_mps=v_by_s, cycle=cyc)
