"""The paper's 2-DOF half-car (heave and pitch, Davari et al. 2017, Eqs. 1-5, Table 3).

States ``x = [z, theta, dz/dt, dtheta/dt]``: heave ``z`` [m] of the CG, positive up, and pitch
``theta`` [rad], positive nose-down (ISO 8855: a positive rotation about the y axis, which
points left). Both are measured from the static equilibrium at rest. The body carries the
whole vehicle mass ``m`` (no unsprung masses, no tyre compliance), so the suspension forces
are the axle loads:

    F_f = F_f0 - 2 k_f (z - l_f theta) - 2 c_f (dz/dt - l_f dtheta/dt)          (Eq. 3)
    F_r = F_r0 - 2 k_r (z + l_r theta) - 2 c_r (dz/dt + l_r dtheta/dt)          (Eq. 4)
    m d2z/dt2          = F_f + F_r - m g                                          (Eq. 1)
    I_yy d2theta/dt2   = -F_f l_f + F_r l_r - M_P,   M_P = m a_x h                (Eqs. 2, 5)

with the static loads ``F_f0 = m g l_r / L``, ``F_r0 = m g l_f / L``. The longitudinal
tyre forces act at the ground, ``h`` below the CG, so an acceleration ``a_x > 0`` pitches
the nose up (negative ``theta``) and moves load to the rear axle. docs/halfcar.md maps
these to the paper's printed signs.

The cycle's speed trace is piecewise linear, so ``a_x`` is piecewise constant between the
trace's samples and a zero-order hold is the *exact* discretisation: the states on the
output grid are exact up to rounding (matrix exponential by scaling and squaring). The only
approximation is the trapezoidal quadrature of the tyre loss power on that grid; its error
is measured in docs/halfcar.md (below 1e-5 relative at the default 10 Hz).
"""

from __future__ import annotations

import functools
import math
from typing import Any, Mapping

import numpy as np

from mjroll.vehicle import CORNERS, GRAVITY_MPS2, Alignment, Vehicle

DEFAULT_RATE_HZ = 10.0


# --- linear algebra ------------------------------------------------------------------------
def expm(matrix: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring with a truncated Taylor series.

    The matrix is scaled by ``2**-s`` so that its 1-norm is at most 0.5, where 20 Taylor
    terms leave a truncation error below ``0.5**21 / 21! ~ 1e-26`` (relative), then squared
    ``s`` times. Accurate to rounding for the small, well-conditioned matrices used here
    (Moler and Van Loan 1978/2003, "Nineteen dubious ways", method 3).
    """
    m = np.asarray(matrix, dtype=float)
    norm = np.abs(m).sum(axis=0).max() if m.size else 0.0
    s = max(0, int(math.ceil(math.log2(norm / 0.5)))) if norm > 0.5 else 0
    a = m / (2.0 ** s)
    eye = np.eye(m.shape[0])
    term = eye.copy()
    out = eye.copy()
    for k in range(1, 21):
        term = term @ a / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def state_space(vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    """``dx/dt = A x + b a_x`` about the static equilibrium (x = [z, theta, dz, dtheta]).

    Parameters: ``vehicle`` -- mass_kg, iyy_kgm2, lf_m, lr_m, cg_height_m and per-wheel
    stiffness_N_per_m / damping_Ns_per_m (axle values are twice these).
    Returns ``A`` (4x4, SI) and ``b`` (4,) [per m/s^2].
    """
    m, iyy = vehicle.mass_kg, vehicle.iyy_kgm2
    lf, lr, h = vehicle.lf_m, vehicle.lr_m, vehicle.cg_height_m
    kf, kr = 2.0 * vehicle.front.stiffness_N_per_m, 2.0 * vehicle.rear.stiffness_N_per_m
    cf, cr = 2.0 * vehicle.front.damping_Ns_per_m, 2.0 * vehicle.rear.damping_Ns_per_m
    # generalised stiffness and damping of the (z, theta) system
    K = np.array([[kf + kr, -kf * lf + kr * lr], [-kf * lf + kr * lr, kf * lf**2 + kr * lr**2]])
    C = np.array([[cf + cr, -cf * lf + cr * lr], [-cf * lf + cr * lr, cf * lf**2 + cr * lr**2]])
    minv = np.diag([1.0 / m, 1.0 / iyy])
    A = np.zeros((4, 4))
    A[0:2, 2:4] = np.eye(2)
    A[2:4, 0:2] = -minv @ K
    A[2:4, 2:4] = -minv @ C
    b = np.array([0.0, 0.0, 0.0, -m * h / iyy])
    return A, b


def natural_frequencies_hz(vehicle: Vehicle, damped: bool = False) -> tuple[float, float]:
    """The two body natural frequencies [Hz], ascending, from the eigenvalues of ``A``.

    ``damped=False`` uses the undamped system (``c = 0``): the roots of
    ``det(K - w^2 M) = 0``; ``damped=True`` the imaginary parts of the damped eigenvalues
    (0 for an overdamped mode).
    """
    if not damped:
        from dataclasses import replace
        vehicle = replace(vehicle, front=replace(vehicle.front, damping_Ns_per_m=0.0),
                          rear=replace(vehicle.rear, damping_Ns_per_m=0.0))
    A, _ = state_space(vehicle)
    w = np.linalg.eigvals(A)
    im = np.sort(np.abs(w.imag))
    # eigenvalues come in conjugate pairs: take one of each pair
    return float(im[1] / (2 * math.pi)), float(im[3] / (2 * math.pi))


def discretise(A: np.ndarray, b: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation: ``x[k+1] = Phi x[k] + gamma a[k]``.

    ``Phi = exp(A dt)``, ``gamma = integral_0^dt exp(A s) ds b``, both from one exponential
    of the augmented matrix ``[[A, b], [0, 0]] dt`` (Van Loan 1978).
    """
    n = A.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = A
    aug[:n, n] = b
    e = expm(aug * dt_s)
    return e[:n, :n], e[:n, n]


def simulate_states(time_s: np.ndarray, speed_mps: np.ndarray, vehicle: Vehicle,
                    rate_hz: float = DEFAULT_RATE_HZ):
    """States of the half-car driven by a piecewise-linear speed trace, on a refined grid.

    Parameters
    ----------
    time_s, speed_mps : the trace's samples [s], [m/s] (strictly increasing time).
    vehicle : the vehicle (see :func:`state_space`).
    rate_hz : output rate [Hz]; each trace interval is cut into ``ceil(T rate)`` equal steps,
        so the trace's samples are on the grid.

    Returns ``(t_s, x, accel_mps2)``: grid times (N,), states (N, 4) relative to the static
    equilibrium, and the acceleration in effect from each grid time on (right-continuous;
    0 at the last point, after the trace ends). Starts at rest in static equilibrium.
    """
    t_k = np.asarray(time_s, dtype=float)
    v_k = np.asarray(speed_mps, dtype=float)
    if not rate_hz > 0 or not math.isfinite(rate_hz):
        raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
    T = np.diff(t_k)
    a_k = np.diff(v_k) / T
    n_k = np.maximum(1, np.ceil(T * rate_hz - 1e-9)).astype(int)
    A, b = state_space(vehicle)

    # One table of Phi(j h), gamma(j h), j = 0..n, per distinct (n, T); built-in cycles have one.
    keys = np.round(T, 9)
    tables: dict[tuple[int, float], tuple[np.ndarray, np.ndarray]] = {}
    for n, key in set(zip(n_k.tolist(), keys.tolist())):
        h = key / n
        phi1, g1 = discretise(A, b, h)
        phis = np.empty((n + 1, 4, 4))
        gams = np.empty((n + 1, 4))
        phis[0], gams[0] = np.eye(4), 0.0
        for j in range(1, n + 1):  # exp(A j h) = exp(A h)^j; gamma accumulates the same way
            phis[j] = phi1 @ phis[j - 1]
            gams[j] = phi1 @ gams[j - 1] + g1
        tables[(n, key)] = (phis, gams)

    # States at the trace's samples: the exact recursion, in plain floats (4x4 is tiny).
    K = T.size
    x_knots = np.zeros((K + 1, 4))
    if len(tables) == 1:
        phis, gams = next(iter(tables.values()))
        P = phis[-1].tolist()
        G = gams[-1].tolist()
        x0 = x1 = x2 = x3 = 0.0
        out = x_knots
        for k, a in enumerate(a_k.tolist()):
            r0, r1, r2, r3 = P
            y0 = r0[0] * x0 + r0[1] * x1 + r0[2] * x2 + r0[3] * x3 + G[0] * a
            y1 = r1[0] * x0 + r1[1] * x1 + r1[2] * x2 + r1[3] * x3 + G[1] * a
            y2 = r2[0] * x0 + r2[1] * x1 + r2[2] * x2 + r2[3] * x3 + G[2] * a
            y3 = r3[0] * x0 + r3[1] * x1 + r3[2] * x2 + r3[3] * x3 + G[3] * a
            x0, x1, x2, x3 = y0, y1, y2, y3
            out[k + 1, 0], out[k + 1, 1], out[k + 1, 2], out[k + 1, 3] = y0, y1, y2, y3
    else:
        x = np.zeros(4)
        for k in range(K):
            phis, gams = tables[(int(n_k[k]), float(keys[k]))]
            x = phis[-1] @ x + gams[-1] * a_k[k]
            x_knots[k + 1] = x

    # Refined grid: within interval k, x(t_k + j h) = Phi(j h) x_k + gamma(j h) a_k.
    starts = np.concatenate(([0], np.cumsum(n_k)))
    n_pts = int(starts[-1]) + 1
    seg = np.repeat(np.arange(K), n_k)
    j = np.arange(n_pts - 1) - starts[seg]
    t = np.empty(n_pts)
    t[:-1] = t_k[seg] + j * (T[seg] / n_k[seg])
    t[-1] = t_k[-1]
    x = np.empty((n_pts, 4))
    x[-1] = x_knots[-1]
    for (n, key), (phis, gams) in tables.items():
        sel = (n_k[seg] == n) & (keys[seg] == key) if len(tables) > 1 else slice(None)
        jj = j[sel]
        ks = seg[sel]
        x[:-1][sel] = (np.einsum("pab,pb->pa", phis[jj], x_knots[ks])
                       + gams[jj] * a_k[ks][:, None])
    accel = np.zeros(n_pts)
    accel[:-1] = a_k[seg]
    return t, x, accel


def axle_loads_N(x: np.ndarray, vehicle: Vehicle,
                 g_mps2: float = GRAVITY_MPS2) -> tuple[np.ndarray, np.ndarray]:
    """Front and rear axle loads [N] (Eqs. 3-4) from states ``x`` (N, 4) about equilibrium."""
    f0, r0 = vehicle.static_axle_loads_N(g_mps2)
    lf, lr = vehicle.lf_m, vehicle.lr_m
    kf, kr = 2.0 * vehicle.front.stiffness_N_per_m, 2.0 * vehicle.rear.stiffness_N_per_m
    cf, cr = 2.0 * vehicle.front.damping_Ns_per_m, 2.0 * vehicle.rear.damping_Ns_per_m
    z, th, dz, dth = x[:, 0], x[:, 1], x[:, 2], x[:, 3]
    ff = f0 - kf * (z - lf * th) - cf * (dz - lf * dth)
    fr = r0 - kr * (z + lr * th) - cr * (dz + lr * dth)
    return ff, fr


def static_deflection(vehicle: Vehicle, g_mps2: float = GRAVITY_MPS2) -> tuple[float, float]:
    """Static heave [m] and pitch [rad] of the equilibrium relative to the unloaded position."""
    f0, r0 = vehicle.static_axle_loads_N(g_mps2)
    # springs carry the static loads: 2 k_f (l_f theta - z) = F_f0, -2 k_r (z + l_r theta) = F_r0
    kf, kr = 2.0 * vehicle.front.stiffness_N_per_m, 2.0 * vehicle.rear.stiffness_N_per_m
    lf, lr = vehicle.lf_m, vehicle.lr_m
    # front deflection d_f = z - l_f theta = -F_f0/kf, rear d_r = z + l_r theta = -F_r0/kr
    d_f, d_r = -f0 / kf, -r0 / kr
    theta = (d_r - d_f) / (lf + lr)
    z = d_f + lf * theta
    return z, theta


def trapezoid(y: np.ndarray, t: np.ndarray):
    """Trapezoidal integral of ``y`` over ``t`` along the last axis (float for 1-D ``y``)."""
    y = np.asarray(y, dtype=float)
    out = np.sum(0.5 * (y[..., 1:] + y[..., :-1]) * np.diff(t), axis=-1)
    return float(out) if out.ndim == 0 else out


# --- routes: grade and roughness ---------------------------------------------------
#: The half-car's default output rate on a rough route (the loads follow the road's waves).
ROUGH_RATE_HZ = 100.0
#: Step of the road response's integration, s (first-order hold of the road inputs).
ROAD_STEP_S = 0.005


def road_input_matrix(vehicle: Vehicle) -> np.ndarray:
    """``B`` of ``dx/dt = A x + B u`` for the road inputs ``u = [a_g, u_f, u_r, du_f, du_r]``:
    ``a_g = g sin(gamma)`` the weight's share along a grade (it loads the body as an
    acceleration does, at the CG height) and the road heights (and rates) under the front and
    rear axle, which enter through the axle springs and dampers:
    ``F_f = F_f0 - 2 k_f (z - l_f theta - u_f) - 2 c_f (dz - l_f dtheta - du_f)`` (Eq. 3 with
    the road), likewise ``F_r`` with ``+ l_r`` (Eq. 4)."""
    m, iyy = vehicle.mass_kg, vehicle.iyy_kgm2
    lf, lr = vehicle.lf_m, vehicle.lr_m
    kf, kr = 2.0 * vehicle.front.stiffness_N_per_m, 2.0 * vehicle.rear.stiffness_N_per_m
    cf, cr = 2.0 * vehicle.front.damping_Ns_per_m, 2.0 * vehicle.rear.damping_Ns_per_m
    _, b = state_space(vehicle)
    B = np.zeros((4, 5))
    B[:, 0] = b
    B[2, 1:] = np.array([kf, kr, cf, cr]) / m
    B[3, 1:] = np.array([-lf * kf, lr * kr, -lf * cf, lr * cr]) / iyy
    return B


def axle_road_heights(route, s_m: np.ndarray, vehicle: Vehicle, contact_length_m: float,
                      envelope: str = "tandem", track_m: float = 1.6):
    """The enveloped road height under the front and rear axle (the mean of the wheel tracks
    at +-``track_m``/2) with the CG at route distance ``s_m``: ``(u_f, u_r)`` [m]; zero on a
    smooth route. The centre line's own height is not an input (its long waves are the
    grade, taken as the weight's share along it)."""
    from mjroll.road.roughness import effective_profiles

    srf = route.surface
    if srf is None:
        z = np.zeros_like(s_m)
        return z, z
    h, _ = effective_profiles(srf, contact_length_m, envelope)
    v = srf.v_m
    track = np.zeros(h.shape[0])
    for side in (-0.5 * track_m, 0.5 * track_m):
        if v.size == 1:
            track += 0.5 * h[:, 0]
            continue
        k = int(np.clip(np.searchsorted(v, side) - 1, 0, v.size - 2))
        w = float(np.clip((side - v[k]) / (v[k + 1] - v[k]), 0.0, 1.0))
        track += 0.5 * ((1.0 - w) * h[:, k] + w * h[:, k + 1])
    grid = srf.s_m
    return (np.interp(s_m + vehicle.lf_m, grid, track),
            np.interp(s_m - vehicle.lr_m, grid, track))


def route_response(t, x, ff, fr, cycle, route, vehicle: Vehicle, *, contact_length_m=None,
                   envelope: str = "tandem"):
    """The half-car on a route's grade and roughness: the response to the road inputs
    (:func:`road_input_matrix`) added to the trace's (the system is linear), the axle loads
    with the road and ``cos(gamma)`` of the weight, and the energies the road adds.

    The inputs are sampled every :data:`ROAD_STEP_S` along the trace (the CG at the trace's
    distance; the road rates from the enveloped profile's slope times the speed) and held
    first-order between samples (exact discretisation by one matrix exponential); the
    response is interpolated onto the output grid ``t``. Returns ``(x, ff, fr, extra)`` with
    ``extra``: ``suspension_damping_J`` (the axle dampers' dissipation, on the fine grid),
    ``grade_potential_J`` (``m g`` times the route's rise) and ``columns`` (time-series
    columns on ``t``: ``route_s_m``, ``route_grade_pct``, ``road_z_front_m``,
    ``road_z_rear_m``, the enveloped road height under each axle).
    """
    from scipy.signal import StateSpace, lsim

    A, _ = state_space(vehicle)
    B = road_input_matrix(vehicle)
    t0, t1 = float(cycle.time_s[0]), float(cycle.time_s[-1])
    n = max(2, int(math.ceil((t1 - t0) / ROAD_STEP_S)) + 1)
    tf = np.linspace(t0, t1, n)
    s = np.asarray(cycle.distance_at(tf), dtype=float)
    vf = np.interp(tf, cycle.time_s, cycle.speed_mps)
    g = route.grade_at(s)
    gam = np.arctan(g)
    if contact_length_m is None:
        contact_length_m = 0.2
    u_f, u_r = axle_road_heights(route, s, vehicle, float(contact_length_m), envelope)
    ds = np.gradient(s)
    safe = np.where(np.abs(ds) > 1e-9, ds, 1.0)
    du_f = np.where(np.abs(ds) > 1e-9, np.gradient(u_f) / safe, 0.0) * vf
    du_r = np.where(np.abs(ds) > 1e-9, np.gradient(u_r) / safe, 0.0) * vf
    U = np.column_stack((GRAVITY_MPS2 * np.sin(gam), u_f, u_r, du_f, du_r))
    _, _, dx = lsim(StateSpace(A, B, np.eye(4), np.zeros((4, 5))), U, tf - t0, interp=True)
    dx = np.asarray(dx).reshape(n, 4)
    # the trace's own response on the fine grid, for the dampers' dissipation
    xt = np.column_stack([np.interp(tf, t, x[:, k]) for k in range(4)]) + dx
    lf, lr = vehicle.lf_m, vehicle.lr_m
    cf, cr = 2.0 * vehicle.front.damping_Ns_per_m, 2.0 * vehicle.rear.damping_Ns_per_m
    rel_f = xt[:, 2] - lf * xt[:, 3] - du_f
    rel_r = xt[:, 2] + lr * xt[:, 3] - du_r
    damping = trapezoid(cf * rel_f ** 2 + cr * rel_r ** 2, tf)
    # onto the output grid
    dxo = np.column_stack([np.interp(t, tf, dx[:, k]) for k in range(4)])
    x2 = x + dxo
    so = np.asarray(cycle.distance_at(t), dtype=float)
    cos_g = 1.0 / np.sqrt(1.0 + route.grade_at(so) ** 2)
    uo_f, uo_r = (np.interp(t, tf, u) for u in (u_f, u_r))
    duo_f, duo_r = (np.interp(t, tf, u) for u in (du_f, du_r))
    kf, kr = 2.0 * vehicle.front.stiffness_N_per_m, 2.0 * vehicle.rear.stiffness_N_per_m
    f0, r0 = vehicle.static_axle_loads_N()
    ff2, fr2 = axle_loads_N(x2, vehicle)
    ff2 = ff2 + f0 * (cos_g - 1.0) + kf * uo_f + cf * duo_f
    fr2 = fr2 + r0 * (cos_g - 1.0) + kr * uo_r + cr * duo_r
    rise = float(route.centre_z_at(np.array([s[-1]]))[0] - route.centre_z_at(np.array([s[0]]))[0])
    extra = {"suspension_damping_J": float(damping),
             "grade_potential_J": float(vehicle.mass_kg * GRAVITY_MPS2 * rise),
             "route": route.name, "route_length_m": route.length_m,
             "route_surface": route.surface.source if route.surface is not None else "smooth",
             "road_step_s": ROAD_STEP_S,
             "columns": {"route_s_m": so, "route_grade_pct": 100.0 * route.grade_at(so),
                         "road_z_front_m": uo_f, "road_z_rear_m": uo_r}}
    return x2, ff2, fr2, extra


def _rows(a: np.ndarray, idx: list[int]) -> np.ndarray:
    """``a[idx]``, as a view where the rows are evenly spaced (no copy)."""
    if len(idx) == 1:
        return a[idx[0]:idx[0] + 1]
    step = idx[1] - idx[0]
    if step > 0 and list(idx) == list(range(idx[0], idx[-1] + 1, step)):
        return a[idx[0]:idx[-1] + 1:step]
    return a[idx]


_STATES: dict = {}


def _states(cycle, vehicle: Vehicle, rate: float):
    """:func:`simulate_states` of the cycle's trace, kept for the next run on the same trace
    with the same body (a study over alignments, temperatures and tyre parameters shares
    them: a fifth of a run); found by the trace's arrays and the state-space matrices, and
    handed out as copies, so no run can change another's."""
    A, b = state_space(vehicle)
    key = (id(cycle.time_s), id(cycle.speed_mps), float(rate), A.tobytes(), b.tobytes())
    got = _STATES.get(key)
    if got is None or got[0] is not cycle.time_s or got[1] is not cycle.speed_mps:
        got = (cycle.time_s, cycle.speed_mps,
               simulate_states(cycle.time_s, cycle.speed_mps, vehicle, rate))
        if len(_STATES) >= 8:
            _STATES.pop(next(iter(_STATES)))
        # the trace's arrays are kept with the entry, so their ids stay theirs
        _STATES[key] = got
    return tuple(a.copy() for a in got[2])


# --- the vehicle model of mjroll.run --------------------------------------------------------
def simulate(cycle, vehicle: Vehicle, tyre, alignment: Alignment,
             options: Mapping[str, Any] | None = None):
    """Half-car run of ``cycle`` (the model function registered as ``"halfcar"``).

    The car follows the trace exactly (speed = target); each axle load is split equally
    between its wheels, which run at the static toe and camber of ``alignment``. Options:
    ``rate_hz`` (output grid, default 10 Hz), ``tyre_exact`` (full tyre model instead of its
    table), ``thermal`` (resolved :class:`mjroll.tyre.thermal.ThermalConditions`: the tyres'
    temperature and pressure scale their rolling resistance; ``thermal_params``, their
    :class:`~mjroll.tyre.thermal.ThermalParams`, default the shipped ones),
    ``allow_infeasible`` (flag a negative wheel load or a pitch beyond
    :data:`mjroll.feasibility.MAX_PITCH_DEG` instead of stopping: the half-car is linear and
    has no lift-off, so past either its states are not a car's). Returns a
    :class:`mjroll.timeseries.ModelResult`.
    """
    import pandas as pd

    from mjroll.feasibility import check_states
    from mjroll.timeseries import ModelResult, wheel_columns
    from mjroll.tyre.base import evaluate_tyre

    options = dict(options or {})
    route = options.get("route")
    rough = route is not None and route.surface is not None
    rate = float(options.get("rate_hz") or (ROUGH_RATE_HZ if rough else DEFAULT_RATE_HZ))
    t, x, accel = _states(cycle, vehicle, rate)
    v = np.interp(t, cycle.time_s, cycle.speed_mps)
    ff, fr = axle_loads_N(x, vehicle)
    road_extra = {}
    if route is not None:
        x, ff, fr, road_extra = route_response(t, x, ff, fr, cycle, route, vehicle,
                                               contact_length_m=options.get("contact_length_m"),
                                               envelope=options.get("envelope") or "tandem")
    n = t.size
    validity = check_states(t, {"front": 0.5 * ff, "rear": 0.5 * fr}, x[:, 1], model="half-car",
                            allow=bool(options.get("allow_infeasible")))

    fz = np.empty((4, n))
    alpha = np.empty((4, 1))
    gamma = np.empty((4, 1))
    for i, c in enumerate(CORNERS):
        fz[i] = 0.5 * (ff if c[0] == "F" else fr)
        alpha[i, 0], gamma[i, 0] = alignment.tyre_angles_rad(c)
    # Wheels of an axle share the load; with equal angles (zero alignment) their inputs are
    # identical, so each distinct (axle, alpha, gamma) is evaluated once. A tyre whose
    # evaluation is mirror-symmetric (the EBM's table: loss even, lateral force odd in
    # (alpha, gamma), by its construction) gives a right wheel, whose angles mirror the
    # left one's under a symmetric alignment, from the left one's row, the side force
    # negated: the same numbers, bit for bit, for half the evaluations (where the slip
    # angle is not zero: the table folds a negative one onto the same nodes; at zero slip
    # and opposite cambers it reads two nodes, equal only to round-off).
    exact = bool(options.get("tyre_exact"))
    mirror = not exact and bool(getattr(tyre, "mirror_symmetric_fast", False))
    keys, sign = [], np.ones((4, 1))
    for i, c in enumerate(CORNERS):
        if mirror and c[1] == "R" and alpha[i, 0] != 0.0:
            keys.append((c[0], -alpha[i, 0], -gamma[i, 0]))
            sign[i] = -1.0
        else:
            keys.append((c[0], alpha[i, 0], gamma[i, 0]))
    rows = sorted(set(keys), key=keys.index)
    pick = [keys.index(k) for k in rows]
    fz_pick = _rows(fz, pick)
    res = evaluate_tyre(tyre, fz_pick, v[None, :], alpha[pick], gamma[pick], exact)
    back = [rows.index(k) for k in keys]
    m = len(rows)
    frr_d = np.broadcast_to(res.rolling_resistance_N, (m, n))
    loss_d = np.broadcast_to(res.loss_power_W, (m, n))
    if not (np.all(np.isfinite(frr_d)) and np.all(np.isfinite(loss_d))):
        bad = int(np.argmax(~(np.isfinite(frr_d) & np.isfinite(loss_d)).all(axis=0)))
        from mjroll.errors import SimulationError
        raise SimulationError("the tyre model returned a non-finite value", time_s=float(t[bad]))
    thermal = options.get("thermal")
    tser = model_thermal = wheels_done = None
    if thermal is not None and thermal.enabled:
        # tyre temperature and pressure (mjroll.tyre.thermal): the rolling part of the loss,
        # F_rr V_x, scaled by the per-wheel multiplier, on the distinct wheels only
        import time

        from mjroll.tyre import thermal as tm

        t_th = time.perf_counter()
        # the grid and the speed are functions of the cycle's trace and the rate only
        # (simulate_states, np.interp): the thermal model finds its kept parts by them
        trace_key = (cycle.time_s, cycle.speed_mps, np.array([rate]))
        p_rr = frr_d * v
        if any(alpha[i, 0] for i in pick):
            p_rr *= np.cos(alpha[pick])          # V_x = V cos(alpha)
        p_oth = loss_d - p_rr
        # the run's own mode and its counterfactual (cold <-> warm) in one pass: they share
        # the grid work; run.mjroll.thermal_outcomes takes the latter from ModelResult.thermal
        other = tm.counterfactual(thermal)
        tser, tcf = tm.integrate_modes(t, p_rr, p_oth, v, fz_pick, [thermal, other],
                                       tm.iso_heat_W(tyre), tyre.pressure_exponent,
                                       params=options.get("thermal_params"),
                                       full=[True, False], distinct=True,
                                       trace=trace_key)
        scale = tser.scale
        # the loss from the start to a grid sample, summed over the four wheels, per mode
        count = [back.count(j) for j in range(m)]
        series = {thermal.mode: (tser, True), other.mode: (tcf, True), "off": (tser, False)}

        def by_cause(ser):
            et, ep = ser.extra_temperature_J.tolist(), ser.extra_pressure_J.tolist()
            return (float(sum(et[j] for j in back)), float(sum(ep[j] for j in back)))

        model_thermal = {
            "cumulative_J": functools.partial(tm.cumulative_loss_J, series=series,
                                              weights=count),
            "extra_by_cause_J": {thermal.mode: by_cause(tser), other.mode: by_cause(tcf)},
            "state": tm.state_summary(tser, back), "time_s": t}
        thermal_wall = time.perf_counter() - t_th
        # the wheels' rows, scaled: written once, in place of the copies an off run makes
        # of the distinct rows (so left out of the thermal model's own time)
        rep = len(back) // m
        if back == [j for j in range(m) for _ in range(rep)]:
            # each distinct row stands for ``rep`` wheels in a row (an axle's pair): the
            # wheels' rows written at once, without the distinct rows in between
            frr4 = np.empty((m, rep, n))
            np.multiply(frr_d[:, None], scale[:, None], out=frr4)
            loss4 = np.empty((m, rep, n))
            np.multiply(scale[:, None], p_rr[:, None], out=loss4)
            loss4 += p_oth[:, None]     # the loss with the rolling part scaled
            wheels_done = (frr4.reshape(m * rep, n), loss4.reshape(m * rep, n))
        else:
            frr_d = frr_d * scale
            loss_d = scale * p_rr
            loss_d += p_oth
    if wheels_done is not None:
        frr, loss = wheels_done
    else:
        frr, loss = frr_d[back], loss_d[back]
    fy = np.broadcast_to(res.lateral_force_N, (m, n))[back]
    if (sign < 0).any():
        fy = fy * sign

    cols: dict[str, np.ndarray] = {
        "time_s": t, "speed_target_mps": v, "speed_mps": v, "accel_mps2": accel,
        "pitch_rad": x[:, 1], "heave_m": x[:, 0],
        "pitch_rate_radps": x[:, 3], "heave_rate_mps": x[:, 2],
        "fz_front_N": ff, "fz_rear_N": fr,
    }
    cols.update(road_extra.pop("columns", {}))
    for kind, flags in validity.flags.items():
        cols[f"infeasible_{kind}"] = flags
    for i, c in enumerate(CORNERS):
        toe_deg = math.degrees(alignment.toe_rad(c))
        camber_deg = math.degrees(alignment.camber_rad(c))
        cols.update(wheel_columns(
            c, fz_N=fz[i], rolling_resistance_N=frr[i], loss_power_W=loss[i],
            toe_deg=np.full(n, toe_deg), camber_deg=np.full(n, camber_deg),
            slip_angle_deg=np.full(n, math.degrees(alpha[i, 0]))))
        cols[f"lateral_force_{c}_N"] = np.ascontiguousarray(fy[i])
    if tser is not None:
        from mjroll.tyre.thermal import series_columns

        t_th = time.perf_counter()
        cols.update(series_columns(tser, back))
        thermal_wall += time.perf_counter() - t_th
    frame = pd.DataFrame(cols, copy=False)
    if tser is None:
        by_wheel = {c: float(trapezoid(loss[i], t)) for i, c in enumerate(CORNERS)}
    else:   # the thermal model's heat input: the segment sums with the multiplier held
        by_wheel = {c: float(tser.loss_J[back[i]]) for i, c in enumerate(CORNERS)}
    f_hz = natural_frequencies_hz(vehicle)
    extra = {
        "sample_rate_hz": rate,
        "integration": "exact zero-order hold of the piecewise-constant cycle acceleration; "
                       "trapezoidal loss quadrature on the output grid",
        "natural_frequencies_undamped_hz": list(f_hz),
        "pitch_max_deg": math.degrees(float(x[:, 1].max())),
        "pitch_min_deg": math.degrees(float(x[:, 1].min())),
        "heave_max_m": float(x[:, 0].max()),
        "heave_min_m": float(x[:, 0].min()),
        "fz_front_max_N": float(ff.max()), "fz_front_min_N": float(ff.min()),
        "fz_rear_max_N": float(fr.max()), "fz_rear_min_N": float(fr.min()),
    }
    extra.update(road_extra)
    if tser is not None:
        from mjroll.tyre.thermal import heat_balance

        extra["thermal_heat_balance_J"] = heat_balance(tser, back)
        extra["thermal_wall_time_s"] = thermal_wall
    if options.get("progress"):
        options["progress"](1.0)
    return ModelResult(timeseries=frame, rolling_loss_by_wheel_J=by_wheel, summary=extra,
                       thermal=model_thermal)
