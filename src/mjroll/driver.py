"""Cycle-following driver: feedforward on the trace plus PI feedback on the speed error.

The driver turns a speed trace into a total wheel torque demand, then splits it into drive
torque at the driven wheels and brake torque at all wheels.

Total longitudinal force demand (all quantities SI)::

    F = m_eff * a_ref + F_roll + c_drag * v_ref^2 + F_grade       (feedforward, road load)
        + k_p * (v_ref - v) + k_i * integral(v_ref - v) dt         (PI feedback)
    T = F * R                                                      (total wheel torque)

with ``m_eff = m + I_wheels / R^2`` the translational mass plus the wheels' spin inertia
reduced to the ground, ``F_roll = rrc * m * g`` an estimate of the rolling resistance and
``c_drag = rho * cd * A / 2`` (zero when drag is off), ``F_grade = m g sin(gamma)`` the
weight's share along a road's grade ``gamma`` at the car (set by the multibody loop from the
route under the car, ``f_extra``; zero on the flat). ``a_ref = (v_ref(t + 2 t_p) -
v_ref(t)) / (2 t_p)`` is the trace's mean slope over a short preview window: a step in the
trace's acceleration (they happen at every 1 Hz sample) becomes a ramp centred ``t_p``
ahead, which makes up for the lag of the driveline and tyre (relaxation length). ``T > 0`` goes to the
driven wheels in equal shares (open differentials); ``T < 0`` becomes brake torque, split
front/rear by the brake balance, equal left/right. While the trace stands still the driver
holds the car with ``hold_brake_Nm`` in total and keeps the integrator at zero.

The feedback gains follow from a closed-loop bandwidth ``omega_c`` on the point mass:
``k_p = m_eff * omega_c`` and ``k_i = k_p * omega_c / 4`` (the PI zero a quarter of the
crossover below it), which keeps the phase margin large against the few tens of
milliseconds of driveline and tyre lag.

Hot path: the control law is a kernel (:func:`driver_command`, compiled by
``mjroll.compiled``) with a cursor into the trace table (time only moves forward); the
multibody loop runs it inside its compiled step.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mjroll import compiled as _c
from mjroll.compiled import kernel
from mjroll.errors import InputError
from mjroll.road.lookup import road_query, route_frame

G_MPS2 = 9.81

DRIVEN_AXLES = ("front", "rear", "all")


@dataclass(frozen=True)
class DriverParams:
    """Driver settings (SI). See the module docstring for the control law.

    Parameters
    ----------
    mass_kg : vehicle mass (chassis and unsprung), kg.
    wheel_radius_m : rolling radius used to turn force into torque, m.
    wheel_inertia_kgm2 : spin inertia of ONE wheel, kg m^2 (all four are counted).
    rrc : rolling resistance coefficient used in the feedforward (estimate), -.
    drag_coeff_Ns2pm2 : rho * cd * A / 2, N s^2/m^2 (0 when drag is off).
    bandwidth_radps : closed-loop bandwidth omega_c of the speed loop, rad/s.
    preview_s : how far ahead the feedforward reads the trace's acceleration, s.
    driven : "front", "rear" or "all".
    brake_front_share : share of the brake torque at the front axle, 0..1.
    hold_brake_Nm : total brake torque while the trace stands still, N m.
    max_drive_Nm : limit of the total drive torque, N m.
    max_brake_Nm : limit of the total brake torque, N m.
    """

    mass_kg: float
    wheel_radius_m: float
    wheel_inertia_kgm2: float = 1.2
    rrc: float = 0.009
    drag_coeff_Ns2pm2: float = 0.0
    bandwidth_radps: float = 4.0
    preview_s: float = 0.0
    driven: str = "front"
    brake_front_share: float = 0.65
    hold_brake_Nm: float = 2000.0
    max_drive_Nm: float = 8000.0
    max_brake_Nm: float = 12000.0

    def __post_init__(self):
        for name in ("mass_kg", "wheel_radius_m", "bandwidth_radps"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(f"must be a positive number, got {value!r}", source=name)
        for name in ("wheel_inertia_kgm2", "rrc", "drag_coeff_Ns2pm2", "preview_s",
                     "hold_brake_Nm", "max_drive_Nm", "max_brake_Nm"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise InputError(f"must be a non-negative number, got {value!r}", source=name)
        if self.driven not in DRIVEN_AXLES:
            raise InputError(f"must be one of {', '.join(DRIVEN_AXLES)}, got {self.driven!r}",
                             source="driven")
        if not 0.0 <= self.brake_front_share <= 1.0:
            raise InputError(f"must be within 0..1, got {self.brake_front_share!r}",
                             source="brake_front_share")

    @property
    def effective_mass_kg(self) -> float:
        return self.mass_kg + 4.0 * self.wheel_inertia_kgm2 / self.wheel_radius_m ** 2

    def drive_shares(self) -> tuple[float, float, float, float]:
        """Share of the drive torque at FL, FR, RL, RR."""
        if self.driven == "front":
            return (0.5, 0.5, 0.0, 0.0)
        if self.driven == "rear":
            return (0.0, 0.0, 0.5, 0.5)
        return (0.25, 0.25, 0.25, 0.25)

    def brake_shares(self) -> tuple[float, float, float, float]:
        """Share of the brake torque at FL, FR, RL, RR."""
        f = 0.5 * self.brake_front_share
        r = 0.5 * (1.0 - self.brake_front_share)
        return (f, f, r, r)


class Trace:
    """A piecewise-linear speed trace read with plain floats and a forward-moving cursor.

    ``speed(t)`` interpolates linearly; ``accel(t)`` is the slope of the segment that holds
    ``t`` (so it jumps at the samples, as the trace's own acceleration does). Before the
    first sample and after the last, the end values are held (acceleration zero).
    """

    def __init__(self, time_s, speed_mps):
        t = [float(x) for x in time_s]
        v = [float(x) for x in speed_mps]
        if len(t) < 2 or len(t) != len(v):
            raise InputError("a trace needs at least two (time, speed) samples", source="cycle")
        for i in range(1, len(t)):
            if not t[i] > t[i - 1]:
                raise InputError("time must increase", source="cycle", where=f"sample {i}")
        self._t = t
        self._v = v
        self._slope = [(v[i + 1] - v[i]) / (t[i + 1] - t[i]) for i in range(len(t) - 1)]
        self._i = 0
        self.t_end_s = t[-1]
        self.t_start_s = t[0]

    def _seek(self, t: float) -> int:
        i = self._i
        tt = self._t
        n = len(tt) - 2
        if t < tt[i]:
            i = max(0, bisect.bisect_right(tt, t) - 1)
        else:
            while i < n and t >= tt[i + 1]:
                i += 1
        self._i = i
        return i

    def speed(self, t: float) -> float:
        tt = self._t
        if t <= tt[0]:
            return self._v[0]
        if t >= tt[-1]:
            return self._v[-1]
        i = self._seek(t)
        return self._v[i] + self._slope[i] * (t - tt[i])

    def accel(self, t: float) -> float:
        tt = self._t
        if t < tt[0] or t >= tt[-1]:
            return 0.0
        return self._slope[self._seek(t)]

    def standing(self, t: float) -> bool:
        """True while the trace stands still at ``t`` (zero speed, not about to move off)."""
        tt = self._t
        if t >= tt[-1]:
            return self._v[-1] == 0.0
        if t < tt[0]:
            return self._v[0] == 0.0
        i = self._seek(t)
        return self._v[i] == 0.0 and self._v[i + 1] == 0.0


FVec = IVec = np.ndarray   # annotations of DriverArrays: float64 (n,), int64 (n,)


class DriverArrays(NamedTuple):
    """The driver's trace, settings and state as named arrays: what :func:`driver_command`
    reads (from Python through :class:`Driver`, or inside the multibody loop's kernels)."""

    t: FVec              # trace sample times, s
    v: FVec              # trace speeds, m/s
    slope: FVec          # trace acceleration of each segment, m/s^2
    cursor: IVec         # (1,) segment of the last read (time only moves forward)
    ahead: IVec          # (1,) the look-ahead's segment
    m_eff: float
    f_roll: float
    cd: float
    R: float
    kp: float
    ki: float
    preview: float
    hold_brake: float
    max_drive: float
    max_brake: float
    int_max: float
    integral: FVec       # (1,) integrator state, N
    last_target: FVec    # (1,) target speed of the last command, m/s
    holding: IVec        # (1,) 1 while the driver holds the car at a standstill
    mg: float            # the car's weight, N (the grade's feedforward)
    f_extra: FVec        # (1,) a feedforward force of the road the loop sets (the grade), N


@kernel
def trace_segment(t_arr, cur, t):
    """The segment of ``t`` (``t_arr[i] <= t < t_arr[i + 1]``, clamped to the last one),
    moving the cursor ``cur`` forward (or searching when ``t`` went back)."""
    i = cur[0]
    n = len(t_arr) - 2
    if t < t_arr[i]:
        lo = 0
        hi = len(t_arr)
        while lo < hi:          # bisect_right
            mid = (lo + hi) // 2
            if t < t_arr[mid]:
                hi = mid
            else:
                lo = mid + 1
        i = lo - 1 if lo > 0 else 0
    else:
        while i < n and t >= t_arr[i + 1]:
            i += 1
    cur[0] = i
    return i


@kernel
def trace_speed(t_arr, v, slope, cur, t):
    """The trace's speed at ``t`` (linear between the samples, the end values held)."""
    if t <= t_arr[0]:
        return v[0]
    if t >= t_arr[len(t_arr) - 1]:
        return v[len(v) - 1]
    i = trace_segment(t_arr, cur, t)
    return v[i] + slope[i] * (t - t_arr[i])


@kernel
def driver_command(D, t_s, v_mps, dt_s):
    """Total drive torque (>= 0) and total brake torque (>= 0), N m, at time ``t_s`` for the
    car at ``v_mps`` (the control law of the module docstring); updates the state."""
    tt = D.t
    last = len(tt) - 1
    if t_s >= tt[last]:
        v_ref = D.v[last]
        a_trace = 0.0
        standing = D.v[last] == 0.0
    elif t_s < tt[0]:
        v_ref = D.v[0]
        a_trace = 0.0
        standing = D.v[0] == 0.0
    else:
        i = trace_segment(tt, D.cursor, t_s)
        v_ref = D.v[0] if t_s == tt[0] else D.v[i] + D.slope[i] * (t_s - tt[i])
        a_trace = D.slope[i]
        standing = D.v[i] == 0.0 and D.v[i + 1] == 0.0
    D.last_target[0] = v_ref
    if standing and v_mps < 0.5:
        D.integral[0] = 0.0
        D.holding[0] = 1
        return 0.0, D.hold_brake
    D.holding[0] = 0
    err = v_ref - v_mps
    # feedforward acceleration: the trace's mean slope over [t, t + 2 t_p], so that a step
    # in the trace's acceleration is met with a ramp centred t_p ahead (the plant lag)
    # instead of a jump
    if D.preview > 0.0:
        ahead = trace_speed(tt, D.v, D.slope, D.ahead, t_s + 2.0 * D.preview)
        a_ff = (ahead - v_ref) / (2.0 * D.preview)
    else:
        a_ff = a_trace
    f = D.m_eff * a_ff + D.f_roll + D.cd * v_ref * v_ref + D.kp * err + D.f_extra[0]
    integ = D.integral[0] + D.ki * err * dt_s
    if integ > D.int_max:
        integ = D.int_max
    elif integ < -D.int_max:
        integ = -D.int_max
    D.integral[0] = integ
    torque = (f + integ) * D.R
    if torque >= 0.0:
        if torque > D.max_drive:
            torque = D.max_drive
        return torque, 0.0
    brake = -torque
    if brake > D.max_brake:
        brake = D.max_brake
    return 0.0, brake


#: the :class:`DriverArrays` of a binding (compiled code: a Bound, mjroll.compiled.reader)
driver_from_binding = _c.reader(DriverArrays)


@kernel(entry=True)
def _command_at(addr, t_s, v_mps, dt_s):
    return driver_command(driver_from_binding(_c.binding_at(addr)), t_s, v_mps, dt_s)


class Driver:
    """Speed-trace follower. ``command(t_s, v_mps, dt_s)`` returns total (drive, brake) torque.

    ``cycle`` is anything with ``time_s`` and ``speed_mps`` arrays (a
    :class:`mjroll.cycles.Cycle`) or a :class:`Trace`. The control law is the kernel
    :func:`driver_command` (one source: called from here, and from the multibody loop's
    compiled step, which runs this driver without Python); its state is :attr:`arrays`.
    """

    def __init__(self, cycle, params: DriverParams):
        self.params = params
        self.trace = cycle if isinstance(cycle, Trace) else Trace(cycle.time_s, cycle.speed_mps)
        p = params
        tr = self.trace
        m_eff = p.effective_mass_kg
        kp = m_eff * p.bandwidth_radps
        self.arrays = DriverArrays(
            t=np.array(tr._t), v=np.array(tr._v), slope=np.array(tr._slope),
            cursor=np.zeros(1, dtype=np.int64), ahead=np.zeros(1, dtype=np.int64),
            m_eff=m_eff, f_roll=p.rrc * p.mass_kg * G_MPS2, cd=float(p.drag_coeff_Ns2pm2),
            R=float(p.wheel_radius_m), kp=kp, ki=kp * p.bandwidth_radps / 4.0,
            preview=float(p.preview_s), hold_brake=float(p.hold_brake_Nm),
            max_drive=float(p.max_drive_Nm), max_brake=float(p.max_brake_Nm),
            # anti-windup: the integrator never asks for more than this force
            int_max=0.3 * p.mass_kg * G_MPS2,
            integral=np.zeros(1), last_target=np.zeros(1), holding=np.zeros(1, dtype=np.int64),
            mg=p.mass_kg * G_MPS2, f_extra=np.zeros(1))
        if _c.INTERPRETED:
            self._views = _c.as_views(self.arrays)
        else:
            self.binding = _c.bind(self.arrays)
            self._addr = int(self.binding.ctypes.data)

    @property
    def last_target_mps(self) -> float:
        return float(self.arrays.last_target[0])

    @property
    def holding(self) -> bool:
        """True while the driver holds the car at a standstill."""
        return bool(self.arrays.holding[0])

    def reset(self) -> None:
        self.arrays.integral[0] = 0.0

    def target_speed(self, t_s: float) -> float:
        return self.trace.speed(t_s)

    def command(self, t_s: float, v_mps: float, dt_s: float) -> tuple[float, float]:
        """Total drive torque (>= 0) and total brake torque (>= 0), N m, at time ``t_s``."""
        if _c.INTERPRETED:
            return driver_command(self._views, float(t_s), float(v_mps), float(dt_s))
        return _command_at(self._addr, float(t_s), float(v_mps), float(dt_s))


@dataclass(frozen=True)
class LateralParams:
    """Settings of the lateral (steering) controller (SI). See :class:`LateralController`.

    wheelbase_m : L of the bicycle model behind the steering law, m.
    steering_ratio : steering-wheel angle over mean road-wheel angle, -.
    lookahead_s, lookahead_min_m : look-ahead distance ``L_d = max(L_min, v t_la)``.
    integral_radps_per_m : road-wheel steer rate per metre of lateral error [rad/(m s)]
        that removes a steady offset (a pulling car); 0 = pure pursuit alone.
    max_steering_wheel_rad : the steering wheel's stop (lock), rad.
    max_steering_rate_radps : the fastest the driver turns the wheel, rad/s (360 deg/s: a
        brisk but ordinary hand; it also keeps the rack's spring from being struck).
    min_speed_mps : below this speed the driver holds the steering wheel still.
    """

    wheelbase_m: float
    steering_ratio: float = 16.0
    lookahead_s: float = 1.0
    lookahead_min_m: float = 5.0
    integral_radps_per_m: float = 0.002
    max_steering_wheel_rad: float = 8.0
    max_steering_rate_radps: float = 2.0 * math.pi
    min_speed_mps: float = 0.5

    def __post_init__(self):
        for name in ("wheelbase_m", "steering_ratio", "lookahead_s", "lookahead_min_m",
                     "max_steering_wheel_rad", "max_steering_rate_radps", "min_speed_mps"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(f"must be a positive number, got {value!r}", source=name)
        v = self.integral_radps_per_m
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise InputError(f"must be a non-negative number, got {v!r}",
                             source="integral_radps_per_m")


class SteerArrays(NamedTuple):
    """A steering controller's settings and state as named arrays: what
    :func:`steering_law` and :func:`steering_start` read (from Python through
    :class:`LateralController` and :class:`PathFollower`, or inside a vehicle's compiled
    step: one source)."""

    kind: int              # 0: keep a line (LateralController), 1: a route (PathFollower)
    wheelbase: float       # L of the bicycle model, m
    ratio: float           # steering ratio, -
    la_s: float            # look-ahead time, s
    la_min: float          # shortest look-ahead, m
    ki: float              # integral gain, rad/(m s)
    lim: float             # the steering wheel's lock, rad
    rate: float            # the hand's fastest rate, rad/s
    vmin: float            # below this speed the wheel is held, m/s
    int_max: float         # the integral's clamp, rad of road-wheel steer
    rear_axle: float       # the rear axle behind the chassis origin (path follower), m
    kus: float             # the understeer feedforward, rad/(m/s^2) (path follower)
    line: FVec             # (4,) the line to keep: x0, y0, cos, sin of its heading
    integral: FVec         # (1,) the integral term, rad of road-wheel steer
    angle: FVec            # (1,) the steering-wheel angle of the last update, rad
    lat_err: FVec          # (1,) the last update's lateral error (+ left), m
    head_err: FVec         # (1,) the last update's heading error, rad (path follower)
    route_s: FVec          # (1,) the rear axle's route distance (path follower), m


def steer_arrays(params, kind: int = 0, rear_axle_m: float = 0.0,
                 kus: float = 0.0) -> SteerArrays:
    """The :class:`SteerArrays` of :class:`LateralParams` ``params`` (and a path follower's
    rear axle and understeer gradient), in their initial state."""
    one = lambda: np.zeros(1)  # noqa: E731
    return SteerArrays(
        kind=int(kind), wheelbase=float(params.wheelbase_m), ratio=float(params.steering_ratio),
        la_s=float(params.lookahead_s), la_min=float(params.lookahead_min_m),
        ki=float(params.integral_radps_per_m), lim=float(params.max_steering_wheel_rad),
        rate=float(params.max_steering_rate_radps), vmin=float(params.min_speed_mps),
        int_max=0.02, rear_axle=float(rear_axle_m), kus=float(kus),
        line=np.array([0.0, 0.0, 1.0, 0.0]), integral=one(), angle=one(), lat_err=one(),
        head_err=one(), route_s=one())


#: the :class:`SteerArrays` of a binding (compiled code: a Bound, mjroll.compiled.reader)
steer_from_binding = _c.reader(SteerArrays)


def steering_start(S, G, E, x_m, y_m, heading_rad):
    """Start a steering law (:func:`steering_law`) from the car's pose: the line to keep
    through ``(x, y)`` along ``heading``; a path follower finds its rear axle on the route
    of the tables ``G``, ``E`` (:class:`mjroll.road.lookup.RoadLookup`; the hint its last
    distance) and resets its state."""
    if S.kind == 0:
        S.line[0] = x_m
        S.line[1] = y_m
        S.line[2] = math.cos(heading_rad)
        S.line[3] = math.sin(heading_rad)
        return
    lr = S.rear_axle
    xr = x_m - lr * math.cos(heading_rad)
    yr = y_m - lr * math.sin(heading_rad)
    s = S.route_s[0]
    for _ in range(3):
        s = road_query(G, E, xr, yr, s)[4]
    S.integral[0] = 0.0
    S.angle[0] = 0.0
    S.route_s[0] = s
    S.lat_err[0] = 0.0
    S.head_err[0] = 0.0


def steering_law(S, G, E, x_m, y_m, hx, hy, v_mps, dt_s):
    """The steering-wheel angle [rad] for the car at ``(x, y)`` with the heading ``(hx,
    hy)`` (world frame; unit for the line keeper) and speed ``v``; updates the state.

    ``S.kind`` 0: :class:`LateralController`'s law (the line of ``S.line``); 1:
    :class:`PathFollower`'s (the route of the tables ``G``, ``E``). The demand
    ``i_s delta`` is limited to the lock and to the hand's rate from the last angle
    (``max``/``min`` as Python computes them: the first of equals)."""
    if S.kind == 0:
        cx = S.line[2]
        cy = S.line[3]
        dx = x_m - S.line[0]
        dy = y_m - S.line[1]
        e = -cy * dx + cx * dy           # lateral offset, + left of the line
        psi = math.atan2(cx * hy - cy * hx, cx * hx + cy * hy)
        S.lat_err[0] = e
        if v_mps < S.vmin:
            return S.angle[0]
        ld = v_mps * S.la_s
        ld = ld if ld > S.la_min else S.la_min
        alpha = math.atan2(-e, ld) - psi
        delta = math.atan(S.wheelbase * 2.0 * math.sin(alpha) / ld)
        integ = S.integral[0] - S.ki * e * dt_s
        integ = integ if integ < S.int_max else S.int_max
        S.integral[0] = integ if integ > -S.int_max else -S.int_max
        sw = S.ratio * (delta + S.integral[0])
    else:
        # not math.hypot: CPython's is its own correctly rounded algorithm, numba's the C
        # library's, and the two differ in the last bit (a compiled vehicle step runs this)
        hn = math.sqrt(hx * hx + hy * hy)
        cx = hx / hn
        cy = hy / hn
        xr = x_m - S.rear_axle * cx
        yr = y_m - S.rear_axle * cy
        q = road_query(G, E, xr, yr, S.route_s[0])
        s = q[4]
        e = q[5]
        S.route_s[0] = s
        th = route_frame(G, s)[2]
        psi = math.atan2(cx * math.sin(th) - cy * math.cos(th),
                         cx * math.cos(th) + cy * math.sin(th))
        S.lat_err[0] = e
        S.head_err[0] = -psi
        if v_mps < S.vmin:
            return S.angle[0]
        ld = v_mps * S.la_s
        ld = ld if ld > S.la_min else S.la_min
        g = route_frame(G, s + ld)
        dx = g[0] - xr
        dy = g[1] - yr
        a = dx * cx + dy * cy
        b = dy * cx - dx * cy
        kappa = 2.0 * b / (a * a + b * b)
        integ = S.integral[0] - S.ki * e * dt_s
        integ = integ if integ < S.int_max else S.int_max
        S.integral[0] = integ if integ > -S.int_max else -S.int_max
        delta = (math.atan(S.wheelbase * kappa)
                 + S.kus * v_mps * v_mps * kappa + S.integral[0])
        sw = S.ratio * delta
    lim = S.lim
    sw = sw if sw < lim else lim
    sw = sw if sw > -lim else -lim
    step = S.rate * dt_s
    last = S.angle[0]
    hi = last + step
    sw = sw if sw < hi else hi
    lo = last - step
    sw = sw if sw > lo else lo
    S.angle[0] = sw
    return sw


class LateralController:
    """Keeps the car on a straight line: pure pursuit (Coulter, *Implementation of the Pure
    Pursuit Path Tracking Algorithm*, CMU-RI-TR-92-01, 1992) with a small integral term.

    The line passes through ``(x0, y0)`` with heading ``psi0`` (the car's pose when the
    cycle starts). With ``e`` the car's lateral offset from the line (+ to its left) and
    ``psi`` its heading error, the goal point ``L_d`` ahead on the line is seen at the angle
    ``alpha = atan2(-e, L_d) - psi`` from the car's heading; the circle through it has the
    curvature ``kappa = 2 sin(alpha) / L_d`` and the bicycle model steers
    ``delta = atan(L kappa)``. The integral ``-k_i int(e) dt`` (clamped) removes a steady
    offset. The steering-wheel angle is ``i_s delta``, + counter-clockwise (steer left),
    limited to the wheel's lock and turned at most at ``max_steering_rate_radps``.
    ``command`` uses plain floats (it runs at the control rate); the law is
    :func:`steering_law` on :attr:`arrays` (a compiled vehicle step runs the same).
    """

    def __init__(self, params: LateralParams, x0_m: float = 0.0, y0_m: float = 0.0,
                 heading_rad: float = 0.0):
        self.params = params
        self.arrays = steer_arrays(params, kind=0)
        self._views = _c.as_views(self.arrays)
        self.set_line(x0_m, y0_m, heading_rad)

    angle_rad = property(lambda self: float(self.arrays.angle[0]))
    lateral_error_m = property(lambda self: float(self.arrays.lat_err[0]))

    def set_line(self, x0_m: float, y0_m: float, heading_rad: float) -> None:
        steering_start(self._views, None, None, float(x0_m), float(y0_m), heading_rad)

    def start(self, x_m: float, y_m: float, heading_rad: float) -> None:
        """The line to keep: through the car's pose when the cycle starts."""
        self.set_line(x_m, y_m, heading_rad)

    def command(self, x_m: float, y_m: float, hx: float, hy: float, v_mps: float,
                dt_s: float) -> float:
        """Steering-wheel angle [rad] for the car at ``(x, y)`` with the unit heading
        ``(hx, hy)`` (world frame) and speed ``v``."""
        return steering_law(self._views, None, None, x_m, y_m, hx, hy, v_mps, dt_s)


@dataclass(frozen=True)
class PathParams:
    """Settings of the path follower (SI), :class:`PathFollower`.

    lateral : the :class:`LateralParams` (wheelbase, steering ratio, look-ahead, integral
        gain, the steering wheel's lock and rate, the standstill speed).
    rear_axle_m : distance of the rear axle behind the chassis origin (the reference point
        of pure pursuit), m.
    understeer_gradient_rad_per_mps2 : the driver's knowledge of the car: the extra road-wheel
        steer per unit lateral acceleration, rad/(m/s^2) (0: pure pursuit and the integral
        alone find it).
    """

    lateral: LateralParams
    rear_axle_m: float
    understeer_gradient_rad_per_mps2: float = 0.0

    def __post_init__(self):
        for name in ("rear_axle_m", "understeer_gradient_rad_per_mps2"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise InputError(f"must be a non-negative number, got {v!r}", source=name)


class PathFollower:
    """Follows a route's centre line: pure pursuit with preview on the path, understeer
    feedforward and an integral of the lateral error.

    ``road`` is a :class:`mjroll.road.lookup.RoadLookup` (its tables). Every update (the
    steering rate), with the rear axle's centre ``r`` (``rear_axle_m`` behind the chassis
    origin along its heading ``h``):

    * ``(s_r, e) = project(r)``: its route distance and lateral offset (+ left); the
      heading error ``psi = atan2(h) - theta(s_r)``;
    * the goal ``g`` on the centre line ``L_d = max(L_min, v t_la)`` ahead of ``s_r``
      (the preview), seen from ``r`` at ``(a, b)`` in the car's frame; pure pursuit's
      circle through it, tangent to the heading, has the curvature ``kappa = 2 b / (a^2 +
      b^2)`` (Coulter 1992; on a circle with the car on it, exactly the circle's);
    * road-wheel steer ``delta = atan(L kappa) + K_us v^2 kappa - k_i int(e) dt``: the
      bicycle model's kinematic steer, the understeer the car needs at the lateral
      acceleration ``v^2 kappa`` (``understeer_gradient_rad_per_mps2``), and the integral
      that removes what is left (clamped);
    * the steering-wheel angle ``i_s delta``, limited to the lock and the hand's rate, as
      :class:`LateralController`.

    ``lateral_error_m``, ``heading_error_rad`` and ``route_s_m`` hold the last update's
    figures. The law is :func:`steering_law` on :attr:`arrays` (plain floats from Python,
    interpreted :func:`road_query` on the lookup's list tables, a few microseconds; a
    compiled vehicle step runs the same on the tables' arrays).
    """

    def __init__(self, params: PathParams, road):
        self.params = params
        self.road = road
        self.arrays = steer_arrays(params.lateral, kind=1, rear_axle_m=params.rear_axle_m,
                                   kus=params.understeer_gradient_rad_per_mps2)
        self._views = _c.as_views(self.arrays)
        self.reset()

    angle_rad = property(lambda self: float(self.arrays.angle[0]))
    lateral_error_m = property(lambda self: float(self.arrays.lat_err[0]))
    heading_error_rad = property(lambda self: float(self.arrays.head_err[0]))
    route_s_m = property(lambda self: float(self.arrays.route_s[0]))

    def reset(self, s_m: float = 0.0) -> None:
        a = self.arrays
        a.integral[0] = a.angle[0] = a.lat_err[0] = a.head_err[0] = 0.0
        a.route_s[0] = float(s_m)

    def start(self, x_m: float, y_m: float, heading_rad: float) -> None:
        """Find the car on the route (the projection's hint: its last distance)."""
        steering_start(self._views, self.road.G, self.road.E, x_m, y_m, heading_rad)

    def steady_angle(self, v_mps: float) -> float:
        """The steering-wheel angle [rad] of steady cornering at ``v_mps`` on the route's
        curve at the car (its last route distance): ``i_s (atan(L kappa) + K_us v^2
        kappa)``, within the lock (a car that starts rolling in a curve)."""
        p = self.params
        lp = p.lateral
        kappa = float(self.road.frame(self.route_s_m)[3])
        delta = (math.atan(lp.wheelbase_m * kappa)
                 + p.understeer_gradient_rad_per_mps2 * v_mps * v_mps * kappa)
        lim = lp.max_steering_wheel_rad
        return max(-lim, min(lim, lp.steering_ratio * delta))

    def command(self, x_m: float, y_m: float, hx: float, hy: float, v_mps: float,
                dt_s: float) -> float:
        """Steering-wheel angle [rad] for the car at ``(x, y)`` with the heading ``(hx, hy)``
        (world frame, not necessarily unit) and speed ``v``."""
        return steering_law(self._views, self.road.G, self.road.E, x_m, y_m, hx, hy, v_mps,
                            dt_s)


def tracking_stats(time_s, speed_mps, target_mps) -> dict:
    """Speed-tracking figures: max |v - v_target| and RMS, both in km/h (human units)."""
    n = len(time_s)
    if n == 0:
        return {"tracking_max_abs_kmh": 0.0, "tracking_rms_kmh": 0.0}
    sq = 0.0
    mx = 0.0
    for v, r in zip(speed_mps, target_mps):
        e = abs(float(v) - float(r))
        sq += e * e
        if e > mx:
            mx = e
    return {"tracking_max_abs_kmh": mx * 3.6, "tracking_rms_kmh": math.sqrt(sq / n) * 3.6}
