"""The K&C-map vehicle's per-step work, compiled: its own integrator and the maps' kinematics.

The vehicle is a rigid body (a free joint: 6 dofs) with four corners, each a travel (a slide
along the body's z axis, ``z``) and a wheel's spin (a hinge about the body's y axis,
``theta``): 14 dofs in MuJoCo's layout of the same tree (:mod:`mjroll.kcmap.model`), so
that MuJoCo's ``mjData`` holds the state and the shared kernels read it as they read the
multibody car's. Per step ``dt`` (:func:`kc_step`, one source compiled with numba or run
interpreted):

1. the body's pose from ``qpos`` (``xpos``, ``xmat``, ``xipos``), the driver's steering
   law every steering period (:func:`mjroll.driver.steering_law`: the rack ``r``);
2. per wheel, from the maps (:mod:`mjroll.kcmap.maps`; cubic in the travel, linear in the
   rack): the wheel centre ``C(z, r) + dC``, the carrier's rotation ``phi(z, r) + dphi``
   (``dC``, ``dphi`` the compliance under the last step's carrier loads: the rig's
   matrices interpolated in the axle's mean travel, and the braked carrier's wind-up beyond
   them from its table, in the axle's mean moment about the spin axis), the spin axis
   ``a = exp([phi]x) R_shim e_y``, the Jacobians ``dC/dz`` and ``omega = J_l(phi) dphi/dz``,
   the suspension's force ``Q_s(z, r)`` with the anti-roll bar and the wheel damping
   ``c(z, r)``; the tyre element's frames (the wheel centre, spin axis, velocities:
   ``v_C = R (V + w x C + dC/dz zdot + dC')``, ``omega_w = R (w + omega zdot + omega')
   + thetadot a``, ``dC'`` and ``omega'`` the compliance's motion as the tyres see it:
   its deflection passed on at the share ``cfa`` a step, the implicit step of the tyre's
   contact spring in series with the compliance);
3. the multibody loop's kernels (:mod:`mjroll.multibody.stepper`): the driver, the tyre
   elements on those frames, drag, the energy sums, a row;
4. the dynamics: the generalised forces of the tyres' wrenches through the maps'
   Jacobians (``Q_z = F . dC/dz + T . omega``: the anti-dive, anti-lift and jacking of the
   contact point's path), of gravity, drag, the springs and bars; the mass matrix ``M``
   and the bias forces ``b`` of the tree in the body frame (Kane's equations with the
   quasi-velocities ``(V, w)`` of the body, :func:`dynamics`), the dampers implicit,
   ``(M + dt D) qacc = Q - b - D qvel`` (solved through the body's 6 x 6 Schur complement:
   the corners' dofs are a diagonal block); the brakes (dry friction on the spin, the
   driver's ``dof_frictionloss``) and the parking lock (a spin held within its
   ``jnt_range``) as MuJoCo's soft constraints on the spins (its reference accelerations
   and regularisers from the model's ``solref``/``solimp``; projected Gauss-Seidel on their
   4 x 4 Delassus matrix); MuJoCo's Euler step, ``qvel += dt qacc``, positions at the new
   velocity (the quaternion as ``mju_quatIntegrate``);
5. the carrier loads for the next step's compliance (the tyre's, and the travel's mass's
   weight and inertia across the body's z axis).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from mjroll import compiled as _c
from mjroll.compiled import kernel, kernel_calling
from mjroll.driver import driver_from_binding, steer_from_binding, steering_law, steering_start
from mjroll.multibody.stepper import chassis_speed, loop_from_binding, loop_post, loop_pre
from mjroll.multibody.tyre_element import arrays_from_binding, tyre_eval_table
from mjroll.road.lookup import road_query, route_frame
from mjroll.tyre.fast_kernel import lookup_from_binding

FMat = FVec = IVec = np.ndarray

#: quantities per corner and grid point of the maps' table (mjroll.kcmap.maps.QUANTITIES)
NQ = 7
#: the recorded columns per row: steering-wheel angle, rack, then each wheel's travel
REC_COLUMNS = ("steering_wheel_angle_rad", "rack_m", "travel_FL_m", "travel_FR_m",
               "travel_RL_m", "travel_RR_m")
#: projected Gauss-Seidel sweeps of the spins' constraint (the 4x4 Delassus matrix is
#: nearly diagonal: the wheels couple only through the body's inertia)
PGS_SWEEPS = 8
#: the dofs: the body's 6, then per corner travel and spin
NV = 14

# the steering law runs every steering period (a call, not inlined: it has several returns)
_steer_law = kernel_calling(steering_law, road_query=road_query, route_frame=route_frame)
_steer_start = kernel_calling(steering_start, road_query=road_query)


class KcArrays(NamedTuple):
    """The vehicle's maps, masses, dof layout, state and work arrays (SI, body frame unless
    said otherwise)."""

    # the maps' grid: travel z0 + j hz, rack r0 + k hr
    z0: float
    hz: float
    ihz: float
    nz: int
    r0: float
    hr: float
    ihr: float
    nr: int
    coef: FMat         # (4 nr (nz-1) NQ, 4) cubic coefficients of every interval
    ucum: FMat         # (4 nr, nz) the spring's potential -int Q_s dz at the grid points
    line0: IVec        # (4,) -1: the corner's maps follow the rack; else its one line
    wc0: FMat          # (4, 3) design wheel centres
    shim: FMat         # (4, 9) static toe and camber: the wheel's rotation, row-major
    comp: FMat         # (ncz 24, 10) compliance per travel and axle (12 rows each)
    kbar: FVec         # (2,) anti-roll bars, N/m of left-right travel difference
    # the masses
    m_c: float
    com_c: FVec        # (3,)
    I_c: FVec          # (9,) row-major, about the body's centre of mass
    m_u: FVec          # (4,) the mass the travel moves (hub and wheel)
    I_w: FMat          # (4, 3) the wheel's principal inertia (x, spin y, z)
    I_h: FMat          # (4, 3) the hub's principal inertia (body axes)
    g_w: FVec          # (3,) gravity, world
    # the dofs (MuJoCo's layout)
    qa: int            # the free joint's first qpos
    zq: IVec           # (4,) travel qpos
    zd: IVec           # (4,) travel dof
    tq: IVec           # (4,) spin qpos
    td: IVec           # (4,) spin dof
    tj: IVec           # (4,) spin joint
    wb: IVec           # (4,) wheel bodies
    ch: int            # the body
    # the tyre element's frames (its ElementArrays read these for the wheels)
    v_anchor: FMat     # (njnt, 3)
    v_axis: FMat       # (njnt, 3)
    v_cvel: FMat       # (nbody, 6)
    v_xipos: FMat      # (nbody, 3)
    v_xmat: FMat       # (nbody, 9)
    v_xfrc: FMat       # (nbody, 6) the tyre element's forces and torques
    v_subtree: FMat    # (nbody, 3)
    # state
    rack: FVec         # (1,) the rack, m (+ left)
    Rb: FVec           # (9,) the body's rotation (world <- body) of this step
    Cl: FMat           # (4, 3) wheel centres
    aB: FMat           # (4, 3) spin axes
    dC: FMat           # (4, 3) dC/dz
    om: FMat           # (4, 3) the carrier's angular velocity per unit travel speed
    qs: FVec           # (4,) the suspension's force on the travel (springs and bars), N
    cw: FVec           # (4,) the wheel damping, N s/m
    defl: FMat         # (4, 6) the compliance's deflection: dphi (3), dC (3)
    load: FMat         # (4, 5) the carriers' loads of the last step: fx, fy, mx, my, mz
    lam: FVec          # (4,) the spins' constraint torques of the last step, N m
    zrange: FVec       # (2,) the smallest and largest travel of any wheel, m
    # the dynamics' work arrays
    M: FMat            # (NV, NV) M + dt D (upper triangle), then the factor of its solve
    rhs: FVec          # (NV,)
    X: FMat            # (5, NV) M^-1 of the spins' unit forces; row 4 the acceleration
    pgs: FMat          # (4, 4) the spins' constraints: acceleration, friction, limit, sign
    # the spins' soft constraints as MuJoCo makes them (mjModel's arrays: the loop sets them)
    dof_solref: FMat   # (nv, 2)
    dof_solimp: FMat   # (nv, 5)
    jnt_solref: FMat   # (njnt, 2)
    jnt_solimp: FMat   # (njnt, 5)
    invweight: FVec    # (nv,) mjModel.dof_invweight0, MuJoCo's diagonal approximation
    # the steering inside the step
    steer_on: IVec     # (1,) 1: the steering law runs every steer_every steps
    steer_every: int
    sw_gain: float     # rack per steering-wheel angle, m/rad
    hand_work: FVec    # (1,) the driver's work through the rack (the springs' energy), J
    # recording
    rec: FMat          # (rows, len(REC_COLUMNS))
    rec_row: IVec      # (1,)
    mval: FMat         # (4, NQ) this step's map values per corner
    mder: FMat         # (4, NQ) and their derivatives along the travel
    # the compliance's travel grid: an axle's mean travel cz0 + k / ihcz
    cz0: float
    ihcz: float
    ncz: int
    # the wind-up beyond the linear compliance: per axle's mean moment about the spin axis
    # wm0 + k / ihwm, the rows of both wheels
    wm0: float
    ihwm: float
    nwm: int
    wrem: FMat         # (nwm 2, 12)
    # the compliance's motion as the tyres see it: each step a share cfa of the deflection
    # not yet passed on (the implicit step of the tyre's contact spring in series with the
    # suspension's compliance at the contact point), dfc the deflection passed on, dvr its
    # rate this step
    cfa: FVec          # (4,)
    dfc: FMat          # (4, 6) dphi (3), dC (3)
    dvr: FMat          # (4, 6)
    dvw: FMat          # (4, 6) that motion in the world: the wheel's angular velocity (3),
    #                    its centre's velocity (3)
    cwork: FVec        # (1,) the tyres' work on that motion (the compliance's energy), J


#: the :class:`KcArrays` of a binding (compiled code: a Bound, mjroll.compiled.reader)
kc_from_binding = _c.reader(KcArrays)


# ------------------------------------------------------------------------- the maps
@kernel(inline=True)
def grid_interval(K, z):
    """The travel grid's interval of ``z``: ``z`` clamped to the grid ``zz``, the
    interval's index ``j`` and the distance ``t`` from its start."""
    n = K.nz - 1
    lo = K.z0
    hi = K.z0 + n * K.hz
    zz = z
    if z < lo:
        zz = lo
    elif z > hi:
        zz = hi
    j = int((zz - lo) * K.ihz)
    if j > n - 1:
        j = n - 1
    elif j < 0:
        j = 0
    return zz, j, zz - (lo + j * K.hz)


@kernel(inline=True)
def map_line(K, c, k, q, z):
    """Quantity ``q`` of corner ``c`` on rack line ``k`` at travel ``z``: value and
    derivative (the cubic of its interval; beyond the grid the end's tangent)."""
    zz, j, t = grid_interval(K, z)
    row = ((c * K.nr + k) * (K.nz - 1) + j) * NQ + q
    c0 = K.coef[row, 0]
    c1 = K.coef[row, 1]
    c2 = K.coef[row, 2]
    c3 = K.coef[row, 3]
    v = ((c3 * t + c2) * t + c1) * t + c0
    d = (3.0 * c3 * t + 2.0 * c2) * t + c1
    if zz != z:
        v += d * (z - zz)
    return v, d


@kernel(inline=True)
def rack_weight(K, c, r):
    """The rack lines of corner ``c`` and the weight of the second: ``(k, w)``, linear
    between the lines and on beyond the outer ones. (Written without a branch that assigns
    an integer: numba's inlining of such a kernel, or of one with several returns, made
    slow code, 0.3 us a call.)"""
    u = (r - K.r0) * K.ihr
    k = int(math.floor(u))
    if k > K.nr - 2:
        k = K.nr - 2
    elif k < 0:
        k = 0
    w = u - k
    own = K.line0[c]
    if own >= 0:
        k = own
        w = 0.0
    return k, w


@kernel(inline=True)
def map_eval(K, c, z, r, q):
    """Quantity ``q`` of corner ``c`` at travel ``z`` and rack ``r``: value, derivative
    along the travel. (Both lines always: an inlined kernel called in a branch made numba's
    code slow, 0.3 us a call; a corner of one line has a second with the weight 0.)"""
    k, w = rack_weight(K, c, r)
    v0, d0 = map_line(K, c, k, q, z)
    v1, d1 = map_line(K, c, k + 1, q, z)
    return v0 + w * (v1 - v0), d0 + w * (d1 - d0)


@kernel
def spring_potential(K, c, z, r):
    """The potential of corner ``c``'s spring force at travel ``z`` and rack ``r``,
    ``U = -int_0^z Q_s dz`` (the exact integral of the cubics; the end's tangent beyond the
    grid), J."""
    k, w = rack_weight(K, c, r)
    u = 0.0
    for kk in range(2):
        wk = 1.0 - w if kk == 0 else w
        if wk == 0.0:
            continue
        line = k + kk
        zz, j, t = grid_interval(K, z)
        row = ((c * K.nr + line) * (K.nz - 1) + j) * NQ + 5
        c0 = K.coef[row, 0]
        c1 = K.coef[row, 1]
        c2 = K.coef[row, 2]
        c3 = K.coef[row, 3]
        uu = K.ucum[c * K.nr + line, j] - (((0.25 * c3 * t + c2 / 3.0) * t + 0.5 * c1) * t
                                          + c0) * t
        if zz != z:
            f = ((c3 * t + c2) * t + c1) * t + c0
            df = (3.0 * c3 * t + 2.0 * c2) * t + c1
            e = z - zz
            uu -= (f + 0.5 * df * e) * e
        u += wk * uu
    return u


@kernel(inline=True)
def rotation(p0, p1, p2):
    """Rodrigues: the rotation matrix of the rotation vector ``p`` (row-major, 9 floats)."""
    th = math.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
    if th < 1e-12:
        s = 1.0
        c = 0.5
    else:
        s = math.sin(th) / th
        c = (1.0 - math.cos(th)) / (th * th)
    return (1.0 + c * (-p1 * p1 - p2 * p2), -s * p2 + c * p0 * p1, s * p1 + c * p0 * p2,
            s * p2 + c * p0 * p1, 1.0 + c * (-p0 * p0 - p2 * p2), -s * p0 + c * p1 * p2,
            -s * p1 + c * p0 * p2, s * p0 + c * p1 * p2, 1.0 + c * (-p0 * p0 - p1 * p1))


@kernel(inline=True)
def left_jacobian_times(p0, p1, p2, d0, d1, d2):
    """``J_l(p) d``: the angular velocity of ``exp([p]x)`` moving at ``dp/dt = d``."""
    th2 = p0 * p0 + p1 * p1 + p2 * p2
    if th2 < 1e-16:
        a = 0.5
        b = 1.0 / 6.0
    else:
        th = math.sqrt(th2)
        a = (1.0 - math.cos(th)) / th2
        b = (th - math.sin(th)) / (th2 * th)
    x0 = p1 * d2 - p2 * d1      # p x d
    x1 = p2 * d0 - p0 * d2
    x2 = p0 * d1 - p1 * d0
    y0 = p1 * x2 - p2 * x1      # p x (p x d)
    y1 = p2 * x0 - p0 * x2
    y2 = p0 * x1 - p1 * x0
    return d0 + a * x0 + b * y0, d1 + a * x1 + b * y1, d2 + a * x2 + b * y2


# -------------------------------------------------------------------- per step: frames
@kernel
def body_pose(K, L):
    """The body's rotation from its quaternion (as ``mju_quat2Mat``), its pose and centre
    of mass into ``xpos``, ``xmat``, ``xipos`` and the element's frames."""
    qa = K.qa
    ch = K.ch
    w = L.qpos[qa + 3]
    x = L.qpos[qa + 4]
    y = L.qpos[qa + 5]
    z = L.qpos[qa + 6]
    q00 = w * w
    q01 = w * x
    q02 = w * y
    q03 = w * z
    q11 = x * x
    q12 = x * y
    q13 = x * z
    q22 = y * y
    q23 = y * z
    q33 = z * z
    R = K.Rb
    R[0] = q00 + q11 - q22 - q33
    R[4] = q00 - q11 + q22 - q33
    R[8] = q00 - q11 - q22 + q33
    R[1] = 2.0 * (q12 - q03)
    R[2] = 2.0 * (q13 + q02)
    R[3] = 2.0 * (q12 + q03)
    R[5] = 2.0 * (q23 - q01)
    R[6] = 2.0 * (q13 - q02)
    R[7] = 2.0 * (q23 + q01)
    for k in range(3):
        L.xpos[ch, k] = L.qpos[qa + k]
        K.v_subtree[ch, k] = L.qpos[qa + k]
    for k in range(9):
        L.xmat[ch, k] = R[k]
        K.v_xmat[ch, k] = R[k]
    for k in range(3):
        L.xipos[ch, k] = (L.qpos[qa + k] + R[3 * k] * K.com_c[0] + R[3 * k + 1] * K.com_c[1]
                          + R[3 * k + 2] * K.com_c[2])
    # the body's velocity for the element: angular (world), linear at its origin (world)
    da = 0
    w0 = L.qvel[da + 3]
    w1 = L.qvel[da + 4]
    w2 = L.qvel[da + 5]
    for k in range(3):
        K.v_cvel[ch, k] = R[3 * k] * w0 + R[3 * k + 1] * w1 + R[3 * k + 2] * w2
        K.v_cvel[ch, 3 + k] = L.qvel[da + k]


@kernel
def wheel_frames(K, L, dt):
    """Step 2 of the module docstring for every wheel: maps, compliance, the element's
    frames, the springs' and dampers' rates."""
    R = K.Rb
    qa = K.qa
    px = L.qpos[qa]
    py = L.qpos[qa + 1]
    pz = L.qpos[qa + 2]
    vw0 = L.qvel[0]
    vw1 = L.qvel[1]
    vw2 = L.qvel[2]
    w0 = L.qvel[3]
    w1 = L.qvel[4]
    w2 = L.qvel[5]
    # the body's velocity in its own frame
    V0 = R[0] * vw0 + R[3] * vw1 + R[6] * vw2
    V1 = R[1] * vw0 + R[4] * vw1 + R[7] * vw2
    V2 = R[2] * vw0 + R[5] * vw1 + R[8] * vw2
    rack = K.rack[0]
    # the compliance's deflections from the last step's loads (per axle, both wheels), the
    # matrix interpolated in the axle's mean travel, the wind-up's remainder added
    for a in range(2):
        zm = 0.5 * (L.qpos[K.zq[2 * a]] + L.qpos[K.zq[2 * a + 1]])
        u = (zm - K.cz0) * K.ihcz
        kz = int(math.floor(u))
        if kz < 0:
            kz = 0
        elif kz > K.ncz - 2:
            kz = K.ncz - 2
        wz = u - kz
        if wz < 0.0:
            wz = 0.0
        elif wz > 1.0:
            wz = 1.0
        b0 = 24 * kz + 12 * a
        b1 = b0 + 24
        # the wind-up's remainder at the axle's mean moment about the spin axis
        u = (0.5 * (K.load[2 * a, 3] + K.load[2 * a + 1, 3]) - K.wm0) * K.ihwm
        km = int(math.floor(u))
        if km < 0:
            km = 0
        elif km > K.nwm - 2:
            km = K.nwm - 2
        wm = u - km
        if wm < 0.0:
            wm = 0.0
        elif wm > 1.0:
            wm = 1.0
        m0 = 2 * km + a
        m1 = m0 + 2
        for row in range(12):
            s = K.wrem[m0, row] + wm * (K.wrem[m1, row] - K.wrem[m0, row])
            for col in range(10):
                cc = K.comp[b0 + row, col] + wz * (K.comp[b1 + row, col]
                                                   - K.comp[b0 + row, col])
                s += cc * K.load[2 * a + col // 5, col % 5]
            K.defl[2 * a + row // 6, row % 6] = s
    # the deflection's motion the tyres see: the multibody car's contact patch moves with
    # its bushings' deflection, so that a held wheel's tyre spring acts in series with the
    # suspension's compliance (a locked-in force after a stop relaxes into both)
    for i in range(4):
        for k in range(6):
            dd = 0.0
            if dt > 0.0:
                dd = K.cfa[i] * (K.defl[i, k] - K.dfc[i, k])
                K.dfc[i, k] += dd
                dd = dd / dt
            K.dvr[i, k] = dd
    for i in range(4):
        z = L.qpos[K.zq[i]]
        if z < K.zrange[0]:
            K.zrange[0] = z
        if z > K.zrange[1]:
            K.zrange[1] = z
        zdot = L.qvel[K.zd[i]]
        # the maps' quantities (map_eval's arithmetic, one inlined site: a short compile)
        kl, wl = rack_weight(K, i, rack)
        for q in range(NQ):
            v0, d0 = map_line(K, i, kl, q, z)
            v1, d1 = map_line(K, i, kl + 1, q, z)
            K.mval[i, q] = v0 + wl * (v1 - v0)
            K.mder[i, q] = d0 + wl * (d1 - d0)
        dx = K.mval[i, 0]
        ddx = K.mder[i, 0]
        dy = K.mval[i, 1]
        ddy = K.mder[i, 1]
        f0 = K.mval[i, 2]
        g0 = K.mder[i, 2]
        f1 = K.mval[i, 3]
        g1 = K.mder[i, 3]
        f2 = K.mval[i, 4]
        g2 = K.mder[i, 4]
        qs = K.mval[i, 5]
        cw = K.mval[i, 6]
        K.qs[i] = qs
        K.cw[i] = cw
        # the carrier: its rotation with the compliance's, the wheel's with the shim
        p0 = f0 + K.defl[i, 0]
        p1 = f1 + K.defl[i, 1]
        p2 = f2 + K.defl[i, 2]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(p0, p1, p2)
        # the spin axis: (R_carrier R_shim) e_y, body frame
        s1 = K.shim[i, 1]
        s4 = K.shim[i, 4]
        s7 = K.shim[i, 7]
        a0 = r00 * s1 + r01 * s4 + r02 * s7
        a1 = r10 * s1 + r11 * s4 + r12 * s7
        a2 = r20 * s1 + r21 * s4 + r22 * s7
        K.aB[i, 0] = a0
        K.aB[i, 1] = a1
        K.aB[i, 2] = a2
        o0, o1, o2 = left_jacobian_times(p0, p1, p2, g0, g1, g2)
        K.om[i, 0] = o0
        K.om[i, 1] = o1
        K.om[i, 2] = o2
        k0, k1, k2 = left_jacobian_times(p0, p1, p2, K.dvr[i, 0], K.dvr[i, 1], K.dvr[i, 2])
        for k in range(3):
            K.dvw[i, k] = R[3 * k] * k0 + R[3 * k + 1] * k1 + R[3 * k + 2] * k2
            K.dvw[i, 3 + k] = (R[3 * k] * K.dvr[i, 3] + R[3 * k + 1] * K.dvr[i, 4]
                               + R[3 * k + 2] * K.dvr[i, 5])
        c0 = K.wc0[i, 0] + dx + K.defl[i, 3]
        c1 = K.wc0[i, 1] + dy + K.defl[i, 4]
        c2 = K.wc0[i, 2] + z + K.defl[i, 5]
        K.Cl[i, 0] = c0
        K.Cl[i, 1] = c1
        K.Cl[i, 2] = c2
        K.dC[i, 0] = ddx
        K.dC[i, 1] = ddy
        K.dC[i, 2] = 1.0
        # velocities, body frame: the centre V + w x C + dC/dz zdot; the wheel's angular
        # velocity w + omega zdot + thetadot a
        u0 = V0 + w1 * c2 - w2 * c1 + ddx * zdot + K.dvr[i, 3]
        u1 = V1 + w2 * c0 - w0 * c2 + ddy * zdot + K.dvr[i, 4]
        u2 = V2 + w0 * c1 - w1 * c0 + zdot + K.dvr[i, 5]
        td = L.qvel[K.td[i]]
        e0 = w0 + o0 * zdot + td * a0 + k0
        e1 = w1 + o1 * zdot + td * a1 + k1
        e2 = w2 + o2 * zdot + td * a2 + k2
        # to the world: the element's frames (cvel about the body's origin)
        b = K.wb[i]
        j = K.tj[i]
        cx = R[0] * c0 + R[1] * c1 + R[2] * c2        # C - origin, world
        cy = R[3] * c0 + R[4] * c1 + R[5] * c2
        cz = R[6] * c0 + R[7] * c1 + R[8] * c2
        K.v_anchor[j, 0] = px + cx
        K.v_anchor[j, 1] = py + cy
        K.v_anchor[j, 2] = pz + cz
        K.v_xipos[b, 0] = px + cx
        K.v_xipos[b, 1] = py + cy
        K.v_xipos[b, 2] = pz + cz
        K.v_axis[j, 0] = R[0] * a0 + R[1] * a1 + R[2] * a2
        K.v_axis[j, 1] = R[3] * a0 + R[4] * a1 + R[5] * a2
        K.v_axis[j, 2] = R[6] * a0 + R[7] * a1 + R[8] * a2
        ww0 = R[0] * e0 + R[1] * e1 + R[2] * e2
        ww1 = R[3] * e0 + R[4] * e1 + R[5] * e2
        ww2 = R[6] * e0 + R[7] * e1 + R[8] * e2
        K.v_cvel[b, 0] = ww0
        K.v_cvel[b, 1] = ww1
        K.v_cvel[b, 2] = ww2
        # the linear part of cvel is the velocity of the wheel's point at the body's
        # origin: v_C - omega_w x (C - origin)
        vc0 = R[0] * u0 + R[1] * u1 + R[2] * u2
        vc1 = R[3] * u0 + R[4] * u1 + R[5] * u2
        vc2 = R[6] * u0 + R[7] * u1 + R[8] * u2
        K.v_cvel[b, 3] = vc0 - (ww1 * cz - ww2 * cy)
        K.v_cvel[b, 4] = vc1 - (ww2 * cx - ww0 * cz)
        K.v_cvel[b, 5] = vc2 - (ww0 * cy - ww1 * cx)
    # the anti-roll bars on the travels, the springs' forces for the energy sums
    for a in range(2):
        il = 2 * a
        ir = 2 * a + 1
        f = K.kbar[a] * (L.qpos[K.zq[il]] - L.qpos[K.zq[ir]])
        K.qs[il] -= f
        K.qs[ir] += f
    for i in range(4):
        L.qfrc_spring[K.zd[i]] = K.qs[i]


@kernel
def potential(K, L):
    """The energy held by the suspension's springs and bars in this state, and by its
    compliance (the tyres' work on its motion), J (the part of the potential energy
    MuJoCo's ``mj_energyPos`` does not see)."""
    u = K.cwork[0]
    for i in range(4):
        u += spring_potential(K, i, L.qpos[K.zq[i]], K.rack[0])
    for a in range(2):
        d = L.qpos[K.zq[2 * a]] - L.qpos[K.zq[2 * a + 1]]
        u += 0.5 * K.kbar[a] * d * d
    return u


@kernel
def steer(K, S, L, A):
    """The driver's steering law (:func:`mjroll.driver.steering_law`) on this state's pose
    and speed: the steering-wheel angle, the rack; the driver's work through it (the
    springs' potential, which follows the rack at the front)."""
    qa = K.qa
    w = L.qpos[qa + 3]
    qx = L.qpos[qa + 4]
    qy = L.qpos[qa + 5]
    qz = L.qpos[qa + 6]
    hx = 1.0 - 2.0 * (qy * qy + qz * qz)
    hy = 2.0 * (qx * qy + w * qz)
    v = chassis_speed(L)
    ang = _steer_law(S, A.road_G, A.road_E0, L.qpos[qa], L.qpos[qa + 1], hx, hy, v,
                     K.steer_every * L.dt)
    r = ang * K.sw_gain
    if r != K.rack[0]:
        u0 = potential(K, L)
        K.rack[0] = r
        K.hand_work[0] += potential(K, L) - u0


@kernel
def steer_start(K, S, L, A):
    """The steering law's start from this pose (the line or the route to keep)."""
    qa = K.qa
    w = L.qpos[qa + 3]
    qx = L.qpos[qa + 4]
    qy = L.qpos[qa + 5]
    qz = L.qpos[qa + 6]
    hx = 1.0 - 2.0 * (qy * qy + qz * qz)
    hy = 2.0 * (qx * qy + w * qz)
    _steer_start(S, A.road_G, A.road_E0, L.qpos[qa], L.qpos[qa + 1], math.atan2(hy, hx))


@kernel
def record(K, L, angle):
    """The vehicle's columns of a row: the steering-wheel angle of the row's state (before
    this step's steering update, as the multibody loop records it), the rack and the
    travels the step then runs with."""
    r = K.rec_row[0]
    if r < K.rec.shape[0]:
        K.rec[r, 0] = angle
        K.rec[r, 1] = K.rack[0]
        for i in range(4):
            K.rec[r, 2 + i] = L.qpos[K.zq[i]]
        K.rec_row[0] = r + 1


# ----------------------------------------------------------------- per step: dynamics
@kernel(inline=True)
def cross_add(out, k, a0, a1, a2, b0, b1, b2):
    """``out[k:k+3] += a x b``."""
    out[k] += a1 * b2 - a2 * b1
    out[k + 1] += a2 * b0 - a0 * b2
    out[k + 2] += a0 * b1 - a1 * b0


@kernel
def dynamics(K, L, A, dt):
    """Step 4 of the module docstring: ``qacc``, the spins' constraint torques, the Euler
    step; then the carriers' loads (step 5)."""
    R = K.Rb
    M = K.M
    rhs = K.rhs
    n = NV
    for r in range(n):
        rhs[r] = 0.0
        for c in range(n):
            M[r, c] = 0.0
    w0 = L.qvel[3]
    w1 = L.qvel[4]
    w2 = L.qvel[5]
    vw0 = L.qvel[0]
    vw1 = L.qvel[1]
    vw2 = L.qvel[2]
    V0 = R[0] * vw0 + R[3] * vw1 + R[6] * vw2
    V1 = R[1] * vw0 + R[4] * vw1 + R[7] * vw2
    V2 = R[2] * vw0 + R[5] * vw1 + R[8] * vw2
    g0 = R[0] * K.g_w[0] + R[3] * K.g_w[1] + R[6] * K.g_w[2]
    g1 = R[1] * K.g_w[0] + R[4] * K.g_w[1] + R[7] * K.g_w[2]
    g2 = R[2] * K.g_w[0] + R[5] * K.g_w[1] + R[8] * K.g_w[2]
    # w x V, the body's part of every point's acceleration
    wv0 = w1 * V2 - w2 * V1
    wv1 = w2 * V0 - w0 * V2
    wv2 = w0 * V1 - w1 * V0
    # --- the body: mass, inertia, bias, gravity, drag (xfrc_applied at its centre of mass)
    m = K.m_c
    c0 = K.com_c[0]
    c1 = K.com_c[1]
    c2 = K.com_c[2]
    mt = m
    S0 = m * c0
    S1 = m * c1
    S2 = m * c2
    J = K.I_c
    for r in range(3):
        for c in range(3):
            M[3 + r, 3 + c] = J[3 * r + c]
    cc = c0 * c0 + c1 * c1 + c2 * c2
    M[3, 3] += m * (cc - c0 * c0)
    M[4, 4] += m * (cc - c1 * c1)
    M[5, 5] += m * (cc - c2 * c2)
    M[3, 4] -= m * c0 * c1
    M[3, 5] -= m * c0 * c2
    M[4, 5] -= m * c1 * c2
    # bias: f = m (w x V + w x (w x c)), n = w x I w
    x0 = w1 * c2 - w2 * c1
    x1 = w2 * c0 - w0 * c2
    x2 = w0 * c1 - w1 * c0
    f0 = m * (wv0 + w1 * x2 - w2 * x1) - m * g0
    f1 = m * (wv1 + w2 * x0 - w0 * x2) - m * g1
    f2 = m * (wv2 + w0 * x1 - w1 * x0) - m * g2
    # drag and other forces at the body's centre of mass (world -> body)
    xf = L.xfrc_applied
    ch = K.ch
    fb0 = R[0] * xf[ch, 0] + R[3] * xf[ch, 1] + R[6] * xf[ch, 2]
    fb1 = R[1] * xf[ch, 0] + R[4] * xf[ch, 1] + R[7] * xf[ch, 2]
    fb2 = R[2] * xf[ch, 0] + R[5] * xf[ch, 1] + R[8] * xf[ch, 2]
    f0 -= fb0
    f1 -= fb1
    f2 -= fb2
    # rhs = Q - b, accumulated as -(b - Q) per body: "f" is the body's b - Q force part
    rhs[0] -= f0
    rhs[1] -= f1
    rhs[2] -= f2
    Iw0 = J[0] * w0 + J[1] * w1 + J[2] * w2
    Iw1 = J[3] * w0 + J[4] * w1 + J[5] * w2
    Iw2 = J[6] * w0 + J[7] * w1 + J[8] * w2
    rhs[3] -= w1 * Iw2 - w2 * Iw1
    rhs[4] -= w2 * Iw0 - w0 * Iw2
    rhs[5] -= w0 * Iw1 - w1 * Iw0
    cross_add(rhs, 3, -c0, -c1, -c2, f0, f1, f2)
    # torques on the body: drag's and the element's (the drive's reaction), world -> body
    for k in range(3):
        rhs[3 + k] += (R[k] * (xf[ch, 3] + K.v_xfrc[ch, 3])
                       + R[3 + k] * (xf[ch, 4] + K.v_xfrc[ch, 4])
                       + R[6 + k] * (xf[ch, 5] + K.v_xfrc[ch, 5]))
    # --- the corners
    for i in range(4):
        zi = K.zd[i]
        ti = K.td[i]
        mu = K.m_u[i]
        mt += mu
        r0 = K.wc0[i, 0]
        r1 = K.wc0[i, 1]
        r2 = K.wc0[i, 2] + L.qpos[K.zq[i]]
        zdot = L.qvel[zi]
        td = L.qvel[ti]
        S0 += mu * r0
        S1 += mu * r1
        S2 += mu * r2
        It = K.I_w[i, 0]
        Is = K.I_w[i, 1]
        Iz = K.I_w[i, 2]
        Hx = K.I_h[i, 0]
        Hy = K.I_h[i, 1]
        Hz = K.I_h[i, 2]
        rr = r0 * r0 + r1 * r1 + r2 * r2
        M[3, 3] += It + Hx + mu * (rr - r0 * r0)
        M[4, 4] += Is + Hy + mu * (rr - r1 * r1)
        M[5, 5] += Iz + Hz + mu * (rr - r2 * r2)
        M[3, 4] -= mu * r0 * r1
        M[3, 5] -= mu * r0 * r2
        M[4, 5] -= mu * r1 * r2
        # travel: V_z, w . (rho x e_z)
        M[2, zi] = mu
        M[3, zi] = mu * r1
        M[4, zi] = -mu * r0
        M[zi, zi] = mu + dt * K.cw[i]
        # spin: w_y
        M[4, ti] = Is
        M[ti, ti] = Is
        # bias of the corner's mass: m (w x V + w x (w x rho) + 2 zdot w x e_z) - m g
        x0 = w1 * r2 - w2 * r1
        x1 = w2 * r0 - w0 * r2
        x2 = w0 * r1 - w1 * r0
        f0 = mu * (wv0 + w1 * x2 - w2 * x1 + 2.0 * zdot * w1) - mu * g0
        f1 = mu * (wv1 + w2 * x0 - w0 * x2 - 2.0 * zdot * w0) - mu * g1
        f2 = mu * (wv2 + w0 * x1 - w1 * x0) - mu * g2
        rhs[0] -= f0
        rhs[1] -= f1
        rhs[2] -= f2
        cross_add(rhs, 3, -r0, -r1, -r2, f0, f1, f2)
        rhs[zi] -= f2
        # the wheel's gyroscopics: I (thetadot w x e_y) + W x I W, W = w + thetadot e_y
        W1 = w1 + td
        a0 = It * (-td * w2)
        a2 = Iz * (td * w0)
        h0 = It * w0
        h1 = Is * W1
        h2 = Iz * w2
        n0 = a0 + W1 * h2 - w2 * h1
        n1 = w2 * h0 - w0 * h2
        n2 = a2 + w0 * h1 - W1 * h0
        rhs[3] -= n0
        rhs[4] -= n1
        rhs[5] -= n2
        rhs[ti] -= n1
        # the hub's: w x I_h w
        rhs[3] -= w1 * Hz * w2 - w2 * Hy * w1
        rhs[4] -= w2 * Hx * w0 - w0 * Hz * w2
        rhs[5] -= w0 * Hy * w1 - w1 * Hx * w0
        # the suspension on the travel (springs, bar; the damper implicit: the loop books
        # its work from dof_damping at the next call, as the multibody car's dampers)
        rhs[zi] += K.qs[i] - K.cw[i] * zdot
        L.dof_damping[zi] = K.cw[i]
        # the tyre element's wrench on the wheel, at the map's wheel centre (world -> body)
        b = K.wb[i]
        F0 = R[0] * K.v_xfrc[b, 0] + R[3] * K.v_xfrc[b, 1] + R[6] * K.v_xfrc[b, 2]
        F1 = R[1] * K.v_xfrc[b, 0] + R[4] * K.v_xfrc[b, 1] + R[7] * K.v_xfrc[b, 2]
        F2 = R[2] * K.v_xfrc[b, 0] + R[5] * K.v_xfrc[b, 1] + R[8] * K.v_xfrc[b, 2]
        T0 = R[0] * K.v_xfrc[b, 3] + R[3] * K.v_xfrc[b, 4] + R[6] * K.v_xfrc[b, 5]
        T1 = R[1] * K.v_xfrc[b, 3] + R[4] * K.v_xfrc[b, 4] + R[7] * K.v_xfrc[b, 5]
        T2 = R[2] * K.v_xfrc[b, 3] + R[5] * K.v_xfrc[b, 4] + R[8] * K.v_xfrc[b, 5]
        rhs[0] += F0
        rhs[1] += F1
        rhs[2] += F2
        cross_add(rhs, 3, K.Cl[i, 0], K.Cl[i, 1], K.Cl[i, 2], F0, F1, F2)
        rhs[3] += T0
        rhs[4] += T1
        rhs[5] += T2
        rhs[zi] += (K.dC[i, 0] * F0 + K.dC[i, 1] * F1 + K.dC[i, 2] * F2
                    + K.om[i, 0] * T0 + K.om[i, 1] * T1 + K.om[i, 2] * T2)
        rhs[ti] += K.aB[i, 0] * T0 + K.aB[i, 1] * T1 + K.aB[i, 2] * T2
    M[0, 0] = mt
    M[1, 1] = mt
    M[2, 2] = mt
    # M_Vw = -[S]x, S = sum m rho (the travel's columns are above)
    M[0, 4] = S2
    M[0, 5] = -S1
    M[1, 3] = -S2
    M[1, 5] = S0
    M[2, 3] = S1
    M[2, 4] = -S0
    # --- the solve: the corners' dofs form a diagonal block D (travel, spin), so with the
    # body's block A and the coupling B the Schur complement S = A - B D^-1 B^T (6 x 6,
    # Cholesky) gives every solve (M + dt D_damp) x = b at a tenth of a 14 x 14 factor's
    # cost. S in the upper triangle of M[:6, :6], its factor in the lower.
    for j in range(6, n):
        idjj = 1.0 / M[j, j]
        for r in range(6):
            brj = M[r, j] * idjj
            for c in range(r, 6):
                M[r, c] -= brj * M[c, j]
    for j in range(6):
        sj = M[j, j]
        for k in range(j):
            sj -= M[j, k] * M[j, k]
        d = math.sqrt(sj)
        M[j, j] = d
        for r in range(j + 1, 6):
            sr = M[j, r]
            for k in range(j):
                sr -= M[r, k] * M[j, k]
            M[r, j] = sr / d
    X = K.X
    schur_solve(M, rhs, X, 4)
    spin_responses(K, M, X)
    # --- the spins' constraints: the brakes' dry friction (dof_frictionloss) and the
    # parking lock (a joint limit), MuJoCo's soft constraints: each row's reference
    # acceleration aref = -b v - k imp pos and regulariser R = (1 - imp) / imp invweight0,
    # solved (projected Gauss-Seidel on the 4 x 4 Delassus matrix A = X[j, t_i]) for
    # (A + R) f = aref - a0 within the friction's box and the limit's half line. As in
    # MuJoCo a held wheel creeps (at (1 - imp) a0 dt) and lets a locked-in tyre force relax.
    lam = K.lam
    P = K.pgs
    for i in range(4):
        ti = K.td[i]
        P[i, 0] = X[4, ti]
        P[i, 1] = 0.0
        P[i, 2] = 0.0
        P[i, 3] = 0.0
    for _ in range(PGS_SWEEPS):
        for i in range(4):
            ti = K.td[i]
            jn = K.tj[i]
            v = L.qvel[ti]
            aii = X[i, ti]
            rw = K.invweight[ti]
            F = L.dof_frictionloss[ti]
            if F > 0.0:
                tc = K.dof_solref[ti, 0]
                if tc < 2.0 * dt:
                    tc = 2.0 * dt
                dmax = K.dof_solimp[ti, 1]
                imp = K.dof_solimp[ti, 0]
                reg = (1.0 - imp) / imp * rw
                aref = -2.0 / (dmax * tc) * v
                old = P[i, 1]
                new = old - (P[i, 0] - aref + reg * old) / (aii + reg)
                if new > F:
                    new = F
                elif new < -F:
                    new = -F
                df = new - old
                P[i, 1] = new
                for j in range(4):
                    P[j, 0] += X[i, K.td[j]] * df
            if L.jnt_limited[jn] != 0:
                q = L.qpos[K.tq[i]]
                lo = q - L.jnt_range[jn, 0]
                hi = L.jnt_range[jn, 1] - q
                sg = 0.0
                pos = 0.0
                if lo < 0.0:
                    sg = 1.0
                    pos = lo
                elif hi < 0.0:
                    sg = -1.0
                    pos = hi
                if sg != 0.0:
                    tc = K.jnt_solref[jn, 0]
                    if tc < 2.0 * dt:
                        tc = 2.0 * dt
                    dr = K.jnt_solref[jn, 1]
                    dmax = K.jnt_solimp[jn, 1]
                    imp = K.jnt_solimp[jn, 0]
                    reg = (1.0 - imp) / imp * rw
                    aref = (-2.0 / (dmax * tc) * (sg * v)
                            - imp * pos / (dmax * dmax * tc * tc * dr * dr))
                    old = P[i, 2]
                    new = old - (sg * P[i, 0] - aref + reg * old) / (aii + reg)
                    if new < 0.0:
                        new = 0.0
                    dl = (new - old) * sg
                    P[i, 2] = new
                    P[i, 3] = sg
                    for j in range(4):
                        P[j, 0] += X[i, K.td[j]] * dl
    for i in range(4):
        lam[i] = P[i, 1] + P[i, 3] * P[i, 2]
    for j in range(4):
        for r in range(n):
            X[4, r] += X[j, r] * lam[j]
    for r in range(n):
        L.qfrc_constraint[r] = 0.0
    for j in range(4):
        L.qfrc_constraint[K.td[j]] = lam[j]
    # --- qacc in MuJoCo's layout (the linear part in the world), the Euler step
    a0 = X[4, 0] + wv0
    a1 = X[4, 1] + wv1
    a2 = X[4, 2] + wv2
    L.qacc[0] = R[0] * a0 + R[1] * a1 + R[2] * a2
    L.qacc[1] = R[3] * a0 + R[4] * a1 + R[5] * a2
    L.qacc[2] = R[6] * a0 + R[7] * a1 + R[8] * a2
    for r in range(3, n):
        L.qacc[r] = X[4, r]
    for r in range(n):
        L.qvel[r] += dt * L.qacc[r]
    qa = K.qa
    for k in range(3):
        L.qpos[qa + k] += dt * L.qvel[k]
    # the quaternion turned by the body's angular velocity (mju_quatIntegrate)
    u0 = L.qvel[3] * dt
    u1 = L.qvel[4] * dt
    u2 = L.qvel[5] * dt
    ang = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    if ang > 0.0:
        s = math.sin(0.5 * ang) / ang
        qw = math.cos(0.5 * ang)
        qx = u0 * s
        qy = u1 * s
        qz = u2 * s
        pw = L.qpos[qa + 3]
        px = L.qpos[qa + 4]
        py = L.qpos[qa + 5]
        pz = L.qpos[qa + 6]
        nw = pw * qw - px * qx - py * qy - pz * qz
        nx = pw * qx + px * qw + py * qz - pz * qy
        ny = pw * qy - px * qz + py * qw + pz * qx
        nz = pw * qz + px * qy - py * qx + pz * qw
        nn = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        L.qpos[qa + 3] = nw / nn
        L.qpos[qa + 4] = nx / nn
        L.qpos[qa + 5] = ny / nn
        L.qpos[qa + 6] = nz / nn
    for i in range(4):
        L.qpos[K.zq[i]] += dt * L.qvel[K.zd[i]]
        L.qpos[K.tq[i]] += dt * L.qvel[K.td[i]]
    carrier_loads(K, A, L)


@kernel
def spin_responses(K, M, X):
    """``X[j] = (M + dt D)^-1 e_t_j`` for the four spins: each spin's column of the coupling
    is ``I_s e_wy`` over its diagonal ``I_s``, so the body's part is one solve for all."""
    for r in range(6):
        X[0, r] = -1.0 if r == 4 else 0.0
    for r in range(6):
        s = X[0, r]
        for k in range(r):
            s -= M[r, k] * X[0, k]
        X[0, r] = s / M[r, r]
    for r in range(5, -1, -1):
        s = X[0, r]
        for k in range(r + 1, 6):
            s -= M[k, r] * X[0, k]
        X[0, r] = s / M[r, r]
    for j in range(1, 4):
        for r in range(6):
            X[j, r] = X[0, r]
    for i in range(4):
        zi = K.zd[i]
        ti = K.td[i]
        sz = 0.0
        st = 0.0
        for r in range(6):
            sz += M[r, zi] * X[0, r]
            st += M[r, ti] * X[0, r]
        for j in range(4):
            X[j, zi] = -sz / M[zi, zi]
            X[j, ti] = ((1.0 if j == i else 0.0) - st) / M[ti, ti]


@kernel
def schur_solve(M, b, X, row):
    """``X[row] = (M + dt D)^-1 b`` with the factor of :func:`dynamics` in ``M``: the body's
    part through the Schur complement, then the corners' diagonal block."""
    n = len(b)
    for r in range(6):
        X[row, r] = b[r]
    for j in range(6, n):
        f = b[j] / M[j, j]
        for r in range(6):
            X[row, r] -= M[r, j] * f
    for r in range(6):
        s = X[row, r]
        for k in range(r):
            s -= M[r, k] * X[row, k]
        X[row, r] = s / M[r, r]
    for r in range(5, -1, -1):
        s = X[row, r]
        for k in range(r + 1, 6):
            s -= M[k, r] * X[row, k]
        X[row, r] = s / M[r, r]
    for j in range(6, n):
        s = b[j]
        for r in range(6):
            s -= M[r, j] * X[row, r]
        X[row, j] = s / M[j, j]


@kernel
def carrier_loads(K, A, L):
    """The loads each carrier took this step (body frame): the tyre's horizontal force at
    the wheel centre with what the travel's mass adds there (its weight's share across the
    body's z axis and its inertia, ``m_u (g - a_C)``: the links that carry the wheel
    accelerate it with the body, the rig's tests have neither), the moments the bearing
    passes on (of the tyre's force about the centre and the aligning moment, across the
    spin axis) and the brake's reaction about the spin axis."""
    R = K.Rb
    pd = A.pend
    # the body's acceleration (its origin's, body frame) and angular velocity and
    # acceleration, for the wheel centres' accelerations; gravity in the body frame
    q = L.qacc
    ao0 = R[0] * q[0] + R[3] * q[1] + R[6] * q[2]
    ao1 = R[1] * q[0] + R[4] * q[1] + R[7] * q[2]
    w0 = L.qvel[3]
    w1 = L.qvel[4]
    w2 = L.qvel[5]
    gb0 = R[0] * K.g_w[0] + R[3] * K.g_w[1] + R[6] * K.g_w[2]
    gb1 = R[1] * K.g_w[0] + R[4] * K.g_w[1] + R[7] * K.g_w[2]
    for i in range(4):
        fw0 = pd[i, 0] + pd[i, 3] + pd[i, 6]
        fw1 = pd[i, 1] + pd[i, 4] + pd[i, 7]
        fw2 = pd[i, 2] + pd[i, 5] + pd[i, 8]
        F0 = R[0] * fw0 + R[3] * fw1 + R[6] * fw2
        F1 = R[1] * fw0 + R[4] * fw1 + R[7] * fw2
        a0 = R[0] * pd[i, 9] + R[3] * pd[i, 10] + R[6] * pd[i, 11]
        a1 = R[1] * pd[i, 9] + R[4] * pd[i, 10] + R[7] * pd[i, 11]
        a2 = R[2] * pd[i, 9] + R[5] * pd[i, 10] + R[8] * pd[i, 11]
        m0 = R[0] * pd[i, 15] + R[3] * pd[i, 16] + R[6] * pd[i, 17]
        m1 = R[1] * pd[i, 15] + R[4] * pd[i, 16] + R[7] * pd[i, 17]
        m2 = R[2] * pd[i, 15] + R[5] * pd[i, 16] + R[8] * pd[i, 17]
        # (P - C) x (F0, F1, 0) + the aligning moment
        m0 += -a2 * F1
        m1 += a2 * F0
        m2 += a0 * F1 - a1 * F0
        s0 = K.aB[i, 0]
        s1 = K.aB[i, 1]
        s2 = K.aB[i, 2]
        ms = m0 * s0 + m1 * s1 + m2 * s2 + K.lam[i]
        # the wheel centre's acceleration across the body's z axis: a_O + dw x r + w x (w x r)
        r0 = K.Cl[i, 0]
        r1 = K.Cl[i, 1]
        r2 = K.Cl[i, 2]
        x0 = w1 * r2 - w2 * r1
        x1 = w2 * r0 - w0 * r2
        x2 = w0 * r1 - w1 * r0
        ac0 = ao0 + q[4] * r2 - q[5] * r1 + w1 * x2 - w2 * x1
        ac1 = ao1 + q[5] * r0 - q[3] * r2 + w2 * x0 - w0 * x2
        K.load[i, 0] = F0 + K.m_u[i] * (gb0 - ac0)
        K.load[i, 1] = F1 + K.m_u[i] * (gb1 - ac1)
        K.load[i, 2] = m0 - ms * s0
        K.load[i, 3] = m1 - ms * s1
        K.load[i, 4] = m2 - ms * s2


@kernel(inline=True)
def compliance_work(K, A, L):
    """Half of a step's work of the tyres' forces and moments (the element's ``pend``) on
    the compliance's motion (``dvw``), as the element books it (a step's forces times the
    mean of its start and end velocities): the energy the compliance takes, which the
    vehicle's dofs do not hold; booked as the springs' (the loop's ``work_spring_J``) and
    held as their energy (:func:`potential`)."""
    pd = A.pend
    for i in range(4):
        hdt = 0.5 * pd[i, 21]
        if hdt > 0.0:
            f0 = pd[i, 0] + pd[i, 3] + pd[i, 6]
            f1 = pd[i, 1] + pd[i, 4] + pd[i, 7]
            f2 = pd[i, 2] + pd[i, 5] + pd[i, 8]
            o0 = K.dvw[i, 0]
            o1 = K.dvw[i, 1]
            o2 = K.dvw[i, 2]
            r0 = pd[i, 9]
            r1 = pd[i, 10]
            r2 = pd[i, 11]
            v0 = K.dvw[i, 3] + o1 * r2 - o2 * r1
            v1 = K.dvw[i, 4] + o2 * r0 - o0 * r2
            v2 = K.dvw[i, 5] + o0 * r1 - o1 * r0
            p = f0 * v0 + f1 * v1 + f2 * v2
            for k in range(3):
                p += (pd[i, 12 + k] + pd[i, 15 + k] + pd[i, 18 + k]) * K.dvw[i, k]
            K.cwork[0] += p * hdt
            L.work_spring_J[0] -= p * hdt


# -------------------------------------------------------------------- the whole step
@kernel
def kc_pre(A, L, D, K, S, dt):
    """Before the tyre model: the body's pose, the steering, the wheels' frames, a row of
    the vehicle's own columns, the multibody loop's phase 1."""
    body_pose(K, L)
    angle = S.angle[0]
    if K.steer_on[0] != 0 and dt > 0.0 and L.step[0] % K.steer_every == 0:
        steer(K, S, L, A)
    wheel_frames(K, L, dt)
    if L.record_next[0] != 0:
        record(K, L, angle)
    # the second half of the last step's work on the compliance's motion (the element
    # settles its own in loop_pre, with these frames)
    compliance_work(K, A, L)
    loop_pre(A, L, D, dt)


@kernel
def kc_post(A, L, K, dt):
    """After the tyre model: the multibody loop's phase 2, the dynamics and the step."""
    loop_post(A, L, dt)
    compliance_work(K, A, L)
    if dt > 0.0:
        dynamics(K, L, A, dt)


@kernel
def kc_step_table(A, T, L, D, K, S, dt):
    kc_pre(A, L, D, K, S, dt)
    tyre_eval_table(A, T)
    kc_post(A, L, K, dt)


# ------------------------------------------------------------------- compiled entries
# A run's top binding: (element, loop, table, driver, the callback's step, vehicle, steering),
# the first five as the multibody stepper's, so that its entries (the speed, a Python
# driver's command) work.
@kernel(entry=True)
def _entry_advance(addr, k, dt):
    top = _c.binding_at(addr)
    A = arrays_from_binding(_c.sub(top, 0))
    L = loop_from_binding(_c.sub(top, 1))
    T = lookup_from_binding(_c.sub(top, 2))
    D = driver_from_binding(_c.sub(top, 3))
    K = kc_from_binding(_c.sub(top, 5))
    S = steer_from_binding(_c.sub(top, 6))
    for _ in range(k):
        kc_step_table(A, T, L, D, K, S, dt)


@kernel(entry=True)
def _entry_pre(addr, dt):
    top = _c.binding_at(addr)
    kc_pre(arrays_from_binding(_c.sub(top, 0)), loop_from_binding(_c.sub(top, 1)),
           driver_from_binding(_c.sub(top, 3)), kc_from_binding(_c.sub(top, 5)),
           steer_from_binding(_c.sub(top, 6)), dt)


@kernel(entry=True)
def _entry_post(addr, dt):
    top = _c.binding_at(addr)
    kc_post(arrays_from_binding(_c.sub(top, 0)), loop_from_binding(_c.sub(top, 1)),
            kc_from_binding(_c.sub(top, 5)), dt)


@kernel(entry=True)
def _entry_potential(addr):
    top = _c.binding_at(addr)
    return potential(kc_from_binding(_c.sub(top, 5)), loop_from_binding(_c.sub(top, 1)))


@kernel(entry=True)
def _entry_start(addr):
    top = _c.binding_at(addr)
    steer_start(kc_from_binding(_c.sub(top, 5)), steer_from_binding(_c.sub(top, 6)),
                loop_from_binding(_c.sub(top, 1)), arrays_from_binding(_c.sub(top, 0)))


def compile_kernels() -> None:
    """Compile, or load from the disk cache, every kernel a run of the K&C-map vehicle
    calls, with the argument types of its calls (:class:`mjroll.kcmap.sim.KcStepper`): its
    entries and the multibody loop's that it shares (the chassis speed, a Python driver's
    command, the two phases around a Python tyre model are compiled where first called)."""
    if _c.INTERPRETED:
        return
    from numba import types

    from mjroll.multibody.stepper import _entry_speed

    i64, f64 = types.int64, types.float64
    _entry_speed.compile((i64,))
    _entry_advance.compile((i64, i64, f64))
    _entry_potential.compile((i64,))
    _entry_start.compile((i64,))
