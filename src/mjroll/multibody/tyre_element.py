"""Tyre force element: one per wheel, acting at the contact point on the local road plane.

One source: the element's arithmetic is the kernels below (plain Python, compiled with
numba by :mod:`mjroll.compiled`; ``MJROLL_PURE_PYTHON=1`` runs the same functions
interpreted, the reference). Its state lives in the named arrays of
:class:`ElementArrays`; :class:`TyreSet` builds them and is the Python face of the element.

Geometry, per wheel, on the road plane through the point ``Q`` with unit normal ``n``
(:attr:`TyreSet.road_point_m`, :attr:`TyreSet.road_normal`; flat road: ``Q = (., ., road_z)``,
``n = +z``), from the wheel centre ``C`` and the spin axis ``s`` (the wheel's hinge axis,
world frame, turned to point to the vehicle's left)::

    x_t = s x n / |s x n|          tyre heading in the road plane
    y_t = n x x_t                  tyre lateral axis (left)
    d   = s x x_t                  unit vector in the wheel plane pointing down to the road
    h   = ((C - Q).n) / (-d.n)     distance centre -> road along d (loaded radius)
    P   = C + h d                  contact point, on the road plane
    delta = R0 - h                 radial tyre deflection

Forces on the wheel at ``P`` (tyre frame; SI):

* vertical (along ``n``): ``F_z = max(0, k_r delta + c_r delta_dot)`` (radial stiffness and
  damping, ``delta_dot = -v_C.n / (-d.n)``, a road plane at rest); zero off the ground.
* longitudinal: a first-order slip model with relaxation length ``sigma_x`` (Pacejka,
  *Tyre and Vehicle Dynamics*, 3rd ed., sec. 7.2): deflection state ``u_x`` with
  ``du_x/dt + |V_x|/sigma_x u_x = -v_sx`` (``v_sx = v_P.x_t`` the contact point's
  longitudinal slip velocity), ``F_x = C_kappa(F_z) u_x / sigma_x + c_low(V) (-v_sx)``,
  ``|F_x| <= mu F_z`` (the state is clipped: sliding). In steady rolling
  ``F_x = C_kappa kappa`` with ``kappa = -v_sx/|V_x|``; at standstill the element is a
  spring of rate ``C_kappa/sigma_x`` with the low-speed damper ``c_low`` (fading out above
  ``v_low``), so it neither divides by zero nor chatters, and a braked wheel holds the car.
  The state is advanced with the implicit update ``u <- (u - v_sx dt) / (1 + |V_x| dt /
  sigma_x)`` which is stable for any speed.
* lateral: the same relaxation for the lateral deflection ``u_y`` driven by the lateral
  slip velocity ``v_sy = v_P.y_t``; the transient slip angle ``alpha' = atan(u_y/sigma_y)``
  (tyre convention: positive when the heading points left of the travel) and the camber to
  the road ``gamma = asin(-d.y_t)`` (positive when the top leans left) go to the tyre
  model, which returns ``F_y``, ``M_z`` (about ``n``), the rolling resistance ``F_rr`` and
  the rolling loss power. A low-speed damper acts laterally as longitudinally.
* rolling resistance: a moment ``-F_rr h sign(Omega)`` about the spin axis (ramped to
  zero over ``|V_x| < v_rr_ramp`` so the sign never chatters), so that a free-rolling
  wheel needs a slip force ``F_x = -F_rr`` to keep turning: the resistance reaches the
  car through the tyre, as on the road.

Inputs set from Python between steps (named per-wheel arrays of :class:`TyreSet`; the
interfaces of the thermal and road models):

* ``rr_scale`` (default 1): multiplies the tyre model's ``F_rr`` and the rolling part of its
  loss power, ``F_rr |V_x| cos(alpha')`` (the rest of the loss, the slip part, is kept), for
  a tyre-temperature model updating it at its own rate;
* ``road_point_m``, ``road_normal``: the local road plane under each wheel (a point on it and
  its unit normal), for grades, banking and road profiles; :meth:`TyreSet.set_road_plane`;
* ``drive_torque_Nm``: drive torque about the spin axis, reacted by the chassis.

Accumulated per wheel (J, from the start or the last reset; the heat input of a thermal
model is the difference between two readings): ``loss_energy_J`` (the tyre model's loss
power, all mechanisms, after ``rr_scale``), ``slip_loss_energy_J`` (its slip part:
``loss - rr_scale F_rr |V_x| cos(alpha')``), ``long_slip_energy_J`` (the dissipation of
the longitudinal slip force, ``-F_x v_sx``, which the tyre model does not see); and the
work terms of the energy audit (``work_*_J``: power delivered to the multibody system,
see ``mjroll.energy``).

Default values (documented choices; the paper gives brush-model parameters, not
whole-tyre ones, see ``docs/multibody_sim.md``): radial stiffness 250 kN/m and damping
300 N s/m (as ``mjroll.multibody.hardpoints``), longitudinal slip stiffness 17 F_z per
unit slip, relaxation lengths 0.15 m (longitudinal) and 0.40 m (lateral, about the
cornering stiffness over the lateral carcass stiffness), mu = 1.0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mjroll import compiled as _c
from mjroll.compiled import kernel
from mjroll.errors import InputError
from mjroll.road.lookup import road_query
from mjroll.tyre.fast_kernel import ebm_lookup, lookup_from_binding

# the road query of mjroll.road.lookup (plain Python over list tables, or compiled here on
# the route's arrays): one source for the lookup and the element
_road_query = kernel(road_query)

CORNERS = ("FL", "FR", "RL", "RR")

# annotations of ElementArrays (the kind decides how compiled code reads a binding back,
# mjroll.compiled.FIELD_KINDS): float64 (rows, k), float64 (rows,), int64 (rows,), scalars
FMat = FVec = IVec = np.ndarray


@dataclass(frozen=True)
class TyreElementParams:
    """Parameters of the tyre force element (SI).

    unloaded_radius_m : R0, m.
    radial_stiffness_Npm : k_r, N/m.
    radial_damping_Nspm : c_r, N s/m.
    slip_stiffness_per_N : C_kappa / F_z, longitudinal slip stiffness per unit load, 1/-.
    relaxation_long_m : sigma_x, m.
    relaxation_lat_m : sigma_y, m.
    friction_coefficient : mu, -.
    low_speed_damping_long_Nspm : c_low in x at standstill, N s/m.
    low_speed_damping_lat_Nspm : c_low in y at standstill, N s/m.
    low_speed_mps : v_low, speed above which the low-speed dampers are off, m/s.
    rr_ramp_mps : speed over which the rolling resistance moment ramps in, m/s.
    cornering_stiffness_per_N : C_alpha / F_z, used only when the tyre model gives no
        lateral force (the ``constant`` and ``j2452`` loss models), 1/rad.
    """

    unloaded_radius_m: float = 0.367
    radial_stiffness_Npm: float = 250e3
    radial_damping_Nspm: float = 300.0
    slip_stiffness_per_N: float = 17.0
    relaxation_long_m: float = 0.15
    relaxation_lat_m: float = 0.40
    friction_coefficient: float = 1.0
    low_speed_damping_long_Nspm: float = 1500.0
    low_speed_damping_lat_Nspm: float = 1500.0
    low_speed_mps: float = 1.0
    rr_ramp_mps: float = 0.1
    cornering_stiffness_per_N: float = 13.5  # about 1 200 N/deg at 5 kN

    def __post_init__(self):
        for name, value in self.__dict__.items():
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(f"must be a positive number, got {value!r}",
                                 source=f"tyre element {name}")


class ElementArrays(NamedTuple):
    """Everything the element's kernels read and write, by name (one entry per wheel
    unless said otherwise; SI units)."""

    # mjData arrays (whole, indexed by the ids below): read, and xfrc_applied written
    xanchor: FMat          # (njnt, 3) joint anchors: the spin hinge's is the wheel centre
    xaxis: FMat            # (njnt, 3) joint axes
    cvel: FMat             # (nbody, 6) com-based velocities (angular, linear)
    xipos: FMat            # (nbody, 3) body centres of mass
    xmat: FMat             # (nbody, 9) body orientations
    xfrc_applied: FMat     # (nbody, 6) the element's forces and torques go here
    subtree_com: FMat      # (nbody, 3) the point cvel refers to is the root's subtree com
    # the wheels
    wheel_body: IVec
    spin_joint: IVec
    flip: IVec             # 1: the hinge axis points right and is turned
    com_at_anchor: IVec    # 1: the wheel's centre of mass is its hinge anchor
    side: FVec             # +1 left, -1 right
    chassis: int
    root: int
    eval_every: int        # the tyre model for each wheel every k steps (staggered)
    linear_lateral: int    # 1: F_y = C_alpha F_z alpha' (the tyre model gives none)
    mirror: int            # 1: a right wheel may reuse its left partner's evaluation
    # parameters (TyreElementParams)
    R0: float
    kr: float
    cr: float
    ckap: float
    sx: float
    sy: float
    mu: float
    clx: float
    cly: float
    vlow: float
    vramp: float
    cstiff: float
    # set from Python between steps
    road_point_m: FMat     # (n, 3) a point of the road plane under the wheel, m
    road_normal: FMat      # (n, 3) its unit normal
    rr_scale: FVec         # factor on F_rr and the rolling loss (thermal model), -
    drive_torque_Nm: FVec  # drive torque about the spin axis (reacted by the chassis)
    # state
    ux_m: FVec             # longitudinal slip deflection
    uy_m: FVec             # lateral slip deflection
    hold: FMat             # (n, 4) last tyre-model outputs per unit load (loss per load, speed)
    eval_count: IVec       # (1,) steps since the start (for the staggered evaluation)
    mirror_hits: IVec      # (1,) right-wheel evaluations taken from the left partner
    # the tyre model's inputs and outputs, between the element's two phases
    model_in: FMat         # (n, 4) fz_N, speed_mps, slip_angle_rad, camber_rad
    model_out: FMat        # (n, 4) frr_N, fy_N, mz_Nm, loss_W
    contact: IVec          # 1: on the ground
    due: IVec              # 1: the model is evaluated now, 2: mirrored, 0: held outputs
    fault: IVec            # (3,) 1 when a model input was not finite; the wheel; the step
    # outputs of the last recorded step
    fz_N: FVec
    fx_N: FVec
    fy_N: FVec
    frr_N: FVec
    mz_Nm: FVec
    loss_W: FVec
    alpha_rad: FVec
    gamma_rad: FVec
    deflection_m: FVec
    speed_mps: FVec        # wheel centre speed along the tyre heading
    spin_radps: FVec
    toe_rad: FVec          # vehicle convention, relative to the chassis heading on the road
    camber_rad: FVec       # vehicle convention, to the road
    heading: FMat          # (n, 3) x_t
    # accumulated energies, J
    loss_energy_J: FVec
    slip_loss_energy_J: FVec
    long_slip_energy_J: FVec
    work_drive_J: FVec
    work_rr_J: FVec
    work_slip_x_J: FVec
    work_slip_y_J: FVec
    work_vert_J: FVec
    work_vdamp_J: FVec
    # the road of a route (mjroll.road.lookup): queried in phase 1 under every wheel centre
    road_on: int           # 1: road_point_m, road_normal and road_grad from the route tables
    road_G: FMat           # the route's geometry table (RoadLookup.arrays()[0])
    road_E: FMat           # its effective surface (enveloped roughness) table
    road_E0: FMat          # (1, 8) an empty surface: the smooth route (the driver's grade)
    road_s_m: FVec         # route distance of each wheel's query (its next hint), m
    road_l_m: FVec         # lateral offset of each wheel from the centre line, m
    road_grad: FMat        # (n, 2) horizontal gradient of the road height under the wheel
    # the last step's forces for the second half of its work terms (settle_pending): per
    # wheel F_x x_t, F_y y_t, F_z n, the point of application from the wheel's CoM, the
    # rolling moment, the aligning moment, the drive torque (3 each), the step's dt
    pend: FMat             # (n, 25) (and the spin axis at the step's start, 22-24)
    qvel: FVec             # (nv,) mjData.qvel
    spin_dof: IVec         # the spin hinges' dofs


# ------------------------------------------------------------------------------ kernels
@kernel
def wheel_geometry(A, i):
    """Contact geometry of wheel ``i`` (module docstring): centre C, spin axis s (to the
    left), road normal n, tyre axes x_t, y_t, down vector d, cos of the wheel plane's tilt
    to the normal ``-d.n`` and the loaded radius h."""
    j = A.spin_joint[i]
    c0 = A.xanchor[j, 0]
    c1 = A.xanchor[j, 1]
    c2 = A.xanchor[j, 2]
    s0 = A.xaxis[j, 0]
    s1 = A.xaxis[j, 1]
    s2 = A.xaxis[j, 2]
    if A.flip[i] != 0:
        s0 = -s0
        s1 = -s1
        s2 = -s2
    n0 = A.road_normal[i, 0]
    n1 = A.road_normal[i, 1]
    n2 = A.road_normal[i, 2]
    x0 = s1 * n2 - s2 * n1
    x1 = s2 * n0 - s0 * n2
    x2 = s0 * n1 - s1 * n0
    nrm = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    if nrm > 0.0:
        x0 = x0 / nrm
        x1 = x1 / nrm
        x2 = x2 / nrm
    y0 = n1 * x2 - n2 * x1
    y1 = n2 * x0 - n0 * x2
    y2 = n0 * x1 - n1 * x0
    d0 = s1 * x2 - s2 * x1
    d1 = s2 * x0 - s0 * x2
    d2 = s0 * x1 - s1 * x0
    cosg = -(d0 * n0 + d1 * n1 + d2 * n2)
    e = ((c0 - A.road_point_m[i, 0]) * n0 + (c1 - A.road_point_m[i, 1]) * n1
         + (c2 - A.road_point_m[i, 2]) * n2)
    h = e / cosg if cosg > 1e-9 else math.inf   # a wheel lying flat has no contact
    return (c0, c1, c2, s0, s1, s2, n0, n1, n2, x0, x1, x2, y0, y1, y2, d0, d1, d2, cosg, h)


@kernel
def contact_velocities(A, i, c0, c1, c2, d0, d1, d2, h):
    """Contact point P = C + h d, the velocity of the wheel's material point there, the
    wheel centre's velocity and the wheel's angular velocity (world frame)."""
    b = A.wheel_body[i]
    r = A.root
    cm0 = A.subtree_com[r, 0]
    cm1 = A.subtree_com[r, 1]
    cm2 = A.subtree_com[r, 2]
    w0 = A.cvel[b, 0]
    w1 = A.cvel[b, 1]
    w2 = A.cvel[b, 2]
    v0 = A.cvel[b, 3]
    v1 = A.cvel[b, 4]
    v2 = A.cvel[b, 5]
    p0 = c0 + h * d0
    p1 = c1 + h * d1
    p2 = c2 + h * d2
    r0 = p0 - cm0
    r1 = p1 - cm1
    r2 = p2 - cm2
    vp0 = v0 + w1 * r2 - w2 * r1
    vp1 = v1 + w2 * r0 - w0 * r2
    vp2 = v2 + w0 * r1 - w1 * r0
    q0 = c0 - cm0
    q1 = c1 - cm1
    q2 = c2 - cm2
    vc0 = v0 + w1 * q2 - w2 * q1
    vc1 = v1 + w2 * q0 - w0 * q2
    vc2 = v2 + w0 * q1 - w1 * q0
    return p0, p1, p2, vp0, vp1, vp2, vc0, vc1, vc2, w0, w1, w2


@_c.route_only()
@kernel(inline=True)
def road_under_wheel(A, i):
    """The road plane under wheel ``i`` from the route tables: the road's effective height
    and normal at the wheel centre's horizontal position (the enveloping filter is centred
    on the wheel centre, as MF-Swift's effective road plane is), and the gradient of the
    height there; the wheel's last route distance is the query's hint."""
    j = A.spin_joint[i]
    x = A.xanchor[j, 0]
    y = A.xanchor[j, 1]
    z, nx, ny, nz, s, l, gx, gy = _road_query(A.road_G, A.road_E, x, y, A.road_s_m[i])
    A.road_point_m[i, 0] = x
    A.road_point_m[i, 1] = y
    A.road_point_m[i, 2] = z
    A.road_normal[i, 0] = nx
    A.road_normal[i, 1] = ny
    A.road_normal[i, 2] = nz
    A.road_grad[i, 0] = gx
    A.road_grad[i, 1] = gy
    A.road_s_m[i] = s
    A.road_l_m[i] = l


@kernel(inline=True)
def deflection_rate(A, i, vc0, vc1, vc2, n2, cosg):
    """Rate of the radial deflection ``d delta / dt = -(v_C - v_Q).n / (-d.n)``.

    ``Q`` is the road point under the wheel centre: it moves with the wheel horizontally and
    rises at the road's rate under it, ``dz/dt = grad z . v_C`` (``road_grad``), so
    ``(v_C - v_Q).n = (v_Cz - grad z . v_C) n_z``. For a road plane at rest (``road_grad``
    its own slope, ``set_road_plane``) this is ``v_C.n``; on a rough road the enveloped
    surface's height rate is not the one its normal implies, and the damper must see the
    former."""
    return -(vc2 - A.road_grad[i, 0] * vc0 - A.road_grad[i, 1] * vc1) * n2 / cosg


@kernel
def settle_pending(A):
    """The second half of the last step's work terms: its forces and moments (``pend``,
    written by :func:`tyre_forces`) with this state's velocities (a step's work is its
    forces times the mean of its start and end velocities)."""
    r = A.root
    cm0 = A.subtree_com[r, 0]
    cm1 = A.subtree_com[r, 1]
    cm2 = A.subtree_com[r, 2]
    ch = A.chassis
    wc0 = A.cvel[ch, 0]
    wc1 = A.cvel[ch, 1]
    wc2 = A.cvel[ch, 2]
    pd = A.pend
    for i in range(len(A.wheel_body)):
        hdt = 0.5 * pd[i, 21]
        if hdt <= 0.0:
            continue
        pd[i, 21] = 0.0
        b = A.wheel_body[i]
        # The work over the step is the generalised force of the step's start (its
        # Jacobian) times the mean generalised velocity: the end velocities are mapped with
        # the start's joint axes. What changes over a step is the spin axis, turned by the
        # car's yaw and the steering while the wheel spins fast: w = w_end - (s_end - s0)
        # q_spin (the other joints are slow); the wheel's CoM is on its axis.
        j = A.spin_joint[i]
        sp = A.qvel[A.spin_dof[i]]
        sgn = -1.0 if A.flip[i] != 0 else 1.0
        u0 = A.cvel[b, 0]
        u1 = A.cvel[b, 1]
        u2 = A.cvel[b, 2]
        w0 = u0 - (sgn * A.xaxis[j, 0] - pd[i, 22]) * sgn * sp
        w1 = u1 - (sgn * A.xaxis[j, 1] - pd[i, 23]) * sgn * sp
        w2 = u2 - (sgn * A.xaxis[j, 2] - pd[i, 24]) * sgn * sp
        # the velocity of the wheel's point where the force was applied: its CoM's (cvel is
        # the body's spatial velocity at the root's subtree CoM) + w x r
        c0 = A.xipos[b, 0] - cm0
        c1 = A.xipos[b, 1] - cm1
        c2 = A.xipos[b, 2] - cm2
        r0 = pd[i, 9]
        r1 = pd[i, 10]
        r2 = pd[i, 11]
        v0 = A.cvel[b, 3] + u1 * c2 - u2 * c1 + w1 * r2 - w2 * r1
        v1 = A.cvel[b, 4] + u2 * c0 - u0 * c2 + w2 * r0 - w0 * r2
        v2 = A.cvel[b, 5] + u0 * c1 - u1 * c0 + w0 * r1 - w1 * r0
        px = pd[i, 0] * v0 + pd[i, 1] * v1 + pd[i, 2] * v2
        A.work_slip_x_J[i] += px * hdt
        A.long_slip_energy_J[i] -= px * hdt
        A.work_slip_y_J[i] += (pd[i, 3] * v0 + pd[i, 4] * v1 + pd[i, 5] * v2
                               + pd[i, 15] * w0 + pd[i, 16] * w1 + pd[i, 17] * w2) * hdt
        A.work_vert_J[i] += (pd[i, 6] * v0 + pd[i, 7] * v1 + pd[i, 8] * v2) * hdt
        A.work_rr_J[i] += (pd[i, 12] * w0 + pd[i, 13] * w1 + pd[i, 14] * w2) * hdt
        A.work_drive_J[i] += (pd[i, 18] * (w0 - wc0) + pd[i, 19] * (w1 - wc1)
                              + pd[i, 20] * (w2 - wc2)) * hdt


@kernel
def tyre_inputs(A, dt):
    """Phase 1 of a step: geometry, radial force, slip states advanced by ``dt``
    (``dt = 0``: only evaluated) -> the tyre model's inputs (``model_in``) and which wheels
    evaluate it now (``due``)."""
    settle_pending(A)
    n = len(A.wheel_body)
    every = A.eval_every
    count = A.eval_count[0]
    due_k = -1 if every == 1 else (-count) % every
    if dt > 0.0:
        A.eval_count[0] = count + 1
    sx = A.sx
    sy = A.sy
    mirror_ok = False
    m_fz = 0.0
    m_v = 0.0
    m_a = 0.0
    m_g = 0.0
    for i in range(n):
        if i % 2 == 0:
            mirror_ok = False
        if A.road_on != 0:
            road_under_wheel(A, i)
        (c0, c1, c2, s0, s1, s2, n0, n1, n2, x0, x1, x2, y0, y1, y2, d0, d1, d2, cosg,
         h) = wheel_geometry(A, i)
        delta = A.R0 - h
        if delta <= 0.0:
            # airborne: no tyre force, slip states relax
            A.ux_m[i] = 0.0
            A.uy_m[i] = 0.0
            A.contact[i] = 0
            A.due[i] = 0
            continue
        (p0, p1, p2, vp0, vp1, vp2, vc0, vc1, vc2, w0, w1,
         w2) = contact_velocities(A, i, c0, c1, c2, d0, d1, d2, h)
        Vx = vc0 * x0 + vc1 * x1 + vc2 * x2            # travel speed along the heading
        vsx = vp0 * x0 + vp1 * x1 + vp2 * x2           # longitudinal slip velocity
        vsy = vp0 * y0 + vp1 * y1 + vp2 * y2           # lateral slip velocity
        ddelta = deflection_rate(A, i, vc0, vc1, vc2, n2, cosg)
        fzr = A.kr * delta + A.cr * ddelta
        fz = fzr if fzr > 0.0 else 0.0
        aVx = Vx if Vx >= 0.0 else -Vx
        # longitudinal slip state (implicit update, stable through standstill)
        ux = (A.ux_m[i] - vsx * dt) / (1.0 + aVx * dt / sx)
        klong = A.ckap * fz / sx
        fmax = A.mu * fz
        if klong * (ux if ux >= 0.0 else -ux) > fmax:
            ux = math.copysign(fmax / klong, ux) if klong > 0.0 else 0.0
        A.ux_m[i] = ux
        # lateral slip state
        uy = (A.uy_m[i] - vsy * dt) / (1.0 + aVx * dt / sy)
        if uy > sy:
            uy = sy
        elif uy < -sy:
            uy = -sy
        A.uy_m[i] = uy
        alpha = math.atan(uy / sy)
        sg = -(d0 * y0 + d1 * y1 + d2 * y2)          # -d . y_t
        if sg > 1.0:
            sg = 1.0
        elif sg < -1.0:
            sg = -1.0
        gamma = math.asin(sg)
        A.contact[i] = 1
        A.model_in[i, 0] = fz
        A.model_in[i, 1] = aVx
        A.model_in[i, 2] = alpha
        A.model_in[i, 3] = gamma
        if not (math.isfinite(fz) and math.isfinite(aVx) and math.isfinite(alpha)
                and math.isfinite(gamma)):
            A.fault[0] = 1
            A.fault[1] = i
            A.due[i] = 0
            continue
        if due_k < 0 or i % every == due_k:
            # A right wheel whose inputs mirror its left partner's (same load and speed,
            # opposite slip angle and camber, to round-off) reuses that evaluation with F_y
            # and M_z negated: the tyre interface guarantees F_y(-a,-g) = -F_y(a,g) and an
            # even loss. Driving straight, the symmetric car halves its tyre-model calls;
            # the error is the model's slope times the tolerance (< 1e-7 N).
            if (i % 2 == 1 and mirror_ok and abs(fz - m_fz) <= 1e-9 * m_fz
                    and abs(aVx - m_v) <= 1e-9 * m_v + 1e-12
                    and abs(alpha + m_a) <= 1e-12 and abs(gamma + m_g) <= 1e-12):
                A.due[i] = 2
            else:
                A.due[i] = 1
                if A.mirror != 0 and i % 2 == 0:
                    m_fz = fz
                    m_v = aVx
                    m_a = alpha
                    m_g = gamma
                    mirror_ok = True
        else:
            A.due[i] = 0


@kernel(inline=True)
def tyre_eval_table(A, T):
    """The EBM table lookup (``T``, :class:`mjroll.tyre.fast_kernel.EBMLookup`) for the
    wheels due now: ``model_in`` -> ``model_out``."""
    for i in range(len(A.wheel_body)):
        if A.due[i] == 1:
            frr, fy, mz, loss = ebm_lookup(T, A.model_in[i, 0], A.model_in[i, 1],
                                           A.model_in[i, 2], A.model_in[i, 3])
            A.model_out[i, 0] = frr
            A.model_out[i, 1] = fy
            A.model_out[i, 2] = mz
            A.model_out[i, 3] = loss


@kernel
def tyre_forces(A, dt, record):
    """Phase 2 of a step: forces and torques -> ``xfrc_applied`` of the wheels (the drive
    reaction -> the chassis), energies summed over ``dt``; the outputs (``fz_N``...) are
    stored when ``record``."""
    n = len(A.wheel_body)
    every = A.eval_every
    ch = A.chassis
    wc0 = A.cvel[ch, 0]
    wc1 = A.cvel[ch, 1]
    wc2 = A.cvel[ch, 2]
    # the chassis heading (its x axis), for toe
    hx = A.xmat[ch, 0]
    hy = A.xmat[ch, 3]
    hz = A.xmat[ch, 6]
    rt0 = 0.0
    rt1 = 0.0
    rt2 = 0.0
    for i in range(n):
        (c0, c1, c2, s0, s1, s2, n0, n1, n2, x0, x1, x2, y0, y1, y2, d0, d1, d2, cosg,
         h) = wheel_geometry(A, i)
        b = A.wheel_body[i]
        w0 = A.cvel[b, 0]
        w1 = A.cvel[b, 1]
        w2 = A.cvel[b, 2]
        omega_s = w0 * s0 + w1 * s1 + w2 * s2
        tq = A.drive_torque_Nm[i]
        hdt = 0.5 * dt
        pd = A.pend
        if tq != 0.0:
            rt0 -= tq * s0
            rt1 -= tq * s1
            rt2 -= tq * s2
            A.work_drive_J[i] += tq * ((w0 - wc0) * s0 + (w1 - wc1) * s1 + (w2 - wc2) * s2) * hdt
        pd[i, 18] = tq * s0
        pd[i, 19] = tq * s1
        pd[i, 20] = tq * s2
        pd[i, 21] = dt
        pd[i, 22] = s0
        pd[i, 23] = s1
        pd[i, 24] = s2
        if record:
            # toe: the heading against the chassis heading, both in the road plane
            hn = hx * n0 + hy * n1 + hz * n2
            e0 = hx - hn * n0
            e1 = hy - hn * n1
            e2 = hz - hn * n2
            cr0 = e1 * x2 - e2 * x1
            cr1 = e2 * x0 - e0 * x2
            cr2 = e0 * x1 - e1 * x0
            A.toe_rad[i] = -A.side[i] * math.atan2(cr0 * n0 + cr1 * n1 + cr2 * n2,
                                                   e0 * x0 + e1 * x1 + e2 * x2)
            A.heading[i, 0] = x0
            A.heading[i, 1] = x1
            A.heading[i, 2] = x2
            A.spin_radps[i] = omega_s
        xf = A.xfrc_applied
        if A.contact[i] == 0:
            for k in range(18):
                pd[i, k] = 0.0
            xf[b, 0] = 0.0
            xf[b, 1] = 0.0
            xf[b, 2] = 0.0
            xf[b, 3] = tq * s0
            xf[b, 4] = tq * s1
            xf[b, 5] = tq * s2
            if record:
                A.fz_N[i] = 0.0
                A.fx_N[i] = 0.0
                A.fy_N[i] = 0.0
                A.frr_N[i] = 0.0
                A.mz_Nm[i] = 0.0
                A.loss_W[i] = 0.0
                A.alpha_rad[i] = 0.0
                A.gamma_rad[i] = 0.0
                A.camber_rad[i] = 0.0
                A.deflection_m[i] = 0.0
                A.speed_mps[i] = 0.0
            continue
        delta = A.R0 - h
        (p0, p1, p2, vp0, vp1, vp2, vc0, vc1, vc2, w0, w1,
         w2) = contact_velocities(A, i, c0, c1, c2, d0, d1, d2, h)
        Vx = vc0 * x0 + vc1 * x1 + vc2 * x2
        vsx = vp0 * x0 + vp1 * x1 + vp2 * x2
        vsy = vp0 * y0 + vp1 * y1 + vp2 * y2
        vpn = vp0 * n0 + vp1 * n1 + vp2 * n2
        ddelta = deflection_rate(A, i, vc0, vc1, vc2, n2, cosg)
        fzr = A.kr * delta + A.cr * ddelta
        fz = A.model_in[i, 0]
        aVx = A.model_in[i, 1]
        alpha = A.model_in[i, 2]
        gamma = A.model_in[i, 3]
        klong = A.ckap * fz / A.sx
        fmax = A.mu * fz
        lowf = 0.0
        if aVx < A.vlow:
            lowf = 1.0 - aVx / A.vlow
            fx = klong * A.ux_m[i] - A.clx * lowf * vsx
        else:   # the low-speed dampers are off
            fx = klong * A.ux_m[i]
        mode = A.due[i]
        if mode == 2:   # mirrored from the left partner
            A.model_out[i, 0] = A.model_out[i - 1, 0]
            A.model_out[i, 1] = -A.model_out[i - 1, 1]
            A.model_out[i, 2] = -A.model_out[i - 1, 2]
            A.model_out[i, 3] = A.model_out[i - 1, 3]
            A.mirror_hits[0] += 1
        if mode != 0:
            frr = A.model_out[i, 0]
            fy = A.model_out[i, 1]
            mz = A.model_out[i, 2]
            loss = A.model_out[i, 3]
            if every > 1:
                ifz = 1.0 / fz if fz > 0.0 else 0.0
                A.hold[i, 0] = frr * ifz
                A.hold[i, 1] = fy * ifz
                A.hold[i, 2] = mz * ifz
                A.hold[i, 3] = loss * ifz / aVx if aVx > 1e-6 else 0.0
        else:
            frr = A.hold[i, 0] * fz
            fy = A.hold[i, 1] * fz
            mz = A.hold[i, 2] * fz
            loss = A.hold[i, 3] * fz * aVx
        # the rolling part of the loss, and the thermal model's factor on it
        roll = frr * aVx * math.cos(alpha)
        sc = A.rr_scale[i]
        if sc != 1.0:
            frr = frr * sc
            loss = loss + (sc - 1.0) * roll
            roll = roll * sc
            if loss < 0.0:
                loss = 0.0
        if A.linear_lateral != 0:
            fy = A.cstiff * fz * alpha
        if lowf != 0.0:
            fy -= A.cly * lowf * vsy
        # friction circle (rarely active on the cycles)
        ft2 = fx * fx + fy * fy
        if ft2 > fmax * fmax and ft2 > 0.0:
            sc = fmax / math.sqrt(ft2)
            fx *= sc
            fy *= sc
        # force in world: fx x_t + fy y_t + fz n
        F0 = fx * x0 + fy * y0 + fz * n0
        F1 = fx * x1 + fy * y1 + fz * n1
        F2 = fx * x2 + fy * y2 + fz * n2
        # rolling resistance moment about s, opposing the spin, ramped near zero
        ramp = Vx / A.vramp
        if ramp > 1.0:
            ramp = 1.0
        elif ramp < -1.0:
            ramp = -1.0
        mrr = -frr * h * ramp
        mt = mrr + tq
        # torque about the wheel's centre of mass
        if A.com_at_anchor[i] != 0:
            a0 = p0 - c0
            a1 = p1 - c1
            a2 = p2 - c2
        else:
            a0 = p0 - A.xipos[b, 0]
            a1 = p1 - A.xipos[b, 1]
            a2 = p2 - A.xipos[b, 2]
        xf[b, 0] = F0
        xf[b, 1] = F1
        xf[b, 2] = F2
        xf[b, 3] = a1 * F2 - a2 * F1 + mt * s0 + mz * n0
        xf[b, 4] = a2 * F0 - a0 * F2 + mt * s1 + mz * n1
        xf[b, 5] = a0 * F1 - a1 * F0 + mt * s2 + mz * n2
        # energies: power delivered to the multibody system over the step. The forces act
        # for the whole step, the velocities change over it: each power is taken at the
        # step's mean velocity, half from this state's and half from the next state's
        # (settle_pending), the work the integrator's update actually receives
        p_sx = fx * vsx
        A.work_rr_J[i] += mrr * omega_s * hdt
        A.work_slip_x_J[i] += p_sx * hdt
        A.work_slip_y_J[i] += (fy * vsy + mz * (w0 * n0 + w1 * n1 + w2 * n2)) * hdt
        A.work_vert_J[i] += fz * vpn * hdt
        A.long_slip_energy_J[i] -= p_sx * hdt
        pd[i, 0] = fx * x0
        pd[i, 1] = fx * x1
        pd[i, 2] = fx * x2
        pd[i, 3] = fy * y0
        pd[i, 4] = fy * y1
        pd[i, 5] = fy * y2
        pd[i, 6] = fz * n0
        pd[i, 7] = fz * n1
        pd[i, 8] = fz * n2
        pd[i, 9] = a0
        pd[i, 10] = a1
        pd[i, 11] = a2
        pd[i, 12] = mrr * s0
        pd[i, 13] = mrr * s1
        pd[i, 14] = mrr * s2
        pd[i, 15] = mz * n0
        pd[i, 16] = mz * n1
        pd[i, 17] = mz * n2
        if fzr > 0.0:
            A.work_vdamp_J[i] -= A.cr * ddelta * ddelta * dt
        A.loss_energy_J[i] += loss * dt
        A.slip_loss_energy_J[i] += (loss - roll) * dt
        if record:
            A.fz_N[i] = fz
            A.fx_N[i] = fx
            A.fy_N[i] = fy
            A.frr_N[i] = frr
            A.mz_Nm[i] = mz
            A.loss_W[i] = loss
            A.alpha_rad[i] = alpha
            A.gamma_rad[i] = gamma
            A.camber_rad[i] = A.side[i] * gamma
            A.deflection_m[i] = delta
            A.speed_mps[i] = Vx
    xc = A.xfrc_applied
    xc[ch, 3] = rt0
    xc[ch, 4] = rt1
    xc[ch, 5] = rt2


@kernel(inline=True)
def element_step_table(A, T, dt, record):
    """A whole step of the element with the EBM table (no Python in between)."""
    tyre_inputs(A, dt)
    tyre_eval_table(A, T)
    tyre_forces(A, dt, record)


# ------------------------------------------------------------------- compiled entries
#: the :class:`ElementArrays` of a binding (compiled code: a Bound, mjroll.compiled.reader)
arrays_from_binding = _c.reader(ElementArrays)


@kernel(entry=True)
def _entry_inputs(addr, dt):
    tyre_inputs(arrays_from_binding(_c.binding_at(addr)), dt)


@kernel(entry=True)
def _entry_forces(addr, dt, record):
    tyre_forces(arrays_from_binding(_c.binding_at(addr)), dt, record)


@kernel(entry=True)
def _entry_step_table(addr, table_addr, dt, record):
    element_step_table(arrays_from_binding(_c.binding_at(addr)),
                       lookup_from_binding(_c.binding_at(table_addr)), dt, record)


# ------------------------------------------------------------------------ Python face
def evaluate_python_model(due, model_in, model_out, fast) -> None:
    """Between the phases, for a tyre model that is a Python callable: ``fast`` for each
    wheel due now (``due``, ``model_in``, ``model_out``: views of the element's arrays)."""
    for i in range(len(due)):
        if due[i] == 1:
            r = fast(model_in[i, 0], model_in[i, 1], model_in[i, 2], model_in[i, 3])
            model_out[i, 0] = r[0]
            model_out[i, 1] = r[1]
            model_out[i, 2] = r[2]
            model_out[i, 3] = r[3]


class TyreSet:
    """The four (or any number of) tyre elements of a vehicle, working on an MjModel/MjData.

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData.
    wheels : sequence of (corner, wheel_body_id, spin_joint_id) tuples.
    chassis_body_id : body whose x axis is the vehicle's heading (for left/right and toe).
    fast : the tyre model's fast path ``fast(fz_N, speed_mps, alpha_rad, gamma_rad) ->
        (frr_N, fy_N, mz_Nm, loss_W)`` (see :mod:`mjroll.tyre`). The EBM's
        (``EBMTable.fast()``) carries its table: the element then does the lookup itself,
        compiled, with no Python call; any other callable is called from Python between the
        element's two phases.
    params : :class:`TyreElementParams`.
    road_z_m : height of the flat road, m (the initial road plane of every wheel).
    eval_every : the tyre model for each wheel every k steps, staggered; in between its
        outputs are held per unit load (the loss per unit load and speed).
    mirror : let a right wheel reuse its left partner's evaluation when the inputs mirror.
    tyre_table : an :class:`mjroll.tyre.fast.EBMTable` whose lookup to use (only if it
        gives the numbers of ``fast``; the EBM's ``fast`` needs none).
    road : a :class:`mjroll.road.lookup.RoadLookup` (None: the flat road at ``road_z_m``, or
        the planes set with :meth:`set_road_plane`): the element then queries the road
        plane under every wheel itself at each step (``road_point_m``, ``road_normal``,
        ``road_grad``, ``road_s_m``, ``road_l_m`` become outputs).

    Named arrays (views into the element's state, writable where they are inputs):
    ``rr_scale``, ``road_point_m``, ``road_normal``, ``drive_torque_Nm`` (inputs);
    ``fz_N``, ``fx_N``, ``fy_N``, ``frr_N``, ``mz_Nm``, ``loss_W``, ``alpha_rad``,
    ``gamma_rad``, ``deflection_m``, ``speed_mps``, ``spin_radps``, ``toe_rad``,
    ``camber_rad`` (outputs of the last recorded step); ``loss_energy_J``,
    ``slip_loss_energy_J``, ``long_slip_energy_J``, ``work_*_J`` (sums, J); ``ux_m``,
    ``uy_m`` (slip states).
    """

    def __init__(self, model, data, wheels, chassis_body_id, fast, params=None,
                 road_z_m: float = 0.0, eval_every: int = 1, mirror: bool = True,
                 tyre_table=None, road=None, frames=None):
        self.params = p = params or TyreElementParams()
        self.fast = fast
        self.eval_every = max(1, int(eval_every))
        self.corners = [w[0] for w in wheels]
        self.n = n = len(wheels)
        # the pairs (0, 1), (2, 3) must be left/right partners for the mirror reuse
        self.mirror = bool(mirror) and self.corners == list(CORNERS)
        # a loss-only tyre model (no lateral force) still needs a cornering force to keep
        # the car on its line: then a linear C_alpha(F_z) is used for F_y (no loss of its own
        # in the model's loss; the slip power still shows in the energy audit)
        # (the EBM's table has its lateral force: no probe, so a run with the table in the
        # kernels never calls the lookup from Python, which then need not be compiled)
        self.linear_lateral = (getattr(fast, "lookup_table", None) is None
                               and abs(fast(5000.0, 20.0, 0.01, 0.0)[1]) < 1e-9)
        self.road_z_m = float(road_z_m)
        self.wheel_body = [int(w[1]) for w in wheels]
        self.spin_joint = [int(w[2]) for w in wheels]
        self.spin_dof = [int(model.jnt_dofadr[j]) for j in self.spin_joint]
        self.chassis = int(chassis_body_id)
        root = int(model.body_rootid[self.chassis])
        for b in self.wheel_body:
            if int(model.body_rootid[b]) != root:
                raise InputError("wheel and chassis are not in the same kinematic tree",
                                 source="MJCF")
        # left (+1) / right (-1) from the design position: the wheel centre's lateral
        # offset in the chassis frame decides; the hinge axis keeps its side of the car (a
        # wheel cannot yaw by 90 deg against the chassis), so whether it must be turned to
        # point left is decided once, here
        # the arrays the element reads for the wheels: mjData's, or a vehicle's own frames
        # (a vehicle that places its wheels itself, mjroll.kcmap)
        geo = {k: getattr(data, k) for k in ("xanchor", "xaxis", "cvel", "xipos", "xmat",
                                            "xfrc_applied", "subtree_com")}
        geo.update(frames or {})
        cx = data.xpos[self.chassis]
        R = data.xmat[self.chassis]
        side, flip = [], []
        for j in self.spin_joint:
            a = geo["xanchor"][j]
            dy = sum((a[k] - cx[k]) * R[3 * k + 1] for k in range(3))
            side.append(1.0 if dy >= 0.0 else -1.0)
            s = geo["xaxis"][j]
            flip.append(1 if s[1] * R[0] - s[0] * R[3] < 0.0 else 0)
        com_at_anchor = [int(not model.body_ipos[b].any() and not model.jnt_pos[j].any())
                         for b, j in zip(self.wheel_body, self.spin_joint)]
        zeros = lambda *shape: np.zeros(shape)  # noqa: E731
        road_point = zeros(n, 3)
        road_point[:, 2] = self.road_z_m
        road_normal = zeros(n, 3)
        road_normal[:, 2] = 1.0
        ivec = lambda x: np.array(x, dtype=np.int64)  # noqa: E731
        self._arrays = ElementArrays(
            xanchor=geo["xanchor"], xaxis=geo["xaxis"], cvel=geo["cvel"], xipos=geo["xipos"],
            xmat=geo["xmat"], xfrc_applied=geo["xfrc_applied"], subtree_com=geo["subtree_com"],
            wheel_body=ivec(self.wheel_body), spin_joint=ivec(self.spin_joint), flip=ivec(flip),
            com_at_anchor=ivec(com_at_anchor), side=np.array(side), chassis=self.chassis,
            root=root, eval_every=self.eval_every, linear_lateral=int(self.linear_lateral),
            mirror=int(self.mirror), R0=p.unloaded_radius_m, kr=p.radial_stiffness_Npm,
            cr=p.radial_damping_Nspm, ckap=p.slip_stiffness_per_N, sx=p.relaxation_long_m,
            sy=p.relaxation_lat_m, mu=p.friction_coefficient,
            clx=p.low_speed_damping_long_Nspm, cly=p.low_speed_damping_lat_Nspm,
            vlow=p.low_speed_mps, vramp=p.rr_ramp_mps, cstiff=p.cornering_stiffness_per_N,
            road_point_m=road_point, road_normal=road_normal, rr_scale=np.ones(n),
            drive_torque_Nm=zeros(n), ux_m=zeros(n), uy_m=zeros(n), hold=zeros(n, 4),
            eval_count=ivec([0]), mirror_hits=ivec([0]), model_in=zeros(n, 4),
            model_out=zeros(n, 4), contact=ivec([0] * n), due=ivec([0] * n),
            fault=ivec([0, 0, -1]), fz_N=zeros(n), fx_N=zeros(n), fy_N=zeros(n),
            frr_N=zeros(n), mz_Nm=zeros(n), loss_W=zeros(n), alpha_rad=zeros(n),
            gamma_rad=zeros(n), deflection_m=zeros(n), speed_mps=zeros(n),
            spin_radps=zeros(n), toe_rad=zeros(n), camber_rad=zeros(n), heading=zeros(n, 3),
            loss_energy_J=zeros(n), slip_loss_energy_J=zeros(n), long_slip_energy_J=zeros(n),
            work_drive_J=zeros(n), work_rr_J=zeros(n), work_slip_x_J=zeros(n),
            work_slip_y_J=zeros(n), work_vert_J=zeros(n), work_vdamp_J=zeros(n),
            road_on=0, road_G=np.zeros((3, 9)), road_E=zeros(1, 8), road_E0=zeros(1, 8),
            road_s_m=zeros(n), road_l_m=zeros(n), road_grad=zeros(n, 2), pend=zeros(n, 25),
            qvel=data.qvel, spin_dof=ivec([model.jnt_dofadr[j] for j in self.spin_joint]))
        self.road = road
        if road is not None:
            G, E = road.arrays()
            self._arrays = self._arrays._replace(road_on=1, road_G=G, road_E=E)
            self._arrays.road_s_m[:] = road._s[0] if road._s else 0.0
        self._data_ref = data   # the views above live as long as data
        # the EBM's own table: the element does the lookup (a table given separately is
        # used only if it reproduces ``fast`` on a spread of inputs)
        self._table = getattr(fast, "lookup_table", None)
        if self._table is None and tyre_table is not None:
            self._table = self._checked_table(tyre_table)
        self.compiled = not _c.INTERPRETED
        if self.compiled:
            self._binding = _c.bind(self._arrays)
            self.binding_address = int(self._binding.ctypes.data)
            if self._table is not None:
                self._table_binding = _c.bind(self._table)
                self.table_address = int(self._table_binding.ctypes.data)
            self._kernel_arrays = self._arrays
        else:
            # interpreted kernels read and write through memoryviews (same buffers)
            self._kernel_arrays = _c.as_views(self._arrays)
            if road is not None:   # list tables: plain Python's fast form of the query
                self._kernel_arrays = self._kernel_arrays._replace(
                    road_G=road.G, road_E=road.E, road_E0=[(0.0,) * 8])
            else:
                self._kernel_arrays = self._kernel_arrays._replace(
                    road_G=[tuple(r) for r in self._arrays.road_G.tolist()],
                    road_E=[(0.0,) * 8], road_E0=[(0.0,) * 8])
            if self._table is not None:
                self._table = _c.as_views(self._table) if isinstance(
                    self._table.lat, np.ndarray) else self._table
        # Python-side views for the tyre model's calls between the phases
        self._glue = (memoryview(self._arrays.due), memoryview(self._arrays.model_in),
                      memoryview(self._arrays.model_out))
        self._fault = memoryview(self._arrays.fault)

    def _checked_table(self, table):
        import itertools

        lookup = table.fast()
        for probe in itertools.product((30.0, 4321.0, 9000.5, 20000.0), (0.0, 0.05, 3.0, -27.0),
                                       (0.0, 0.003, -0.021, 0.2), (0.0, -0.011, 0.04, 0.3)):
            got = lookup(*probe)
            if tuple(float(x) for x in got) != tuple(float(x) for x in self.fast(*probe)):
                return None
        return table.lookup_table()

    # -- the named arrays --------------------------------------------------------------
    def __getattr__(self, name):
        arrays = self.__dict__.get("_arrays")
        if arrays is not None and name in ElementArrays._fields:
            return getattr(arrays, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def arrays(self) -> ElementArrays:
        """The element's named arrays (numpy views of its state and of mjData)."""
        return self._arrays

    @property
    def tyre_in_kernel(self) -> bool:
        """True when the tyre model is evaluated inside the element (the EBM table)."""
        return self._table is not None

    @property
    def mirror_hits(self) -> int:
        return int(self._arrays.mirror_hits[0])

    def set_road_plane(self, i: int, height_m: float, normal=(0.0, 0.0, 1.0),
                       at_xy=None) -> None:
        """The road under wheel ``i``: the plane through ``(x, y, height_m)`` with the normal
        ``normal`` (normalised here), ``(x, y)`` = ``at_xy`` or the wheel centre's current
        horizontal position."""
        nv = np.asarray(normal, dtype=float)
        norm = float(np.sqrt(nv @ nv))
        if not (norm > 0.0 and np.isfinite(nv).all() and nv[2] > 0.0):
            raise InputError(f"road normal must point up, got {normal!r}", source="road")
        if at_xy is None:
            at_xy = self._arrays.xanchor[self.spin_joint[i], :2]
        if self._arrays.road_on:
            raise ValueError("the road planes of a route come from its tables")
        nv = nv / norm
        self._arrays.road_point_m[i] = (float(at_xy[0]), float(at_xy[1]), float(height_m))
        self._arrays.road_normal[i] = nv
        # a plane at rest: the road under a moving wheel rises by the plane's own slope
        self._arrays.road_grad[i] = (-nv[0] / nv[2], -nv[1] / nv[2])

    def reset_energies(self) -> None:
        """Zero the accumulated energies (the start of an audited interval)."""
        a = self._arrays
        for name in ("loss_energy_J", "slip_loss_energy_J", "long_slip_energy_J",
                     "work_drive_J", "work_rr_J", "work_slip_x_J", "work_slip_y_J",
                     "work_vert_J", "work_vdamp_J"):
            getattr(a, name)[:] = 0.0
        a.pend[:, 21] = 0.0      # nothing of an earlier step is carried into the interval

    # -- stored energy of the element (for the energy audit) -------------------------------
    def stored_energy_J(self) -> float:
        """Elastic energy in the tyres' radial springs (at the last recorded step)."""
        e = 0.0
        kr = self.params.radial_stiffness_Npm
        for dl in self._arrays.deflection_m.tolist():
            if dl > 0.0:
                e += 0.5 * kr * dl * dl
        return e

    # -- a step ------------------------------------------------------------------------
    def apply(self, dt: float, record: bool = True) -> None:
        """Compute the forces from the current state (after ``mj_step1``) and write them
        into ``xfrc_applied`` of the wheel bodies; advance the slip states by ``dt``
        (``dt = 0``: evaluate only).

        ``record=False`` skips storing the per-wheel outputs (:attr:`fz_N`, ...), which
        only the output samples read; the forces, states and sums are the same."""
        dt = float(dt)
        record = bool(record)
        if self.compiled:
            if self._table is not None:
                _entry_step_table(self.binding_address, self.table_address, dt, record)
            else:
                _entry_inputs(self.binding_address, dt)
                evaluate_python_model(*self._glue, self.fast)
                _entry_forces(self.binding_address, dt, record)
        else:
            A = self._kernel_arrays
            if self._table is not None:
                element_step_table(A, self._table, dt, record)
            else:
                tyre_inputs(A, dt)
                evaluate_python_model(*self._glue, self.fast)
                tyre_forces(A, dt, record)
        if self._fault[0]:
            self.raise_fault()

    def raise_fault(self, time_s: float | None = None) -> None:
        """Raise the error of a wheel whose tyre-model inputs were not finite: the tyre
        model's own (it is called with them), else a :class:`SimulationError`."""
        from mjroll.errors import SimulationError

        f = self._fault
        i = int(f[1])
        f[0] = 0
        inputs = tuple(float(x) for x in self._arrays.model_in[i])
        self.fast(*inputs)
        raise SimulationError(f"the tyre model's inputs at wheel {self.corners[i]} are not "
                              f"finite {inputs}: NaN or exploding state", time_s=time_s)

    def heading_rad(self, i: int) -> float:
        """Heading of wheel ``i`` minus the chassis heading, in the road plane, rad."""
        return -float(self._arrays.side[i]) * float(self._arrays.toe_rad[i])

    def clear(self) -> None:
        xf = self._arrays.xfrc_applied
        for b in self.wheel_body:
            xf[b] = 0.0
        xf[self.chassis, 3:6] = 0.0
