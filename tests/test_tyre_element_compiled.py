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
    """A whole (short) cycle through simulate_cycle: summary and energy terms unchanged."""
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
                                 options=SimOptions(settle_s=0.5, tyre_eval_every=4))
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
