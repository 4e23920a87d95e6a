"""Geometry of a tyre's contact with a flat road, from the wheel's pose, and a vertical
tyre spring. Plain floats throughout: called once per wheel per simulation step.

The wheel is a rigid disc of unloaded radius ``R`` with centre ``c`` and unit spin axis
``a`` (world frame; for mjroll's wheels ``a`` is the wheel body's local +y, pointing left
on both sides). On the road plane ``z = z_road`` with normal ``n = e_z``:

* contact-frame x (the wheel's heading on the road): ``e_x = (a x n) / |a x n|``
  (ISO 8855 / ISO-W axis system: x forward along the wheel plane, z up the road normal),
* contact-frame y: ``e_y = n x e_x``, contact-frame z: ``e_z = n``,
* the direction in the wheel plane towards the road: ``v = a x e_x`` (``v = -e_z`` for an
  upright wheel), and the loaded radius ``r_l = (c_z - z_road) / (-v_z)``, the distance
  from the centre along ``v`` to the road,
* contact point ``P = c + r_l v`` (on the road), penetration ``R - r_l`` (positive when the
  tyre is deflected).

The camber of the wheel on the road (tyre convention, positive when the top leans to the
wheel's left, +y of the contact frame) is ``gamma = asin(-a . n)``.

Reference: the standard flat-road contact of single-contact-point tyre models, e.g.
Pacejka, *Tire and Vehicle Dynamics*, 3rd ed. (2012), section 10.1 (contact point on the
road along the wheel plane's vertical through the wheel centre).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from mjroll.multibody import hardpoints as hp


class ContactGeometry(NamedTuple):
    """Contact of one wheel with the flat road (world frame, SI units)."""

    px: float  # contact point [m]
    py: float
    pz: float
    penetration_m: float  # R - loaded radius; <= 0: no contact
    loaded_radius_m: float
    xx: float  # contact-frame x axis (heading), unit
    xy: float
    xz: float
    yx: float  # contact-frame y axis (left), unit
    yy: float
    yz: float
    camber_rad: float  # tyre convention: + when the top leans to the wheel's left
    radial_cos: float  # -v_z: cosine between the wheel-plane radius to P and the vertical


def flat_road_contact(cx: float, cy: float, cz: float, ax: float, ay: float, az: float,
                      radius_m: float = hp.TYRE_UNLOADED_RADIUS_M,
                      road_z_m: float = 0.0) -> ContactGeometry:
    """Contact point, penetration and contact-frame axes of a wheel on a flat road.

    Parameters
    ----------
    cx, cy, cz : wheel centre [m], world frame.
    ax, ay, az : unit spin axis of the wheel (pointing to the wheel's left), world frame.
    radius_m : unloaded tyre radius ``R`` [m].
    road_z_m : height of the road plane [m].

    Returns a :class:`ContactGeometry` (see the module docstring for the equations).
    """
    # e_x = a x n with n = (0, 0, 1)
    hx, hy = ay, -ax
    norm = math.sqrt(hx * hx + hy * hy)
    if norm < 1e-9:
        raise ValueError("wheel spin axis is vertical: the wheel lies flat on the road")
    hx /= norm
    hy /= norm
    # v = a x e_x (e_x has no z component)
    vx = -az * hy
    vy = az * hx
    vz = ax * hy - ay * hx
    radial_cos = -vz
    loaded = (cz - road_z_m) / radial_cos
    return ContactGeometry(
        px=cx + loaded * vx, py=cy + loaded * vy, pz=road_z_m,
        penetration_m=radius_m - loaded, loaded_radius_m=loaded,
        xx=hx, xy=hy, xz=0.0, yx=-hy, yy=hx, yz=0.0,
        camber_rad=math.asin(max(-1.0, min(1.0, -az))), radial_cos=radial_cos,
    )


def penetration_rate_mps(wheel_centre_vz_mps: float, geometry: ContactGeometry) -> float:
    """Rate of change of the penetration [m/s] from the wheel centre's vertical velocity,
    neglecting the (slow) change of the wheel's tilt: ``-v_cz / cos``."""
    return -wheel_centre_vz_mps / geometry.radial_cos


def vertical_tyre_force_N(penetration_m: float, penetration_rate_mps: float = 0.0,
                          stiffness_Npm: float = hp.TYRE_VERTICAL_STIFFNESS_NPM,
                          damping_Nspm: float = hp.TYRE_VERTICAL_DAMPING_NSPM) -> float:
    """Vertical tyre force [N], a linear spring-damper in the penetration that can only push:

    ``F_z = max(0, k p + c dp/dt)`` for ``p > 0``, else 0.

    Parameters: ``penetration_m`` ``p`` [m], ``penetration_rate_mps`` [m/s], radial
    stiffness ``k`` [N/m] (default ``TYRE_VERTICAL_STIFFNESS_NPM``, 250 kN/m), damping ``c``
    [N s/m]. The road normal load of mjroll's tyre models is this force.
    """
    if penetration_m <= 0.0:
        return 0.0
    f = stiffness_Npm * penetration_m + damping_Nspm * penetration_rate_mps
    return f if f > 0.0 else 0.0


def wrench_at_com(px: float, py: float, pz: float, fx: float, fy: float, fz: float,
                  comx: float, comy: float, comz: float) -> tuple[float, ...]:
    """A force applied at point P, as MuJoCo's ``xfrc_applied`` row of the body whose
    centre of mass is at ``com``: ``(F, (P - com) x F)``."""
    rx, ry, rz = px - comx, py - comy, pz - comz
    return (fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx)


def apply_vertical_tyre_springs(model, data, info,
                                stiffness_Npm: float = hp.TYRE_VERTICAL_STIFFNESS_NPM,
                                damping_Nspm: float = hp.TYRE_VERTICAL_DAMPING_NSPM,
                                road_z_m: float = 0.0) -> dict[str, float]:
    """Set ``data.xfrc_applied`` of the four wheels to a vertical tyre spring-damper at each
    contact point (no horizontal force): the minimal tyre of the static-equilibrium test and
    a template for the full force element. Reads the pose and velocities of the last
    ``mj_step1`` (or ``mj_forward``): call it between ``mj_step1`` and ``mj_step2``. Returns ``{corner: F_z [N]}``.

    ``info`` is a :class:`mjroll.multibody.model.ModelInfo`; ``road_z_m`` is the road height
    in the world (0 for ``suv.xml`` on its free joint).
    """
    out = {}
    vel = _VEL
    for c in info.corners:
        b = info.wheel_body[c]
        site = info.wheel_centre_site[c]
        cx, cy, cz = (float(v) for v in data.site_xpos[site])
        m = data.xmat[b]
        g = flat_road_contact(cx, cy, cz, float(m[1]), float(m[4]), float(m[7]),
                              info.wheel_radius_m, road_z_m)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, site, vel, 0)
        fz = vertical_tyre_force_N(g.penetration_m, penetration_rate_mps(float(vel[5]), g),
                                   stiffness_Npm, damping_Nspm)
        com = data.xipos[b]
        data.xfrc_applied[b] = wrench_at_com(g.px, g.py, g.pz, 0.0, 0.0, fz,
                                             float(com[0]), float(com[1]), float(com[2]))
        out[c] = fz
    return out


_VEL = np.zeros(6)
