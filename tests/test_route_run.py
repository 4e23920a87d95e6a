"""The multibody car on routes (issue 15): steady cornering, grade and bank statics, compiled
against interpreted, `mjroll run ROUTE` per input format, and its bad input (exit 2)."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mjroll import compiled
from mjroll.cli import main
from mjroll.cycles import Cycle
from mjroll.multibody import hardpoints as hp
from mjroll.road.route import route_from_rows
from mjroll.run import run_cycle, run_route

HERE = Path(__file__).resolve().parent
CORNERS = ("FL", "FR", "RL", "RR")
G = 9.81


def _status(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def _steady(r, t_from):
    ts = r.timeseries
    return ts[ts.time_s >= t_from]


# --- steady cornering ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def circle_run():
    """12 m/s on a left circle of R = 60 m (2.4 m/s^2) after a clothoid, 8 s steady."""
    R = 60.0
    rt = route_from_rows("circle", [0, 10, 30, 600], curvature_1pm=[0, 0, 1 / R, 1 / R])
    cyc = Cycle("c", np.array([0.0, 1.0, 9.0, 22.0]), np.array([0.0, 0.0, 12.0, 12.0]))
    return R, 12.0, run_cycle(cyc, "multibody", options={"settle_s": 0.5, "route": rt})


def test_steady_circle_lateral_acceleration_is_v2_over_r(circle_run):
    R, v, r = circle_run
    w = _steady(r, 16.0)
    ay = v * v / R
    # kinematics: the yaw rate times the speed (the car follows the circle)
    yaw = np.unwrap(np.radians(w["yaw_deg"].to_numpy()))
    rate = np.polyfit(w["time_s"].to_numpy(), yaw, 1)[0]
    assert rate * v == pytest.approx(ay, rel=0.01)
    # kinetics: the tyres' lateral forces carry the weight's share v^2 / (R g)
    fy = sum(w[f"lateral_force_{c}_N"].mean() for c in CORNERS)
    fz = sum(w[f"fz_{c}_N"].mean() for c in CORNERS)
    assert fy / fz == pytest.approx(ay / G, rel=0.03)
    # the driver keeps to the centre line and reports it
    assert abs(w["lateral_offset_m"]).max() < 0.3
    assert abs(w["heading_error_deg"]).max() < 2.0
    assert r.summary["route_s_end_m"] > 200.0
    # the outer (right) wheels carry more in a left turn
    assert w["fz_FR_N"].mean() > w["fz_FL_N"].mean() + 500.0
    assert w["fz_RR_N"].mean() > w["fz_RL_N"].mean() + 200.0


def test_steady_circle_understeers(circle_run):
    """An understeering car needs more road-wheel steer than the Ackermann angle L/R, and
    its front axle runs at the larger slip angle (delta - L/R = alpha_f - alpha_r)."""
    R, v, r = circle_run
    w = _steady(r, 16.0)
    delta = math.radians(w["steering_wheel_angle_deg"].mean()) / hp.STEERING_RATIO
    ackermann = hp.WHEELBASE_M / R
    assert delta > ackermann * 1.05
    # the driver's feedforward is this car's understeer gradient (sim's constant)
    from mjroll.multibody.sim import UNDERSTEER_GRADIENT_RAD_PER_MPS2 as K

    assert (delta - ackermann) / (v * v / R) == pytest.approx(K, rel=0.1)
    af = abs(w["slip_angle_FL_deg"].mean() + w["slip_angle_FR_deg"].mean()) / 2
    ar = abs(w["slip_angle_RL_deg"].mean() + w["slip_angle_RR_deg"].mean()) / 2
    assert af > ar


# --- grade and bank -----------------------------------------------------------------------
class _AxleSampler:
    """A frame sampler that keeps, at its last sample, the front and rear axle's wheel
    centres ahead of the car's centre of mass along the road (grade ``g``) and the CoM's
    height above the road plane through the origin."""

    def __init__(self, g):
        gam = math.atan(g)
        self.t = np.array([math.cos(gam), 0.0, math.sin(gam)])
        self.n = np.array([-math.sin(gam), 0.0, math.cos(gam)])
        self.next_time_s = 0.0

    def bind(self, model, **_):
        from mjroll.multibody.sim import find_vehicle_parts

        self.model = model
        _, self.wheels = find_vehicle_parts(model)

    def sample(self, data, t, **_):
        m = self.model
        c = (m.body_mass[:, None] * data.xipos).sum(0) / m.body_mass.sum()
        x = [(data.xanchor[j] - c) @ self.t for _, _, j in self.wheels]
        self.front_m, self.rear_m, self.h_m = np.mean(x[:2]), -np.mean(x[2:]), c @ self.n
        self.next_time_s = t + 0.5


def _straight(g=0.0, **kw):
    smp = _AxleSampler(g)
    rt = route_from_rows("straight", [0, 400], grade=[g, g], **kw)
    cyc = Cycle("c", np.array([0.0, 1.0, 7.0, 13.0]), np.array([0.0, 0.0, 10.0, 10.0]))
    r = run_cycle(cyc, "multibody", options={"settle_s": 0.5, "route": rt,
                                             "frame_sampler": smp})
    w = _steady(r, 10.5)
    fz = {c: w[f"fz_{c}_N"].mean() for c in CORNERS}
    return r, w, fz, sum(fz.values()), smp


def test_grade_force_and_load_shares_are_the_closed_form():
    """On a 6 % climb at constant speed the tyres' longitudinal forces carry the weight's
    share along the road (sum F_x / sum F_z = tan gamma) and the front axle loses
    h tan(gamma) / L of the load (within 5 %; 2.7 % more, because the body pitches and its
    CoM moves 0.8 mm rearwards over the axles: with the measured axle positions and CoM
    height the share is the rigid body's to 1e-4); the audit books the climb as potential
    energy."""
    g = 0.06
    r0, _, fz0, n0, a0 = _straight()
    r, w, fz, n, a = _straight(g)
    fx = sum(w[f"longitudinal_force_{c}_N"].mean() for c in CORNERS)
    assert fx / n == pytest.approx(g, rel=0.005)
    assert n / n0 == pytest.approx(1.0 / math.sqrt(1.0 + g * g), rel=1e-3)
    h = r.summary["com_height_m"]
    share0 = (fz0["FL"] + fz0["FR"]) / n0
    share = (fz["FL"] + fz["FR"]) / n
    assert share - share0 == pytest.approx(-h * g / hp.WHEELBASE_M, rel=0.05)
    # moments about the rear contacts with the measured geometry; the rolling moments' share
    # (the same on the flat) from the flat run
    rolling = share0 - a0.rear_m / (a0.front_m + a0.rear_m)
    expect = (a.rear_m - a.h_m * g) / (a.front_m + a.rear_m) + rolling
    assert share == pytest.approx(expect, abs=1e-4)
    # the grade mechanism: m g dz over the distance driven (within the body's heave)
    m = r.summary["energy_audit_J"]
    mech = r.summary["energy_by_mechanism_J"]
    dz = g / math.sqrt(1 + g * g) * r.summary["distance_driven_m"]
    assert mech["grade_J"] == pytest.approx(hp.MASS_KG * G * dz, rel=0.01)
    assert abs(mech["residual_J"]) < 5e-4 * m["drive_work_J"]


class _ContactSampler:
    """A frame sampler (the run's hook) that keeps, at its last sample, each wheel's contact
    point as the tyre element places it (wheel centre + h d, d in the wheel plane towards the
    road plane), the element's force, and the car's centre of mass."""

    def __init__(self, normal):
        self.next_time_s = 0.0
        self.n = np.asarray(normal, float)

    def bind(self, model, **_):
        from mjroll.multibody.sim import find_vehicle_parts

        self.model = model
        _, self.wheels = find_vehicle_parts(model)

    def sample(self, data, t, **_):
        m, n = self.model, self.n
        self.com = (m.body_mass[:, None] * data.xipos).sum(0) / m.body_mass.sum()
        self.rows = []
        for _, w, j in self.wheels:
            c, s = data.xanchor[j].copy(), data.xaxis[j].copy()
            d = -(n - (n @ s) * s)
            d /= np.linalg.norm(d)
            p = c + (c @ n) / -(d @ n) * d       # the road plane passes through the origin
            self.rows.append((p, data.xfrc_applied[w, :3].copy(), math.asin(s @ n)))
        self.next_time_s = t + 0.5


def test_bank_side_force_and_load_transfer():
    """On a straight road with 10 % cross slope (left edge up) the tyres hold the weight's
    share across it (sum F_y / sum F_z = tan phi); the moments about the centre of mass
    balance with the contact points where the element puts them; and the downhill (right)
    wheels carry the moment of the weight's share, sum (F_L - F_R) t / 2 = -h tan(phi)
    sum F_z for a rigid car, here 8.7 % more: the CoM sits 1.4 mm downhill of the axles'
    mid-line (2.6 points) and the wheels lean 0.45-0.5 deg downhill against the road (the
    tyres' deflection and the suspension's roll), which puts the contacts 2.5-3 mm uphill of
    the wheel centres (0.35 m sin 0.5 deg; 5.5 points)."""
    b = 0.10
    phi = math.atan(b)
    nrm = np.array([0.0, -math.sin(phi), math.cos(phi)])
    lat = np.array([0.0, math.cos(phi), math.sin(phi)])
    smp = _ContactSampler(nrm)
    rt = route_from_rows("straight", [0, 400], bank=[b, b])
    cyc = Cycle("c", np.array([0.0, 1.0, 7.0, 13.0]), np.array([0.0, 0.0, 10.0, 10.0]))
    r = run_cycle(cyc, "multibody", options={"settle_s": 0.5, "route": rt,
                                             "frame_sampler": smp})
    w = _steady(r, 10.5)
    fz = {c: w[f"fz_{c}_N"].mean() for c in CORNERS}
    n = sum(fz.values())
    fy = sum(w[f"lateral_force_{c}_N"].mean() for c in CORNERS)
    assert fy / n == pytest.approx(b, rel=0.005)
    # the roll moment about the CoM of the element's forces at its contact points: zero
    roll = sum((p - smp.com) @ lat * (f @ nrm) - (p - smp.com) @ nrm * (f @ lat)
               for p, f, _ in smp.rows)
    lever = sum(abs((p - smp.com) @ nrm * (f @ lat)) for p, f, _ in smp.rows)
    assert abs(roll) < 2e-3 * lever
    tilt = [math.degrees(t) for _, _, t in smp.rows]
    assert 0.3 < min(tilt) and max(tilt) < 0.7          # all four lean downhill
    h = r.summary["com_height_m"]
    moment = ((fz["FL"] - fz["FR"]) * hp.TRACK_FRONT_M / 2
              + (fz["RL"] - fz["RR"]) * hp.TRACK_REAR_M / 2) / n
    assert -moment / (h * b) == pytest.approx(1.087, abs=0.01)
    assert abs(w["lateral_offset_m"]).max() < 0.15


# --- compiled and interpreted ---------------------------------------------------------------
PROBE = """
import sys, numpy as np
from mjroll.cycles import Cycle
from mjroll.road.route import route_from_rows
from mjroll.road.roughness import roughness_for_route
from mjroll.run import run_cycle
from mjroll import compiled
rt = route_from_rows("probe", [0, 8, 20, 120], curvature_1pm=[0, 0, 0.02, 0.02],
                     grade=[0.0, 0.02, 0.04, 0.04], bank=[0.0, 0.0, -0.03, -0.03])
rt = rt.with_surface(roughness_for_route(rt, "B", seed=2))
cyc = Cycle("c", np.array([0.0, 0.5, 4.0]), np.array([0.0, 0.0, 8.0]))
r = run_cycle(cyc, "multibody", options={"settle_s": 0.3, "route": rt}, thermal="off")
ts = r.timeseries
np.savez(sys.argv[1], **{c: ts[c].to_numpy(dtype=float) for c in ts.columns},
         rolling_loss_J=np.array([r.summary["rolling_loss_J"]]))
print("interpreted" if compiled.INTERPRETED else "compiled")
"""


def _probe(tmp_path, interpreted):
    env = dict(os.environ)
    env.pop("MJROLL_PURE_PYTHON", None)
    if interpreted:
        env["MJROLL_PURE_PYTHON"] = "1"
    out = tmp_path / f"{'i' if interpreted else 'c'}.npz"
    p = subprocess.run([sys.executable, "-c", PROBE, str(out)], env=env, capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    return dict(np.load(out)), p.stdout


@pytest.mark.skipif(compiled.INTERPRETED, reason="the compiled path is off here")
def test_route_run_compiled_equals_interpreted(tmp_path):
    """A short curved, graded, banked, class B route: the compiled kernels (road_query in
    numba on arrays) and the interpreted reference (plain Python on lists) agree bit for
    bit."""
    comp, t1 = _probe(tmp_path, False)
    interp, t2 = _probe(tmp_path, True)
    assert "compiled" in t1 and "interpreted" in t2
    assert comp.keys() == interp.keys()
    for k in comp:
        np.testing.assert_array_equal(interp[k], comp[k], err_msg=k)
    assert comp["rolling_loss_J"][0] > 0.0
    assert abs(comp["road_z_FL_m"]).max() > 1e-3        # the road under the wheel moved


# --- the command line ---------------------------------------------------------------------
SHORT_CYCLE = "time_s,speed_kmh\n0,0\n1,0\n6,25\n9,25\n"


@pytest.fixture()
def short_cycle(tmp_path):
    p = tmp_path / "short.csv"
    p.write_text(SHORT_CYCLE)
    return p


def _route_csv(tmp_path, radius_m=80.0, limit_kmh=None):
    p = tmp_path / "route.csv"
    extra = ",speed_limit_kmh" if limit_kmh else ""
    rows = [(0, 0, 0, 0), (10, 0, 1, 0), (30, 1 / radius_m, 3, -4), (200, 1 / radius_m, 3, -4)]
    text = "distance_m,curvature_1pm,grade_pct,bank_pct" + extra + "\n" + "".join(
        f"{d},{k},{g},{b}" + (f",{limit_kmh}" if limit_kmh else "") + "\n"
        for d, k, g, b in rows)
    p.write_text("# a test route\n" + text)
    return p


def test_cli_route_csv(tmp_path, short_cycle, capsys):
    out = tmp_path / "o"
    rc = main(["run", str(_route_csv(tmp_path)), "--cycle", str(short_cycle),
               "--roughness", "B", "--out", str(out), "--json", "--quiet"])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    assert s["route"] == "route" and s["route_length_m"] == pytest.approx(200.0)
    assert s["lateral_offset_max_m"] < 0.3
    ts = pd.read_parquet(out / "timeseries.parquet")
    for col in ("route_s_m", "lateral_offset_m", "heading_error_deg", "route_grade_pct",
                "road_z_FL_m"):
        assert col in ts.columns
    assert ts["route_s_m"].iloc[-1] == pytest.approx(s["distance_driven_m"], rel=0.02)
    assert s["energy_by_mechanism_J"]["grade_J"] > 0.0


def test_cli_route_gpx_with_its_own_speed(tmp_path, capsys):
    from mjroll.road.gpx import write_gpx
    from mjroll.road.route import route_cycle

    rt = route_from_rows("bend", [0, 30, 60, 200], curvature_1pm=[0, 0, 0.01, 0.01],
                         grade=[0.0, 0.0, 0.03, 0.03])
    cyc = Cycle("c", np.array([0.0, 2.0, 8.0, 12.0]), np.array([0.0, 0.0, 7.0, 7.0]))
    gpx = tmp_path / "t.gpx"
    write_gpx(gpx, rt, cyc)
    rc = main(["run", str(gpx), "--out", str(tmp_path / "o"), "--json", "--quiet"])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    assert s["route_source"].endswith("t.gpx")
    assert s["distance_m"] == pytest.approx(route_cycle(rt, cyc).distance_m, rel=0.1)
    assert s["speed_error_max_kmh"] < 1.0


def test_cli_route_crg(tmp_path, short_cycle, capsys):
    rc = main(["run", "iso-c", "--cycle", str(short_cycle), "--out", str(tmp_path / "o"),
               "--quiet"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "iso8608_class_c_400m" in text and "lateral offset max" in text
    assert "suspension damping" in text


def test_cli_halfcar_refuses_curves(tmp_path, short_cycle, capsys):
    rc = _status(["run", str(_route_csv(tmp_path)), "--cycle", str(short_cycle),
                  "--model", "halfcar", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert "route.csv" in err and "radius 80 m" in err and "half-car" in err


def _gpx_without(tmp_path, tag):
    from mjroll.road.gpx import write_gpx

    rt = route_from_rows("r", [0, 200])
    cyc = Cycle("c", np.array([0.0, 2.0, 20.0]), np.array([0.0, 0.0, 10.0]))
    p = tmp_path / "bad.gpx"
    write_gpx(p, rt, cyc)
    text = p.read_text()
    i = text.index(f"<{tag}>", text.index(f"<{tag}>") + 1)   # the second point's
    j = text.index(f"</{tag}>", i) + len(tag) + 3
    p.write_text(text[:i] + text[j:])
    return p


@pytest.mark.parametrize("case,what", [
    ("grip", "needs mu"),
    ("gpx_time", "point"),
    ("gpx_ele", "point"),
    ("crg", "REFERENCE_LINE_INCREMENT"),
    ("crg_kd", "KD_Definition"),
    ("cycle_flags", "applies to a route"),
    ("conventional", "conventional model has no road"),
])
def test_cli_route_bad_input_exit_2(tmp_path, capsys, case, what):
    if case == "grip":    # 60 km/h on R = 25 m: 11.1 m/s^2
        fast = tmp_path / "fast.csv"
        fast.write_text("time_s,speed_kmh\n0,0\n6,60\n9,60\n")
        argv = ["run", str(_route_csv(tmp_path, radius_m=25.0)), "--cycle", str(fast)]
    elif case in ("gpx_time", "gpx_ele"):
        argv = ["run", str(_gpx_without(tmp_path, "time" if case == "gpx_time" else "ele"))]
    elif case == "crg":
        src = (HERE.parent / "roads" / "iso8608_class_c_400m.crg").read_text()
        lines = [ln for ln in src.splitlines() if "REFERENCE_LINE_INCREMENT" not in ln]
        p = tmp_path / "bad.crg"
        p.write_text("\n".join(lines) + "\n")
        argv = ["run", str(p)]
    elif case == "crg_kd":    # the section of the data channels left out (lines 11-15)
        lines = (HERE.parent / "roads" / "iso8608_class_c_400m.crg").read_text().splitlines()
        p = tmp_path / "bad.crg"
        p.write_text("\n".join(lines[:10] + lines[15:]) + "\n")
        argv = ["run", str(p)]
    elif case == "conventional":
        argv = ["run", "iso-c", "--model", "conventional"]
    else:
        argv = ["run", "nedc", "--speed-limit-kmh", "50"]
    rc = _status(argv + ["--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert len(err.splitlines()) == 1 and what in err, err
    assert not (tmp_path / "o" / "summary.json").exists()


def test_route_grip_allow_infeasible_runs_on():
    """Beyond the grip (a wet road's 0.4 here) the run is refused; with allow_infeasible it
    runs and reports the demand: 10 m/s on R = 30 m, 3.3 m/s^2, while accelerating."""
    rt = route_from_rows("bend", [0, 5, 15, 100], curvature_1pm=[0, 0, 1 / 30.0, 1 / 30.0])
    cyc = Cycle("c", np.array([0.0, 0.5, 4.0, 6.0]), np.array([0.0, 0.0, 10.0, 10.0]))
    from mjroll.errors import InputError

    with pytest.raises(InputError, match="needs mu 0.4"):
        run_route(rt, cycle=cyc, mu=0.4)
    r = run_route(rt, cycle=cyc, mu=0.4, options={"allow_infeasible": True, "settle_s": 0.3})
    s = r.summary
    # the check samples at 10 Hz: its peak is the last sample of the ramp, at 9.71 m/s
    v = 10.0 - 0.1 * 10.0 / 3.5
    assert s["route_grip_mu_required_max"] == pytest.approx(
        math.hypot(v * v / 30.0, 10.0 / 3.5) / G, rel=0.005)
    assert s["route_grip_exceeded_m"] > 0.0


# --- energy by mechanism ------------------------------------------------------------------
@pytest.fixture(scope="module")
def mechanism_runs():
    """The same trace (to 15 m/s, hold, brake to rest) on a curved, banked 3 % climb,
    smooth and ISO 8608 class C, aero drag on."""
    import dataclasses

    from mjroll.road.roughness import roughness_for_route
    from mjroll.vehicle import load_vehicle

    veh = load_vehicle(None)
    veh = dataclasses.replace(veh, aero=dataclasses.replace(veh.aero, enabled=True))
    rt = route_from_rows("m", [0, 20, 50, 300], curvature_1pm=[0, 0, 0.01, 0.01],
                         grade=[0, 0, 0.03, 0.03], bank=[0, 0, -0.03, -0.03])
    cyc = Cycle("c", np.array([0, 1.0, 9.0, 14.0, 20.0, 22.0]),
                np.array([0, 0, 15.0, 15.0, 0.0, 0.0]))
    out = {}
    for cls in (None, "C"):
        r2 = rt.with_surface(roughness_for_route(rt, cls, seed=1)) if cls else rt
        out[cls] = (r2, veh, run_cycle(cyc, "multibody", vehicle=veh,
                                       options={"settle_s": 0.5, "route": r2}))
    return out


@pytest.mark.parametrize("cls", [None, "C"])
def test_energy_by_mechanism_closes_and_each_term_is_its_physics(mechanism_runs, cls):
    rt, veh, r = mechanism_runs[cls]
    s = r.summary
    m = s["energy_by_mechanism_J"]
    drive = s["energy_audit_J"]["drive_work_J"]
    assert sum(m.values()) == pytest.approx(drive, rel=1e-12)
    assert abs(m["residual_J"]) < 5e-4 * drive          # closes within 0.05 %
    ts = r.timeseries
    t = ts["time_s"].to_numpy()
    v = ts["speed_mps"].to_numpy()
    # grade: m g times the route's rise between where the car stood at the start and the end
    s0, s1 = float(ts["route_s_m"].iloc[0]), float(ts["route_s_m"].iloc[-1])
    rise = float(rt.centre_z_at(np.array([s1]))[0] - rt.centre_z_at(np.array([s0]))[0])
    assert m["grade_J"] == pytest.approx(hp.MASS_KG * G * rise, rel=0.01)
    # aero: the drag's work from the time series
    c = 0.5 * veh.aero.air_density_kgpm3 * veh.aero.cda_m2
    assert m["aero_J"] == pytest.approx(np.trapezoid(c * v ** 3, t), rel=0.02)
    # brakes: at least the kinetic energy of 15 m/s less what the climb and the losses take
    assert m["brakes_J"] > 0.0
    assert m["kinetic_energy_change_J"] == pytest.approx(0.0, abs=1e-3 * drive)
    # the rolling moment's work against the time series' rolling resistance times speed
    assert m["rolling_resistance_J"] == pytest.approx(s["rolling_resistance_work_J"], rel=0.02)
    assert m["lateral_slip_J"] > 0.0 and m["longitudinal_slip_J"] > 0.0


def test_roughness_feeds_the_dampers(mechanism_runs):
    smooth = mechanism_runs[None][2].summary["energy_by_mechanism_J"]
    rough = mechanism_runs["C"][2].summary["energy_by_mechanism_J"]
    assert rough["suspension_damping_J"] > 10.0 * smooth["suspension_damping_J"]
    assert rough["tyre_vertical_J"] > 10.0 * max(smooth["tyre_vertical_J"], 1.0)
    # the smooth road's climb is the same climb
    assert rough["grade_J"] == pytest.approx(smooth["grade_J"], rel=0.01)


def test_cli_halfcar_drives_a_straight_rough_crg(tmp_path, short_cycle, capsys):
    rc = main(["run", "iso-c", "--model", "halfcar", "--cycle", str(short_cycle),
               "--out", str(tmp_path / "o"), "--json", "--quiet"])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    assert s["route"] == "iso8608_class_c_400m" and s["suspension_damping_J"] > 0.0
    assert s["sample_rate_hz"] == 100.0
    ts = pd.read_parquet(tmp_path / "o" / "timeseries.parquet")
    assert ts["road_z_front_m"].std() > 1e-3 and ts["route_s_m"].iloc[-1] > 30.0


def test_cli_route_rerun_draws_the_road_and_the_path(tmp_path, short_cycle, capsys):
    pytest.importorskip("rerun")
    from rerun.chunk import RrdReader

    rrd = tmp_path / "r.rrd"
    rc = main(["run", str(_route_csv(tmp_path)), "--cycle", str(short_cycle), "--out",
               str(tmp_path / "o"), "--json", "--quiet", "--rerun", str(rrd)])
    assert rc == 0
    entities = {ch.entity_path for ch in RrdReader(rrd).stream()}
    assert {"/world/road", "/world/path", "/world/chassis"} <= entities


def test_cornering_drag_is_the_side_force_times_the_slip_velocity(circle_run):
    """The lateral-slip mechanism of the circle run against the time series: per wheel
    |F_y| V tan|alpha| (the side force times the contact's lateral slip velocity),
    integrated over the run, is all of it but the aligning moments' work against the yaw of
    the wheels (M_z r, which the time series does not carry): 4.4 % here, about 60 N m a
    wheel at 0.2 rad/s."""
    R, v, r = circle_run
    ts = r.timeseries
    t = ts["time_s"].to_numpy()
    p = sum(np.abs(ts[f"lateral_force_{c}_N"].to_numpy()) * ts["speed_mps"].to_numpy()
            * np.tan(np.radians(np.abs(ts[f"slip_angle_{c}_deg"].to_numpy())))
            for c in CORNERS)
    lat = r.summary["energy_by_mechanism_J"]["lateral_slip_J"]
    assert 0.93 < np.trapezoid(p, t) / lat < 0.99
    assert lat > 0.2 * r.summary["energy_by_mechanism_J"]["rolling_resistance_J"]
