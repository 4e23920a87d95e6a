"""Steering: the steering-wheel angle moves the rack through the stated ratio; the driver's
lateral controller keeps the car on its line."""

import math

import numpy as np
import pytest

from mjroll.cycles import Cycle
from mjroll.driver import LateralController, LateralParams
from mjroll.errors import InputError
from mjroll.multibody import hardpoints as hp
from mjroll.multibody import kc, sim
from mjroll.multibody.steering import RackSteering
from mjroll.run import run_cycle


def _steer(rig):
    m = rig.measure()
    return 0.5 * (-m["FL"]["toe_rad"] + m["FR"]["toe_rad"])   # + left


@pytest.mark.parametrize("suspension", ["compliant", "rigid"])
def test_steering_wheel_to_road_wheels_through_the_ratio(suspension):
    """16 deg at the steering wheel turn the front wheels 1 deg (mean, + left) on the
    body-fixed car (compliant: the rack spring's reference moves; rigid: the rack)."""
    rig = kc.StaticRig(suspension)
    rack = RackSteering(rig.model, rig.info)
    for sw_deg in (16.0, -32.0):
        rig.reset()
        rig.solve(rack_m=rack.rack_m(math.radians(sw_deg)))
        assert math.degrees(_steer(rig)) == pytest.approx(sw_deg / hp.STEERING_RATIO, rel=0.01)
    # a left turn moves the rack to the right: the tie rods sit behind the axle
    assert rack.rack_m(math.radians(10.0)) < 0.0


def test_lateral_controller_law():
    p = LateralParams(wheelbase_m=2.774, integral_radps_per_m=0.0)
    ctl = LateralController(p)
    # on the line, heading along it: no steering
    assert ctl.command(10.0, 0.0, 1.0, 0.0, 20.0, 0.01) == pytest.approx(0.0, abs=1e-12)
    # 0.5 m right of the line: steer left (+), pure pursuit's delta = atan(2 L sin(alpha)/L_d)
    sw = ctl.command(0.0, -0.5, 1.0, 0.0, 20.0, 1.0)
    ld = 20.0 * p.lookahead_s
    want = p.steering_ratio * math.atan(2 * p.wheelbase_m * math.sin(math.atan2(0.5, ld)) / ld)
    assert sw == pytest.approx(want, rel=1e-12) and sw > 0
    # pointing left of the line: steer right
    h = math.radians(2.0)
    assert LateralController(p).command(0.0, 0.0, math.cos(h), math.sin(h), 20.0, 1.0) < 0
    # the hand's speed: 10 ms moves the wheel by at most 360 deg/s x 10 ms
    c3 = LateralController(p)
    assert c3.command(0.0, -3.0, 1.0, 0.0, 20.0, 0.01) == pytest.approx(
        p.max_steering_rate_radps * 0.01)
    # the integral term removes a steady offset: it grows with the error's integral
    pi = LateralParams(wheelbase_m=2.774)
    a = LateralController(pi)
    s1 = a.command(0.0, -0.1, 1.0, 0.0, 20.0, 1.0)
    s2 = a.command(0.0, -0.1, 1.0, 0.0, 20.0, 1.0)
    assert s2 - s1 == pytest.approx(pi.steering_ratio * pi.integral_radps_per_m * 0.1)
    # standing: the wheel is held where it is
    c2 = LateralController(p)
    assert c2.command(0.0, -2.0, 1.0, 0.0, 0.1, 0.01) == 0.0
    # the steering wheel's lock
    assert abs(LateralController(p).command(0.0, -50.0, 1.0, 0.0, 2.0, 10.0)) == \
        p.max_steering_wheel_rad
    with pytest.raises(InputError, match="wheelbase_m"):
        LateralParams(wheelbase_m=-1.0)


def _offset_run(vehicle=None, offset_m=0.4, end_s=30.0):
    """A run to 20 m/s (2 m/s^2) whose line is ``offset_m`` left of where the car starts."""
    orig = sim.Steering.start

    def start(self, x, y, hx, hy, data=None):
        orig(self, x, y, hx, hy)
        self.controller.set_line(x, y + offset_m, math.atan2(hy, hx))

    t = np.arange(0.0, end_s + 1.0)
    v = np.minimum(t * 2.0, 20.0)
    v[0] = 0.0
    sim.Steering.start = start
    try:
        return run_cycle(Cycle("offset", t, v), "multibody", vehicle=vehicle,
                         options={"rate_hz": 5})
    finally:
        sim.Steering.start = orig


@pytest.fixture(scope="module")
def offset_run():
    return _offset_run()


def test_car_returns_to_its_line(offset_run):
    ts = offset_run.timeseries
    y = ts["y_m"].to_numpy()
    sw = ts["steering_wheel_angle_deg"].to_numpy()
    t = ts["time_s"].to_numpy()
    y0 = y[0]
    assert abs(y[-1] - y0 - 0.4) < 0.02          # on the line at the end
    assert np.max(y - y0) < 0.4 + 0.15           # a small overshoot
    assert np.max(sw) > 1.0                      # it steered left to get there
    assert np.all(np.abs(sw[t > 25.0]) < 0.1)    # and is straight again
    # the steering is in the energy audit: the balance still closes
    assert offset_run.summary["energy_balance_residual_rel"] < 5e-4


def test_straight_run_does_not_steer():
    """The symmetric car on its line: the controller has nothing to do."""
    t = np.arange(0.0, 16.0)
    v = np.minimum(t * 1.5, 15.0)
    v[0] = 0.0
    r = run_cycle(Cycle("straight", t, v), "multibody", options={"rate_hz": 5})
    ts = r.timeseries
    # the symmetric car drifts by micrometres (the constraint solver's round-off is not
    # mirror-symmetric); the controller answers with hundredths of a degree at the wheel
    # (1/16 of it at the road wheels), far below anything that changes a tyre's slip
    assert np.max(np.abs(ts["steering_wheel_angle_deg"])) < 1e-2
    assert np.max(np.abs(ts["y_m"] - ts["y_m"].iloc[0])) < 1e-4


def test_vehicle_steering_ratio_reaches_the_steering():
    """``steering_ratio`` of the vehicle file's [suspension]: the driver's controller and the
    rack both use it, so the road wheels (and the car's path) are the same while the
    steering wheel turns by the ratio's share: 12/16 of the 16:1 car's angle (a line 2 cm
    off, so that neither run meets the hand's rate limit or the lock)."""
    import dataclasses

    from mjroll.vehicle import default_vehicle

    base = default_vehicle()
    veh = dataclasses.replace(base, suspension=dataclasses.replace(base.suspension,
                                                                   steering_ratio=12.0))
    quick = _offset_run(veh, 0.02, 12.0).timeseries
    ref = _offset_run(None, 0.02, 12.0).timeseries
    sw, sw0 = quick["steering_wheel_angle_deg"].to_numpy(), ref[
        "steering_wheel_angle_deg"].to_numpy()
    big = np.abs(sw0) > 0.02
    assert big.sum() > 8
    assert sw[big] == pytest.approx(sw0[big] * 12.0 / 16.0, rel=1e-4, abs=1e-4)
    assert np.max(np.abs(quick["y_m"].to_numpy() - ref["y_m"].to_numpy())) < 1e-5
