"""The K&C-map vehicle: its maps against the rig they come from, its runs against the
multibody car's, its energy balance, its cache, its commands.

Lean on purpose: the maps are derived twice (the default SUV and a vehicle file, some 10 s
each on a cold cache), the runs are 9 s of a trace in one interpreted subprocess (the
reference: benchmarks/bench_kcmap.py --bitwise holds the compiled step to it bit for bit,
and runs the whole cycles and routes of docs/kcmap.md; tests/test_compare.py runs the
compiled step)."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjroll.cli import main
from mjroll.kcmap import maps as km
from mjroll.kcmap_validation import FTP_ALIGNMENT
from mjroll.multibody import hardpoints as hp
from mjroll.vehicle import Alignment, load_vehicle

HERE = Path(__file__).resolve().parent
ALIGNED = Alignment(**FTP_ALIGNMENT)
#: the rear lower arm's rear bushing at half its axial rate (0.125 MN/m, the low end of its
#: production band, docs/kc.md)
SOFT_TOML = '[suspension.bushings.rear.LCA_B]\naxial_N_per_m = 1.25e5\n'


@pytest.fixture(scope="module")
def maps0():
    """The default car's maps at toe 0.2 deg, camber -1 deg (derived once, then cached)."""
    return km.maps_for("compliant", None, ALIGNED)


@pytest.fixture(scope="module")
def soft_file(tmp_path_factory):
    from mjroll.vehicle import default_vehicle

    p = tmp_path_factory.mktemp("veh") / "soft.toml"
    p.write_text(default_vehicle().to_toml() + "\n" + SOFT_TOML)
    return p


@pytest.fixture(scope="module")
def probe(maps0, soft_file, tmp_path_factory):
    """Both models on the probe's 9 s trace, the default car and the soft vehicle file, in
    an interpreted process (the maps from the cache this process filled)."""
    km.vehicle_maps(load_vehicle(str(soft_file)), None, ALIGNED)
    out = tmp_path_factory.mktemp("probe") / "probe.json"
    env = dict(os.environ, MJROLL_PURE_PYTHON="1")
    p = subprocess.run([sys.executable, str(HERE / "kcmap_probe.py"), str(out),
                        str(soft_file)], env=env, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    doc = json.loads(out.read_text())
    assert doc["interpreted"] is True
    return doc


def _rig(alignment):
    """The rig the maps are measured on: pads at the design contact points."""
    return km.design_rig("compliant", None, alignment)


def _check_point(maps0, rig, rack, tol_deg):
    """The maps at the rig's state (its pads moved, the rack held at ``rack``) against the
    rig's wheel centre (within ``tol_deg`` x 10 mm/deg), toe and camber, FL and RL."""
    from mjroll.kcmap.maps import _interp_line, _toe_camber
    from mjroll.multibody.linkage import shim_rotation
    from mjroll.multibody.model import measure_toe_camber

    for c in ("FL", "RL"):
        ci = hp.CORNERS.index(c)
        axle = hp.axle_of(c)
        wc = rig.wheel_centre(c) - rig.data.xpos[rig.info.chassis_body]
        z = wc[2] - maps0.design_wc_m[ci, 2]
        front = axle == "front"
        k = min(int(np.searchsorted(maps0.rack_m, rack, side="right")) - 1,
                len(maps0.rack_m) - 2) if front else 2
        w = (rack - maps0.rack_m[k]) / (maps0.rack_m[1] - maps0.rack_m[0]) if front else 0.0
        q = ((1 - w) * _interp_line(maps0.curves[ci, k], maps0.travel_m, z)
             + w * _interp_line(maps0.curves[ci, k + 1], maps0.travel_m, z))
        toe, cam = measure_toe_camber(rig.data, rig.info, c)
        shim = shim_rotation(c, maps0.alignment_rad[f"toe_{axle}_rad"],
                             maps0.alignment_rad[f"camber_{axle}_rad"])
        t_m, c_m = _toe_camber(*q[2:5], hp.side_sign(c), shim)
        assert math.degrees(t_m) == pytest.approx(math.degrees(toe), abs=tol_deg), (c, rack)
        assert math.degrees(c_m) == pytest.approx(math.degrees(cam), abs=tol_deg), (c, rack)
        tol_m = 10e-3 * tol_deg
        assert q[0] == pytest.approx(wc[0] - maps0.design_wc_m[ci, 0], abs=tol_m), (c, rack)
        assert q[1] == pytest.approx(wc[1] - maps0.design_wc_m[ci, 1], abs=tol_m), (c, rack)


def test_maps_reproduce_the_rig_between_their_points(maps0):
    """Off the maps' travel grid (37 mm) at a rack line (15 mm) the rig's toe and camber
    within 0.003 deg and its wheel centre within 0.03 mm (static alignment included);
    between rack lines (7 mm: the front maps are linear between lines 15 mm apart, about
    4 deg of road-wheel steer) within 0.03 deg and 0.3 mm; under a combined load (braking
    at the contact with a side force and an aligning moment on both front wheels, the rack
    coupling them) the linear compliance gives the rig's toe and camber change within 5 %;
    the bounce test's wheel rate and the roll test's stiffness the maps predict are the
    rig.s within 1 and 4 % (the roll figure linearised at the design state against the
    rig.s +-1 deg)."""
    from mjroll.multibody.model import measure_toe_camber

    rig = _rig(ALIGNED)
    for rack, tol_deg in ((0.015, 0.003), (0.007, 0.03)):
        rig.reset()
        rig.solve(pad_dz_m={c: 0.037 for c in hp.CORNERS}, rack_m=rack)
        _check_point(maps0, rig, rack, tol_deg)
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
    # the bounce and roll tests of the rig against what the maps predict of them
    figs = km.map_figures(maps0)
    half = {c: abs(float(rig.contact_point(c)[1] - rig.data.xpos[rig.info.chassis_body][1]))
            for c in hp.CORNERS}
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
        assert figs[axle]["roll_stiffness_Nm_per_rad"] == pytest.approx(roll, rel=0.04), axle
    # the unsprung mass: more than the wheel, less than a whole corner; the whole car's
    # mass is the multibody car's
    for i in range(4):
        m = maps0.hub_mass_kg[i] + maps0.wheel_mass_kg[i]
        assert hp.WHEEL_MASS_KG + 10.0 < m < 60.0
    assert maps0.chassis_mass_kg + sum(maps0.hub_mass_kg + maps0.wheel_mass_kg) == \
        pytest.approx(maps0.total_mass_kg, rel=1e-12)


def test_the_compliance_follows_the_travel_and_the_brake_s_wind_up(maps0):
    """Every wheel braked (350 N m about the spin axis, between the wind-up table's points)
    at 15 mm of rebound (between the compliance's travels), the pads' forces at the tyres'
    points: the maps (matrices interpolated in the travel, the wind-up's remainder in the
    moment) give the rig's toe within 0.004 deg (measured 0.0007 front, 0.0025 rear),
    where the design state's linear compliance misses the rear's by 0.036 deg."""
    from mjroll.multibody.linkage import shim_rotation
    from mjroll.multibody.model import measure_toe_camber

    my, dz = 350.0, -0.015
    rel = maps0.contact_offset_m
    pads = {c: dz for c in hp.CORNERS}
    loads = {}
    for i, c in enumerate(hp.CORNERS):
        f = np.array([my / rel[i, 2], 0.0, 0.0])
        loads[c] = {"force": tuple(f), "at": "centre", "moment": tuple(np.cross(rel[i], f))}
    rig = _rig(ALIGNED)
    rig.solve(pad_dz_m=pads)
    km._solve_on_tyre_points(rig, loads, pads)
    k0 = int(np.argmin(np.abs(maps0.rack_m)))
    for a, axle in enumerate((hp.FRONT_CORNERS, hp.REAR_CORNERS)):
        c = axle[0]
        i = hp.CORNERS.index(c)
        z = (rig.wheel_centre(c)[2] - rig.data.xpos[rig.info.chassis_body][2]
             - maps0.design_wc_m[i, 2])
        L = np.concatenate([np.r_[loads[w]["force"][:2], loads[w]["moment"]] for w in axle])
        C = np.array([[np.interp(z, maps0.compliance_travel_m,
                                 maps0.compliance_by_travel[:, a, r, k]) for k in range(10)]
                      for r in range(12)])
        rem = np.array([np.interp(my, maps0.windup_my_Nm, maps0.windup_remainder[:, a, r])
                        for r in range(12)])
        q = km._interp_line(maps0.curves[i, k0], maps0.travel_m, z)
        axle_name = hp.axle_of(c)
        shim = shim_rotation(c, getattr(ALIGNED, f"toe_{axle_name}_rad"),
                             getattr(ALIGNED, f"camber_{axle_name}_rad"))
        toe_maps = km._toe_camber(*(q[2:5] + (C @ L + rem)[:3]), 1.0, shim)[0]
        toe_linear = km._toe_camber(*(q[2:5] + (maps0.compliance[a] @ L)[:3]), 1.0, shim)[0]
        toe_rig = measure_toe_camber(rig.data, rig.info, c)[0]
        assert math.degrees(toe_maps - toe_rig) == pytest.approx(0.0, abs=0.004), c
        if axle_name == "rear":
            assert abs(math.degrees(toe_linear - toe_rig)) > 0.02


def test_the_cache_derives_once_and_keys_the_inputs(maps0, soft_file):
    """Read back from the disk cache (nothing derived, the same arrays), for any static
    alignment (the maps are measured at the design alignment; the run's is the wheel's
    rotation on its carrier); the key holds the suspension's inputs: another suspension,
    bar or bushing, another key."""
    km._MEMORY.clear()
    n = len(km.DERIVED)
    for al in (ALIGNED, Alignment()):
        again = km.maps_for("compliant", None, al)
        assert len(km.DERIVED) == n and again is not maps0 and again.key == maps0.key
        np.testing.assert_array_equal(again.curves, maps0.curves)
        np.testing.assert_array_equal(again.compliance, maps0.compliance)
        assert again.alignment_rad["camber_front_rad"] == al.camber_front_rad
    soft = load_vehicle(str(soft_file)).suspension.overrides()
    keys = {km.cache_key("compliant", None), km.cache_key("rigid", None),
            km.cache_key("compliant", {"anti_roll_bar_Nm_per_deg": {"rear": 200.0}}),
            km.cache_key("compliant", soft)}
    assert len(keys) == 4


def test_a_short_trace_agrees_with_the_multibody_car(probe):
    """9 s (0-30 km/h in 4 s and a stop in 3 s), toe 0.2 deg and camber -1 deg: the rolling
    loss, drive work, toe and wheel loads of the two models (docs/kcmap.md gives FTP-75's
    figures); the K&C-map vehicle's energy audit closes (its integrator, the
    maps' springs and dampers, the brakes' constraint forces)."""
    b = probe["base"]
    f = b["figures"]
    # measured: -0.005 %, 0.0073 deg (most of it in the stop at 2.8 m/s^2 and the rocking
    # after it, docs/kcmap.md, "Where and why the two differ"), 0.37 %
    assert abs(f["rolling_loss_rel"]) < 3e-3
    assert abs(f["drive_work_rel"]) < 2e-3
    assert f["toe_rms_deg"] < 0.012
    assert f["wheel_load_rms_rel"] < 0.02
    assert b["residual_rel"] < 1e-5
    audit = b["audit_J"]
    assert audit["suspension_damping_J"] > 0.0 and audit["brake_work_J"] > 0.0
    # the dynamic toe and load swing are the maps': they move as the multibody car's do
    # (the toe's range 12 % short: the rocking after the stop toes the front out to 0.071
    # deg against the multibody car's 0.033, in phase with it)
    assert b["toe_FL_range_deg"]["kcmap"] == pytest.approx(b["toe_FL_range_deg"]["multibody"],
                                                           rel=0.15)
    assert b["fz_FL_range_N"]["kcmap"] == pytest.approx(b["fz_FL_range_N"]["multibody"],
                                                        rel=0.05)
    assert b["model"] == "kcmap"
    # mjroll compare's ladder: every rung, each reduction's distance and cost; the K&C map
    # is nearer the multibody car than the half-cars (static toe) in loss and toe
    rows = {r["model"]: r for r in probe["ladder"]}
    assert list(rows) == ["halfcar_paper", "halfcar_reduced", "kcmap", "multibody"]
    kc = rows["kcmap"]
    assert kc["rolling_loss_rel_diff_to_multibody"] == pytest.approx(f["rolling_loss_rel"],
                                                                    abs=1e-12)
    assert kc["rms_toe_diff_max_deg"] == pytest.approx(f["toe_rms_deg"], rel=1e-9)
    for half in ("halfcar_paper", "halfcar_reduced"):
        assert abs(kc["rolling_loss_rel_diff_to_multibody"]) < abs(
            rows[half]["rolling_loss_rel_diff_to_multibody"])
        assert kc["rms_toe_diff_max_deg"] < 0.5 * rows[half]["rms_toe_diff_max_deg"]
    assert rows["multibody"]["cost_rel_to_multibody"] == 1.0
    assert all(r["wall_time_s"] > 0.0 for r in rows.values())


def test_a_bushing_change_moves_both_models_the_same_way(probe, maps0, soft_file):
    """The softer rear lower-arm bushing: the maps follow the vehicle file (another key),
    the static side forces of toe-in and negative camber steer the rear wheels further, and
    the rolling loss rises (0.21 % for the multibody car on this trace); the K&C-map
    vehicle's change is the multibody car's within 25 %."""
    soft = probe["vehicle"]
    key = km.cache_key("compliant", load_vehicle(str(soft_file)).suspension.overrides())
    assert soft["kcmap_key"] == key != maps0.key
    loss = {m: (soft["figures"]["rolling_loss_J"][m], probe["base"]["figures"]
                ["rolling_loss_J"][m]) for m in ("kcmap", "multibody")}
    change = {m: a / b - 1.0 for m, (a, b) in loss.items()}
    assert change["multibody"] > 1e-3
    assert change["kcmap"] == pytest.approx(change["multibody"], rel=0.25)


def test_cli_writes_the_maps(tmp_path, capsys, maps0):
    path = tmp_path / "maps.json"
    assert main(["kc", "--maps", str(path), "--toe", "0.2", "--camber", "-1", "--json"]) == 0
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
    rows = {r["travel_mm"]: r for r in doc["corners"]["FL"]["rows"] if r["rack_mm"] == 0.0}
    # the static alignment at design; toe-in +, camber - top inboard: bump at the front
    # toes out and gains negative camber
    assert rows[0.0]["toe_deg"] == pytest.approx(0.2, abs=1e-6)
    assert rows[0.0]["camber_deg"] == pytest.approx(-1.0, abs=1e-6)
    assert rows[45.0]["toe_deg"] < rows[-45.0]["toe_deg"]
    assert rows[45.0]["camber_deg"] < rows[-45.0]["camber_deg"]
    assert main(["kc", "--maps", str(tmp_path / "maps.csv")]) == 2
    assert "--maps" in capsys.readouterr().err
    assert main(["kc", "--toe", "0.2"]) == 2
    assert "--toe" in capsys.readouterr().err
    assert main(["run", "nedc", "--model", "kcmap", "--rerun", str(tmp_path / "r.rrd")]) == 2
    assert "multibody" in capsys.readouterr().err


def test_sweeps_derive_each_missing_suspension_once_before_their_workers(maps0, monkeypatch,
                                                                       tmp_path):
    """What a sweep hands its processes to derive before the runs: each suspension of a
    K&C-map run whose maps are not cached, once (a repeated one, an alignment of a cached
    one and another model's runs add nothing)."""
    from types import SimpleNamespace

    from mjroll import sweep
    from mjroll.vehicle import default_vehicle

    base = default_vehicle()
    km.maps_for("compliant", None, ALIGNED)      # the default car's maps: in memory
    path = tmp_path / "soft.toml"
    path.write_text(base.to_toml() + "\n" + SOFT_TOML.replace("1.25e5", "2.0e5"))
    soft = load_vehicle(str(path))
    assert not km.maps_cached(soft)
    got = []
    monkeypatch.setattr(sweep, "prebuild", lambda task, items, workers, what, log=None:
                        got.append((task, items, workers)))

    def spec(model, veh, suspension=None):
        return SimpleNamespace(model=model, vehicle_obj=veh, vehicle=None,
                               suspension=suspension)

    sweep.prebuild_maps([spec("kcmap", base), spec("kcmap", soft), spec("kcmap", soft),
                         spec("multibody", soft), spec("kcmap", base, "rigid")], 2)
    (task, items, workers), = got
    assert task == "mjroll.sweep:build_maps" and workers == 2
    want = [(True, None)] + ([] if km.maps_cached(base, "rigid") else [(False, "rigid")])
    assert [(v is soft, s) for v, s in items] == want
