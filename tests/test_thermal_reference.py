"""The thermal model's grid integration (mjroll.tyre.thermal.integrate_modes, rewritten for
speed) against the implementation it replaced (tests/thermal_reference.py, unchanged from
mjroll 6eecd3d): the same numbers to round-off, on a half-car's FTP-75 inputs, on an
irregular grid with distinct and repeated wheels, and in a whole run's outputs."""

import math

import numpy as np
import pytest

import thermal_reference as ref
from mjroll import halfcar
from mjroll.cycles import load_cycle
from mjroll.run import evaluate_tyre, make_tyre, run_cycle
from mjroll.tyre import thermal as tm
from mjroll.vehicle import CORNERS, load_vehicle


def _halfcar_inputs(cycle="ftp75"):
    """What mjroll.halfcar.simulate hands the thermal model (zero alignment: one row per
    axle), built here from its parts."""
    cyc, veh = load_cycle(cycle), load_vehicle(None)
    _, tyre = make_tyre(veh)
    t, x, _ = halfcar.simulate_states(cyc.time_s, cyc.speed_mps, veh, halfcar.DEFAULT_RATE_HZ)
    v = np.interp(t, cyc.time_s, cyc.speed_mps)
    ff, fr = halfcar.axle_loads_N(x, veh)
    fz = np.stack([0.5 * ff, 0.5 * fr])
    res = evaluate_tyre(tyre, fz, v[None, :], np.zeros((2, 1)), np.zeros((2, 1)))
    p_rr = np.broadcast_to(res.rolling_resistance_N, fz.shape) * v
    p_oth = np.broadcast_to(res.loss_power_W, fz.shape) - p_rr
    return cyc, tyre, t, p_rr, p_oth, v, fz


def _compare(new, old, n_rows, full=True):
    """Every output of a ThermalSeries against the former one's."""
    for name in ("loss_J", "loss_rolling_base_J", "extra_temperature_J", "extra_pressure_J"):
        np.testing.assert_allclose(getattr(new, name), getattr(old, name), rtol=1e-11,
                                   atol=1e-6, err_msg=name)
    if full:
        for name in ("heat_stored_J", "heat_rejected_J", "heat_to_road_J"):
            np.testing.assert_allclose(getattr(new, name), getattr(old, name), rtol=1e-10,
                                       atol=1e-6, err_msg=name)
        for name in ("scale", "temperature_factor", "pressure_factor"):
            a, b = getattr(new, name), getattr(old, name)
            assert a.shape == b.shape == (n_rows, new._grid.t.size), name
            np.testing.assert_allclose(a, b, rtol=1e-12, err_msg=name)
        for name in ("tread_temp_K", "gas_temp_K", "wheel_temp_K"):
            np.testing.assert_allclose(getattr(new, name), getattr(old, name), rtol=0,
                                       atol=1e-9, err_msg=name)
        np.testing.assert_allclose(new.pressure_Pa, old.pressure_Pa, rtol=1e-12, atol=1e-6)
        np.testing.assert_allclose(new.tread_temp_end_K(), old.tread_temp_end_K(), atol=1e-9)
        assert new.tread_temp_max_K() == pytest.approx(old.tread_temp_max_K(), abs=1e-9)
        np.testing.assert_allclose(new.pressure_end_Pa(), old.pressure_end_Pa(), rtol=1e-12)
    np.testing.assert_allclose(new.segment_scale, old.segment_scale, rtol=1e-12)


def test_half_car_inputs_give_the_former_numbers():
    """FTP-75's half-car inputs, a cold start with its warm counterfactual (one call, as the
    half-car makes it), and -7 degC alone: every output to round-off, and the loss from
    the start at the phases' bounds is the former per-segment energies' running sum."""
    cyc, tyre, t, p_rr, p_oth, v, fz = _halfcar_inputs()
    heat, beta = tm.iso_heat_W(tyre), tyre.pressure_exponent
    cold = tm.ThermalConditions().resolved(cyc.name)
    warm = tm.ThermalConditions(mode="warm").resolved(cyc.name)
    new = tm.integrate_modes(t, p_rr, p_oth, v, fz, [cold, warm], heat, beta, full=[True, False])
    old = ref.integrate_modes(t, p_rr, p_oth, v, fz, [cold, warm], heat, beta,
                              full=[True, False])
    _compare(new[0], old[0], 2)
    _compare(new[1], old[1], 2, full=False)
    assert new[0]._grid.regular                       # the einsum path
    # the loss from the start: the former series' segment energies, summed
    count = np.array([2.0, 2.0])
    dt = np.diff(t)
    e_rr = 0.5 * (p_rr[:, 1:] + p_rr[:, :-1]) * dt
    e_ot = 0.5 * (p_oth[:, 1:] + p_oth[:, :-1]) * dt
    idx = np.array([0, 1, 39, 40, 41, 5051, 12345, t.size - 2, t.size - 1])
    got = tm.cumulative_loss_J(idx, {"cold": (new[0], True), "warm": (new[1], True),
                                     "off": (new[0], False)}, count)
    for name, seg in (("cold", old[0].segment_scale * e_rr), ("warm", old[1].segment_scale * e_rr),
                      ("off", e_rr)):
        cum = np.concatenate(([0.0], np.cumsum(count @ (seg + e_ot))))
        np.testing.assert_allclose(got[name], cum[idx], rtol=1e-11, atol=1e-6, err_msg=name)
    assert got["cold"][-1] == pytest.approx(float(count @ new[0].loss_J), rel=1e-12)
    # another ambient, one mode
    c7 = tm.ThermalConditions(ambient_c=-7.0)
    _compare(tm.integrate(t, p_rr, p_oth, v, fz, c7, heat, beta),
             ref.integrate(t, p_rr, p_oth, v, fz, c7, heat, beta), 2)


def test_irregular_grid_and_repeated_wheels():
    """A grid of uneven steps (the reduceat path), four wheels of which two are the same
    (integrated once), speed per wheel, a slip loss, a tyre start and 1 Hz steps; and a
    second grid of the same size, start and end (the kept intervals must not be reused)."""
    rng = np.random.default_rng(14)
    n = 3001
    t = np.concatenate(([0.0], np.cumsum(rng.uniform(0.02, 0.3, n - 1))))
    base_v = 15.0 * (1.0 + np.sin(t / 40.0)) * (t > 20.0)
    v = np.stack([base_v, base_v * 1.01, base_v, base_v * 0.98])
    fz = np.stack([5000.0 + 300 * np.sin(t / 7.0), 4800.0 + 0 * t,
                   5000.0 + 300 * np.sin(t / 7.0), 4400.0 + 200 * np.cos(t / 5.0)])
    p_rr = 0.009 * fz * np.abs(v)
    p_oth = 0.002 * fz * np.abs(v) * (1.0 + 0.5 * np.sin(t / 3.0)) ** 2
    p_rr[2], p_oth[2] = p_rr[0], p_oth[0]              # wheel 2 is wheel 0
    conds = [tm.ThermalConditions(ambient_c=5.0, tyre_start_c=-2.0, rate_hz=1.0),
             tm.ThermalConditions(mode="warm", ambient_c=5.0, rate_hz=1.0)]
    for grid in range(2):
        new = tm.integrate_modes(t, p_rr, p_oth, v, fz, conds, 2000.0, -0.4)
        old = ref.integrate_modes(t, p_rr, p_oth, v, fz, conds, 2000.0, -0.4)
        assert new[0]._grid.rows == [0, 1, 0, 2] and not new[0]._grid.regular
        for a, b in zip(new, old):
            _compare(a, b, 4)
        idx = rng.integers(0, n, 12)
        got = tm.cumulative_loss_J(idx, {"x": (new[0], True)})["x"]
        seg = np.sum(old[0].segment_scale * 0.5 * (p_rr[:, 1:] + p_rr[:, :-1]) * np.diff(t)
                     + 0.5 * (p_oth[:, 1:] + p_oth[:, :-1]) * np.diff(t), axis=0)
        np.testing.assert_allclose(got, np.concatenate(([0.0], np.cumsum(seg)))[idx],
                                   rtol=1e-11, atol=1e-6)
        t = t.copy()
        t[1:-1] += rng.uniform(-0.005, 0.005, n - 2)    # same size, start and end


def test_run_outputs_are_the_former_ones():
    """A whole half-car run (FTP-75, cold start, 0.2 deg toe-in on the front axle, so the
    front wheels run at opposite slip angles): its time-series columns and summary against
    the former integration of the same inputs, wheel by wheel."""
    toe = math.radians(0.2)
    r = run_cycle("ftp75", "halfcar", alignment={"toe_front_rad": toe})
    ts, s = r.timeseries, r.summary
    cyc, tyre, t, _, _, v, fz = _halfcar_inputs()
    from mjroll.vehicle import Alignment

    align = Alignment.coerce({"toe_front_rad": toe})
    alpha = np.array([[align.tyre_angles_rad(c)[0]] for c in CORNERS])
    gamma = np.array([[align.tyre_angles_rad(c)[1]] for c in CORNERS])
    fz4 = fz[[0, 0, 1, 1]]
    res = evaluate_tyre(tyre, fz4, v[None, :], alpha, gamma)
    p_rr = np.broadcast_to(res.rolling_resistance_N, fz4.shape) * v * np.cos(alpha)
    p_oth = np.broadcast_to(res.loss_power_W, fz4.shape) - p_rr
    cold = tm.ThermalConditions().resolved(cyc.name)
    warm = tm.ThermalConditions(mode="warm").resolved(cyc.name)
    old, old_w = ref.integrate_modes(t, p_rr, p_oth, v, fz4, [cold, warm], tm.iso_heat_W(tyre),
                                     tyre.pressure_exponent, full=[True, False])
    np.testing.assert_array_equal(ts["time_s"].to_numpy(), t)
    for i, c in enumerate(CORNERS):
        np.testing.assert_allclose(ts[f"rr_scale_{c}"], old.scale[i], rtol=1e-12)
        np.testing.assert_allclose(ts[f"tread_temp_{c}_degC"], old.tread_temp_K[i] - 273.15,
                                   atol=1e-9)
        np.testing.assert_allclose(ts[f"gas_temp_{c}_degC"], old.gas_temp_K[i] - 273.15,
                                   atol=1e-9)
        np.testing.assert_allclose(ts[f"inflation_pressure_{c}_kPa"], old.pressure_Pa[i] / 1e3,
                                   rtol=1e-12)
        np.testing.assert_allclose(ts[f"loss_power_{c}_W"],
                                   res.loss_power_W[i] + (old.scale[i] - 1.0) * p_rr[i],
                                   rtol=1e-12, atol=1e-9)
    assert s["rolling_loss_J"] == pytest.approx(float(np.sum(old.loss_J)), rel=1e-12)
    assert s["rolling_loss_warm_J"] == pytest.approx(float(np.sum(old_w.loss_J)), rel=1e-11)
    assert s["rolling_loss_thermal_off_J"] == pytest.approx(
        float(np.sum(old.loss_rolling_base_J)) + float(np.sum(
            0.5 * (p_oth[:, 1:] + p_oth[:, :-1]) * np.diff(t))), rel=1e-11)
    assert s["cold_extra_by_cause_J"]["temperature"] == pytest.approx(
        float(np.sum(old.extra_temperature_J)), rel=1e-10)
    assert s["warm_extra_by_cause_J"]["pressure"] == pytest.approx(
        float(np.sum(old_w.extra_pressure_J)), rel=1e-9)
    hb = s["thermal_heat_balance_J"]
    assert hb["stored_J"] == pytest.approx(float(np.sum(old.heat_stored_J)), rel=1e-10)
    assert hb["to_road_J"] == pytest.approx(float(np.sum(old.heat_to_road_J)), rel=1e-10)


def test_multibody_samples_give_the_state_accessors():
    """MultibodyThermal keeps the raw states at the output rows and derives the columns
    afterwards, vectorised: each column equals WheelThermal's scalar accessor of that row's
    state (tread_temp_K, gas_temp_K, pressure_Pa, scale), exactly."""
    from types import SimpleNamespace

    wt = tm.WheelThermal(4, tm.ThermalConditions(ambient_c=-7.0, tyre_start_c=-3.0), 1900.0,
                         -0.4)
    tyres = SimpleNamespace(loss_energy_J=np.zeros(4), fz_N=np.array([5200.0, 5100.0, 4300.0,
                                                                      4400.0]),
                            rr_scale=np.ones(4))
    hook = tm.MultibodyThermal(wt, 0.004, 5)
    hook.start(tyres)
    expected = []
    for step in range(1, 40001):          # 160 s
        tyres.loss_energy_J += 0.004 * np.array([400.0, 420.0, 300.0, 310.0]) * (
            1.0 + 0.5 * math.sin(step / 300.0))
        if step % 250 == 0:           # an output row
            hook.sample()
            expected.append([(wt.tread_temp_K(i) - 273.15, wt.gas_temp_K(i) - 273.15,
                              wt.pressure_Pa(i) / 1e3, wt.scale[i]) for i in range(4)])
        if step == hook.next_step:
            hook.update(step, tyres, 20.0 + 5.0 * math.sin(step / 700.0))
    assert wt.th_t[0] > 4.0 + 1.0 and len(expected) == 160       # it warmed up
    cols = hook.columns(CORNERS)
    exp = np.array(expected)                          # (rows, wheel, quantity)
    for i, c in enumerate(CORNERS):
        for j, name in enumerate((f"tread_temp_{c}_degC", f"gas_temp_{c}_degC",
                                  f"inflation_pressure_{c}_kPa", f"rr_scale_{c}")):
            np.testing.assert_array_equal(cols[name], exp[:, i, j], err_msg=name)


def test_kept_parts_are_reused_only_for_the_same_inputs():
    """The grid's, the speed's and the loads' parts kept between runs (_grid_of,
    _speed_part, _load_part): reused for the same inputs (found by content or by the
    trace the grid comes from), never for other loads or another grid of the same size;
    and a regular grid whose blocks' sample times differ (the broadcast interpolation,
    not the matrix product) gives the former numbers too."""
    rng = np.random.default_rng(7)
    n = 2401                                      # 240 s at 10 Hz: 60 intervals of 40
    t = np.arange(n) * 0.1
    v = 12.0 * (1.0 - np.cos(t / 30.0)) + 0.5
    fz = np.stack([5200.0 + 200.0 * np.sin(t / 9.0), 4300.0 + 150.0 * np.cos(t / 7.0)])
    p_rr = 0.009 * fz * v
    p_oth = 0.001 * fz * v
    cond = [tm.ThermalConditions(ambient_c=10.0)]
    trace = (np.array([0.0, 240.0]), np.array([1.0, 2.0]), np.array([10.0]))
    a = tm.integrate_modes(t, p_rr, p_oth, v, fz, cond, 2000.0, -0.4, trace=trace)[0]
    b = tm.integrate_modes(t, p_rr, p_oth, v, fz, cond, 2000.0, -0.4, trace=trace)[0]
    assert a._grid.load is b._grid.load and a._grid.speed is b._grid.speed
    assert a._grid.lerp is not None                # evenly sampled: the matrix product
    _compare(b, ref.integrate(t, p_rr, p_oth, v, fz, cond[0], 2000.0, -0.4), 2)
    # other loads on the same trace: a new loads' part, the former numbers
    fz2 = fz * 1.1
    c = tm.integrate_modes(t, p_rr, p_oth, v, fz2, cond, 2000.0, -0.4, trace=trace)[0]
    assert c._grid.load is not a._grid.load and c._grid.speed is a._grid.speed
    _compare(c, ref.integrate(t, p_rr, p_oth, v, fz2, cond[0], 2000.0, -0.4), 2)
    # without a trace key: found by content
    e = tm.integrate_modes(t, p_rr, p_oth, v, fz, cond, 2000.0, -0.4)[0]
    assert e._grid.t is a._grid.t and e._grid.load is a._grid.load
    # the same size, ends and trace key's size but other times inside the blocks (not at
    # their starts: still 40 segments an interval), another trace key: a new grid
    t2 = t.copy()
    inside = np.arange(n) % 40 != 0
    inside[-1] = False
    t2[inside] += rng.uniform(-0.02, 0.02, int(inside.sum()))
    trace2 = (np.array([0.0, 240.0]), np.array([1.0, 2.5]), np.array([10.0]))
    d = tm.integrate_modes(t2, p_rr, p_oth, v, fz, cond, 2000.0, -0.4, trace=trace2)[0]
    assert d._grid is not a._grid and d._grid.regular and d._grid.lerp is None
    _compare(d, ref.integrate(t2, p_rr, p_oth, v, fz, cond[0], 2000.0, -0.4), 2)
