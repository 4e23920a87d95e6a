"""The road under a wheel, per simulation step: height and unit normal at a world point.

This is what the multibody run calls in its hot path (about 1000 times per simulated second
per wheel), so it is built for cheap scalar queries:

* Everything is precomputed once per run by :class:`RoadLookup`: the route's stations and
  the roughness already enveloped for the tyre's contact length (effective height and
  slope, :mod:`mjroll.road.roughness`), in two flat tables with O(1) indexing (uniform
  grids, ``i = int(s / ds)``).
* :func:`road_query` is one plain function over those tables, written so that it runs as
  plain Python on lists (the fast interpreted form: list indexing returns Python floats) and
  compiles unchanged with numba on float64 arrays (``RoadLookup.arrays()``): one source for
  both.

Geometry of a query at world ``(x, y)`` with a distance hint ``s_hint`` (the wheel's last
distance; the hint only picks the first station tried):

1. Projection on the centre line. From station ``i`` (position ``p_i``, heading
   ``theta_i``, and ``kappa`` the mean curvature of the interval to the next station, so
   that the circle's heading meets the next station's) the point's offsets along and across the tangent are
   ``a``, ``c``; on the station's osculating circle the foot of the perpendicular is at
   ``ds = q (1 - (q kappa)^2 / 3)``, ``q = a / (1 - kappa c)`` (the series of
   ``atan(a kappa / (1 - kappa c)) / kappa``), and the lateral offset is ``l = c - kappa
   a^2 / (2 (1 - kappa c))``. If ``ds`` falls outside the interval the next station is tried
   (at most four moves: a wheel moves centimetres per step).
2. Height ``z = z_c(s) + b(s) l + r_e(s, l)``: centre line (quadratic between stations),
   bank (linear), effective roughness (bilinear in ``s`` and ``l`` between the tracks, held
   beyond the border tracks).
3. Normal: with ``z_s = g + b' l + r_e,s`` (the effective slope of the enveloping filter)
   and ``z_l = b + r_e,l``, the surface's horizontal gradient in the world frame is
   ``grad z = z_s / (1 - kappa l) t + z_l n`` (``t``, ``n`` the centre line's tangent and
   left normal at the foot), and the unit normal ``(-grad z, 1) / |(-grad z, 1)|``.

The tyre element takes the plane through ``(x, y, z)`` with this normal as the
road under the wheel: query at the wheel centre's ``(x, y)``; the contact point lies within
centimetres of it, where the enveloped surface is planar to well within the tyre's
deflection.
"""

from __future__ import annotations

import math

import numpy as np

from mjroll.road.roughness import effective_profiles

#: Values per station (row) in the geometry table: x, y, cos theta, sin theta, the interval's
#: mean curvature, z, grade, bank, the station's curvature; the header row holds (stations,
#: 0, ds, 1/ds, length, 0, 0, 0, 0).
#: The surface table's header row: (stations, tracks, s0, ds, 1/ds, v0, dv, 1/dv); its rows
#: hold (effective height, effective slope) per track, tracks in increasing v.
HEADER = 8


def _as_array(rows) -> np.ndarray:
    width = max(len(r) for r in rows)
    out = np.zeros((len(rows), width))
    for i, r in enumerate(rows):
        out[i, :len(r)] = r
    return out


def road_query(G, E, x, y, s_hint):
    """Road height, unit normal and height gradient at world ``(x, y)`` (module docstring).

    ``G``, ``E``: the geometry and surface tables of :class:`RoadLookup`, row 0 a header, one
    row per station after it (lists of tuples for plain Python, 2-D float64 arrays for
    numba). Returns ``(z, nx, ny, nz, s, l, gx, gy)``: road height [m], unit normal (world),
    route distance and lateral offset (left +) of the point [m], and the horizontal gradient
    of the road *height* ``(dz/dx, dz/dy)`` [m/m].

    The normal comes from the effective slope of the enveloping filter, the gradient from
    the effective height itself (``grad z . v`` is the rate at which the road under a wheel
    moving at ``v`` rises, what the tyre's vertical damping needs); on a smooth route the
    two agree, on a rough one the tandem cam's slope is not the derivative of its height.
    """
    n, _, h, ih, _, _, _, _, _ = G[0]
    last = int(n) - 2
    i = int(s_hint * ih)
    if i < 0:
        i = 0
    elif i > last:
        i = last
    for it in range(5):
        px, py, c, sn, kap, zc, g0, b0, _ = G[1 + i]
        dx = x - px
        dy = y - py
        a = dx * c + dy * sn
        lat = dy * c - dx * sn
        den = 1.0 - kap * lat
        q = a / den
        qk = q * kap
        ds = q * (1.0 - qk * qk / 3.0)
        if it == 4:
            break
        if ds < -1e-9 and i > 0:
            j = i - 1 - int(-ds * ih)
            i = j if j > 0 else 0
        elif ds > h + 1e-9 and i < last:
            j = i + int(ds * ih)
            i = j if j < last else last
        else:
            break
    if ds < -1e-9 and i == 0:
        # before the start: straight on backwards with the start's heading, grade and bank
        s = a
        l = lat
        ct = c
        st = sn
        kap = 0.0
        grade = g0
        bank = b0
        zc += a * g0
        dbank = 0.0
    elif ds > h + 1e-9 and i == last:
        # beyond the end: straight on with the end's heading, grade and bank
        px, py, ct, st, _, zc, grade, bank, _ = G[2 + last]
        dx = x - px
        dy = y - py
        a = dx * ct + dy * st
        s = (last + 1) * h + a
        l = dy * ct - dx * st
        kap = 0.0
        zc += a * grade
        dbank = 0.0
    else:
        # on the route: the station's osculating circle
        s = i * h + ds
        l = lat - kap * a * a / (2.0 * den)
        dth = kap * ds
        ct = c - sn * dth - 0.5 * c * dth * dth
        st = sn + c * dth - 0.5 * sn * dth * dth
        nxt = G[2 + i]
        g1 = nxt[6]
        b1 = nxt[7]
        f = ds * ih
        grade = g0 + (g1 - g0) * f
        bank = b0 + (b1 - b0) * f
        zc += ds * (g0 + 0.5 * (g1 - g0) * f)
        dbank = (b1 - b0) * ih
    z = zc + bank * l
    zs = grade + dbank * l
    zl = bank
    zh = zs        # the s-derivative of the height (zs carries the filter's slope)
    hd = E[0]      # header: indexed, the rows of a many-track grid are wider than it
    ns = hd[0]
    nv = hd[1]
    if ns > 1.5:
        s0 = hd[2]
        ihs = hd[4]
        us = (s - s0) * ihs
        held = 0.0
        if us < 0.0:
            us = 0.0
            held = 1.0
        j = int(us)
        if j > ns - 2:
            j = int(ns) - 2
        fs = us - j
        if fs > 1.0:
            fs = 1.0
            held = 1.0
        row0 = E[1 + j]
        row1 = E[2 + j]
        if nv < 1.5:
            z += row0[0] + (row1[0] - row0[0]) * fs
            zs += row0[1] + (row1[1] - row0[1]) * fs
            zh += (1.0 - held) * (row1[0] - row0[0]) * ihs
        else:
            v0 = hd[5]
            ihv = hd[7]
            uv = (l - v0) * ihv
            k = 0
            fv = 0.0
            inside = 1.0
            if uv <= 0.0:
                inside = 0.0
            elif uv >= nv - 1.0:
                k = int(nv) - 2
                fv = 1.0
                inside = 0.0
            else:
                k = int(uv)
                fv = uv - k
            p = 2 * k
            h00 = row0[p]
            h01 = row0[p + 2]
            h10 = row1[p]
            h11 = row1[p + 2]
            e0 = h00 + (h01 - h00) * fv
            e1 = h10 + (h11 - h10) * fv
            z += e0 + (e1 - e0) * fs
            d0 = row0[p + 1] + (row0[p + 3] - row0[p + 1]) * fv
            d1 = row1[p + 1] + (row1[p + 3] - row1[p + 1]) * fv
            zs += d0 + (d1 - d0) * fs
            zh += (1.0 - held) * (e1 - e0) * ihs
            zl += inside * ((h01 - h00) + ((h11 - h10) - (h01 - h00)) * fs) * ihv
    rad = 1.0 / (1.0 - kap * l)
    gs = zs * rad
    gx = gs * ct - zl * st
    gy = gs * st + zl * ct
    inv = 1.0 / math.sqrt(1.0 + gx * gx + gy * gy)
    hs = zh * rad
    return (z, -gx * inv, -gy * inv, inv, s, l, hs * ct - zl * st, hs * st + zl * ct)


def route_frame(G, s_m):
    """The centre line of the geometry table ``G`` (:class:`RoadLookup`) at route distance
    ``s_m``: ``(x, y, heading_rad, curvature_1pm)`` (the clothoid between the stations,
    straight on beyond the ends). Plain Python on the list table, compiled unchanged on its
    array (a path follower inside a compiled step)."""
    n, _, h, ih, length, _, _, _, _ = G[0]
    last = int(n) - 2
    i = int(s_m * ih)
    i = 0 if i < 0 else (last if i > last else i)
    px, py, c, sn, _, _, _, _, k0 = G[1 + i]
    t = s_m - i * h
    if s_m < 0.0 or s_m > length:
        if s_m > length:
            px, py, c, sn, _, _, _, _, _ = G[2 + last]
            t = s_m - length
        return px + c * t, py + sn * t, math.atan2(sn, c), 0.0
    k1 = G[2 + i][8]
    th = math.atan2(sn, c) + k0 * t + (k1 - k0) * t * t / (2 * h)
    return (px + c * t - sn * k0 * t * t / 2.0, py + sn * t + c * k0 * t * t / 2.0,
            th, k0 + (k1 - k0) * t / h)


class RoadLookup:
    """The precomputed road of one run: tables for :func:`road_query` and per-wheel cursors.

    Parameters
    ----------
    route : :class:`~mjroll.road.route.Route` (with or without a surface).
    contact_length_m : the tyre's contact length 2a [m] for the enveloping filter (the static
        one of the run's tyre; ignored without a surface).
    envelope : ``"tandem"`` (Schmeitz-Pacejka tandem cam, default), ``"average"`` (moving
        average over the contact length) or ``"point"`` (no enveloping).
    wheels : number of per-wheel cursors (4: FL, FR, RL, RR).
    envelope_kw : extra parameters of the enveloping filter (``radius_m``, ``ellips_*``).

    Per step: :meth:`contact` (per-wheel cursor) or :func:`road_query` with :attr:`G`,
    :attr:`E` and the caller's own hint. Per control period: :meth:`frame` (centre line at a
    distance, for path following and preview) and :meth:`project`.
    """

    def __init__(self, route, contact_length_m: float = 0.2, envelope: str = "tandem",
                 wheels: int = 4, **envelope_kw):
        self.route = route
        self.contact_length_m = float(contact_length_m)
        self.envelope = envelope
        self.G = self._geometry_table(route)
        self.E = self._surface_table(route.surface, contact_length_m, envelope, envelope_kw)
        self._s = [0.0] * wheels

    @staticmethod
    def _geometry_table(route) -> list:
        h = route.ds_m
        k = route.curvature_1pm
        # the projection circle of each interval has the interval's mean curvature: its
        # heading then meets the next station's exactly (linear curvature, clothoids)
        k_mid = np.concatenate((0.5 * (k[:-1] + k[1:]), [0.0]))
        cols = np.column_stack((route.x_m, route.y_m, np.cos(route.heading_rad),
                                np.sin(route.heading_rad), k_mid, route.z_m,
                                route.grade, route.bank, k))
        head = (float(route.n), 0.0, h, 1.0 / h, float(route.length_m), 0.0, 0.0, 0.0, 0.0)
        return [head] + [tuple(r) for r in cols.tolist()]

    @staticmethod
    def _surface_table(surface, contact_length_m, envelope, kw) -> list:
        if surface is None:
            return [(0.0,) * HEADER]
        hgt, slope = effective_profiles(surface, contact_length_m, envelope, **kw)
        v = surface.v_m
        hv = float(v[1] - v[0]) if v.size > 1 else 1.0
        if v.size > 2 and np.ptp(np.diff(v)) > 1e-9 * hv:
            raise ValueError("lateral track offsets must be evenly spaced for the lookup")
        head = (float(surface.n), float(v.size), surface.s0_m, surface.ds_m, 1.0 / surface.ds_m,
                float(v[0]), hv, 1.0 / hv)
        inter = np.empty((surface.n, v.size, 2))
        inter[:, :, 0] = hgt
        inter[:, :, 1] = slope
        return [head] + [tuple(r) for r in inter.reshape(surface.n, -1).tolist()]

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The two tables as 2-D float64 arrays (rows padded to one width), for
        :func:`road_query` compiled by numba."""
        return _as_array(self.G), _as_array(self.E)

    def query(self, x: float, y: float, s_hint: float):
        """``(z, nx, ny, nz, s, l)`` at world ``(x, y)``: :func:`road_query` on the tables."""
        return road_query(self.G, self.E, x, y, s_hint)[:6]

    def contact(self, wheel: int, x: float, y: float):
        """Road height and unit normal ``(z, nx, ny, nz)`` under wheel ``wheel`` at world
        ``(x, y)``; the wheel's cursor (its last route distance) is the hint."""
        z, nx, ny, nz, s, _, _, _ = road_query(self.G, self.E, x, y, self._s[wheel])
        self._s[wheel] = s
        return z, nx, ny, nz

    def reset(self, s_m: float = 0.0) -> None:
        """Put every wheel cursor at route distance ``s_m`` (start of a run)."""
        self._s = [float(s_m)] * len(self._s)

    def project(self, x: float, y: float, s_hint: float) -> tuple[float, float]:
        """Route distance and lateral offset (left +) of world point ``(x, y)``."""
        r = road_query(self.G, self.E, x, y, s_hint)
        return r[4], r[5]

    def frame(self, s_m: float) -> tuple[float, float, float, float]:
        """Centre line at route distance ``s_m``: ``(x, y, heading_rad, curvature_1pm)``
        (for a path-following controller and its preview). Plain floats
        (:func:`route_frame`)."""
        return route_frame(self.G, s_m)

    def query_many(self, x, y, s_hint=0.0):
        """Vectorised convenience (not for the hot path): arrays ``(z, nx, ny, nz, s, l)`` for
        points ``(x[k], y[k])`` queried in order, each hinted by the previous distance."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        y = np.atleast_1d(np.asarray(y, dtype=float))
        out = np.empty((x.size, 6))
        s = float(s_hint)
        G, E = self.G, self.E
        for k in range(x.size):
            r = road_query(G, E, float(x[k]), float(y[k]), s)
            out[k] = r[:6]
            s = r[4]
        return tuple(out.T)
