"""The thermal model in whole runs: energy over a cycle, counterfactuals against real runs,
the rate, the multibody hook (Python and compiled element), outputs, CLI and sweep axes."""

import json
import math

import numpy as np
import pytest

from mjroll.cli import main
from mjroll.cycles import Cycle, load_cycle
from mjroll.run import run_cycle
from mjroll.tyre.thermal import ThermalConditions
from mjroll.vehicle import CORNERS


@pytest.fixture(scope="module")
def ftp_cold():
    return run_cycle("ftp75", "halfcar")


def test_heat_stored_plus_rejected_is_the_loss_over_a_cycle(ftp_cold):
    """FTP-75, half-car, cold start: the heat the thermal masses received is the rolling
    loss the run reports (the tyre model's dissipation, scaled), and stored + rejected
    equals it; within 0.1 % (the issue's bound), in fact to round-off."""
    s = ftp_cold.summary
    hb = s["thermal_heat_balance_J"]
    assert hb["heat_in_J"] == pytest.approx(s["rolling_loss_J"], rel=1e-9)
    assert hb["stored_J"] + hb["rejected_J"] == pytest.approx(hb["heat_in_J"], rel=1e-9)
    assert 0.0 < hb["to_road_J"] < hb["rejected_J"]
    assert hb["stored_J"] > 0.0                       # the tyres end warmer than they started
    # and the loss power in the series integrates to it (to the held multiplier's steps)
    ts = ftp_cold.timeseries
    t = ts["time_s"].to_numpy()
    p = sum(ts[f"loss_power_{c}_W"].to_numpy() for c in CORNERS)
    assert np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)) == pytest.approx(
        s["rolling_loss_J"], rel=1e-3)


def test_counterfactuals_are_the_other_runs(ftp_cold):
    """A cold run's warm and thermal-off figures are what the warm and the off runs give."""
    s = ftp_cold.summary
    warm = run_cycle("ftp75", "halfcar", thermal="warm").summary
    off = run_cycle("ftp75", "halfcar", thermal="off").summary
    assert s["rolling_loss_warm_J"] == pytest.approx(warm["rolling_loss_J"], rel=1e-9)
    assert warm["rolling_loss_cold_J"] == pytest.approx(s["rolling_loss_J"], rel=1e-9)
    assert s["rolling_loss_thermal_off_J"] == pytest.approx(off["rolling_loss_J"], rel=1e-9)
    # the split by cause adds up to the cold start's extra over thermal off
    cause = s["cold_extra_by_cause_J"]
    assert cause["temperature"] + cause["pressure"] == pytest.approx(
        s["rolling_loss_J"] - s["rolling_loss_thermal_off_J"], rel=1e-9)
    assert cause["temperature"] > cause["pressure"] > 0.0
    # bag by bag: bag 1 is the cold start, the phases add up
    bags = s["cold_start_penalty_by_phase_rel"]
    assert bags["bag_1"] > bags["bag_2"] > bags["bag_3"] > 0.0
    assert sum(s["rolling_loss_cold_by_phase_J"].values()) == pytest.approx(
        s["rolling_loss_J"], rel=1e-9)
    # a colder ambient costs more
    cold7 = run_cycle("ftp75", "halfcar", thermal={"ambient_c": -7.0}).summary
    assert cold7["rolling_loss_J"] > s["rolling_loss_J"] * 1.2


def test_slow_rate_converges():
    """The default 0.25 Hz against 4 Hz: the cycle's loss within 2e-5."""
    a = run_cycle("nedc", "halfcar", thermal={"ambient_c": -7.0}).summary["rolling_loss_J"]
    b = run_cycle("nedc", "halfcar", thermal={"ambient_c": -7.0, "rate_hz": 4.0}).summary
    assert a == pytest.approx(b["rolling_loss_J"], rel=2e-5)


def test_outputs_have_the_tyre_state(ftp_cold, tmp_path):
    ts = ftp_cold.timeseries
    for c in CORNERS:
        for col in (f"tread_temp_{c}_degC", f"gas_temp_{c}_degC",
                    f"inflation_pressure_{c}_kPa", f"rr_scale_{c}"):
            assert col in ts.columns, col
    assert ts["tread_temp_FL_degC"].iloc[0] == pytest.approx(25.0)
    assert ts["inflation_pressure_FL_kPa"].iloc[0] == pytest.approx(210.0)
    assert ts["tread_temp_FL_degC"].iloc[-1] > 35.0
    from mjroll.figures import run_figures
    paths = run_figures(ftp_cold, tmp_path)
    assert (tmp_path / "tyre_thermal.png") in paths


def _short_cycle():
    t = np.arange(0.0, 91.0)
    v = np.interp(t, [0, 10, 80, 90], [0, 60, 60, 0]) / 3.6
    return Cycle("short", t, v)


@pytest.mark.parametrize("pure", [False, True])
def test_multibody_hook(pure, monkeypatch):
    """The multibody car, cold at -7 degC: the thermal masses receive the step-integrated
    loss; the Python and the compiled tyre element apply the multiplier alike; the
    counterfactual thermal-off loss (from the series) is the off run's."""
    if pure:
        monkeypatch.setenv("MJROLL_PURE_PYTHON", "1")
    cyc = _short_cycle()
    r = run_cycle(cyc, "multibody", tyre_model="constant", thermal={"ambient_c": -7.0},
                  options={"settle_s": 0.5})
    s = r.summary
    hb = s["thermal_heat_balance_J"]
    assert hb["heat_in_J"] == pytest.approx(s["rolling_loss_J"], rel=1e-3)
    assert hb["stored_J"] + hb["rejected_J"] == pytest.approx(hb["heat_in_J"], rel=1e-9)
    assert s["energy_balance_residual_rel"] <= 0.005
    scale = r.timeseries["rr_scale_FL"].to_numpy()
    assert scale[0] > 1.8 and np.all(np.diff(scale) <= 1e-12)   # warms, never cools here
    off = run_cycle(cyc, "multibody", tyre_model="constant", thermal="off",
                    options={"settle_s": 0.5}).summary
    assert s["rolling_loss_thermal_off_J"] == pytest.approx(off["rolling_loss_J"], rel=1e-3)
    test_multibody_hook.results[pure] = s["rolling_loss_J"]
    if len(test_multibody_hook.results) == 2:
        a, b = test_multibody_hook.results.values()
        assert a == pytest.approx(b, rel=1e-6)


test_multibody_hook.results = {}


def test_cli_thermal_options(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", "nedc", "--model", "halfcar", "--out", str(out), "--json",
                 "--ambient-c", "14", "--tyre-start-c", "10"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["ambient_degC"] == 14.0 and s["tyre_start_degC"] == 10.0
    assert s["thermal_mode"] == "cold" and s["rolling_loss_J"] == s["rolling_loss_cold_J"]
    assert main(["run", "wltc", "--model", "halfcar", "--out", str(tmp_path / "w"), "--json",
                 "--warm-start"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["ambient_degC"] == 23.0 and s["rolling_loss_J"] == s["rolling_loss_warm_J"]
    for args, match in ((["--thermal", "off", "--ambient-c", "5"], "--ambient-c"),
                        (["--warm-start", "--tyre-start-c", "5"], "--tyre-start-c"),
                        (["--ambient-c", "80"], "--ambient-c"),
                        (["--tyre-start-c", "nan"], "--tyre-start-c")):
        try:
            status = main(["run", "nedc", "--model", "halfcar", "--out", str(tmp_path / "x")]
                          + args)
        except SystemExit as exc:       # argparse's own usage errors
            status = exc.code
        assert status == 2
        err = capsys.readouterr().err
        assert match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_sweep_thermal_and_ambient_axes(tmp_path):
    from mjroll import sweep

    path = tmp_path / "c.csv"
    path.write_text("time_s,speed_kmh\n0,0\n20,50\n60,50\n70,0\n")
    specs = sweep.expand_grid([str(path)], ["halfcar"], [0.0], [0.0],
                              thermal=["cold", "off"], ambient_c=[23.0, -7.0])
    assert [(s.thermal, s.ambient_c) for s in specs] == [("cold", 23.0), ("cold", -7.0),
                                                           ("off", None)]
    assert len({s.key for s in specs}) == 3
    res = sweep.run_sweep(specs, tmp_path / "s", workers=1)
    t = res.results
    assert list(t["status"]) == ["ok"] * 3
    loss = dict(zip(zip(t["thermal"], t["ambient_degC"].fillna(999.0)), t["rolling_loss_J"]))
    assert loss[("cold", -7.0)] > loss[("cold", 23.0)] > loss[("off", 999.0)]
    # each is its own reference (different thermal conditions)
    assert np.allclose(t["rel_change_vs_reference"], 0.0)
    with pytest.raises(Exception, match="--ambient-c"):
        sweep.parse_temperatures("5,nope")
    with pytest.raises(Exception, match="--thermal"):
        sweep.parse_thermal_modes("cold,tepid")


def test_conventional_model_has_no_thermal():
    s = run_cycle("nedc", "conventional", tyre_model="constant").summary
    assert s["thermal_mode"] == "off" and "rolling_loss_cold_J" not in s
    assert ThermalConditions.coerce("off").enabled is False
    assert math.isfinite(load_cycle("us06").distance_m)
