"""The virtual K&C rig: cross-checked against an independent linear static solution, its
figures against the published ranges, the bushings' formulation by measurement."""

import json
import math

import mujoco
import numpy as np
import pytest

from mjroll.cli import main
from mjroll.multibody import hardpoints as hp
from mjroll.multibody import kc, kc_linear, published
from mjroll.multibody.contact import flat_road_contact, wrench_at_com
from mjroll.multibody.model import load_model, measure_toe_camber

DEG = math.degrees(1.0)


@pytest.fixture(scope="module")
def rig_figures():
    return kc.run_tests("compliant")["figures"]


@pytest.fixture(scope="module")
def linear_figures():
    return kc_linear.compliance_figures()


# Figures whose size makes a relative comparison meaningless get an absolute floor: the
# opposed-lateral toe of the front wheel is 0.001 deg/kN (the bushings' toe-in and the
# trail's toe-out nearly cancel there).
FLOOR = {"lateral_toe_in_rad_per_N": 0.002 / DEG / 1e3}


@pytest.mark.parametrize("axle", ["front", "rear"])
def test_rig_equals_independent_linear_solution(rig_figures, linear_figures, axle):
    """Issue 12: the rig's compliance figures (MuJoCo statics of the condensed bushings)
    equal the linear static solution of rigid bodies, full 6x6 bushings, links and springs
    about the preloaded design state (kc_linear, no MuJoCo) within 5 %."""
    checked = 0
    for key in kc_linear.CROSS_CHECKED:
        if key not in linear_figures[axle]:
            continue
        a, b = rig_figures[axle][key], linear_figures[axle][key]
        tol = 0.05 * abs(b) + FLOOR.get(key, 0.0)
        assert abs(a - b) <= tol, (axle, key, a, b)
        checked += 1
    assert checked >= 16


def test_compliance_is_the_bushings(rig_figures):
    """The rigid suspension has no compliance steer or camber (what it shows at the contact
    patch is the kinematics' small remainder), the compliant one does."""
    rigid = kc.run_tests("rigid")["figures"]
    for axle in ("front", "rear"):
        for key in ("brake_steer_toe_in_rad_per_N", "lateral_camber_rad_per_N",
                    "aligning_steer_opposed_rad_per_Nm", "brake_wc_longitudinal_m_per_N"):
            assert abs(rigid[axle][key]) < 0.02 * abs(rig_figures[axle][key]), (axle, key)


def test_rig_holds_the_static_loads():
    rig = kc.StaticRig()
    rig.solve()
    m = rig.measure()
    for c in hp.CORNERS:
        assert m[c]["pad_force_N"] == pytest.approx(hp.static_wheel_load_N(c), rel=1e-5)
        # (to the file's printed precision of the preloads)
        assert abs(m[c]["toe_rad"]) < 1e-7 and abs(m[c]["camber_rad"]) < 1e-7


def test_figures_sit_in_the_published_ranges():
    """Every K&C and kinematic figure of the default car sits in its range, of every kind
    (published, brief, course, data point: mjroll.multibody.published), among them the
    rear lateral force compliance steer in the production band of measured rear axles
    (0.01-0.05 deg/kN), both lateral camber compliances, both roll cambers to the road and
    the front camber monotonic over the +-80 mm travel."""
    rep = kc.kc_report()
    assert len(rep["ranges"]) == len(published.RANGES) >= 28
    for r in rep["ranges"]:
        assert r["inside"], r
    got = {(r["axle"], r["figure"]) for r in rep["ranges"]}
    assert {("rear", "lateral_steer_understeer_deg_per_kN"),
            ("front", "lateral_camber_deg_per_kN"), ("rear", "lateral_camber_deg_per_kN"),
            ("front", "roll_camber_ground_pct"), ("rear", "roll_camber_ground_pct"),
            ("front", "camber_monotonic_in_travel")} <= got
    # the design choices the ranges leave open: toe-in under braking at both axles,
    # understeer under lateral force at both, the front axle taking ~60 % of the roll
    # stiffness (above its 53 % weight share) and the paper's wheel rates
    c = rep["compliance"]
    assert c["front"]["brake_steer_toe_in_deg_per_kN"] > 0 < c["rear"][
        "brake_steer_toe_in_deg_per_kN"]
    assert 55.0 < rep["vehicle"]["roll_stiffness_front_share_pct"] < 65.0
    for axle in ("front", "rear"):
        assert c[axle]["wheel_rate_N_per_mm"] == pytest.approx(
            hp.WHEEL_RATE_NPM[axle] / 1e3, rel=0.01)
    # the anti-roll bars' roll stiffness: each axle's over its springs' alone
    arb = {a: hp.ANTI_ROLL_BAR_NM_PER_DEG[a] for a in ("front", "rear")}
    springs = {a: hp.WHEEL_RATE_NPM[a] * (2 * 0.8) ** 2 / 2 / DEG for a in ("front", "rear")}
    for axle in ("front", "rear"):
        assert c[axle]["roll_stiffness_Nm_per_deg"] == pytest.approx(
            arb[axle] + springs[axle], rel=0.03)
    assert set(published.check(rep)[0]) >= {"value", "low", "high", "source", "inside"}


def test_overrides_move_the_figures_as_physics_says():
    """A softer rear bushing of the front lower arm lets the arm yaw more under braking: more
    toe-in and more longitudinal compliance; the linear solution follows the same override."""
    ov = {"bushings": {"front": {"LCA_B": {"radial_Npm": 2.0e6}}}}
    soft = kc.run_tests("compliant", ov)["figures"]["front"]
    base = kc.run_tests("compliant")["figures"]["front"]
    assert soft["brake_steer_toe_in_rad_per_N"] > 1.5 * base["brake_steer_toe_in_rad_per_N"]
    assert soft["brake_wc_longitudinal_m_per_N"] > base["brake_wc_longitudinal_m_per_N"]
    lin = kc_linear.compliance_figures(ov)["front"]
    assert soft["brake_steer_toe_in_rad_per_N"] == pytest.approx(
        lin["brake_steer_toe_in_rad_per_N"], rel=0.05)


def test_bushing_stiffness_is_physical_in_the_time_domain():
    """The formulation by measurement: the compliant car simulated (MuJoCo's discrete
    integrator, 4 ms, bushings as joint springs) settles under a lateral force at one
    contact patch to the toe and camber of the rig's static solution (within 3 %: the
    simulation's pads are springs and push at the wheel's moving lowest point); the
    stiffness in the file is the physical one in N/m."""
    model, info = load_model(fixed_body=True)
    model.opt.timestep = 0.004
    for cc in hp.CORNERS:  # the brakes on (the rig's wheels are locked)
        model.dof_damping[info.spin_dof_adr[cc]] = 1e5
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    c = "FL"
    road = float(data.xpos[info.chassis_body][2]) - hp.CG_HEIGHT_M
    k_pad, c_pad = 2.0e6, 3000.0  # a stiff pad (explicit: sqrt(k/m) dt < 1 at 4 ms)
    z0 = {}
    for cc in hp.CORNERS:
        b = info.wheel_body[cc]
        cen = data.site_xpos[info.wheel_centre_site[cc]]
        rot = data.xmat[b]
        z0[cc] = flat_road_contact(*cen, rot[1], rot[4], rot[7], road_z_m=road).loaded_radius_m
    fy = -2000.0  # towards the centre line on the left wheel
    for _ in range(1000):
        mujoco.mj_step1(model, data)
        for cc in hp.CORNERS:
            b = info.wheel_body[cc]
            cen = data.site_xpos[info.wheel_centre_site[cc]]
            rot = data.xmat[b]
            g = flat_road_contact(*cen, rot[1], rot[4], rot[7], road_z_m=road)
            vz = data.cvel[b][5]  # ~ the wheel's vertical speed (its frame at the centre)
            fz = hp.static_wheel_load_N(cc) + k_pad * (z0[cc] - g.loaded_radius_m) - c_pad * vz
            fyc = fy if cc == c else 0.0
            data.xfrc_applied[b] = wrench_at_com(g.px, g.py, g.pz, 0.0, fyc, fz,
                                                 *data.xipos[b])
        mujoco.mj_step2(model, data)
    spin = [info.spin_dof_adr[cc] for cc in hp.CORNERS]
    rest = np.delete(data.qvel, spin)
    assert np.max(np.abs(rest)) < 1e-4
    toe, camber = measure_toe_camber(data, info, c)
    rig = kc.StaticRig()
    rig.solve(loads={c: {"force": (0.0, fy, 0.0)}})
    want = rig.measure()[c]
    assert toe == pytest.approx(want["toe_rad"], rel=0.03)
    assert camber == pytest.approx(want["camber_rad"], rel=0.03)
    assert abs(camber) > 1e-3 * math.radians(1.0) * 100  # it did deflect (> 0.1 mrad)


def test_compliant_model_is_stable_only_with_the_discrete_integrator():
    """Why the formulation is joint springs under ``discrete``: its position-implicit step
    keeps the bushings' modes (up to ~5 000 rad/s on the 0.3 kg link mounts) stable at
    4 ms, where an explicit treatment of stiffness (implicitfast) diverges."""
    from mjroll.multibody.contact import apply_vertical_tyre_springs

    results = {}
    for integ in (mujoco.mjtIntegrator.mjINT_DISCRETE, mujoco.mjtIntegrator.mjINT_IMPLICITFAST):
        model, info = load_model()
        model.opt.timestep = 0.004
        model.opt.integrator = integ
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        ok = True
        for _ in range(125):
            mujoco.mj_step1(model, data)
            apply_vertical_tyre_springs(model, data, info, damping_Nspm=1500.0)
            mujoco.mj_step2(model, data)
            if not np.all(np.isfinite(data.qvel)) or np.max(np.abs(data.qvel)) > 100.0:
                ok = False
                break
        results[integ] = ok
    assert results[mujoco.mjtIntegrator.mjINT_DISCRETE]
    assert not results[mujoco.mjtIntegrator.mjINT_IMPLICITFAST]


def test_cli_kc_writes_files_and_json(tmp_path, capsys):
    """The default car with the vehicle file's steering ratio (14:1 instead of 16:1): the
    pinion's c-factor follows from it and the linkage's own gain (linkage.py)."""
    from mjroll.multibody.build import steering_gain_rad_per_m
    from mjroll.vehicle import default_vehicle

    out = tmp_path / "kc"
    veh = tmp_path / "v.toml"
    veh.write_text(default_vehicle().to_toml() + "steering_ratio = 14.0\n")
    assert main(["kc", "--json", "--out", str(out), "--vehicle", str(veh)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["suspension"] == "compliant"
    assert data["vehicle"]["steering_ratio"] == 14.0
    assert data["vehicle"]["c_factor_mm_per_rev"] == pytest.approx(
        2e3 * math.pi / (14.0 * abs(steering_gain_rad_per_m())), rel=0.02)
    # caster: the steering axis from the lower ball joint to the strut's top mount
    p = hp.corner_hardpoints("FL")
    axis = p["SPRING_C"] - p["LCA_U"]
    assert data["kinematics"]["front"]["caster_deg"] == pytest.approx(
        math.degrees(math.atan2(-axis[0], axis[2])), abs=1e-6)
    assert "brake_steer_toe_in_deg_per_kN" in data["compliance"]["rear"]
    assert (out / "kc.png").stat().st_size > 10_000
    import pandas as pd

    frame = pd.read_csv(out / "kc.csv")
    assert set(frame["test"]) >= {"bounce", "roll", "braking", "lateral_opposed", "steering"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ranges"] == data["ranges"]


@pytest.mark.parametrize("extra, key", [
    ('\n[suspension.bushings.front.LCA_X]\nradial_N_per_m = 1.0\n',
     "suspension.bushings.front.LCA_X"),
    ("steering_ratio = 50.0\n", "suspension.steering_ratio"),
])
def test_cli_kc_bad_vehicle_is_one_line(tmp_path, capsys, extra, key):
    bad = tmp_path / "v.toml"
    from mjroll.vehicle import default_vehicle

    bad.write_text(default_vehicle().to_toml() + extra)
    assert main(["kc", "--vehicle", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0]
    assert not (tmp_path / "o").exists()
