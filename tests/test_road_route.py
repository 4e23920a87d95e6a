"""Routes: geometry against closed forms (circle, clothoid by Fresnel integrals, vertical
curves), the per-step lookup against the route and a numerical gradient, speed profiles,
the grip check, and the route CSV's bad input."""

import math

import numpy as np
import pytest
from scipy.special import fresnel

from mjroll.errors import InputError
from mjroll.road.lookup import RoadLookup, road_query
from mjroll.road.roughness import TrackProfiles, iso8608_profiles
from mjroll.road.route import (Route, check_grip, cycle_from_speed, read_route_csv,
                               route_cycle, route_from_rows, speed_profile)


def test_full_circle_closes():
    R = 50.0
    L = 2 * math.pi * R
    r = Route.from_curvature("c", np.full(629, 1 / R), ds_m=L / 628)
    x, y = r.xy_at(L)
    assert math.hypot(x, y) < 1e-6
    s = np.linspace(0, L, 7)
    x, y = r.xy_at(s)
    assert np.allclose(np.hypot(x, y - R), R, atol=1e-6)
    assert r.heading_at(L) == pytest.approx(2 * math.pi, abs=1e-9)


def test_clothoid_matches_fresnel_integrals():
    """kappa = s / A^2 from rest: x = A sqrt(pi) C(s / (A sqrt(pi))), y likewise with S."""
    A = 120.0
    L = 200.0
    s = np.arange(0.0, L + 0.25, 0.5)
    r = Route.from_curvature("k", s / A ** 2, ds_m=0.5)
    t = s / (A * math.sqrt(math.pi))
    S, C = fresnel(t)
    xe, ye = A * math.sqrt(math.pi) * C, A * math.sqrt(math.pi) * S
    assert np.max(np.hypot(r.x_m - xe, r.y_m - ye)) < 1e-6
    # between stations too
    q = np.array([10.3, 77.77, 150.01, 199.9])
    S, C = fresnel(q / (A * math.sqrt(math.pi)))
    x, y = r.xy_at(q)
    assert np.max(np.hypot(x - A * math.sqrt(math.pi) * C, y - A * math.sqrt(math.pi) * S)) < 1e-5


def test_vertical_curve_and_elevation_input():
    # grade 0 -> 6 % over 200 m: a parabola z = 0.06 s^2 / 400
    r = route_from_rows("v", [0, 100, 300, 400], grade=[0, 0, 0.06, 0.06])
    for s in (50.0, 150.25, 299.9, 350.0):
        u = min(max(s - 100.0, 0.0), 200.0)
        expect = 0.06 * u * u / 400.0 + (0.06 * (s - 300.0) if s > 300 else 0.0)
        assert r.centre_z_at(s) == pytest.approx(expect, abs=1e-9)
    # an elevation profile: grade continuous (PCHIP), heights through the points
    e = route_from_rows("e", [0, 100, 200, 300], elevation_m=[200, 203, 203, 199])
    assert e.elevation_at(np.array([0.0, 100.0, 200.0, 300.0])) == pytest.approx(
        [200, 203, 203, 199], abs=1e-6)
    assert np.max(np.abs(np.diff(e.grade))) < 2e-3
    assert e.z_m[0] == 0.0 and e.elevation0_m == 200.0


def _test_route(surface=None):
    r = route_from_rows("t", [0, 100, 150, 400, 450, 600],
                        curvature_1pm=[0, 0, 0.01, 0.01, 0, 0],
                        grade=[0, 0.02, 0.05, 0.05, 0.0, 0],
                        bank=[0.025, 0.025, -0.06, -0.06, 0.025, 0.025])
    return r if surface is None else r.with_surface(surface)


@pytest.mark.parametrize("l", [0.0, 0.8, -0.8, 1.7])
def test_lookup_reproduces_the_route(l):
    r = _test_route()
    lk = RoadLookup(r)
    s = np.linspace(-5.0, 605.0, 1501)
    x, y, z = r.position_at(s, l)
    zq, nx, ny, nz, sq, lq = lk.query_many(x, y, -5.0)
    assert np.max(np.abs(sq - s)) < 5e-5
    assert np.max(np.abs(lq - l)) < 1e-5
    assert np.max(np.abs(zq - z)) < 5e-6
    assert np.allclose(nx * nx + ny * ny + nz * nz, 1.0)


def test_lookup_normal_is_the_surface_gradient():
    """The normal against central differences of the lookup's own height in world x, y, on a
    banked, sloped curve with a smooth two-track surface (point follower)."""
    s = np.arange(-20.0, 620.0, 0.05)
    z = np.column_stack((0.01 * np.sin(2 * np.pi * s / 7.0), 0.012 * np.cos(2 * np.pi * s / 9.0)))
    lk = RoadLookup(_test_route(TrackProfiles(-20.0, 0.05, (-0.8, 0.8), z)), envelope="point")
    h = 0.01   # the mapping may step by a few micrometres at a station
    worst = 0.0
    for sv in (30.0, 120.0, 260.0, 430.0):
        for lv in (-0.5, 0.0, 0.6):
            x, y, _ = lk.route.position_at(sv, lv)
            zc, nx, ny, nz, _, _ = lk.query(x, y, sv)
            gx = (lk.query(x + h, y, sv)[0] - lk.query(x - h, y, sv)[0]) / (2 * h)
            gy = (lk.query(x, y + h, sv)[0] - lk.query(x, y - h, sv)[0]) / (2 * h)
            n = np.array([-gx, -gy, 1.0]) / math.sqrt(1 + gx * gx + gy * gy)
            worst = max(worst, float(np.max(np.abs(n - [nx, ny, nz]))))
    assert worst < 5e-4   # the point follower's slope is the central difference of the grid


def test_lookup_height_gradient_is_the_derivative_of_its_height():
    """road_query's (gx, gy) against central differences of its own height on a banked,
    sloped curve with class C roughness seen through the tandem cam (whose slope, which
    tilts the normal, is not the derivative of its height); off the stations' boundaries
    the height is bilinear, so the difference is round-off and the tiny circle error."""
    srf = iso8608_profiles("C", 640.0, seed=3, s0_m=-20.0)
    lk = RoadLookup(_test_route(srf), contact_length_m=0.2)
    h = 1e-4
    worst = tilt = 0.0
    for sv in (30.013, 120.021, 260.037, 430.041):
        for lv in (-0.5, 0.1, 0.6):
            x, y, _ = lk.route.position_at(sv, lv)
            r = road_query(lk.G, lk.E, x, y, sv)
            gx = (lk.query(x + h, y, sv)[0] - lk.query(x - h, y, sv)[0]) / (2 * h)
            gy = (lk.query(x, y + h, sv)[0] - lk.query(x, y - h, sv)[0]) / (2 * h)
            worst = max(worst, abs(r[6] - gx), abs(r[7] - gy))
            tilt = max(tilt, abs(-r[1] / r[3] - r[6]))   # the normal's own slope differs
    assert worst < 2e-5
    assert tilt > 1e-3


def test_lookup_height_on_a_rough_road_is_bilinear():
    srf = iso8608_profiles("C", 640.0, seed=2, s0_m=-20.0)
    r = _test_route(srf)
    lk = RoadLookup(r, envelope="point")
    for sv, lv in ((10.0, 0.3), (222.22, -0.8), (333.3, 0.8), (500.0, 1.2)):
        x, y, z = r.position_at(sv, lv)
        assert lk.query(x, y, sv)[0] == pytest.approx(z, abs=2e-6)


def test_lookup_serves_the_enveloped_surface():
    """The lookup's roughness is the enveloped profile (tandem cam, 0.2 m contact), which
    keeps the long waves and takes out about half of the power at 3-8 cycles/m."""
    from mjroll.road.roughness import effective_profiles, profile_psd

    srf = iso8608_profiles("D", 640.0, seed=2, s0_m=-20.0)
    smooth = _test_route()
    r = smooth.with_surface(srf)
    hgt, _ = effective_profiles(srf, 0.2, "tandem")
    eff = TrackProfiles(srf.s0_m, srf.ds_m, srf.v_m, hgt)
    s = np.linspace(100, 110, 401)
    x, y, _ = r.position_at(s, 0.5)
    got = RoadLookup(r, contact_length_m=0.2).query_many(x, y, 100.0)[0]
    base = RoadLookup(smooth).query_many(x, y, 100.0)[0]
    assert np.max(np.abs(got - base - eff.height_at(s, 0.5))) < 1e-6
    n, g_raw = profile_psd(srf.z_m[:, 1], srf.ds_m)
    _, g_eff = profile_psd(hgt[:, 1], srf.ds_m)
    band = (n > 3.0) & (n < 8.0)
    assert np.sum(g_eff[band]) < 0.6 * np.sum(g_raw[band])
    long = (n > 0.02) & (n < 0.2)
    assert np.sum(g_eff[long]) == pytest.approx(np.sum(g_raw[long]), rel=0.02)


def test_lookup_frame_and_contact_cursors():
    r = _test_route()
    lk = RoadLookup(r)
    for sv in (0.0, 123.4, 300.0, 599.9, 650.0, -3.0):
        x, y, th, k = lk.frame(sv)
        xe, ye = r.xy_at(sv)
        assert (x, y) == pytest.approx((xe, ye), abs=1e-6)
        assert th == pytest.approx(r.heading_at(sv), abs=1e-9)
        assert k == pytest.approx(r.curvature_at(sv), abs=1e-12)
    x, y, _ = r.position_at(200.0, 0.7)
    lk.reset(199.0)
    z, nx, ny, nz = lk.contact(2, x, y)
    assert lk._s[2] == pytest.approx(200.0, abs=1e-5) and lk._s[0] == 199.0
    assert z == pytest.approx(r.position_at(200.0, 0.7)[2], abs=1e-6)


def test_lookup_compiles_with_numba_and_agrees():
    numba = pytest.importorskip("numba")
    srf = iso8608_profiles("C", 640.0, seed=2, s0_m=-20.0)
    lk = RoadLookup(_test_route(srf))
    G, E = lk.arrays()
    q = numba.njit(road_query)
    for sv, lv in ((10.0, 0.3), (222.22, -0.8), (610.0, 0.1)):
        x, y, _ = lk.route.position_at(sv, lv)
        assert q(G, E, x, y, sv) == pytest.approx(road_query(lk.G, lk.E, x, y, sv), abs=1e-12)


# --- speed --------------------------------------------------------------------------------
def test_speed_profile_closed_forms():
    r = route_from_rows("arc", [0, 1000, 1001, 3000, 3001, 4000],
                        curvature_1pm=[0, 0, 0.01, 0.01, 0, 0])
    v = speed_profile(r, 100 / 3.6, a_lat_mps2=2.0, a_accel_mps2=1.0, a_decel_mps2=1.5)
    s = r.s_m
    # comfort speed on the arc: sqrt(a_lat R); from rest: v^2 = 2 a s; to rest: 2 a_dec (L - s)
    assert v[(s > 1400) & (s < 2600)] == pytest.approx(math.sqrt(2.0 * 100.0), rel=1e-9)
    assert v[s == 100.0][0] == pytest.approx(math.sqrt(2 * 1.0 * 100.0), rel=1e-9)
    assert v[s == 3900.0][0] == pytest.approx(math.sqrt(2 * 1.5 * 100.0), rel=1e-9)
    assert v.max() == pytest.approx(100 / 3.6)
    c = cycle_from_speed(r, v)
    assert c.distance_m == pytest.approx(r.length_m, rel=1e-9)
    # from rest with constant acceleration: t = sqrt(2 s / a) (exact for the trace)
    i = int(100.0 / r.ds_m)
    assert c.time_s[i] == pytest.approx(math.sqrt(2 * 100.0 / 1.0), rel=1e-9)


def test_route_cycle_precedence_and_length_check():
    r = route_from_rows("r", [0, 2000], curvature_1pm=[0, 0], speed_mps=[10.0, 10.0])
    assert route_cycle(r).distance_m == pytest.approx(2000.0)
    assert route_cycle(r, speed_limit_kmh=50).stats().max_speed_kmh == pytest.approx(50.0)
    with pytest.raises(InputError, match="covers 11013 m, the route only 2000 m"):
        route_cycle(r, "nedc")
    bare = route_from_rows("b", [0, 100], curvature_1pm=[0, 0])
    with pytest.raises(InputError, match="no speed for the route"):
        route_cycle(bare)
    stop = route_from_rows("s", [0, 10, 20, 30], curvature_1pm=[0] * 4, speed_mps=[5, 0, 0, 5])
    with pytest.raises(InputError, match="never gets past"):
        cycle_from_speed(stop, stop.speed_mps)


def test_grip_check_names_place_and_margin(tmp_path):
    f = tmp_path / "tight.csv"
    f.write_text("distance_m,curvature_1pm\n0,0\n1000,0\n1010,0.02\n1060,0.02\n1070,0\n"
                 "3000,0\n")
    r = read_route_csv(f)
    # the driver's profile at 12.5 m/s^2 lateral: 90 km/h on the 50 m radius, against mu g
    # = 8.83 m/s^2: 42 % beyond the grip; worst at the arc's end (line 5), where the driver
    # also accelerates again at 1 m/s^2: mu = hypot(12.5, 1) / 9.81 = 1.28
    with pytest.raises(InputError) as exc:
        check_grip(r, route_cycle(r, speed_limit_kmh=300, a_lat_mps2=12.5), mu=0.9)
    msg = str(exc.value)
    assert msg.startswith(str(f)) and "line 5, s = 1060.0 m" in msg and "radius 50 m" in msg
    assert "90.0 km/h" in msg and "needs mu 1.28" in msg and "the tyres hold 0.90" in msg
    assert "+42%" in msg
    ok = check_grip(r, route_cycle(r, speed_limit_kmh=300, a_lat_mps2=2.0), mu=0.9)
    # braking into the arc at 1.5 m/s^2 while turning at up to 2 m/s^2
    assert ok.ok and ok.max_mu_required == pytest.approx(math.hypot(2.0, 1.5) / 9.81, rel=0.05)


def test_grip_demand_on_a_banked_curve():
    """A curve banked for its speed (tan phi = v^2 / (g R), towards the inside) needs no side
    friction: mu_req is only the longitudinal part."""
    R, v = 100.0, 20.0
    bank = -v * v / (9.81 * R)
    r = route_from_rows("b", [0, 5000], curvature_1pm=[1 / R, 1 / R], bank=[bank, bank])
    from mjroll.cycles import Cycle
    c = Cycle("steady", np.array([0.0, 200.0]), np.array([v, v]))
    assert check_grip(r, c).max_mu_required == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("text,where,what", [
    ("distance_m,curvature_1pm\n0,0\n10,x\n", "line 3", "'x' is not a number"),
    ("distance_m,curvature\n0,0\n", "line 1", "unknown column 'curvature'"),
    ("distance_m,grade_pct,elevation_m\n0,0,0\n", "line 1", "both grade_pct and elevation_m"),
    ("distance_m,curvature_1pm\n0,0\n10,0\n5,0\n", "line 4", "distances must increase"),
    ("distance_m,curvature_1pm\n0,0\n10,0.5\n", "line 3", "tighter than a car can turn"),
    ("distance_m,grade_pct\n0,0\n10,55\n", "line 3", "beyond 40 %"),
    ("distance_m,curvature_1pm\n0,0\n10,nan\n", "line 3", "is NaN"),
    ("distance_m,curvature_1pm\n0,0\n10\n", "line 3", "1 cells, the header has 2"),
    ("distance_m,speed_kmh,speed_mps\n0,0,0\n", "line 1", "more than one speed column"),
    ("distance_m,curvature_1pm,speed_kmh\n0,0,10\n10,0,-5\n", "line 3", "negative speed"),
    ("distance_m\n0\n10\n", "line 1", "nothing describes the road"),
    ("# only a comment\n", None, "no header line"),
])
def test_route_csv_errors(tmp_path, text, where, what):
    f = tmp_path / "route.csv"
    f.write_text(text)
    with pytest.raises(InputError) as exc:
        read_route_csv(f)
    msg = str(exc.value)
    assert msg.startswith(str(f)) and what in msg and "\n" not in msg
    if where:
        assert where in msg


def test_route_csv_reads_units_and_offsets(tmp_path):
    f = tmp_path / "r.csv"
    f.write_text("# comment\ndistance_m,curvature_1pm,grade_pct,bank_pct,speed_kmh\n"
                 "1000,0,0,2,36\n1100,0.004,4,-3,72\n1200,0,4,2,72\n")
    r = read_route_csv(f)
    assert r.length_m == 200.0
    assert r.grade_at(100.0) == pytest.approx(0.04)
    assert r.bank_at(50.0) == pytest.approx(-0.005)
    assert r.speed_at(0.0) == pytest.approx(10.0)
    assert r.row_at(150.0) == "line 4"
    st = r.stats()
    assert st.min_radius_m == pytest.approx(250.0) and st.min_radius_at_m == pytest.approx(100.0)
    assert st.elevation_gain_m == pytest.approx(0.02 * 100 + 0.04 * 100, rel=1e-9)
