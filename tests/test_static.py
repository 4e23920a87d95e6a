"""Static equilibrium of the free SUV on vertical tyre springs; loop closure under load;
the flat-road contact geometry."""

import math

import mujoco
import numpy as np
import pytest

from mjroll.multibody import hardpoints as hp
from mjroll.multibody.contact import (
    apply_vertical_tyre_springs,
    flat_road_contact,
    vertical_tyre_force_N,
    wrench_at_com,
)
from mjroll.multibody.model import (
    Alignment,
    corner_alignment,
    load_model,
    loop_closure_error_m,
    measure_alignment,
)

ALIGN = Alignment.from_deg(toe_front_deg=0.2, camber_front_deg=-1.0, toe_rear_deg=0.3,
                            camber_rear_deg=-1.5)


@pytest.fixture(scope="module")
def settled():
    """Dropped from 25 mm with 1 deg of roll and 0.5 deg of pitch, settled for 4 s."""
    model, info = load_model(ALIGN)
    data = mujoco.MjData(model)
    q = info.chassis_qpos_adr
    data.qpos[q + 2] += 0.025
    roll, pitch = math.radians(1.0) / 2, math.radians(0.5) / 2
    data.qpos[q + 3:q + 7] = [math.cos(roll) * math.cos(pitch), math.sin(roll) * math.cos(pitch),
                              math.cos(roll) * math.sin(pitch), -math.sin(roll) * math.sin(pitch)]
    mujoco.mj_forward(model, data)
    worst_gap = 0.0
    for _ in range(4000):
        mujoco.mj_step1(model, data)
        forces = apply_vertical_tyre_springs(model, data, info, damping_Nspm=1500.0)
        mujoco.mj_step2(model, data)
        worst_gap = max(worst_gap, loop_closure_error_m(model, data))
    return model, info, data, forces, worst_gap


def test_wheel_loads_equal_static_axle_loads(settled):
    model, info, data, forces, _ = settled
    assert np.max(np.abs(data.qvel)) < 1e-3  # at rest
    weight = hp.MASS_KG * hp.GRAVITY_MPS2
    assert sum(forces.values()) == pytest.approx(weight, rel=1e-3)
    front = hp.MASS_KG * hp.GRAVITY_MPS2 * hp.LR_M / hp.WHEELBASE_M  # 10 085 N
    rear = hp.MASS_KG * hp.GRAVITY_MPS2 * hp.LF_M / hp.WHEELBASE_M  # 8 907 N
    assert forces["FL"] + forces["FR"] == pytest.approx(front, rel=0.01)
    assert forces["RL"] + forces["RR"] == pytest.approx(rear, rel=0.01)
    for c in hp.CORNERS:
        assert forces[c] == pytest.approx(hp.static_wheel_load_N(c), rel=0.01)
    assert forces["FL"] == pytest.approx(forces["FR"], rel=0.005)
    assert forces["RL"] == pytest.approx(forces["RR"], rel=0.005)


def test_settles_at_design_ride_height_with_its_alignment(settled):
    """The springs' preloads put the static equilibrium at the design pose: CG height
    0.506 m within 2 mm, level, toe and camber within 0.02 deg of the static values."""
    model, info, data, _, _ = settled
    q = info.chassis_qpos_adr
    assert data.qpos[q + 2] == pytest.approx(hp.CG_HEIGHT_M, abs=0.002)
    quat = data.qpos[q + 3:q + 7]
    assert 2 * math.degrees(math.asin(min(1.0, np.linalg.norm(quat[1:])))) < 0.1
    for c, (toe, camber) in measure_alignment(data, info).items():
        want_toe, want_camber = corner_alignment(ALIGN, c)
        assert abs(math.degrees(toe - want_toe)) < 0.02
        assert abs(math.degrees(camber - want_camber)) < 0.02


def test_loop_closure_tight_during_drop_and_braking(settled):
    """Loop-closure gap below 0.1 mm while dropping, and under braking at 4 m/s^2 (beyond
    the 3.8 m/s^2 of US06), with the braking force at the contact patches."""
    model, info, data, _, worst_drop = settled
    assert worst_drop < 1e-4
    decel = 4.0
    worst = 0.0
    for _ in range(1500):
        mujoco.mj_step1(model, data)
        forces = apply_vertical_tyre_springs(model, data, info, damping_Nspm=1500.0)
        for c in hp.CORNERS:
            b = info.wheel_body[c]
            share = 0.35 if c[0] == "F" else 0.15
            cen = data.site_xpos[info.wheel_centre_site[c]]
            cp = np.array([cen[0], cen[1], 0.0])
            fx = -share * hp.MASS_KG * decel
            data.xfrc_applied[b] += wrench_at_com(*cp, fx, 0.0, 0.0, *data.xipos[b])
            # the brake holds the wheel: cancel the spin torque r x F of the contact force
            # with a joint torque, whose reaction goes to the upright
            data.qfrc_applied[info.spin_dof_adr[c]] = (cp[2] - cen[2]) * -fx
        mujoco.mj_step2(model, data)
        worst = max(worst, loop_closure_error_m(model, data))
        assert np.all(np.isfinite(data.qpos))
    assert worst < 1e-4
    assert data.qvel[info.chassis_dof_adr] < -3.0  # it did brake (moving backwards now)
    for c in hp.CORNERS:
        assert abs(data.qvel[info.spin_dof_adr[c]]) < 1.0  # brakes held them (free: ~1000 rad/s)
    # steady load transfer m a h / L from rear to front (353 N per m/s^2, both wheels)
    transfer = hp.MASS_KG * decel * hp.CG_HEIGHT_M / hp.WHEELBASE_M
    front = forces["FL"] + forces["FR"] - 2 * hp.static_wheel_load_N("FL")
    assert front == pytest.approx(transfer, rel=0.05)


def test_contact_geometry_upright_and_cambered_wheel():
    g = flat_road_contact(1.0, 0.8, 0.35, 0.0, 1.0, 0.0, radius_m=0.367, road_z_m=0.0)
    assert (g.px, g.py, g.pz) == pytest.approx((1.0, 0.8, 0.0))
    assert g.penetration_m == pytest.approx(0.017)
    assert (g.xx, g.xy, g.yx, g.yy) == pytest.approx((1.0, 0.0, 0.0, 1.0))
    assert g.camber_rad == pytest.approx(0.0)
    # top leaning left by 2 deg: spin axis (0, cos, -sin); the contact point moves left of
    # the centre's foot by r tan(gamma) and the loaded radius grows by 1/cos
    gam = math.radians(2.0)
    g = flat_road_contact(0.0, 0.0, 0.35, 0.0, math.cos(gam), -math.sin(gam), 0.367, 0.0)
    assert g.camber_rad == pytest.approx(gam)
    assert g.loaded_radius_m == pytest.approx(0.35 / math.cos(gam))
    assert g.py == pytest.approx(-0.35 * math.tan(gam))
    # toe: heading turned 1 deg to the left: axis rotated too
    t = math.radians(1.0)
    g = flat_road_contact(0.0, 0.0, 0.35, -math.sin(t), math.cos(t), 0.0, 0.367, 0.0)
    assert math.degrees(math.atan2(g.xy, g.xx)) == pytest.approx(1.0)


def test_vertical_force_only_pushes():
    assert vertical_tyre_force_N(-0.001, 0.0) == 0.0
    assert vertical_tyre_force_N(0.01, -10.0, 250e3, 300.0) == 0.0  # would pull
    assert vertical_tyre_force_N(0.02, 0.1, 250e3, 300.0) == pytest.approx(5030.0)
    # the wrench of a force at a point: torque = r x F
    w = wrench_at_com(0.0, 0.0, -0.3, 0.0, 0.0, 100.0, 0.1, 0.0, 0.0)
    assert w == pytest.approx((0, 0, 100.0, 0.0, 10.0, 0.0))


@pytest.mark.parametrize("suspension", ["compliant", "rigid"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_bump_stops_hold_under_abuse_loads(sign, suspension):
    """40 kN (8 x the static load) pushing every wheel up, or pulling it down, with the body
    fixed: the joint ranges stop the travel, no linkage flips, the loops stay closed (the
    compliant linkage's rubber deflects to its stops under such a load: a few degrees more
    camber than the ideal joints)."""
    model, info = load_model(fixed_body=True, suspension=suspension)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    worst = 0.0
    for _ in range(1500):
        mujoco.mj_step1(model, data)
        for c in hp.CORNERS:
            b = info.wheel_body[c]
            cen = data.site_xpos[info.wheel_centre_site[c]]
            data.xfrc_applied[b] = wrench_at_com(cen[0], cen[1], 0.0, 0.0, 0.0, sign * 40e3,
                                                 *data.xipos[b])
        mujoco.mj_step2(model, data)
        worst = max(worst, loop_closure_error_m(model, data))
    assert np.all(np.isfinite(data.qpos)) and worst < 1e-3
    for c in hp.CORNERS:
        dz = data.site_xpos[info.wheel_centre_site[c]][2] - hp.ride_height_wheel_centre_m(c)
        assert 0.10 < sign * dz < 0.18  # well past the +-80 mm analysed, then stopped
        toe, camber = (math.degrees(v) for v in measure_alignment(data, info)[c])
        assert abs(toe) < 3.0 and abs(camber) < (6.0 if suspension == "rigid" else 10.0)
