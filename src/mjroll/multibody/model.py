"""Load the multibody SUV (``mjcf/suv.xml``) with its static alignment and suspension variant,
and measure toe and camber from a simulation state.

Suspension variants: ``"compliant"`` (the file: bushings, tie rods, toe links and
steering as springs, see :mod:`mjroll.multibody.compliance`) and ``"rigid"`` (the ideal
joints: the bushing slides removed, the tie rods, toe links and rack held by their
``*_hold`` equality constraints). Both have the same kinematics, wheel rates, anti-roll bars
and masses. Vehicle-file overrides of the bushings, bars or steering rebuild the MJCF text
with :func:`generate` (springs resized and preloads recomputed).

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
from mjroll.multibody import build
from mjroll.multibody import compliance as cp
from mjroll.multibody import hardpoints as hp
from mjroll.multibody.linkage import shim_rotation
from mjroll.multibody.statics import PadRig, bounce_wheel_rates_Npm
from mjroll.resources import data_file
from mjroll.vehicle import Alignment

SUSPENSIONS = ("compliant", "rigid")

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
    rack_qpos_adr: int = -1
    rack_equality: int = -1
    suspension: str = "compliant"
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


def _check_suspension(suspension: str) -> None:
    if suspension not in SUSPENSIONS:
        raise InputError(f"must be one of {', '.join(SUSPENSIONS)}, got {suspension!r}",
                         source="suspension")


def make_rigid(spec: mujoco.MjSpec) -> None:
    """Turn the compliant model into the ideal-joint one, in place: delete the bushing slides
    (joints named ``bush_*``, including the tie-rod and toe-link mounts' slides, which welds
    the mounts to the rack or body), hold the rack by its equality and take its stiffness
    off (the arms' torsional rates and the anti-roll bars stay: they are springs of the
    kinematic motion, not compliance)."""
    for j in list(spec.joints):
        if j.name.startswith("bush_"):
            spec.delete(j)
    for e in spec.equalities:
        if e.name == "rack_hold":
            e.active = True
    rack = spec.joint("rack_F_slide")
    if rack is not None:
        rack.stiffness = np.zeros(3)
        rack.damping = np.zeros(3)


def _apply(spec: mujoco.MjSpec, al: Alignment, fixed_body: bool, suspension: str,
           source: str) -> mujoco.MjSpec:
    for c in hp.CORNERS:
        wheel = spec.body(f"wheel_{c}")
        if wheel is None:
            raise InputError(f"no body wheel_{c}", source=source)
        toe, camber = corner_alignment(al, c)
        rot = shim_rotation(c, toe, camber)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, rot.ravel())
        wheel.quat = quat
    if suspension == "rigid":
        make_rigid(spec)
    if fixed_body:
        spec.delete(spec.joint("chassis_free"))
    return spec


def build_spec_from_text(text: str, alignment: Alignment | None = None, *,
                         fixed_body: bool = False, suspension: str = "compliant") -> mujoco.MjSpec:
    """:func:`build_spec` for an MJCF text (e.g. from :func:`generate`)."""
    _check_suspension(suspension)
    al = alignment or Alignment()
    _check_alignment(al)
    try:
        spec = mujoco.MjSpec.from_string(text)
    except Exception as exc:
        raise InputError(str(exc).strip().splitlines()[0], source="MJCF text") from None
    return _apply(spec, al, fixed_body, suspension, "MJCF text")


def build_spec(alignment: Alignment | None = None, *, fixed_body: bool = False,
               path: str | Path | None = None, suspension: str = "compliant",
               overrides: dict | None = None) -> mujoco.MjSpec:
    """The model's ``MjSpec`` with the static alignment applied, the ``suspension`` variant
    (``"compliant"`` or ``"rigid"``) and, for kinematic analysis, the chassis free joint
    removed so that the body is fixed in space. ``overrides`` (bushings, anti-roll bars,
    rack: see :func:`model_text`) rebuild the MJCF from the hardpoint table."""
    _check_suspension(suspension)
    al = alignment or Alignment()
    _check_alignment(al)
    if overrides:
        if path is not None:
            raise InputError("suspension overrides need the built-in MJCF, not a file",
                             source=str(path))
        return build_spec_from_text(model_text(overrides), al, fixed_body=fixed_body,
                                    suspension=suspension)
    path = Path(path) if path is not None else default_mjcf_path()
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser message
        raise InputError(str(exc).strip().splitlines()[0], source=str(path)) from None
    return _apply(spec, al, fixed_body, suspension, str(path))


_TEXT_CACHE: dict = {}


def model_text(overrides: dict) -> str:
    """The MJCF text of the SUV with ``overrides``: ``{"bushings": {axle: {name: {field:
    value}}}, "anti_roll_bar_Nm_per_deg": {axle: value}, "rack_stiffness_Npm": value}``
    (any key may be missing). Cached by value (a rebuild takes a fraction of a second)."""
    import json

    key = json.dumps(overrides, sort_keys=True, default=float)
    if key not in _TEXT_CACHE:
        try:
            table = cp.bushing_table(overrides.get("bushings"))
        except (KeyError, TypeError) as exc:
            raise InputError(f"unknown bushing or field: {exc}", source="suspension") from None
        from mjroll.errors import SimulationError

        try:
            _TEXT_CACHE[key] = generate(table, overrides.get("anti_roll_bar_Nm_per_deg"),
                                        overrides.get("rack_stiffness_Npm"))
        except (SimulationError, RuntimeError, np.linalg.LinAlgError) as exc:
            # the preload balance or the rig's bounce test of the coils' rate (statics)
            raise SimulationError(f"building the suspension with the vehicle file's "
                                  f"[suspension] values: {exc}") from None
    return _TEXT_CACHE[key]


def generate(table: dict | None = None, arb_roll_Nm_per_deg: dict | None = None,
             rack_Npm: float | None = None) -> str:
    """The text of ``mjcf/suv.xml`` (or of a variant with other bushings ``table``, bar
    stiffness or rack stiffness).

    Each pass builds the file, solves the static balance of the design pose for the elastic
    elements' preloads (:func:`balance_preloads`) and writes them in;
    then the compliant car's wheel rate is measured by the K&C rig's bounce test
    (:func:`mjroll.multibody.statics.bounce_wheel_rates_Npm`: the bushings and links
    deflect in series with the coil) and the coils' share of the target
    rate is corrected; two corrections bring it to the paper's Table 2 within 0.1 %.
    """
    table = table or cp.bushing_table()
    arb = build.anti_roll_bars(arb_roll_Nm_per_deg)
    rack_k = cp.rack_stiffness_Npm(rack_Npm)
    scale = {"front": 1.0, "rear": 1.0}
    for it in range(3):
        first = build.mjcf_text(table, {}, arb, rack_k, scale)
        forces = balance_preloads(build_spec_from_text(first, fixed_body=True).compile())
        preload = {name: f["springref"] for name, f in forces["joints"].items()}
        text = build.mjcf_text(table, preload, arb, rack_k, scale)
        if it == 2:
            break
        model = build_spec_from_text(text, fixed_body=True).compile()
        rig = PadRig(model, make_info(model, Alignment(), True))
        rates = bounce_wheel_rates_Npm(rig)
        for axle in scale:
            scale[axle] *= hp.WHEEL_RATE_NPM[axle] / rates[axle]
    return text


def _has_bushings(model: mujoco.MjModel) -> bool:
    return any((mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or "").startswith("bush_")
               for j in range(model.njnt))


def load_model(alignment: Alignment | None = None, *, fixed_body: bool = False,
               path: str | Path | None = None, suspension: str = "compliant",
               overrides: dict | None = None) -> tuple[mujoco.MjModel, ModelInfo]:
    """Compile the SUV with static ``alignment``; returns ``(model, info)``.

    ``fixed_body=True`` removes the chassis free joint (chassis fixed at its design pose),
    for the kinematic analysis. ``path`` defaults to the packaged ``mjcf/suv.xml``;
    ``suspension`` is ``"compliant"`` (default) or ``"rigid"``; ``overrides`` see
    :func:`model_text`. A compliant model needs MuJoCo's ``discrete`` integrator (the only
    one that treats joint stiffness implicitly, docs/kc.md): another one is refused.
    """
    al = alignment or Alignment()
    spec = build_spec(al, fixed_body=fixed_body, path=path, suspension=suspension,
                      overrides=overrides)
    try:
        model = spec.compile()
    except Exception as exc:
        raise InputError(str(exc).strip().splitlines()[0], source=str(path or "suv.xml")) from None
    check_integrator(model)
    if not al.is_zero and _has_bushings(model):
        rebalance_preloads(model)
    info = make_info(model, al, fixed_body)
    info.suspension = suspension
    return model, info


def rebalance_preloads(model: mujoco.MjModel) -> None:
    """Move the bushing springs' references so that the design pose is the static
    equilibrium of this model (the file's preloads are those of zero alignment: a cambered
    wheel's contact point sits off the centre's foot, and its load then twists the
    compliant linkage a little). So the static toe and camber hold exactly on the loaded
    car, as a workshop sets them."""
    forces = balance_preloads(model)
    for name, f in forces["joints"].items():
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        model.qpos_spring[model.jnt_qposadr[j]] += f["springref"]


def check_integrator(model: mujoco.MjModel) -> None:
    """Refuse a model with bushing joints under an integrator other than ``discrete``."""
    if model.opt.integrator != mujoco.mjtIntegrator.mjINT_DISCRETE and _has_bushings(model):
        raise InputError("the compliant suspension needs integrator=\"discrete\": only it "
                         "integrates the bushings' stiffness implicitly (docs/kc.md)",
                         source="integrator")


def tendon_jacobian(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The tendons' length Jacobian ``d L / d qvel`` as a dense (ntendon, nv) array."""
    ten_j = np.zeros((model.ntendon, model.nv))
    if model.ntendon:
        mujoco.mju_sparse2dense(ten_j, data.ten_J, model.ten_J_rownnz, model.ten_J_rowadr,
                                model.ten_J_colind)
    return ten_j


def balance_preloads(model: mujoco.MjModel) -> dict:
    """Forces of the elastic elements at the design pose of a fixed-body model (``qpos0``,
    zero velocity): the least-squares solution of the static balance

    ``qfrc_bias - qfrc_passive = J_eq^T lambda + sum_c J_c^T F_c e_z
    + sum_j e_j tau_j + sum_k J_k^T t_k``

    for the loop-closure forces ``lambda``, the vertical tyre forces ``F_c`` at the design
    contact points, the generalised forces ``tau_j`` of the bushing slides and of the rack,
    and the tensions ``t_k`` of the tie rods and toe links. Returns, per joint, ``force``
    and the ``springref`` that makes the joint spring supply it at ``q = 0``
    (``tau / k``); per tendon, ``force`` and the ``springlength_offset_m`` (``t / k``);
    per corner, ``wheel_force_N``; and the balance's largest residual ``residual_N``.
    """
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    nv = model.nv
    if mujoco.mj_isSparse(model):
        jac = np.zeros((data.nefc, nv))
        mujoco.mju_sparse2dense(jac, data.efc_J, data.efc_J_rownnz, data.efc_J_rowadr,
                                data.efc_J_colind)
    else:
        jac = np.asarray(data.efc_J).reshape(data.nefc, nv)
    ten_j = tendon_jacobian(model, data)
    rows = np.flatnonzero(data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
    cols, labels = [jac[rows].T], []
    jp = np.zeros((3, nv))
    chassis = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "chassis")
    road_z = float(data.xpos[chassis][2]) - hp.CG_HEIGHT_M
    for c in hp.CORNERS:
        from mjroll.multibody.contact import flat_road_contact

        wb = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"wheel_{c}")
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"wheel_centre_{c}")
        cen, rot = data.site_xpos[sid], data.xmat[wb]
        # the tyre's contact point: the wheel's lowest point (off the centre's foot when the
        # wheel is cambered), as the tyre element applies the load
        g = flat_road_contact(*cen, rot[1], rot[4], rot[7], road_z_m=road_z)
        point = np.array([g.px, g.py, g.pz])
        mujoco.mj_jac(model, data, jp, None, point, wb)
        cols.append(jp[2][:, None].copy())
        labels.append(("wheel", c, 0.0))
    for j in range(model.njnt):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or ""
        k = float(model.jnt_stiffness[j])
        if (name.startswith("bush_") or name == "rack_F_slide") and k > 0:
            e = np.zeros((nv, 1))
            e[model.jnt_dofadr[j]] = 1.0
            cols.append(e)
            labels.append(("joint", name, k))
    for t in range(model.ntendon):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_TENDON, t) or ""
        k = float(model.tendon_stiffness[t])
        if name.startswith("tierod_") and k > 0:
            cols.append(ten_j[t][:, None].copy())
            labels.append(("tendon", name, k))
    a = np.hstack(cols)
    b = data.qfrc_bias - data.qfrc_passive
    x, *_ = np.linalg.lstsq(a, b, rcond=None)
    resid = float(np.max(np.abs(a @ x - b)))
    out = {"joints": {}, "tendons": {}, "wheel_force_N": {}, "residual_N": resid}
    for (kind, name, k), v in zip(labels, x[len(rows):]):
        if kind == "wheel":
            out["wheel_force_N"][name] = float(v)
        elif kind == "joint":
            out["joints"][name] = {"force": float(v), "springref": float(v) / k}
        else:
            out["tendons"][name] = {"force": float(v), "springlength_offset_m": float(v) / k}
    return out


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
    info.rack_qpos_adr = int(model.jnt_qposadr[info.rack_joint])
    info.rack_equality = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, "rack_hold")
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


def _source_mjcf_path() -> Path:
    """``mjcf/suv.xml`` of the source tree (what :func:`main` writes)."""
    return Path(__file__).resolve().parents[3] / "mjcf" / "suv.xml"


def main() -> None:
    path = _source_mjcf_path()
    text = generate()
    from mjroll.output import write_text

    write_text(path, text)
    path.chmod(0o644)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
