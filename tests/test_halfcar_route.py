"""The half-car on a route's grade and roughness (issue 15): closed-form grade statics, the
harmonic response to a sinusoidal road against the system's frequency response, and the
refusal of curves."""

import math

import numpy as np
import pytest

from mjroll.cycles import Cycle
from mjroll.errors import InputError
from mjroll.halfcar import road_input_matrix, state_space
from mjroll.road.roughness import TrackProfiles
from mjroll.road.route import route_from_rows
from mjroll.run import run_cycle, run_route
from mjroll.vehicle import GRAVITY_MPS2, load_vehicle

VEH = load_vehicle(None)


def _cruise(v, t_end):
    return Cycle("c", np.array([0.0, 1.0, 1.0 + v / 1.0, t_end]), np.array([0.0, 0.0, v, v]))


def test_halfcar_on_a_grade_moves_load_to_the_rear_by_the_closed_form():
    g = 0.05
    cyc = _cruise(10.0, 40.0)
    flat = run_cycle(cyc, "halfcar", options={"route": route_from_rows("f", [0, 1000])})
    up = run_cycle(cyc, "halfcar", options={"route": route_from_rows("g", [0, 1000],
                                                                     grade=[g, g])})
    w0 = flat.timeseries[flat.timeseries.time_s > 30]
    w1 = up.timeseries[up.timeseries.time_s > 30]
    mg = VEH.mass_kg * GRAVITY_MPS2
    cos_g, sin_g = 1 / math.hypot(1, g), g / math.hypot(1, g)
    d_front = w1["fz_front_N"].mean() - w0["fz_front_N"].mean()
    total = (w1["fz_front_N"] + w1["fz_rear_N"]).mean()
    L = VEH.lf_m + VEH.lr_m
    assert total == pytest.approx(mg * cos_g, rel=1e-6)
    expect = -mg * VEH.cg_height_m * sin_g / L + mg * VEH.lr_m / L * (cos_g - 1)
    assert d_front == pytest.approx(expect, rel=1e-3)
    s = up.summary
    assert s["grade_potential_J"] == pytest.approx(mg * g * s["distance_m"], rel=1e-3)


def test_halfcar_on_a_sinusoidal_road_matches_the_frequency_response():
    """5 mm, 10 m waves (both tracks) at 15 m/s, point follower: the front axle load's
    amplitude once the transient has died is |k_f (U_f - z_f) + c_f j w (U_f - z_f)| from
    the state space's (j w I - A)^-1 B, an independent computation."""
    v, lam, amp = 15.0, 10.0, 0.005
    ds = 0.05
    s = np.arange(0.0, 1200.0 + ds, ds) - 10.0
    z = amp * np.sin(2 * math.pi * s / lam)
    srf = TrackProfiles(s0_m=-10.0, ds_m=ds, v_m=np.array([-0.8, 0.8]),
                        z_m=np.column_stack((z, z)), source="sine")
    rt = route_from_rows("sine", [0, 1150]).with_surface(srf)
    cyc = _cruise(v, 60.0)
    r = run_cycle(cyc, "halfcar", options={"route": rt, "envelope": "point", "rate_hz": 200})
    ts = r.timeseries
    w = ts[ts.time_s > 40]
    got = 0.5 * (w["fz_front_N"].max() - w["fz_front_N"].min())
    om = 2 * math.pi * v / lam
    A, _ = state_space(VEH)
    B = road_input_matrix(VEH)
    # the road under the front axle leads the rear one by the wheelbase
    L = VEH.lf_m + VEH.lr_m
    uf, ur = 1.0, np.exp(-1j * om * L / v)
    u = amp * np.array([0.0, uf, ur, 1j * om * uf, 1j * om * ur])
    X = np.linalg.solve(1j * om * np.eye(4) - A, B @ u)
    kf, cf = 2 * VEH.front.stiffness_N_per_m, 2 * VEH.front.damping_Ns_per_m
    rel = amp * uf - (X[0] - VEH.lf_m * X[1])
    expect = abs((kf + 1j * om * cf) * rel)
    assert got == pytest.approx(expect, rel=0.01)
    assert r.summary["suspension_damping_J"] > 0.0


def test_halfcar_refuses_curves():
    rt = route_from_rows("c", [0, 50, 100], curvature_1pm=[0, 0.01, 0.01])
    with pytest.raises(InputError, match="radius 100 m; the half-car has no lateral"):
        run_route(rt, "halfcar", cycle=_cruise(5.0, 12.0))
