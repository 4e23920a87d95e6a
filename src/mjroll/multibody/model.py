"""Load the multibody SUV (``mjcf/suv.xml``) with its static alignment, and measure toe and
camber from a simulation state.

Static alignment is applied when the model is loaded, through ``mujoco.MjSpec``: each
wheel body's orientation on its upright is turned by the axle's toe and camber (a hub
shim, see :func:`mjroll.multibody.linkage.shim_rotation`). The design pose is the static
ride height, so toe and camber there equal the requested values exactly; over the wheel
travel the curves keep the linkage's shape, shifted by the static values (a tie-rod length
change would also tilt the bump-steer curve slightly; the shim keeps kinematics and
alignment separate).

Conventions (ISO 8855, as the half-car): toe-in positive (the front of the wheel points
towards the car's centre line), camber negative when the top of the wheel leans inboard.
Both are measured in the chassis frame (relative to the body, as an alignment rig does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from mjroll.errors import InputError
from mjroll.multibody import hardpoints as hp
from mjroll.multibody.linkage import shim_rotation
from mjroll.resources import data_file
from mjroll.vehicle import Alignment

# Largest static alignment accepted [rad]: far beyond any real setting (toe 0.5 deg, camber
# 1-2 deg in the paper) but small enough that the shim stays a small rotation.
MAX_STATIC_ANGLE_RAD = math.radians(10.0)


def corner_alignment(alignment: Alignment, corner: str) -> tuple[float, float]:
    """(toe_rad, camber_rad) of a corner from an axle :class:`mjroll.vehicle.Alignment`."""
    if hp.axle_of(corner) == "front":
        return alignment.toe_front_rad, alignment.camber_front_rad
    return alignment.toe_rear_rad, alignment.camber_rear_rad


@dataclass
class ModelInfo:
    """Names and ids of the parts of the loaded model that mjroll uses (all ints)."""

    alignment: Alignment
    fixed_body: bool
    chassis_body: int
    chassis_qpos_adr: int  # -1 when the body is fixed
    chassis_dof_adr: int
    corners: tuple = hp.CORNERS
    side: dict = field(default_factory=dict)  # corner -> +1.0 left / -1.0 right
    wheel_body: dict = field(default_factory=dict)
    upright_body: dict = field(default_factory=dict)
    spin_joint: dict = field(default_factory=dict)
    spin_qpos_adr: dict = field(default_factory=dict)
    spin_dof_adr: dict = field(default_factory=dict)
    spindle_site: dict = field(default_factory=dict)  # wheel centre, on the upright
    wheel_centre_site: dict = field(default_factory=dict)  # wheel centre, on the wheel
    spring_tendon: dict = field(default_factory=dict)
    damper_tendon: dict = field(default_factory=dict)
    equality_ids: tuple = ()
    rack_joint: int = -1
    road_z_m: float = 0.0  # world frame (the chassis body starts at z = h above it)
    wheel_radius_m: float = hp.TYRE_UNLOADED_RADIUS_M


def default_mjcf_path() -> Path:
    return data_file("mjcf", "suv.xml")


def _check_alignment(al: Alignment) -> None:
    for name in ("toe_front_rad", "camber_front_rad", "toe_rear_rad", "camber_rear_rad"):
        v = getattr(al, name)
        if not math.isfinite(v) or abs(v) > MAX_STATIC_ANGLE_RAD:
            raise InputError(
                f"{math.degrees(v) if math.isfinite(v) else v} deg is outside "
                f"+-{math.degrees(MAX_STATIC_ANGLE_RAD):.0f} deg", source=name.replace(
                    "_rad", "").replace("_", " "))


def build_spec(alignment: Alignment | None = None, *, fixed_body: bool = False,
               path: str | Path | None = None) -> mujoco.MjSpec:
    """The model's ``MjSpec`` with the static alignment applied (and, for kinematic
    analysis, the chassis free joint removed so that the body is fixed in space)."""
    al = alignment or Alignment()
    _check_alignment(al)
    path = Path(path) if path is not None else default_mjcf_path()
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser message
        raise InputError(str(exc).strip().splitlines()[0], source=str(path)) from None
    for c in hp.CORNERS:
        wheel = spec.body(f"wheel_{c}")
        if wheel is None:
            raise InputError(f"no body wheel_{c}", source=str(path))
        toe, camber = corner_alignment(al, c)
        rot = shim_rotation(c, toe, camber)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, rot.ravel())
        wheel.quat = quat
    if fixed_body:
        spec.delete(spec.joint("chassis_free"))
    return spec


def load_model(alignment: Alignment | None = None, *, fixed_body: bool = False,
               path: str | Path | None = None) -> tuple[mujoco.MjModel, ModelInfo]:
    """Compile the SUV with static ``alignment``; returns ``(model, info)``.

    ``fixed_body=True`` removes the chassis free joint (chassis fixed at its design pose),
    for the kinematic analysis. ``path`` defaults to the packaged ``mjcf/suv.xml``.
    """
    al = alignment or Alignment()
    spec = build_spec(al, fixed_body=fixed_body, path=path)
    try:
        model = spec.compile()
    except Exception as exc:
        raise InputError(str(exc).strip().splitlines()[0], source=str(path or "suv.xml")) from None
    return model, make_info(model, al, fixed_body)


def make_info(model: mujoco.MjModel, alignment: Alignment, fixed_body: bool) -> ModelInfo:
    def oid(kind, name):
        i = mujoco.mj_name2id(model, kind, name)
        if i < 0:
            raise InputError(f"the model has no {kind.name[5:].lower()} {name!r}",
                             source="suv.xml")
        return i

    chassis = oid(mujoco.mjtObj.mjOBJ_BODY, "chassis")
    if fixed_body:
        qadr = dadr = -1
    else:
        j = oid(mujoco.mjtObj.mjOBJ_JOINT, "chassis_free")
        qadr, dadr = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])
    info = ModelInfo(alignment=alignment, fixed_body=fixed_body, chassis_body=chassis,
                     chassis_qpos_adr=qadr, chassis_dof_adr=dadr)
    B, J, S, T = (mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_JOINT,
                  mujoco.mjtObj.mjOBJ_SITE, mujoco.mjtObj.mjOBJ_TENDON)
    for c in hp.CORNERS:
        info.side[c] = hp.side_sign(c)
        info.wheel_body[c] = oid(B, f"wheel_{c}")
        info.upright_body[c] = oid(B, f"upright_{c}")
        j = oid(J, f"spin_{c}")
        info.spin_joint[c] = j
        info.spin_qpos_adr[c] = int(model.jnt_qposadr[j])
        info.spin_dof_adr[c] = int(model.jnt_dofadr[j])
        info.spindle_site[c] = oid(S, f"SPINDLE_{c}")
        info.wheel_centre_site[c] = oid(S, f"wheel_centre_{c}")
        info.spring_tendon[c] = oid(T, f"spring_{c}")
        info.damper_tendon[c] = oid(T, f"damper_{c}")
    info.equality_ids = tuple(range(model.neq))
    info.rack_joint = oid(J, "rack_F_slide")
    return info


def wheel_axis_in_chassis(data: mujoco.MjData, info: ModelInfo, corner: str) -> tuple:
    """Unit spin axis of a wheel (its local +y) in the chassis frame: three floats."""
    w = data.xmat[info.wheel_body[corner]]
    c = data.xmat[info.chassis_body]
    wx, wy, wz = float(w[1]), float(w[4]), float(w[7])  # column 1 of the wheel rotation
    return (float(c[0]) * wx + float(c[3]) * wy + float(c[6]) * wz,
            float(c[1]) * wx + float(c[4]) * wy + float(c[7]) * wz,
            float(c[2]) * wx + float(c[5]) * wy + float(c[8]) * wz)


def measure_toe_camber(data: mujoco.MjData, info: ModelInfo, corner: str) -> tuple[float, float]:
    """Toe-in and camber [rad] of one corner, relative to the chassis, from ``data.xmat``
    (valid after ``mj_forward``/``mj_step``/``mj_kinematics``). Plain floats, a few
    microseconds: ``toe = atan2(s a_x, a_y)``, ``camber = -asin(s a_z)`` with ``a`` the
    spin axis in the chassis frame and ``s`` = +1 left, -1 right."""
    ax, ay, az = wheel_axis_in_chassis(data, info, corner)
    s = info.side[corner]
    return math.atan2(s * ax, ay), -math.asin(max(-1.0, min(1.0, s * az)))


def measure_alignment(data: mujoco.MjData, info: ModelInfo) -> dict[str, tuple[float, float]]:
    """``{corner: (toe_rad, camber_rad)}`` for the four corners (see
    :func:`measure_toe_camber`)."""
    return {c: measure_toe_camber(data, info, c) for c in info.corners}


def loop_closure_error_m(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """Largest gap of the connect (ball-joint) loop closures [m], from ``data.eq`` state:
    recomputed from the bodies' poses, so valid after ``mj_kinematics``."""
    worst = 0.0
    for i in range(model.neq):
        if model.eq_type[i] != mujoco.mjtEq.mjEQ_CONNECT:
            continue
        b1, b2 = model.eq_obj1id[i], model.eq_obj2id[i]
        a1, a2 = model.eq_data[i, 0:3], model.eq_data[i, 3:6]
        p1 = data.xpos[b1] + data.xmat[b1].reshape(3, 3) @ a1
        p2 = data.xpos[b2] + data.xmat[b2].reshape(3, 3) @ a2
        worst = max(worst, float(np.linalg.norm(p1 - p2)))
    return worst
