"""Steering of the multibody SUV: a steering-wheel angle moves the rack.

The rack-and-pinion gear turns the steering-wheel angle ``delta_sw`` into rack travel; the
overall ratio ``i_s = delta_sw / delta`` (``hardpoints.STEERING_RATIO``, 16:1) relates it
to the mean road-wheel steer angle ``delta`` (+ left), so with the linkage's kinematic gain
``G = d delta / d y_rack`` at straight-ahead (``linkage.steering_gain_rad_per_m``) the
rack's position is

    y_rack = delta_sw / (i_s G)

(the pinion's c-factor, rack travel per steering-wheel turn, is ``2 pi / (i_s |G|)``). The
driver's hands hold the steering wheel: in the compliant model the rack is a spring
(the column's torsion bar and the rack mounts, ``RACK_STIFFNESS_NPM``) whose free position
is ``y_rack``; in the rigid model the ``rack_hold`` equality puts it there.
"""

from __future__ import annotations

import functools

from mjroll.multibody import hardpoints as hp
from mjroll.multibody.linkage import steering_gain_rad_per_m as gain


@functools.lru_cache(maxsize=1)
def steering_gain_rad_per_m() -> float:
    return gain()


def set_rack_position(model, info, rack_m: float) -> None:
    """Move the held steering wheel so that the rack's free position is ``rack_m`` [m, +
    to the left]. Compliant model: the rack spring's reference (``qpos_spring``); rigid
    model: the ``rack_hold`` equality's offset (``eq_data[0]``). Both are written (a few
    hundred nanoseconds), so the call works for either variant."""
    model.qpos_spring[info.rack_qpos_adr] = rack_m
    if info.rack_equality >= 0:
        model.eq_data[info.rack_equality, 0] = rack_m


class RackSteering:
    """The steering-wheel angle [rad, + counter-clockwise = steer left] -> the rack of
    ``model``. ``set(angle)`` is the hook the simulation loop calls at the control rate."""

    def __init__(self, model, info, ratio: float = hp.STEERING_RATIO,
                 gain_rad_per_m: float | None = None):
        self.model = model
        self.info = info
        self.ratio = float(ratio)
        self.gain = float(gain_rad_per_m if gain_rad_per_m is not None
                          else steering_gain_rad_per_m())
        self._qadr = info.rack_qpos_adr
        self._eq = info.rack_equality
        self.angle_rad = 0.0

    def rack_m(self, steering_wheel_rad: float) -> float:
        return steering_wheel_rad / (self.ratio * self.gain)

    def set(self, steering_wheel_rad: float) -> None:
        self.angle_rad = steering_wheel_rad
        rack = steering_wheel_rad / (self.ratio * self.gain)
        self.model.qpos_spring[self._qadr] = rack
        if self._eq >= 0:
            self.model.eq_data[self._eq, 0] = rack
