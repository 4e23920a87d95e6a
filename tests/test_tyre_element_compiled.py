"""The compiled tyre element (mjroll.multibody._ctyre) against the element's Python path:
the same arithmetic in the same order, so the same numbers."""

import mb_testcar as tc
import mujoco
import numpy as np
import pytest

from mjroll.driver import DriverParams, Trace
from mjroll.multibody import _ctyre, sim
from mjroll.multibody.sim import SimOptions, find_vehicle_parts, simulate_cycle
from mjroll.multibody.tyre_element import TyreSet
from mjroll.tyre import get_model

pytestmark = pytest.mark.skipif(_ctyre.library() is None,
                                reason="no C compiler: the element runs its Python path")


def _run_steps(compiled, every, n_steps=1500):
    m, d = tc.build(toe_deg=0.3, camber_deg=-0.5)
    chassis, wheels = find_vehicle_parts(m)
    mujoco.mj_forward(m, d)
    ts = TyreSet(m, d, wheels, chassis, get_model("ebm").fast(), eval_every=every,
                 compiled=compiled)
    assert ts.compiled == compiled
    dt = m.opt.timestep
    for k in range(n_steps):
        mujoco.mj_step1(m, d)
        tq = 200.0 if k < 900 else -150.0      # drive, then a reversed torque
        for i in range(4):
            ts.drive_torque_Nm[i] = tq if i < 2 else 0.0
        d.xfrc_applied[chassis][1] = 800.0 if 300 < k < 700 else 0.0   # a side push
        ts.apply(dt, record=k % 7 == 0)
        mujoco.mj_step2(m, d)
    mujoco.mj_step1(m, d)
    ts.apply(0.0)
    return (np.array(ts.loss_sum_W), np.array(ts.sum_p), d.qpos.copy(), d.qvel.copy(),
            d.xfrc_applied.copy(), np.array(ts._state), ts.mirror_hits)


@pytest.mark.parametrize("every", [1, 4])
def test_compiled_element_gives_the_python_numbers(every):
    py = _run_steps(False, every)
    c = _run_steps(True, every)
    for a, b in zip(py[:-1], c[:-1]):
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)
    assert c[-1] == py[-1]                      # the same mirror reuse
    assert abs(py[2][1]) > 1e-3                 # the push moved the car sideways
    assert py[0].min() > 0.0                    # every wheel rolled with a loss


def test_compiled_run_matches_python_run():
    """A whole (short) cycle through simulate_cycle, the compiled run with the EBM lookup in
    C as well: summary, energy terms and series unchanged."""
    trace = Trace([0.0, 1.0, 6.0, 9.0, 12.0], [0.0, 0.0, 10.0, 10.0, 0.0])
    out = {}
    for compiled in (False, True):
        m, d = tc.build(toe_deg=0.2)
        orig = sim.TyreSet
        sim.TyreSet = lambda *a, _o=orig, _c=compiled, **k: _o(*a, compiled=_c, **k)
        try:
            run = simulate_cycle(m, d, trace, get_model("ebm").fast(),
                                 driver_params=DriverParams(mass_kg=tc.MASS,
                                                            wheel_radius_m=0.36,
                                                            wheel_inertia_kgm2=tc.WHEEL_IYY),
                                 options=SimOptions(settle_s=0.5, tyre_eval_every=4),
                                 tyre_table=get_model("ebm").table() if compiled else None)
        finally:
            sim.TyreSet = orig
        out[compiled] = run
    a, b = out[False], out[True]
    assert a.summary["rolling_loss_J"] > 0.0
    for k in ("rolling_loss_J", "loop_closure_max_m", "energy_balance_residual_rel",
              "tracking_max_abs_kmh"):
        assert b.summary[k] == pytest.approx(a.summary[k], rel=1e-9, abs=1e-15), k
    for k, v in a.energy.items():
        assert b.energy[k] == pytest.approx(v, rel=1e-9, abs=1e-9), k
    for k, v in a.series.items():
        np.testing.assert_allclose(b.series[k], v, rtol=1e-9, atol=1e-9, err_msg=k)


def test_ebm_lookup_in_c_gives_the_fast_path_numbers():
    """mjroll_ebm_eval repeats EBMTable.fast operation by operation: equal to the last bit,
    over loads, speeds (through standstill), slip angles and cambers beyond the table."""
    import ctypes

    lib = _ctyre.library()
    table = get_model("ebm").table()
    fast = table.fast()
    T = _ctyre.ebm_table_array(table)
    rng = np.random.default_rng(7)
    n = 4000
    cols = (np.concatenate([rng.uniform(1.0, 17000.0, n // 2), rng.uniform(0.0, 6000.0, n // 2)]),
            np.where(rng.random(n) < 0.2, rng.uniform(-0.5, 0.5, n), rng.uniform(-40, 40, n)),
            np.where(rng.random(n) < 0.1, rng.uniform(-0.2, 0.2, n), rng.normal(0, 0.02, n)),
            np.where(rng.random(n) < 0.1, rng.uniform(-0.3, 0.3, n), rng.normal(0, 0.03, n)))
    inp, out = np.zeros(4), np.zeros(4)
    args = [ctypes.c_void_p(x.ctypes.data) for x in (T, inp, out)]
    worst = 0.0
    for k in range(n):
        q = tuple(float(c[k]) for c in cols)
        inp[:] = q
        lib.mjroll_ebm_eval(*args)
        ref = fast(*q)
        assert tuple(out.tolist()) == ref, q
        worst = max(worst, abs(ref[1]))
    assert worst > 1000.0          # the probe reached real lateral forces


def test_table_of_another_tyre_is_not_used():
    """The element takes the EBM table only if it reproduces the given fast path."""
    m, d = tc.build()
    chassis, wheels = find_vehicle_parts(m)
    mujoco.mj_forward(m, d)
    ebm = get_model("ebm")
    ok = TyreSet(m, d, wheels, chassis, ebm.fast(), eval_every=4, tyre_table=ebm.table())
    assert ok.tyre_in_c
    other = get_model("constant").fast()
    ts = TyreSet(m, d, wheels, chassis, other, eval_every=4, tyre_table=ebm.table())
    assert not ts.tyre_in_c


def test_tyre_model_errors_still_raised_with_the_table_in_c():
    """A NaN reaching the tyre model raises its input error, as on the Python path."""
    from mjroll.errors import InputError

    m, d = tc.build()
    chassis, wheels = find_vehicle_parts(m)
    mujoco.mj_forward(m, d)
    ebm = get_model("ebm")
    ts = TyreSet(m, d, wheels, chassis, ebm.fast(), eval_every=4, tyre_table=ebm.table())
    mujoco.mj_step1(m, d)
    ts.apply(m.opt.timestep)
    d.cvel[wheels[3][1]][3] = float("nan")    # wheel 3 is due at the second step
    with pytest.raises((InputError, ValueError)):
        ts.apply(m.opt.timestep)
