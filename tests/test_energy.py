"""Energy audit pieces against closed forms."""

import mujoco
import pytest

from mjroll.energy import BALANCE_TERMS, energy_balance, mechanical_energy_J


def test_mechanical_energy_of_a_moving_body():
    xml = """<mujoco><option gravity="0 0 -9.81"/><worldbody>
      <body pos="0 0 2"><freejoint/><inertial pos="0 0 0" mass="3" diaginertia="0.1 0.2 0.3"/>
      </body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qvel[:] = [1.0, 2.0, 0.0, 0.0, 0.0, 4.0]
    mujoco.mj_forward(m, d)
    ke, pe = mechanical_energy_J(m, d)
    assert ke == pytest.approx(0.5 * 3 * 5.0 + 0.5 * 0.3 * 16.0)
    assert pe == pytest.approx(3 * 9.81 * 2.0)


def test_balance_residual():
    works = {k: 10.0 for k in BALANCE_TERMS if k not in ("kinetic_energy_change_J",
                                                         "potential_energy_change_J")}
    works["drive_work_J"] = 200.0
    out = energy_balance(works, 50.0, -20.0)
    n = len(works) - 1
    assert out["residual_J"] == pytest.approx(200.0 - 10.0 * n - 30.0)
    assert out["residual_rel"] == pytest.approx(abs(out["residual_J"]) / 200.0)


def test_free_fall_in_the_loop_conserves_energy():
    """MuJoCo's integration with no forces but gravity: KE + PE constant to O(dt)."""
    xml = """<mujoco><option gravity="0 0 -9.81" timestep="0.001"/><worldbody>
      <body pos="0 0 10"><freejoint/><inertial pos="0 0 0" mass="2" diaginertia="1 1 1"/>
      </body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    e0 = sum(mechanical_energy_J(m, d))
    for _ in range(1000):
        mujoco.mj_step(m, d)
    e1 = sum(mechanical_energy_J(m, d))
    assert abs(e1 - e0) < 1e-3 * 2 * 9.81 * 5
