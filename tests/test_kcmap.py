"""The K&C-map vehicle: its maps against the rig they come from, its runs against the
multibody car's, its energy balance, its cache, its compiled and interpreted kernels, its
commands."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjroll import compiled
from mjroll.cli import main
from mjroll.cycles import Cycle, load_cycle
from mjroll.kcmap import maps as km
from mjroll.kcmap_validation import FTP_ALIGNMENT, figures
from mjroll.multibody import hardpoints as hp
from mjroll.run import run_cycle
from mjroll.vehicle import Alignment, load_vehicle

HERE = Path(__file__).resolve().parent
ALIGNED = Alignment(**FTP_ALIGNMENT)
needs_numba = pytest.mark.skipif(compiled.INTERPRETED, reason="the compiled path is off here")


@pytest.fixture(scope="module")
def maps0():
    """The default car's maps at zero alignment (derived on first use, then cached)."""
    return km.maps_for("compliant", None, Alignment())


@pytest.fixture(scope="module")
def ftp_cut():
    """FTP-75's first 60 s: a standing start, the first hill's acceleration and braking."""
    c = load_cycle("ftp75")
    return Cycle("ftp75 0-60 s", c.time_s[:61], c.speed_mps[:61])


@pytest.fixture(scope="module")
def base_runs(ftp_cut):
    """Both models on the cut with toe 0.2 deg and camber -1 deg, the tyres warm."""
    return {m: run_cycle(ftp_cut, m, alignment=ALIGNED, thermal="warm")
            for m in ("kcmap", "multibody")}


def _rig(alignment=None):
    """The rig the maps are measured on: pads at the design contact points."""
    from mjroll.multibody.contact import flat_road_contact
    from mjroll.multibody.kc import StaticRig

    rig = StaticRig("compliant", None, alignment=alignment)
    d = rig.data
    road_z = float(d.xpos[rig.info.chassis_body][2]) - hp.CG_HEIGHT_M
    for c in hp.CORNERS:
        b = rig.info.wheel_body[c]
        rot = d.xmat[b].reshape(3, 3)
        g = flat_road_contact(*rig.wheel_centre(c), rot[0, 1], rot[1, 1], rot[2, 1],
                              road_z_m=road_z)
        rig.cp_local[c] = rot.T @ (np.array([g.px, g.py, g.pz]) - d.xpos[b])
        rig.z0[c] = float(rig.contact_point(c)[2])
    return rig


def test_maps_reproduce_the_rig_between_their_points(maps0):
    """Off the maps' grid (travel 37 mm, rack 7 mm; the rack's maps are linear between
    lines 15 mm apart) the rig's wheel centre, toe and camber; and under a combined load
    (braking at the contact with a side force and an aligning moment on both front wheels,
    the rack coupling them) the linear compliance the rig's change within 5 %."""
    from mjroll.kcmap.maps import _interp_line, _toe_camber
    from mjroll.multibody.model import measure_toe_camber

    rig = _rig()
    z_pad, rack = 0.037, 0.007
    rig.solve(pad_dz_m={c: z_pad for c in hp.CORNERS}, rack_m=rack)
    for i, c in enumerate(("FL", "RL")):
        ci = hp.CORNERS.index(c)
        wc = rig.wheel_centre(c) - rig.data.xpos[rig.info.chassis_body]
        z = wc[2] - maps0.design_wc_m[ci, 2]
        k = int(np.searchsorted(maps0.rack_m, rack)) - 1 if c[0] == "F" else 2
        w = (rack - maps0.rack_m[k]) / (maps0.rack_m[1] - maps0.rack_m[0]) if c[0] == "F" else 0
        q = ((1 - w) * _interp_line(maps0.curves[ci, k], maps0.travel_m, z)
             + w * _interp_line(maps0.curves[ci, k + 1], maps0.travel_m, z))
        toe, cam = measure_toe_camber(rig.data, rig.info, c)
        t_m, c_m = _toe_camber(*q[2:5], hp.side_sign(c))
        assert math.degrees(t_m) == pytest.approx(math.degrees(toe), abs=0.003), c
        assert math.degrees(c_m) == pytest.approx(math.degrees(cam), abs=0.003), c
        assert q[0] == pytest.approx(wc[0] - maps0.design_wc_m[ci, 0], abs=5e-5)
        assert q[1] == pytest.approx(wc[1] - maps0.design_wc_m[ci, 1], abs=5e-5)
    rig.reset()
    rig.solve()
    t0 = {c: measure_toe_camber(rig.data, rig.info, c) for c in hp.FRONT_CORNERS}
    loads = {"FL": {"force": (-600.0, -300.0, 0.0), "moment": (0.0, 0.0, 10.0)},
             "FR": {"force": (-600.0, 300.0, 0.0), "moment": (0.0, 0.0, -10.0)}}
    rig.solve(loads=loads)
    h = -maps0.contact_offset_m[0, 2]
    L = []
    for c in hp.FRONT_CORNERS:
        fx, fy, _ = loads[c]["force"]
        L += [fx, fy, h * fy, -h * fx, loads[c]["moment"][2]]
    dX = maps0.compliance[0] @ np.array(L)
    for wi, c in enumerate(hp.FRONT_CORNERS):
        toe, cam = measure_toe_camber(rig.data, rig.info, c)
        s = hp.side_sign(c)
        assert -s * dX[6 * wi + 2] == pytest.approx(toe - t0[c][0], rel=0.05), c
        assert -s * dX[6 * wi] == pytest.approx(cam - t0[c][1], rel=0.05), c


def test_map_figures_are_the_rigs(maps0):
    """What the maps say the rig measures (the bounce test's wheel rate and roll stiffness
    with the bar) against the rig's own tests: the pads' force over +-3 mm, the roll
    moment over +-1 deg."""
    figs = km.map_figures(maps0)
    rig = _rig()
    half = {c: abs(float(rig.contact_point(c)[1])) for c in hp.CORNERS}
    pad = []
    for z in (-0.003, 0.003):
        rig.reset()
        rig.solve(pad_dz_m={c: z for c in hp.CORNERS})
        pad.append(np.array(rig.f_pad))
    moment = []
    for phi in (math.radians(1.0), -math.radians(1.0)):
        rig.reset()
        rig.solve(pad_dz_m={c: -hp.side_sign(c) * phi * half[c] for c in hp.CORNERS})
        f = np.array(rig.f_pad)
        moment.append(((f[1] - f[0]) * half["FL"], (f[3] - f[2]) * half["RL"]))
    for a, axle in enumerate(("front", "rear")):
        rate = float(np.mean((pad[1] - pad[0])[2 * a:2 * a + 2])) / 0.006
        assert figs[axle]["wheel_rate_Npm"] == pytest.approx(rate, rel=0.01), axle
        roll = (moment[0][a] - moment[1][a]) / math.radians(2.0)
        assert figs[axle]["roll_stiffness_Nm_per_rad"] == pytest.approx(roll, rel=0.02), axle
    # the unsprung mass: more than the wheel and upright, less than the whole corner
    for i in range(4):
        m = maps0.hub_mass_kg[i] + maps0.wheel_mass_kg[i]
        assert hp.WHEEL_MASS_KG + 10.0 < m < 60.0
    # the whole car's mass and the travel's: the multibody car's
    assert maps0.chassis_mass_kg + sum(maps0.hub_mass_kg + maps0.wheel_mass_kg) == \
        pytest.approx(maps0.total_mass_kg, rel=1e-12)


def test_a_cycle_cut_agrees_with_the_multibody_car(base_runs):
    """FTP-75's first 60 s, toe 0.2 deg and camber -1 deg: the rolling loss, the toe, the
    wheel loads of the two models (docs/kcmap.md holds the whole cycle to 0.1 %, 0.003 deg
    and 1 %); the K&C-map vehicle's energy audit closes (a conservation check of its own
    integrator, its maps' springs and dampers, the brakes' constraint forces)."""
    f = figures(base_runs["kcmap"], base_runs["multibody"])
    assert abs(f["rolling_loss_rel"]) < 5e-4
    assert abs(f["drive_work_rel"]) < 2e-3
    assert f["toe_rms_deg"] < 0.004
    assert f["wheel_load_rms_rel"] < 0.005
    s = base_runs["kcmap"].summary
    assert s["energy_balance_residual_rel"] < 1e-5
    audit = s["energy_audit_J"]
    assert audit["suspension_damping_J"] > 0.0 and audit["brake_work_J"] > 0.0
    assert abs(audit["integrator_spring_loss_J"]) < 1e-3 * audit["suspension_damping_J"]
    # the dynamic toe is the maps': it moves as the multibody car's does
    ts = base_runs["kcmap"].timeseries
    mb = base_runs["multibody"].timeseries
    assert ts["toe_FL_deg"].max() - ts["toe_FL_deg"].min() == pytest.approx(
        mb["toe_FL_deg"].max() - mb["toe_FL_deg"].min(), rel=0.1)
    assert s["model"] == "kcmap" and s["kcmap_key"]


def test_a_bushing_change_moves_both_models_the_same_way(tmp_path, ftp_cut, base_runs):
    """A softer rear toe link (3 instead of 9 kN/mm): the rear axle's lateral compliance
    steer grows, the static side forces of toe-in and negative camber toe the rear wheels
    in further, and the rolling loss rises; the maps follow the vehicle file, and the K&C-map
    vehicle's change is the multibody car's within 25 %."""
    toml = tmp_path / "soft.toml"
    toml.write_text('[suspension.bushings.rear.TIEROD]\naxial_N_per_m = 3.0e6\n')
    veh = load_vehicle(str(toml))
    key = km.cache_key("compliant", veh.suspension.overrides(), ALIGNED)
    assert key != km.cache_key("compliant", None, ALIGNED)
    soft = {m: run_cycle(ftp_cut, m, vehicle=str(toml), alignment=ALIGNED, thermal="warm")
            for m in ("kcmap", "multibody")}
    assert soft["kcmap"].summary["kcmap_key"] == key
    change = {m: soft[m].summary["rolling_loss_J"] / base_runs[m].summary["rolling_loss_J"]
              - 1.0 for m in soft}
    assert change["multibody"] > 1e-4 and change["kcmap"] > 1e-4
    assert change["kcmap"] == pytest.approx(change["multibody"], rel=0.25)


def test_the_same_inputs_never_derive_twice(tmp_path, maps0):
    """A fresh process finds the maps in the cache (nothing derived), the key holds the
    inputs: another alignment, another suspension, another key."""
    code = ("from mjroll.kcmap import maps\nfrom mjroll.vehicle import Alignment\n"
            "m = maps.maps_for('compliant', None, Alignment())\n"
            "print(len(maps.DERIVED), m.key)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=600, env=dict(os.environ))
    assert p.returncode == 0, p.stderr
    derived, key = p.stdout.split()
    assert derived == "0" and key == maps0.key
    keys = {km.cache_key("compliant", None, Alignment()), km.cache_key("rigid", None, None),
            km.cache_key("compliant", None, ALIGNED),
            km.cache_key("compliant", {"anti_roll_bar_Nm_per_deg": {"rear": 200.0}}, None)}
    assert len(keys) == 4


@needs_numba
def test_interpreted_reference_gives_the_compiled_numbers_bit_for_bit(tmp_path, maps0):
    """A short trace with toe and camber from a cold start, and a short curved, graded,
    banked class B route (the path follower's law in the vehicle's step): every series
    column and every audit term the same in a compiled and an interpreted process."""
    km.maps_for("compliant", None, ALIGNED)    # into the cache for the two processes
    got = {}
    for name, interp in (("compiled", False), ("interpreted", True)):
        env = dict(os.environ)
        env.pop("MJROLL_PURE_PYTHON", None)
        if interp:
            env["MJROLL_PURE_PYTHON"] = "1"
        out = tmp_path / f"{name}.npz"
        p = subprocess.run([sys.executable, str(HERE / "kcmap_probe.py"), str(out)], env=env,
                           capture_output=True, text=True, timeout=900)
        assert p.returncode == 0, p.stderr
        assert p.stdout.strip() == name
        got[name] = dict(np.load(out))
    a, b = got["compiled"], got["interpreted"]
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(b[k], a[k], err_msg=k)
    assert a["route_rolling_loss_J"][0] > 0.0 and np.abs(a["route_y_m"]).max() > 1.0


def test_cli_writes_the_maps_and_runs_the_vehicle(tmp_path, capsys, maps0):
    path = tmp_path / "maps.json"
    assert main(["kc", "--maps", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["key"] == maps0.key and out["figures"]["front"]["wheel_rate_Npm"] > 1e4
    doc = json.loads(path.read_text())
    assert doc["format"] == km.FORMAT
    row = doc["corners"]["FL"]["rows"][0]
    assert set(row) >= {"rack_mm", "travel_mm", "toe_deg", "camber_deg", "wheel_centre_mm",
                        "spring_force_N", "damping_Nspm", "carrier_rotation_deg"}
    assert len(doc["corners"]["FL"]["rows"]) == len(km.RACK_M) * len(km.TRAVEL_M)
    assert len(doc["corners"]["RL"]["rows"]) == len(km.TRAVEL_M)
    assert np.array(doc["compliance"]["front"]["matrix"]).shape == (12, 10)
    # toe-in positive, camber negative with the top inboard: bump at the front toes out
    rows = {r["travel_mm"]: r for r in doc["corners"]["FL"]["rows"] if r["rack_mm"] == 0.0}
    assert rows[45.0]["toe_deg"] < rows[-45.0]["toe_deg"]
    assert rows[45.0]["camber_deg"] < rows[-45.0]["camber_deg"]
    assert main(["kc", "--maps", str(tmp_path / "maps.csv")]) == 2
    assert "--maps" in capsys.readouterr().err
    assert main(["kc", "--toe", "0.2"]) == 2
    cyc = tmp_path / "short.csv"
    cyc.write_text("time_s,speed_kmh\n0,0\n2,0\n8,25\n12,0\n14,0\n")
    assert main(["run", str(cyc), "--model", "kcmap", "--out", str(tmp_path / "run"),
                 "--json", "--thermal", "off"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["model"] == "kcmap" and s["kcmap_key"] == maps0.key
    assert main(["run", str(cyc), "--model", "kcmap", "--rerun", str(tmp_path / "r.rrd")]) == 2
    assert "multibody" in capsys.readouterr().err
