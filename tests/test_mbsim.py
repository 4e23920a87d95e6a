"""The multibody loop on the small test car: tracking, outputs, health checks."""

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

import mb_testcar as tc
from mjroll.driver import DriverParams, Trace
from mjroll.errors import InputError, SimulationError
from mjroll.multibody.sim import SimOptions, loop_closure_gap_m, simulate_cycle
from mjroll.multibody.tyre_element import TyreElementParams
from mjroll.tyre import get_model

CYCLES = Path(__file__).resolve().parents[1] / "cycles"


def _segment(name, t_end):
    data = np.genfromtxt(CYCLES / name, delimiter=",", names=True)
    keep = data["time_s"] <= t_end
    return Trace(data["time_s"][keep], data["speed_kmh"][keep] / 3.6)


def _driver(**kw):
    return DriverParams(mass_kg=tc.MASS, wheel_radius_m=0.36, wheel_inertia_kgm2=tc.WHEEL_IYY,
                        **kw)


@pytest.fixture(scope="module")
def ftp_run():
    m, d = tc.build(toe_deg=0.2)
    return simulate_cycle(m, d, _segment("ftp75.csv", 130.0), get_model("constant").fast(),
                          driver_params=_driver())


def test_tracking_on_ftp75_segment(ftp_run):
    s = ftp_run.summary
    assert s["tracking_max_abs_kmh"] <= 0.5
    assert s["tracking_rms_kmh"] <= 0.1
    assert ftp_run.series["speed_mps"].max() > 12.0   # the segment reaches 50 km/h
    # the summary's tracking is taken at the 100 Hz control rate: it bounds the 10 Hz samples
    sampled = np.abs(ftp_run.series["speed_mps"] - ftp_run.series["target_speed_mps"]).max()
    assert s["tracking_max_abs_kmh"] >= sampled * 3.6 - 1e-9


def test_energy_balance_closes(ftp_run):
    e = ftp_run.energy
    assert ftp_run.summary["energy_balance_residual_rel"] <= 0.005
    assert e["drive_work_J"] > 1e5
    # every term is accounted for: dissipations are non-negative
    for k in ("brake_work_J", "rolling_resistance_work_J", "long_slip_work_J",
              "lat_slip_work_J", "suspension_damping_J", "tyre_vertical_damping_J"):
        assert e[k] >= -1e-6, k


def test_rolling_resistance_work_matches_tyre_loss(ftp_run):
    """With the constant-RRC model the tyre's loss is F_rr |V|; the element applies it as a
    moment F_rr h about the spin axis: the two integrals agree to the wheel slip."""
    e = ftp_run.energy
    assert e["rolling_resistance_work_J"] == pytest.approx(ftp_run.summary["rolling_loss_J"],
                                                           rel=0.01)
    # and it is the RRC times the load times the distance
    assert ftp_run.summary["rolling_loss_J"] == pytest.approx(
        get_model("constant").rrc * 9.81 * tc.MASS * ftp_run.summary["distance_m"], rel=0.01)


def test_outputs_are_decimated_and_carry_per_wheel_columns(ftp_run):
    s = ftp_run.series
    dt = np.diff(s["time_s"])
    assert np.allclose(dt, 0.1, atol=1e-9)
    for c in ("FL", "FR", "RL", "RR"):
        for q in ("fz_{}_N", "toe_{}_rad", "camber_{}_rad", "slip_angle_{}_rad"):
            assert q.format(c) in s
    summ = ftp_run.summary
    for k in ("timestep_s", "loop_closure_max_m", "energy_balance_residual_rel"):
        assert k in summ
    assert summ["timestep_s"] == 0.002


def test_braking_load_transfer_sign(ftp_run):
    """Braking moves load to the front axle and pitches the nose down (pitch > 0)."""
    s = ftp_run.series
    braking = s["brake_torque_Nm"] > 500.0
    braking &= s["speed_mps"] > 3.0
    assert braking.sum() > 10
    front = s["fz_FL_N"] + s["fz_FR_N"]
    steady = (s["speed_mps"] > 3.0) & (s["brake_torque_Nm"] == 0) & (s["drive_torque_Nm"] < 300)
    assert front[braking].mean() > front[steady].mean() + 100.0
    assert s["pitch_rad"][braking].mean() > s["pitch_rad"][steady].mean()


def test_progress_and_rate_option():
    m, d = tc.build()
    calls = []
    run = simulate_cycle(m, d, Trace([0, 1, 4, 6], [0, 0, 5, 0]), get_model("constant").fast(),
                         driver_params=_driver(), options=SimOptions(output_rate_hz=5.0,
                                                                     settle_s=0.2),
                         progress=calls.append)
    assert calls[-1] == 1.0 and calls == sorted(calls) and len(calls) > 20
    assert np.allclose(np.diff(run.series["time_s"]), 0.2)


def test_blow_up_raises_simulation_error_naming_the_time(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)   # MuJoCo warns here; its log must not reach the cwd
    m, d = tc.build()
    stiff = TyreElementParams(radial_stiffness_Npm=5e8)  # explicit spring far beyond dt
    with pytest.raises(SimulationError, match=r"t = \d+\.\d+ s"):
        simulate_cycle(m, d, Trace([0, 1, 4], [0, 0, 5]), get_model("constant").fast(),
                       driver_params=_driver(), tyre_params=stiff,
                       options=SimOptions(settle_s=0.0))


def test_nan_from_tyre_raises_simulation_error(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    m, d = tc.build()
    def bad(fz, v, a, g):
        return (math.nan if v > 1.0 else 0.0), 0.0, 0.0, 0.0
    with pytest.raises(SimulationError, match="NaN|unstable|exploding"):
        simulate_cycle(m, d, Trace([0, 1, 5], [0, 0, 5]), bad, driver_params=_driver(),
                       options=SimOptions(settle_s=0.0))
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_mujoco_warnings_leave_no_log_file_in_the_working_directory(tmp_path, monkeypatch,
                                                                    capfd):
    import mjroll.multibody  # noqa: F401  (switches MuJoCo's log file and console off)

    monkeypatch.chdir(tmp_path)
    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body></worldbody></mujoco>")
    d = mujoco.MjData(m)
    d.qfrc_applied[0] = math.nan
    mujoco.mj_step(m, d)
    # the warning happened (mjroll's health checks read this counter) ...
    assert d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number \
        + d.warning[mujoco.mjtWarning.mjWARN_BADQVEL].number > 0
    # ... and reached neither a MUJOCO_LOG.TXT in the cwd nor stdout (--json stays clean)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert "WARNING" not in capfd.readouterr().out


def test_loop_closure_gap_is_the_anchor_distance():
    xml = """<mujoco><worldbody>
      <body name="a" pos="0 0 1"><freejoint/><geom size="0.1" contype="0" conaffinity="0"/></body>
      <body name="b" pos="0.3 0.4 1"><freejoint/><geom size="0.1" contype="0" conaffinity="0"/></body>
      </worldbody><equality><connect body1="a" body2="b" anchor="0 0 0"/></equality></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert loop_closure_gap_m(m, d) == pytest.approx(0.0, abs=1e-12)  # closed as defined
    d.qpos[7:10] += (0.3, 0.4, 0.0)                 # pull body b away by 0.5 m
    mujoco.mj_forward(m, d)
    assert loop_closure_gap_m(m, d) == pytest.approx(0.5, rel=1e-9)


def test_solver_option_is_set_for_the_run_and_restored():
    """``SimOptions.solver`` sets MuJoCo's constraint solver for the run only: the summary
    names it, the model's own solver is back afterwards, a short run follows the same speed
    trace with PGS as with the model's solver once it moves (a different solver, the same
    physics), and
    an unknown name is an input error naming the option."""
    with pytest.raises(InputError, match="solver"):
        SimOptions(solver="Jacobi")
    m, d = tc.build()
    own = int(m.opt.solver)
    trace = Trace([0, 1, 4, 6], [0, 0, 5, 0])
    runs = {}
    for solver in ("PGS", None):
        runs[solver] = simulate_cycle(m, d, trace, get_model("constant").fast(),
                                      driver_params=_driver(),
                                      options=SimOptions(solver=solver, settle_s=0.2))
        assert int(m.opt.solver) == own
    assert runs["PGS"].summary["solver"] == "mjSOL_PGS"
    assert runs[None].summary["solver"] == mujoco.mjtSolver(own).name
    # once the trace moves off (the short settling still rings differently at rest), to
    # 2 mm/s on a 5 m/s hill (measured 0.5 mm/s: the solvers stop at different residuals)
    moving = runs[None].series["time_s"] >= 1.0
    assert np.allclose(runs["PGS"].series["speed_mps"][moving],
                       runs[None].series["speed_mps"][moving], atol=2e-3)


def test_a_run_that_starts_moving_starts_rolling():
    """A trace at 5 m/s from its first instant: the settled car is set rolling at 5 m/s
    (sim.start_rolling) and holds it from the first sample, the energy books closed."""
    m, d = tc.build()
    run = simulate_cycle(m, d, Trace([0, 5], [5, 5]), get_model("constant").fast(),
                         driver_params=_driver())
    v = run.series["speed_mps"]
    assert v[0] == pytest.approx(5.0, abs=1e-3)
    assert np.max(np.abs(v - 5.0)) < 0.02
    assert run.summary["energy_balance_residual_rel"] < 1e-3


def test_multibody_model_through_run_cycle():
    """The registered model on the real MJCF SUV, a 40 s urban segment."""
    from mjroll.cycles import Cycle, load_cycle
    from mjroll.run import required_columns, run_cycle

    ftp = load_cycle("ftp75")
    keep = ftp.time_s <= 40.0
    cyc = Cycle("ftp75-40s", ftp.time_s[keep], ftp.speed_mps[keep])
    res = run_cycle(cyc, "multibody", tyre_model="constant", thermal="off",
                    options={"settle_s": 0.5})
    s = res.summary
    assert s["speed_error_max_kmh"] <= 0.5 and s["speed_error_rms_kmh"] <= 0.1
    assert s["energy_balance_residual_rel"] <= 0.005
    assert 0.0 < s["loop_closure_max_m"] < 1e-3
    from mjroll.multibody.sim import DEFAULT_TIMESTEP_S

    assert s["timestep_s"] == DEFAULT_TIMESTEP_S
    assert set(required_columns()) <= set(res.timeseries.columns)
    # zero alignment, constant RRC: the loss is the conventional one to the distance driven
    assert s["rolling_loss_rel_diff"] == pytest.approx(0.0, abs=5e-3)


@pytest.mark.parametrize("suspension", ["compliant", "rigid"])
def test_default_settings_keep_the_loss_at_half_the_step(suspension):
    """The run's default settings (``discrete`` at 5 ms, the model's CG solver, the EBM
    tyre every 4th step, a cold start) against the same run at 2.5 ms, on FTP-75's first
    hill (0-125 s, rest to rest), for both suspensions. Bounds from the documented step
    check (docs/multibody_sim.md, "Time step, integrator and solver"): the whole cycle's
    loss within 0.01 % of the half-step run, here ten times tighter (1e-5; measured about
    1e-6 on this segment); every wheel's dynamic toe within 0.005 deg (measured 0.0006 deg
    compliant, 0.0023 deg rigid); the energy residual <= 0.05 % and the loop closure
    <= 0.1 mm at both steps."""
    from mjroll.cycles import Cycle, load_cycle
    from mjroll.multibody import build, sim
    from mjroll.run import run_cycle

    ftp = load_cycle("ftp75")
    keep = ftp.time_s <= 125.0
    cyc = Cycle("ftp75-hill1", ftp.time_s[keep], ftp.speed_mps[keep])
    opts = {"suspension": suspension}
    ref = run_cycle(cyc, "multibody", options=opts)
    s = ref.summary
    assert (s["timestep_s"], s["integrator"], s["suspension"]) == (
        sim.DEFAULT_TIMESTEP_S, f"mjINT_{sim.DEFAULT_INTEGRATOR.upper()}", suspension)
    assert s["solver"] == f"mjSOL_{build.SOLVER}"
    half = run_cycle(cyc, "multibody", options={**opts,
                                                "timestep_s": 0.5 * sim.DEFAULT_TIMESTEP_S})
    h = half.summary
    assert h["timestep_s"] == 0.5 * sim.DEFAULT_TIMESTEP_S
    assert s["rolling_loss_J"] == pytest.approx(h["rolling_loss_J"], rel=1e-5)
    a, b = ref.timeseries, half.timeseries
    assert np.array_equal(a["time_s"].to_numpy(), b["time_s"].to_numpy())
    for c in ("FL", "FR", "RL", "RR"):
        assert np.max(np.abs(a[f"toe_{c}_deg"] - b[f"toe_{c}_deg"])) < 0.005
    for x in (s, h):
        assert x["energy_balance_residual_rel"] <= 5e-4
        assert x["loop_closure_max_m"] <= 1e-4


def test_exemplary_cycle_is_eudc_then_first_ece15():
    from mjroll.multibody.alignment_figure import exemplary_cycle

    c = exemplary_cycle()
    # EUDC 6 954.9 m + ECE-15 1 014.6 m (cycles/SOURCES.md), 400 s + 195 s (+1 s joint)
    assert c.distance_m == pytest.approx(6954.9 + 1014.6, abs=1.0)
    assert c.duration_s == pytest.approx(596.0)
    assert c.speed_mps.max() * 3.6 == pytest.approx(120.0)


def test_run_plot_writes_fig3_for_multibody(tmp_path):
    from mjroll.cli import main

    cyc = tmp_path / "c.csv"
    cyc.write_text("time_s,speed_kmh\n0,0\n2,0\n8,25\n12,0\n13,0\n")
    out = tmp_path / "o"
    assert main(["run", str(cyc), "--model", "multibody", "--tyre-model", "constant",
                 "--out", str(out), "--plot", "--quiet"]) == 0
    assert (out / "fig03_dynamic_alignment.png").stat().st_size > 10_000
    import pandas as pd
    ts = pd.read_parquet(out / "timeseries.parquet")
    # dynamic toe and camber: they move while the car accelerates and brakes
    assert ts["camber_FL_deg"].max() - ts["camber_FL_deg"].min() > 0.05


def test_suv_waits_at_a_red_light_without_creep_or_chatter():
    """The MJCF SUV drives off, stops, and waits 40 s braked: after the stop's rocking it
    moves less than 0.1 mm (issue: 1 mm) and the speed settles to zero (no chatter)."""
    from mjroll.multibody.model import load_model

    m, _ = load_model()
    d = mujoco.MjData(m)
    trace = Trace([0, 1, 6, 11, 51], [0, 0, 8, 0, 0])
    run = simulate_cycle(m, d, trace, get_model("constant").fast(),
                         driver_params=DriverParams(mass_kg=1936.0, wheel_radius_m=0.347),
                         options=SimOptions(settle_s=0.5, timestep_s=0.005, road_z_m=0.0))
    s = run.series
    wait = s["time_s"] >= 15.0
    x = s["x_m"][wait]
    assert x.max() - x.min() < 1e-4
    late = s["time_s"] >= 18.0
    assert np.abs(s["speed_mps"][late]).max() < 1e-3


def test_vehicle_that_the_mjcf_does_not_describe_is_refused():
    from dataclasses import replace

    from mjroll.cycles import Cycle
    from mjroll.run import run_cycle
    from mjroll.vehicle import load_vehicle

    v = load_vehicle(None)
    heavy = replace(v, mass_kg=2100.0, front=replace(v.front, stiffness_N_per_m=20000.0))
    cyc = Cycle("c", np.array([0.0, 5.0]), np.array([0.0, 0.0]))
    with pytest.raises(InputError, match="mass_kg, front.stiffness_N_per_m"):
        run_cycle(cyc, "multibody", vehicle=heavy)
