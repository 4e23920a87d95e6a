"""Three real users' inputs on the multibody car, each with its energy books closed (the
audit's residual as small as on the regulated cycles, docs/multibody_sim.md):

- a phone's GPX log that starts from rest with no parked lead (1 Hz fixes with the GPS
  error model of tests/test_road_gpx.py): the speed trace starts at 0 and the car drives it;
- a trace that starts while moving (a user cycle at 50 km/h, a route CSV's speed column, a
  log cropped mid-drive): the car starts rolling in steady state, the kinetic energy of the
  start in the books, no start transient beyond the stated bounds;
- a cycle on a rough road as a user types it (``mjroll run CYCLE --roughness C``).

Short cuts of 30-40 s keep them cheap.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjroll.cli import main
from mjroll.cycles import Cycle
from mjroll.road.gpx import read_gpx, write_gpx
from mjroll.road.route import route_from_rows
from mjroll.run import run_cycle, run_route
from mjroll.vehicle import default_vehicle

KMH = 1.0 / 3.6
#: The phone's error: per horizontal axis a Gauss-Markov process of 2 m and 60 s plus 0.7 m
#: white noise (about a 5 m 95 % radius), vertically 4 m + 1.5 m (docs/roads.md, GPX).
PHONE = {"sigma_m": 2.0, "tau_s": 60.0, "white_m": 0.7, "sigma_z_m": 4.0, "tau_z_s": 60.0,
         "white_z_m": 1.5}
#: Bounds of the start transient of a trace that starts moving: the speed within 0.05 km/h
#: of the trace and every wheel load within 0.5 % of its steady mean over the first 3 s.
START_SPEED_ERROR_KMH = 0.05
START_LOAD_DEVIATION = 0.005


def _pull_away():
    """A 400 m drive from rest with no wait: 1.5 m/s^2 to 50 km/h, cruise, 1.5 m/s^2 to rest,
    3 s standing; on a straight, a 150 m-radius bend and a straight."""
    vmax, a = 50 * KMH, 1.5
    t1 = vmax / a
    cruise = (400.0 - vmax ** 2 / a) / vmax
    t = np.array([0.0, t1, t1 + cruise, 2 * t1 + cruise, 2 * t1 + cruise + 3.0])
    route = route_from_rows("phone", [0, 150, 200, 300, 600],
                            curvature_1pm=[0, 0, 1 / 150, 1 / 150, 0])
    return route, Cycle("phone", t, np.array([0.0, vmax, vmax, 0.0, 0.0]))


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_a_phone_log_from_rest_starts_at_rest(tmp_path, seed):
    """Without the parked lead the one-sided spline carried the first seconds' mean speed to
    the first fix (3.7-7.6 km/h with these seeds); mirrored at a standing end it starts at
    0 and follows the 1.5 m/s^2 pull-away within the GPS error."""
    route, cyc = _pull_away()
    f = tmp_path / "phone.gpx"
    write_gpx(f, route, cyc, noise=PHONE, seed=seed)
    g = read_gpx(f).cycle
    assert g.speed_mps[0] == 0.0
    early = g.time_s <= 8.0
    assert np.max(np.abs(g.speed_mps[early] - cyc.speed_at(g.time_s[early]))) < 1.0
    rms = np.sqrt(np.mean((g.speed_mps - cyc.speed_at(g.time_s)) ** 2))
    assert rms < 0.6                      # docs/roads.md: with GPS error, rms < 0.6 m/s
    assert g.speed_mps[-1] == 0.0         # it ends standing too


def test_a_log_cropped_mid_drive_starts_at_its_speed(tmp_path):
    """A log that starts at 50 km/h: continued oddly past its first fix, the speed there is
    the drive's within the GPS error (not pulled to 0 nor lifted)."""
    route = route_from_rows("hw", [0, 600])
    cyc = Cycle("hw", np.array([0.0, 20.0, 30.0, 40.0]),
                np.array([50.0, 50.0, 70.0, 70.0]) * KMH)
    for seed in (1, 2, 3):
        write_gpx(tmp_path / "hw.gpx", route, cyc, noise=PHONE, seed=seed)
        v0 = read_gpx(tmp_path / "hw.gpx").cycle.speed_mps[0]
        assert v0 == pytest.approx(50 * KMH, abs=5 * KMH)


def test_the_phone_log_drives_the_multibody_car(tmp_path, capsys):
    route, cyc = _pull_away()
    f = tmp_path / "phone.gpx"
    write_gpx(f, route, cyc, noise=PHONE, seed=1)
    out = tmp_path / "o"
    assert main(["run", str(f), "--out", str(out), "--quiet", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["model"] == "multibody" and s["distance_m"] == pytest.approx(400.0, rel=0.02)
    assert s["energy_balance_residual_rel"] < 1e-4
    assert s["tracking_max_abs_kmh"] < 3.0


def _moving_cycle():
    """50 km/h from the first second: 20 s cruise, then 10 s braking to rest."""
    return Cycle("at50", np.array([0.0, 20.0, 30.0, 32.0]),
                 np.array([50.0, 50.0, 0.0, 0.0]) * KMH, source="a trace at 50 km/h")


@pytest.fixture(scope="module")
def moving_run():
    return run_cycle(_moving_cycle(), "multibody")


def test_a_trace_at_speed_starts_rolling_in_steady_state(moving_run):
    ts, s = moving_run.timeseries, moving_run.summary
    t = ts["time_s"].to_numpy()
    first = t <= 3.0
    err = np.abs(ts["speed_mps"] - ts["speed_target_mps"]).to_numpy() * 3.6
    assert err[first].max() < START_SPEED_ERROR_KMH
    steady = (t > 8.0) & (t < 18.0)
    for c in ("FL", "FR", "RL", "RR"):
        fz = ts[f"fz_{c}_N"].to_numpy()
        mean = fz[steady].mean()
        assert np.max(np.abs(fz[first] - mean)) < START_LOAD_DEVIATION * mean, c
    # the tyres' temperatures start where the thermal model's start state says
    assert ts["tread_temp_FL_degC"].iloc[0] == pytest.approx(s["tyre_start_degC"], abs=0.05)
    assert s["energy_balance_residual_rel"] < 1e-4


def test_the_kinetic_energy_of_the_start_enters_the_books(moving_run):
    """From 50 km/h to rest the audit's kinetic-energy change is minus the start's: the car's
    1/2 m v^2 and the wheels' 1/2 I (v/h)^2 (h the loaded radius), by hand 190.4 kJ."""
    v = default_vehicle()
    v0 = 50 * KMH
    h = v.tyre.unloaded_radius_m - v.static_wheel_loads_N()["FL"] / 250e3
    ke = 0.5 * v.mass_kg * v0 ** 2 + 4 * 0.5 * v.wheel_spin_inertia_kgm2 * (v0 / h) ** 2
    assert ke == pytest.approx(190.4e3, rel=2e-3)
    dke = moving_run.summary["energy_by_mechanism_J"]["kinetic_energy_change_J"]
    assert -dke == pytest.approx(ke, rel=3e-3)
    # braked to rest: the brakes take most of it
    assert moving_run.summary["energy_by_mechanism_J"]["brakes_J"] > 0.8 * ke


def test_a_route_speed_column_that_starts_moving_drives_the_multibody_car(tmp_path):
    """A route CSV whose speed column starts at 50 km/h: on the route (Newton solver, road
    lookup) the car starts rolling there too."""
    f = tmp_path / "r.csv"
    f.write_text("distance_m,curvature_1pm,speed_kmh\n0,0,50\n150,0,50\n250,0.004,50\n"
                 "300,0.004,30\n340,0,0\n")
    r = run_route(f, "multibody", thermal="off")
    s, ts = r.summary, r.timeseries
    assert ts["speed_mps"].iloc[0] == pytest.approx(50 * KMH, abs=0.01)
    assert s["energy_balance_residual_rel"] < 1e-4
    assert s["lateral_offset_max_m"] < 0.3
    err = np.abs(ts["speed_mps"] - ts["speed_target_mps"]).to_numpy() * 3.6
    assert err[ts["time_s"].to_numpy() <= 3.0].max() < START_SPEED_ERROR_KMH


def test_a_cycle_on_a_rough_road_drives_the_multibody_car(tmp_path, capsys):
    trace = tmp_path / "t.csv"
    trace.write_text("time_s,speed_kmh\n0,0\n8,40\n30,40\n38,0\n")
    assert main(["run", str(trace), "--roughness", "C", "--out", str(tmp_path / "o"),
                 "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "road              t on a straight flat road of 333.5 m" in text
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert "ISO 8608 class C" in s["cycle_road"] and "ISO 8608 class C" in s["route_surface"]
    assert s["energy_balance_residual_rel"] < 1e-4
    m = s["energy_by_mechanism_J"]
    assert m["suspension_damping_J"] > 100.0 and m["tyre_vertical_J"] > 10.0
