"""The per-step work of the multibody loop, compiled, and who runs it.

Per time step, after MuJoCo's velocity stage (``mj_step1``) and before its constraint
solve and integration: the built-in driver every control period
(:func:`mjroll.driver.driver_command`, its command applied by :func:`apply_command`),
the drive torque to the driven wheels, the tyre elements
(:mod:`mjroll.multibody.tyre_element`), the aerodynamic drag, the energy sums of the
dofs (brake friction, the other constraint forces, the dampers), and at the output
samples one row of the time series. All of it is :func:`loop_pre` / :func:`loop_post`,
one source run three ways (:class:`Stepper`):

``callback``
    compiled, installed as MuJoCo's ``mjcb_control``: MuJoCo calls it inside ``mj_step``
    (no Python, no GIL), and the loop advances in chunks of ``mj_step(model, data, k)``
    between the events that need Python (the output checks, a Rerun frame, a driver of
    the caller's). Needs a tyre model the element evaluates itself (the EBM).
``python``
    ``mj_step1``, the compiled phases with a Python tyre model between them, ``mj_step2``,
    step by step from Python (any tyre model callable: MF6.1, J2452, constant, a user's).
``interpreted``
    the same, every kernel run as Python (``MJROLL_PURE_PYTHON=1``): the reference.

All three give the same numbers: ``mj_step`` is ``mj_step1`` + ``mj_step2``, and the
callback runs at the end of ``mj_step1``, where the ``python`` mode calls the kernels.
"""

from __future__ import annotations

import functools
import math
import threading
from typing import NamedTuple

import mujoco
import numpy as np

from mjroll import compiled as _c
from mjroll.compiled import kernel
from mjroll.driver import driver_command, driver_from_binding
from mjroll.multibody.tyre_element import (
    ElementArrays,
    FMat,
    FVec,
    IVec,
    _road_query,
    arrays_from_binding,
    evaluate_python_model,
    tyre_eval_table,
    tyre_forces,
    tyre_inputs,
)
from mjroll.tyre.fast_kernel import lookup_from_binding

#: per-wheel columns of the recorded rows, after those of the car (``road_z_m``: the height
#: of the road plane under the wheel, world frame)
WHEEL_COLUMNS = ("fz_N", "fx_N", "fy_N", "toe_rad", "camber_rad", "slip_angle_rad", "frr_N",
                 "loss_W", "road_z_m")
#: the car's columns of a recorded row. On a route (``road_on``) pitch and heave are taken
#: against the route's smooth surface under the chassis origin (pitch: the body x axis
#: against the road's normal there; heave: the CoM's height above that road point along the
#: normal), and ``route_s_m``, ``route_l_m`` are the chassis origin's route distance and
#: lateral offset (left +); on the flat road pitch and heave are world-frame and the route
#: columns 0. ``yaw_rad``: heading of the chassis x axis, counter-clockwise from world x.
CAR_COLUMNS = ("speed_mps", "x_m", "pitch_rad", "heave_m", "drive_torque_Nm",
               "brake_torque_Nm", "y_m", "yaw_rad", "route_s_m", "route_l_m")
NCAR = len(CAR_COLUMNS)
NWHEEL = len(WHEEL_COLUMNS)


BVec = np.ndarray   # a bool array (as bytes in compiled code)

#: the parking lock: a held wheel slower than this is pinned, +-LOCK_GAP_RAD about its angle
LOCK_SPEED_RADPS = 0.02
LOCK_GAP_RAD = 1e-4     # 0.035 mm at the tread


class LoopArrays(NamedTuple):
    """What the loop's kernels read and write besides the tyre elements (SI)."""

    qpos: FVec
    qvel: FVec
    qacc: FVec
    qfrc_constraint: FVec
    qfrc_damper: FVec
    xpos: FMat
    xipos: FMat
    xmat: FMat
    xfrc_applied: FMat
    spin_dof: IVec         # the brakes' dofs (the wheels' spin hinges)
    drive_share: FVec      # share of the total drive torque per wheel
    chassis: int
    chassis_dof: int       # first dof of the chassis' free joint (linear velocity, world)
    drag_coeff: float      # rho cd A / 2, N s^2/m^2
    dt: float              # the time step, s
    mode: IVec             # (1,) 0: idle, 1: a step of dt, 2: evaluate only (dt = 0)
    ctl: FVec              # (2,) total drive torque, total brake torque (the driver's), N m
    step: IVec             # (1,) steps taken
    record_next: IVec      # (1,) 1: record a row at the next call
    rec: FMat              # (rows, NCAR + NWHEEL n) the recorded rows (CAR_COLUMNS, WHEEL_COLUMNS)
    rec_row: IVec          # (1,) rows recorded
    heave_z0: FVec         # (1,) reference height of the chassis centre of mass, m
    health: FVec           # (2,) at the last row: sum of qpos, qvel, qacc; max |qvel|
    work_brake_J: FVec     # (1,) work of the brakes' friction constraint force
    work_constraint_J: FVec  # (1,) of the other constraint forces
    work_damper_J: FVec    # (1,) of the dampers (qfrc_damper)
    work_drag_J: FVec      # (1,) dissipated by the drag (>= 0)
    # the driver's commands and what they act on
    t0: float              # time of step 0, s
    ctl_every: int         # steps per control period
    ctl_dt: float          # the control period, s
    driver_on: IVec        # (1,) 1: the built-in driver runs in the kernels every period
    chassis_qadr: int      # first qpos of the chassis' free joint
    brake_share: FVec      # share of the total brake torque per wheel
    spin_qadr: IVec        # the spin hinges' qpos
    spin_jnt: IVec         # the spin hinges
    locked: IVec           # 1: the wheel is pinned by its parking lock
    jnt_range: FMat        # (njnt, 2) mjModel.jnt_range (the parking lock's limits)
    jnt_limited: BVec      # (njnt,) mjModel.jnt_limited
    dof_frictionloss: FVec  # (nv,) mjModel.dof_frictionloss (the brakes)
    trk: FVec              # (6,) sum of squared tracking errors, max error, updates,
    #                        speed and target at the max, its time
    route_s: FVec          # (1,) the chassis origin's route distance (the hint of its query)
    # the work of the dofs' forces over a step is booked at the next call, when the step's
    # constraint forces (its solve) and its end velocities are known: F . (v0 + v1) / 2
    qvel_prev: FVec        # (nv,) the velocities at the last call
    tenvel_prev: FVec      # (ntendon,) the tendons' velocities at the last call
    ten_velocity: FVec     # (ntendon,) mjData.ten_velocity
    dof_damping: FVec      # (nv,) mjModel.dof_damping
    tendon_damping: FVec   # (ntendon,) mjModel.tendon_damping
    tendon_implicit: int   # 1: the integrator treats tendon damping implicitly (not Euler)
    pend_dt: FVec          # (1,) the last call's step (0: nothing to book)
    pend_drag: FVec        # (2,) the drag force of the last step (world x, y), N
    # the springs' work as the integrator applies it (the audit compares it with their
    # stored energy: the difference is the integrator's numerical loss)
    qfrc_spring: FVec      # (nv,) mjData.qfrc_spring
    spring_prev: FVec      # (nv,) the spring forces of the last call's state
    dof_stiffness: FVec    # (nv,) each dof's joint stiffness (mjModel.jnt_stiffness by dof)
    tendon_stiffness: FVec  # (ntendon,) mjModel.tendon_stiffness
    spring_implicit: int   # 1: the integrator takes the springs at the step's end (discrete)
    work_spring_J: FVec    # (1,) work of the springs on the system


#: the :class:`LoopArrays` of a binding (compiled code: a Bound, mjroll.compiled.reader)
loop_from_binding = _c.reader(LoopArrays)
#: the :class:`ElementArrays` of a run on the flat road (the route's code left out)
flat_arrays_from_binding = _c.reader(ElementArrays, flat=True)


@kernel(inline=True)
def chassis_speed(L):
    """The chassis' speed along its heading in the road plane, from qpos and qvel."""
    qa = L.chassis_qadr
    da = L.chassis_dof
    w = L.qpos[qa + 3]
    x = L.qpos[qa + 4]
    y = L.qpos[qa + 5]
    z = L.qpos[qa + 6]
    return L.qvel[da] * (w * w + x * x - y * y - z * z) + L.qvel[da + 1] * 2.0 * (x * y + w * z)


@kernel
def apply_command(L, drive, brake, holding, v, target, t):
    """A driver's command: the total drive torque (to the wheels at each step), the brake
    torque (dof_frictionloss of the spin hinges, by the brake shares), the parking lock
    while it holds the car (a stopped wheel pinned by a joint limit, a position constraint
    that cannot creep as dry friction does), the tracking figures."""
    err = v - target
    L.trk[0] += err * err
    L.trk[2] += 1.0
    if err < 0.0:
        err = -err
    if err > L.trk[1]:
        L.trk[1] = err
        L.trk[3] = v
        L.trk[4] = target
        L.trk[5] = t
    L.ctl[0] = drive
    n = len(L.spin_dof)
    if brake != L.ctl[1]:
        L.ctl[1] = brake
        for i in range(n):
            L.dof_frictionloss[L.spin_dof[i]] = brake * L.brake_share[i]
    if holding:
        for i in range(n):
            w = L.qvel[L.spin_dof[i]]
            if L.locked[i] == 0 and (w if w >= 0.0 else -w) < LOCK_SPEED_RADPS:
                q = L.qpos[L.spin_qadr[i]]
                j = L.spin_jnt[i]
                L.jnt_range[j, 0] = q - LOCK_GAP_RAD
                L.jnt_range[j, 1] = q + LOCK_GAP_RAD
                L.jnt_limited[j] = 1
                L.locked[i] = 1
    else:
        some = False
        for i in range(n):
            if L.locked[i] != 0:
                some = True
        if some:
            for i in range(n):
                L.jnt_limited[L.spin_jnt[i]] = 0
                L.locked[i] = 0


@kernel(inline=True)
def chassis_on_route(A, L):
    """The smooth route under the chassis origin: ``(z, nx, ny, nz, s, l)`` (the hint is the
    chassis' last route distance, kept)."""
    ch = L.chassis
    z, nx, ny, nz, s, l, _, _ = _road_query(A.road_G, A.road_E0, L.xpos[ch, 0],
                                            L.xpos[ch, 1], L.route_s[0])
    L.route_s[0] = s
    return z, nx, ny, nz, s, l


@_c.route_only(default=0.0)
@kernel(inline=True)
def grade_slope(A, L):
    """The road's grade at the car along its heading, ``tan(gamma) = -(n_x h_x + n_y h_y)
    / n_z`` (``n`` the smooth route's normal under the chassis, ``h`` the unit horizontal
    heading), + uphill."""
    _, nx, ny, nz, _, _ = chassis_on_route(A, L)
    ch = L.chassis
    hx = L.xmat[ch, 0]
    hy = L.xmat[ch, 3]
    hn = math.sqrt(hx * hx + hy * hy)
    return -(nx * hx + ny * hy) / (nz * hn) if hn > 0.0 else 0.0


@kernel(inline=True)
def grade_force(A, L, D):
    """The weight's share along the road's grade at the car, along its heading: ``m g
    sin(gamma)`` (:func:`grade_slope`)."""
    slope = grade_slope(A, L)
    return D.mg * slope / math.sqrt(1.0 + slope * slope)


@_c.route_only(default=(0.0, 0.0, 0.0, 0.0))
@kernel(inline=True)
def pitch_heave_on_route(A, L):
    """Against the route's smooth surface under the chassis origin: the sine of the pitch
    (the body x axis against the road's normal), the heave (the CoM's height above the road
    point along the normal), the route distance and lateral offset."""
    ch = L.chassis
    z, nx, ny, nz, s, l = chassis_on_route(A, L)
    sp = -(L.xmat[ch, 0] * nx + L.xmat[ch, 3] * ny + L.xmat[ch, 6] * nz)
    hv = ((L.xipos[ch, 0] - L.xpos[ch, 0]) * nx + (L.xipos[ch, 1] - L.xpos[ch, 1]) * ny
          + (L.xipos[ch, 2] - z) * nz)
    return sp, hv, s, l


@kernel(inline=True)
def loop_pre(A, L, D, dt):
    """Before the tyre model: the built-in driver at the control periods, the drive torque
    to the wheels, the element's phase 1."""
    if L.driver_on[0] != 0 and dt > 0.0 and L.step[0] % L.ctl_every == 0:
        v = chassis_speed(L)
        t = L.t0 + L.step[0] * L.dt
        if A.road_on != 0:
            D.f_extra[0] = grade_force(A, L, D)
        drive, brake = driver_command(D, t, v, L.ctl_dt)
        apply_command(L, drive, brake, D.holding[0] != 0, v, D.last_target[0], t)
    drive = L.ctl[0]
    for i in range(len(L.drive_share)):
        A.drive_torque_Nm[i] = drive * L.drive_share[i]
    before = A.fault[0]
    tyre_inputs(A, dt)
    if before == 0 and A.fault[0] != 0:
        A.fault[2] = L.step[0]


@kernel
def record_row(A, L, v):
    """One row of the time series (the state of this call) and the health figures."""
    r = L.rec_row[0]
    rec = L.rec
    if r < rec.shape[0]:
        ch = L.chassis
        rec[r, 0] = v
        rec[r, 1] = L.xpos[ch, 0]
        if A.road_on != 0:
            # pitch against the road under the car, heave above it (along its normal)
            sp, hv, s, l = pitch_heave_on_route(A, L)
            rec[r, 8] = s
            rec[r, 9] = l
        else:
            # pitch positive nose-down (ISO 8855): the chassis x axis' z component is negative
            sp = -L.xmat[ch, 6]
            hv = L.xipos[ch, 2]
            rec[r, 8] = 0.0
            rec[r, 9] = 0.0
        if sp > 1.0:
            sp = 1.0
        elif sp < -1.0:
            sp = -1.0
        rec[r, 2] = math.asin(sp)
        rec[r, 3] = hv - L.heave_z0[0]
        rec[r, 4] = L.ctl[0]
        rec[r, 5] = L.ctl[1]
        rec[r, 6] = L.xpos[ch, 1]
        rec[r, 7] = math.atan2(L.xmat[ch, 3], L.xmat[ch, 0])
        for i in range(len(A.wheel_body)):
            o = NCAR + NWHEEL * i
            rec[r, o] = A.fz_N[i]
            rec[r, o + 1] = A.fx_N[i]
            rec[r, o + 2] = A.fy_N[i]
            rec[r, o + 3] = A.toe_rad[i]
            rec[r, o + 4] = A.camber_rad[i]
            rec[r, o + 5] = A.alpha_rad[i]
            rec[r, o + 6] = A.frr_N[i]
            rec[r, o + 7] = A.loss_W[i]
            rec[r, o + 8] = A.road_point_m[i, 2]
        L.rec_row[0] = r + 1
    # a NaN or inf anywhere in the state makes the sum non-finite
    total = 0.0
    for q in range(len(L.qpos)):
        total += L.qpos[q]
    qmax = 0.0
    for q in range(len(L.qvel)):
        w = L.qvel[q]
        total += w + L.qacc[q]
        if w < 0.0:
            w = -w
        if w > qmax or w != w:
            qmax = w
    L.health[0] = total
    L.health[1] = qmax


@kernel
def settle_dof_works(L):
    """The dofs' work over the last step (``pend_dt``), now that its constraint forces
    (``qfrc_constraint`` of its solve) and its end velocities (this state's) are known:
    each force times the step's mean velocity. The integrators treat joint (and, but for
    Euler, tendon) damping implicitly, so the dampers' force over the step is the one of
    the end velocity: ``-d v1``, ``-b (J v1)``; the drag acted at the chassis' CoM. The
    ``discrete`` integrator also takes the springs at the step's end, ``f(q0) - h K v1``
    (implicit in position, which damps fast spring modes numerically): their work is booked
    so, and the audit sets it against their stored energy."""
    h = L.pend_dt[0]
    if h <= 0.0:
        return
    L.pend_dt[0] = 0.0
    pb = 0.0
    for k in range(len(L.spin_dof)):
        q = L.spin_dof[k]
        pb += L.qfrc_constraint[q] * 0.5 * (L.qvel_prev[q] + L.qvel[q])
    pc = 0.0
    pd = 0.0
    ps = 0.0
    hk = h if L.spring_implicit != 0 else 0.0
    for q in range(len(L.qvel)):
        v1 = L.qvel[q]
        vm = 0.5 * (L.qvel_prev[q] + v1)
        pc += L.qfrc_constraint[q] * vm
        d = L.dof_damping[q]
        if d != 0.0:
            pd -= d * vm * v1
        ps += (L.spring_prev[q] - hk * L.dof_stiffness[q] * v1) * vm
    for k in range(len(L.ten_velocity)):
        t1 = L.ten_velocity[k]
        t0 = L.tenvel_prev[k]
        b = L.tendon_damping[k]
        if b != 0.0:
            pd -= b * 0.5 * (t0 + t1) * (t1 if L.tendon_implicit != 0 else t0)
        ks = L.tendon_stiffness[k]
        if ks != 0.0:
            ps -= hk * ks * 0.5 * (t0 + t1) * t1
    L.work_spring_J[0] += ps * h
    L.work_brake_J[0] += pb * h
    L.work_constraint_J[0] += (pc - pb) * h
    L.work_damper_J[0] += pd * h
    da = L.chassis_dof
    L.work_drag_J[0] -= (L.pend_drag[0] * 0.5 * (L.qvel_prev[da] + L.qvel[da])
                         + L.pend_drag[1] * 0.5 * (L.qvel_prev[da + 1] + L.qvel[da + 1])) * h


@kernel(inline=True)
def loop_post(A, L, dt):
    """After the tyre model: the element's phase 2, drag, the dofs' energy sums, a row."""
    row = L.record_next[0] != 0
    tyre_forces(A, dt, row or dt == 0.0)
    settle_dof_works(L)
    ch = L.chassis
    da = L.chassis_dof
    hx = L.xmat[ch, 0]
    hy = L.xmat[ch, 3]
    v = L.qvel[da] * hx + L.qvel[da + 1] * hy
    cd = L.drag_coeff
    if cd > 0.0:
        fd = -cd * v * abs(v)
        L.xfrc_applied[ch, 0] = fd * hx   # at the chassis CoM (no pitch moment from drag)
        L.xfrc_applied[ch, 1] = fd * hy
        L.pend_drag[0] = fd * hx
        L.pend_drag[1] = fd * hy
    # this step's works are booked at the next call (settle_dof_works)
    for q in range(len(L.qvel)):
        L.qvel_prev[q] = L.qvel[q]
        L.spring_prev[q] = L.qfrc_spring[q]
    for k in range(len(L.ten_velocity)):
        L.tenvel_prev[k] = L.ten_velocity[k]
    L.pend_dt[0] = dt
    if row:
        record_row(A, L, v)
        L.record_next[0] = 0
    if dt > 0.0:
        L.step[0] += 1


@kernel(inline=True)
def loop_step_table(A, T, L, D, dt):
    loop_pre(A, L, D, dt)
    tyre_eval_table(A, T)
    loop_post(A, L, dt)


@kernel(entry=True)
def _entry_pre(addr, dt):
    top = _c.binding_at(addr)
    loop_pre(arrays_from_binding(_c.sub(top, 0)), loop_from_binding(_c.sub(top, 1)),
             driver_from_binding(_c.sub(top, 3)), dt)


@kernel(entry=True)
def _entry_command(addr, drive, brake, holding, v, target, t):
    top = _c.binding_at(addr)
    apply_command(loop_from_binding(_c.sub(top, 1)), drive, brake, holding, v, target, t)


@kernel(entry=True)
def _entry_speed(addr):
    return chassis_speed(loop_from_binding(_c.sub(_c.binding_at(addr), 1)))


@kernel(entry=True)
def _entry_post(addr, dt):
    top = _c.binding_at(addr)
    loop_post(arrays_from_binding(_c.sub(top, 0)), loop_from_binding(_c.sub(top, 1)), dt)


@kernel(entry=True)
def _entry_step_table(addr, dt):
    top = _c.binding_at(addr)
    loop_step_table(arrays_from_binding(_c.sub(top, 0)), lookup_from_binding(_c.sub(top, 2)),
                    loop_from_binding(_c.sub(top, 1)), driver_from_binding(_c.sub(top, 3)), dt)


def control_callback(m, d):
    """MuJoCo's ``mjcb_control`` (compiled as a C function by :func:`compiled_callback`):
    the step function of a registered ``mjData``'s run (:func:`step_function`, whose
    address is field 4 of the run's binding), called with that binding."""
    addr = _c.lookup_data(_c.voidptr_address(d))
    if addr == 0:
        return
    _c.call_address(_c.binding_at(addr)[1 + 3 * 4], addr)


def step_flat(addr):
    """The loop's step with the EBM table, for a run on the flat road (the route's code
    left out, :func:`mjroll.compiled.route_only`): a C function ``void(uint64)`` of the
    run's binding."""
    top = _c.binding_at(addr)
    L = loop_from_binding(_c.sub(top, 1))
    mode = L.mode[0]
    if mode != 0:   # loop_step_table, its three phases inlined here one by one
        A = flat_arrays_from_binding(_c.sub(top, 0))
        dt = L.dt if mode == 1 else 0.0
        loop_pre(A, L, driver_from_binding(_c.sub(top, 3)), dt)
        tyre_eval_table(A, lookup_from_binding(_c.sub(top, 2)))
        loop_post(A, L, dt)


def step_route(addr):
    """:func:`step_flat` for a run on a route."""
    top = _c.binding_at(addr)
    L = loop_from_binding(_c.sub(top, 1))
    mode = L.mode[0]
    if mode != 0:   # loop_step_table, its three phases inlined here one by one
        A = arrays_from_binding(_c.sub(top, 0))
        dt = L.dt if mode == 1 else 0.0
        loop_pre(A, L, driver_from_binding(_c.sub(top, 3)), dt)
        tyre_eval_table(A, lookup_from_binding(_c.sub(top, 2)))
        loop_post(A, L, dt)


_CFUNCS: dict = {}
_CFUNC_LOCK = threading.Lock()


def _cfunc(fn, signature):
    with _CFUNC_LOCK:
        if fn not in _CFUNCS:
            from numba import types

            _CFUNCS[fn] = _c.cfunc(signature(types))(fn)
    return _CFUNCS[fn]


def compiled_callback():
    """:func:`control_callback` as a C function (numba ``cfunc``, built or loaded from the
    disk cache on first use; a compile ahead of the run, :func:`compile_kernels`, may be
    building it in another thread)."""
    return _cfunc(control_callback, lambda t: t.void(t.voidptr, t.voidptr))


def step_function(route: bool):
    """The C function of the loop's step (:func:`step_flat` or :func:`step_route`) that the
    callback calls for a run (built or loaded from the disk cache on first use)."""
    return _cfunc(step_route if route else step_flat, lambda t: t.void(t.uint64))


def compile_kernels(mode: str, route: bool = False) -> None:
    """Compile, or load from the disk cache, every kernel a run in step ``mode``
    (``callback``: the EBM in MuJoCo's callback; ``python``: a Python tyre model between
    the phases) on the flat road or a ``route`` calls, with the argument types of its
    calls, so that none compiles on its first call inside the run: the entries that Python
    calls (the chassis speed, the closure gap) and, for the callback, the C functions (with
    everything they call); for the ``python`` mode, the two phases."""
    if _c.INTERPRETED:
        return
    from numba import types

    i64, f64 = types.int64, types.float64
    _entry_speed.compile((i64,))
    max_gap.compile((types.Array(f64, 1, "C"), types.Array(i64, 2, "C")))
    if mode == "callback":
        compiled_callback()
        step_function(route)
    else:
        _entry_pre.compile((i64, f64))
        _entry_post.compile((i64, f64))


@kernel(entry=True)
def max_gap(efc_pos, rows):
    """Largest distance ``sqrt(sum efc_pos[r]^2)`` over the row triples ``rows`` (G, 3): the
    loop-closure gap of connect (and the position part of weld) constraints, m."""
    worst = 0.0
    for g in range(rows.shape[0]):
        a = efc_pos[rows[g, 0]]
        b = efc_pos[rows[g, 1]]
        c = efc_pos[rows[g, 2]]
        gap = math.sqrt(a * a + b * b + c * c)
        if gap > worst:
            worst = gap
    return worst


def _dof_stiffness(model) -> np.ndarray:
    """Each dof's joint stiffness (a ball joint's on its three dofs, a free joint has none)."""
    out = np.zeros(model.nv)
    for j in range(model.njnt):
        k = float(model.jnt_stiffness[j])
        typ = int(model.jnt_type[j])
        if k == 0.0 or typ == mujoco.mjtJoint.mjJNT_FREE:
            continue
        a = int(model.jnt_dofadr[j])
        out[a:a + (3 if typ == mujoco.mjtJoint.mjJNT_BALL else 1)] = k
    return out


MODES = ("callback", "python", "interpreted")


class Stepper:
    """Runs the loop's per-step work for ``tyres`` (a :class:`TyreSet` on ``model``,
    ``data``) in the fastest way available (module docstring), or in ``mode``.

    ``rows``: number of time-series rows to hold. Use as a context manager (the callback
    is installed and the data registered inside it)."""

    def __init__(self, model, data, tyres, *, drive_share, chassis: int, chassis_dof: int,
                 chassis_qadr: int = 0, brake_share=None, drag_coeff_Ns2pm2: float = 0.0,
                 rows: int = 1, mode: str | None = None, driver=None, t0_s: float = 0.0,
                 ctl_every: int = 1):
        from mjroll.driver import Driver, DriverParams, Trace

        self.model = model
        self.data = data
        self.tyres = tyres
        n = tyres.n
        dt = float(model.opt.timestep)
        # the built-in driver (mjroll.driver.Driver) runs in the kernels; another one is
        # called from Python (a stand-in fills the kernels' driver slot)
        self.builtin_driver = isinstance(driver, Driver)
        self.driver = driver if self.builtin_driver else Driver(
            Trace([0.0, 1.0], [0.0, 0.0]), DriverParams(mass_kg=1.0, wheel_radius_m=1.0))
        one = lambda: np.zeros(1)  # noqa: E731
        ione = lambda: np.zeros(1, dtype=np.int64)  # noqa: E731
        self.arrays = L = LoopArrays(
            qpos=data.qpos, qvel=data.qvel, qacc=data.qacc,
            qfrc_constraint=data.qfrc_constraint, qfrc_damper=data.qfrc_damper,
            xpos=data.xpos, xipos=data.xipos, xmat=data.xmat, xfrc_applied=data.xfrc_applied,
            spin_dof=np.array(tyres.spin_dof, dtype=np.int64),
            drive_share=np.array(drive_share, dtype=float), chassis=int(chassis),
            chassis_dof=int(chassis_dof), drag_coeff=float(drag_coeff_Ns2pm2), dt=dt,
            mode=ione(), ctl=np.zeros(2), step=ione(), record_next=ione(),
            rec=np.zeros((max(1, rows), len(CAR_COLUMNS) + len(WHEEL_COLUMNS) * n)),
            rec_row=ione(), heave_z0=one(), health=np.zeros(2), work_brake_J=one(),
            work_constraint_J=one(), work_damper_J=one(), work_drag_J=one(), t0=float(t0_s),
            ctl_every=int(ctl_every), ctl_dt=ctl_every * dt, driver_on=ione(),
            chassis_qadr=int(chassis_qadr),
            brake_share=np.array(brake_share if brake_share is not None else [0.0] * n,
                                 dtype=float),
            spin_qadr=np.array([model.jnt_qposadr[j] for j in tyres.spin_joint], dtype=np.int64),
            spin_jnt=np.array(tyres.spin_joint, dtype=np.int64),
            locked=np.zeros(n, dtype=np.int64), jnt_range=model.jnt_range,
            jnt_limited=model.jnt_limited, dof_frictionloss=model.dof_frictionloss,
            trk=np.zeros(6), route_s=one(), qvel_prev=np.zeros(model.nv),
            tenvel_prev=np.zeros(model.ntendon), ten_velocity=data.ten_velocity,
            dof_damping=model.dof_damping, tendon_damping=model.tendon_damping,
            tendon_implicit=int(model.opt.integrator != mujoco.mjtIntegrator.mjINT_EULER),
            pend_dt=one(), pend_drag=np.zeros(2), qfrc_spring=data.qfrc_spring,
            spring_prev=np.zeros(model.nv), dof_stiffness=_dof_stiffness(model),
            tendon_stiffness=model.tendon_stiffness,
            spring_implicit=int(model.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE),
            work_spring_J=one())
        if len(L.drive_share) != n:
            raise ValueError("one drive share per wheel")
        if mode is None:
            if _c.INTERPRETED:
                mode = "interpreted"
            elif tyres.tyre_in_kernel and model.opt.integrator != mujoco.mjtIntegrator.mjINT_RK4:
                mode = "callback"
            else:
                mode = "python"
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if mode == "callback" and not tyres.tyre_in_kernel:
            raise ValueError("the callback mode needs a tyre model the element evaluates "
                             "(the EBM table)")
        if (mode == "interpreted") != _c.INTERPRETED:
            raise ValueError(f"mode {mode!r} in a process with MJROLL_PURE_PYTHON "
                             f"{'set' if _c.INTERPRETED else 'unset'}")
        self.mode = mode
        self._mode = memoryview(L.mode)
        self._bind()
        self._glue = tyres._glue
        self._active = False

    def _bind(self, extra: tuple = ()) -> None:
        """The bindings of the compiled entries: (element, loop, table, driver) and the
        ``extra`` bindings of a vehicle that steps itself; the memoryviews of the
        interpreted kernels."""
        L, tyres = self.arrays, self.tyres
        if self.mode != "interpreted":
            self._binding = _c.bind(L)
            tb = tyres._table_binding if tyres.tyre_in_kernel else np.zeros(1, np.uint64)
            step = (step_function(route=tyres.road is not None).address
                    if self.mode == "callback" else 0)
            # field 4: the step the control callback calls; a vehicle's own from 5 on
            self._top = _c.bind((tyres._binding, self._binding, tb, self.driver.binding,
                                 int(step)) + tuple(extra))
            self.address = int(self._top.ctypes.data)
        else:
            self._views = _c.as_views(L)
            self._dviews = self.driver._views

    # -- context ------------------------------------------------------------------------
    def __enter__(self):
        if self.mode == "callback":
            _c.register_data(self.data._address, self.address)
            try:
                _c.install_control_callback(compiled_callback())
            except BaseException:
                _c.unregister_data(self.data._address)
                raise
            self._mode[0] = 1    # every mj_step of this data runs the kernels from now on
        self._active = True
        return self

    def __exit__(self, *exc):
        self._mode[0] = 0
        if self.mode == "callback" and self._active:
            _c.remove_control_callback()
            _c.unregister_data(self.data._address)
        self._active = False
        return False

    # -- stepping -----------------------------------------------------------------------
    def advancer(self):
        """The fastest callable ``f(k)`` for :meth:`advance` (inside the context)."""
        if self.mode == "callback":
            return functools.partial(mujoco.mj_step, self.model, self.data)
        return self.advance

    def advance(self, k: int) -> None:
        """``k`` time steps (inside the context)."""
        m, d = self.model, self.data
        if self.mode == "callback":
            mujoco.mj_step(m, d, k)
            return
        dt = float(m.opt.timestep)
        step1, step2 = mujoco.mj_step1, mujoco.mj_step2
        tyres = self.tyres
        if self.mode == "python":
            addr = self.address
            if tyres.tyre_in_kernel:
                fn = _entry_step_table
                for _ in range(k):
                    step1(m, d)
                    fn(addr, dt)
                    step2(m, d)
            else:
                pre, post, fast, glue = _entry_pre, _entry_post, tyres.fast, self._glue
                for _ in range(k):
                    step1(m, d)
                    pre(addr, dt)
                    evaluate_python_model(*glue, fast)
                    post(addr, dt)
                    step2(m, d)
        else:
            A, L, D = tyres._kernel_arrays, self._views, self._dviews
            T = tyres._table
            for _ in range(k):
                step1(m, d)
                if T is not None:
                    loop_step_table(A, T, L, D, dt)
                else:
                    loop_pre(A, L, D, dt)
                    evaluate_python_model(*self._glue, tyres.fast)
                    loop_post(A, L, dt)
                step2(m, d)

    def evaluate(self) -> None:
        """The per-step work for the current state with ``dt = 0`` (slip states and sums
        unchanged; the tyre outputs, and a row if one is due, recorded): ``mj_step1`` and
        the kernels, no integration."""
        m, d = self.model, self.data
        if self.mode == "callback":
            self._mode[0] = 2
            mujoco.mj_step1(m, d)
            self._mode[0] = 1
            return
        mujoco.mj_step1(m, d)
        tyres = self.tyres
        if self.mode == "python":
            if tyres.tyre_in_kernel:
                _entry_step_table(self.address, 0.0)
            else:
                _entry_pre(self.address, 0.0)
                evaluate_python_model(*self._glue, tyres.fast)
                _entry_post(self.address, 0.0)
        else:
            A, L, D = tyres._kernel_arrays, self._views, self._dviews
            if tyres._table is not None:
                loop_step_table(A, tyres._table, L, D, 0.0)
            else:
                loop_pre(A, L, D, 0.0)
                evaluate_python_model(*self._glue, tyres.fast)
                loop_post(A, L, 0.0)

    def lock_wheels(self) -> None:
        """Engage the parking lock of every wheel now (as the driver's hold does for a
        stopped wheel): each spin hinge pinned +-LOCK_GAP_RAD about its angle."""
        L = self.arrays
        for i in range(len(L.spin_jnt)):
            j = int(L.spin_jnt[i])
            q = float(L.qpos[L.spin_qadr[i]])
            L.jnt_range[j, 0] = q - LOCK_GAP_RAD
            L.jnt_range[j, 1] = q + LOCK_GAP_RAD
            L.jnt_limited[j] = 1
            L.locked[i] = 1

    def start_driver(self) -> None:
        """From now on the built-in driver runs in the kernels every control period."""
        if self.builtin_driver:
            self.arrays.driver_on[0] = 1

    def speed(self) -> float:
        """:func:`chassis_speed` of the current state (for a driver called from Python)."""
        if self.mode == "interpreted":
            return chassis_speed(self._views)
        return _entry_speed(self.address)

    def command(self, drive, brake, holding, v, target, t) -> None:
        """:func:`apply_command` of a driver called from Python."""
        args = (float(drive), float(brake), bool(holding), float(v), float(target), float(t))
        if self.mode == "interpreted":
            apply_command(self._views, *args)
        else:
            _entry_command(self.address, *args)

    # -- what a vehicle that steps itself adds (the multibody car: nothing) ------------------
    def stored_energy_J(self) -> float:
        """Energy held by force elements outside MuJoCo's springs (the audit's potential
        energy beside ``mj_energyPos``), J."""
        return 0.0

    def extra_works(self) -> dict:
        """Work terms of the energy audit beside the loop's (``mjroll.energy``), J."""
        return {}

    def series(self, rows: int, t0_s: float, period_s: float) -> dict:
        """Time-series columns beside the loop's, for its ``rows`` rows."""
        return {}

    def reset_sums(self) -> None:
        """Zero every energy sum (tyres and loop): the start of the audited interval."""
        self.tyres.reset_energies()
        L = self.arrays
        for a in (L.work_brake_J, L.work_constraint_J, L.work_damper_J, L.work_drag_J,
                  L.work_spring_J):
            a[:] = 0.0
        L.pend_dt[0] = 0.0
