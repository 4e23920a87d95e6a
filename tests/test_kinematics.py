"""Kinematics of the MuJoCo SUV against an independent loop-closure solution, wheel rates."""

import math

import mujoco
import numpy as np
import pytest

from mjroll.errors import InputError
from mjroll.multibody import hardpoints as hp
from mjroll.multibody.kinematics import parallel_travel
from mjroll.multibody.linkage import CornerLinkage
from mjroll.multibody.model import Alignment, corner_alignment, load_model
from mjroll.multibody.contact import flat_road_contact

ALIGN = Alignment.from_deg(toe_front_deg=0.3, camber_front_deg=-1.0, toe_rear_deg=0.15,
                            camber_rear_deg=-1.5)


@pytest.fixture(scope="module")
def sweep():
    return parallel_travel(ALIGN, travel_m=0.08, step_m=0.005)


def test_mujoco_matches_independent_loop_closure(sweep):
    """Toe and camber of MuJoCo's linkage agree with a Newton solution of the loop-closure
    equations from the same hardpoints within 0.01 deg over +-80 mm (wheel centre 0.05 mm)."""
    zs = sweep["travel_m"]
    worst_deg = 0.0
    for c in hp.CORNERS:
        toe, camber = corner_alignment(ALIGN, c)
        ref = CornerLinkage(c, toe, camber)
        q = sweep["corners"][c]
        for i, z in enumerate(zs):
            s = ref.state(float(z))
            worst_deg = max(worst_deg, abs(math.degrees(q["toe_rad"][i] - s["toe_rad"])),
                            abs(math.degrees(q["camber_rad"][i] - s["camber_rad"])))
            assert abs(q["wc_x_m"][i] - s["wc_x"]) < 5e-5
            assert abs(q["wc_y_m"][i] - s["wc_y"]) < 5e-5
            assert abs(q["spring_length_m"][i] - s["spring_length_m"]) < 5e-5
    assert worst_deg < 0.01
    # the curves are not trivial: the linkage really steers and cambers the wheel
    fl = sweep["corners"]["FL"]
    assert np.ptp(np.degrees(fl["camber_rad"])) > 0.5
    assert np.ptp(np.degrees(sweep["corners"]["RL"]["toe_rad"])) > 0.2


def test_static_alignment_holds_at_ride_height(sweep):
    for c in hp.CORNERS:
        toe, camber = corner_alignment(ALIGN, c)
        r = sweep["ride"][c]
        assert abs(math.degrees(r["toe_rad"] - toe)) < 0.01
        assert abs(math.degrees(r["camber_rad"] - camber)) < 0.01


def test_left_right_mirror(sweep):
    for a, b in (("FL", "FR"), ("RL", "RR")):
        qa, qb = sweep["corners"][a], sweep["corners"][b]
        for k in ("toe_rad", "camber_rad", "half_track_change_m", "wc_x_shift_m",
                  "wheel_force_N"):
            assert np.allclose(qa[k], qb[k], atol=1e-9, rtol=1e-7), k


def test_wheel_rate_and_ride_load_from_static_balance():
    """The wheel rate (static contact force over deflection, body fixed, +-10 mm) is the
    paper's Table 2 value within 3 %; at ride height the wheel holds its static load."""
    s = parallel_travel(travel_m=0.01, step_m=0.005)  # poses at -10, -5, 0, +5, +10 mm
    assert np.allclose(s["travel_m"], [-0.01, -0.005, 0.0, 0.005, 0.01])
    for c in hp.CORNERS:
        f = s["corners"][c]["wheel_force_N"]
        rate = (f[-1] - f[0]) / 0.02
        assert rate == pytest.approx(hp.WHEEL_RATE_NPM[hp.axle_of(c)], rel=0.03)
        assert f[2] == pytest.approx(hp.static_wheel_load_N(c), rel=0.005)


def test_wheel_damping_at_ride_height(sweep):
    """Damper force at the contact point over wheel speed, at ride height: paper Table 2
    (4 500 / 3 500 N s/m) within 3 %, through the dampers' motion ratio."""
    for c in hp.CORNERS:
        want = hp.WHEEL_DAMPING_NSPM[hp.axle_of(c)]
        assert sweep["ride"][c]["wheel_damping_Nspm"] == pytest.approx(want, rel=0.03)


def _settled_centre_z(model, data, info, forces):
    """Push each wheel up at its contact point with a constant vertical force (body fixed),
    simulate to rest, return the wheel-centre heights."""
    mujoco.mj_resetData(model, data)
    mujoco.mj_forward(model, data)
    for _ in range(2500):
        mujoco.mj_step1(model, data)
        for c in hp.CORNERS:
            b = info.wheel_body[c]
            cen = data.site_xpos[info.wheel_centre_site[c]]
            m = data.xmat[b]
            g = flat_road_contact(*cen, m[1], m[4], m[7], road_z_m=0.0)
            r = np.array([g.px, g.py, g.pz]) - data.xipos[b]
            f = np.array([0.0, 0.0, forces[c]])
            data.xfrc_applied[b] = np.concatenate([f, np.cross(r, f)])
        mujoco.mj_step2(model, data)
    assert np.max(np.abs(data.qvel)) < 1e-4
    return {c: float(data.site_xpos[info.wheel_centre_site[c]][2]) for c in hp.CORNERS}


def test_wheel_rate_measured_by_simulation():
    """Same wheel rate measured dynamically: MuJoCo's soft constraints, springs and gravity,
    constant contact forces for about +-10 mm, settled to rest."""
    model, info = load_model(fixed_body=True)
    data = mujoco.MjData(model)
    z = {}
    for sign in (-1.0, 1.0):
        f = {c: hp.static_wheel_load_N(c) + sign * 0.01 * hp.WHEEL_RATE_NPM[hp.axle_of(c)]
             for c in hp.CORNERS}
        z[sign] = (_settled_centre_z(model, data, info, f), f)
    for c in hp.CORNERS:
        dz = z[1.0][0][c] - z[-1.0][0][c]
        assert 0.015 < dz < 0.025  # about +-10 mm
        rate = (z[1.0][1][c] - z[-1.0][1][c]) / dz
        assert rate == pytest.approx(hp.WHEEL_RATE_NPM[hp.axle_of(c)], rel=0.03)


def test_ride_height_geometry_of_a_production_suv():
    """Issue 12's geometry: every kinematic ride-height figure of the design car (no static
    alignment) in its sourced range (mjroll.multibody.published), and the rear camber
    monotonic over +-80 mm."""
    from mjroll.multibody import published

    sweep = parallel_travel(travel_m=0.08, step_m=0.01)
    rep = {"kinematics": {}}
    for axle, c in (("front", "FL"), ("rear", "RL")):
        r = sweep["ride"][c]
        rep["kinematics"][axle] = {
            "caster_deg": math.degrees(r["caster_rad"]), "kingpin_deg": math.degrees(
                r["kingpin_rad"]), "trail_mm": r["trail_m"] * 1e3,
            "scrub_radius_mm": r["scrub_radius_m"] * 1e3,
            "roll_centre_height_mm": r["roll_centre_height_m"] * 1e3,
            "side_view_swing_arm_mm": r["side_view_swing_arm_m"] * 1e3,
            "bump_steer_deg_per_m": math.degrees(r["bump_steer_rad_per_m"]),
            "anti_dive_pct": 100 * r["anti_brake"], "anti_lift_brake_pct": 100 * r["anti_brake"],
            "anti_lift_traction_pct": 100 * r["anti_drive"],
            "camber_monotonic_in_travel": bool(np.all(np.diff(
                sweep["corners"][c]["camber_rad"]) < 0))}
    checked = [x for x in published.check(rep) if x["section"] == "kinematics"]
    assert len(checked) == 14
    for x in checked:
        assert x["inside"], x
    # both axles gain negative camber in bump and positive in rebound over +-80 mm, the
    # front (a strut) without the reversal near full bump
    for c, bump in (("FL", -0.3), ("RL", -1.0)):
        cam = np.degrees(sweep["corners"][c]["camber_rad"])
        assert np.all(np.diff(cam) < 0), c
        assert cam[0] > 0.5 and cam[-1] < bump, (c, cam[0], cam[-1])
    # the anti-dive from the side-view force angle: 65 % of tan(theta)/(h/L)
    r = sweep["ride"]["FL"]
    assert r["anti_brake"] == pytest.approx(0.65 * r["anti_brake_geometric"])
    assert 0.90 < sweep["ride"]["FL"]["motion_ratio"] < 1.0


def test_travel_limits_are_input_errors():
    with pytest.raises(InputError, match="travel"):
        parallel_travel(travel_m=0.5)
    with pytest.raises(InputError):
        parallel_travel(travel_m=0.0)
