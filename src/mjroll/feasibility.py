"""Can the vehicle do what a run asks of it? Trace demands and model states against physics.

Two kinds of check, shared by every vehicle model (half-car, multibody, conventional) and by
the command line (``mjroll run``, ``mjroll cycles``):

1. Before a run, :func:`check_trace`: the speed trace's demand, segment by segment (the
   trace is piecewise linear, so its acceleration ``a`` is constant on each segment and the
   speed at its ends bounds everything in between), against

   - the tyres, quasi-static with the load transfer ``m a h / L`` (Gillespie 1992,
     *Fundamentals of Vehicle Dynamics*, ch. 2, "traction-limited acceleration" and
     ch. 3, "brake proportioning"): accelerating, the driven axle's longitudinal force
     ``m_c a + F_roll + F_drag`` at most ``mu`` times its load, e.g. front drive
     ``mu m (g l_r - a h) / L``; braking, each axle's share of the braking force (the
     vehicle's fixed brake balance) at most ``mu`` times its load, e.g. rear
     ``(1 - beta) (m |a| - F_roll - F_drag) <= mu m (g l_f - |a| h) / L``;
   - the powertrain: the tractive power ``F v`` with ``F = m_eff a + F_roll + F_drag`` at
     most ``driveline_efficiency * max_power_W``, and the wheel torque ``F r`` at most
     ``max_wheel_torque_Nm`` (``[powertrain]`` of the vehicle file).

   ``m_c = m + n_undriven I_w / r^2`` (the undriven wheels' spin inertia is accelerated
   through the contact), ``m_eff = m + 4 I_w / r^2``, ``F_roll = rrc m g``.

   On a road (``check_trace(..., road=route)``) the same statics on the road's grade
   ``gamma = atan(g)`` and cross slope ``phi = atan(b)`` in a curve of curvature ``kappa``
   (quasi-static, rigid body; Gillespie 1992 ch. 2 "Grade" and ch. 6 "Steady-state
   cornering"; Wong 2008 ch. 3): the weight's share along the road ``m g sin(gamma)`` adds to
   the force the tyres and the powertrain must give, ``F = m_c a + F_roll + F_drag +
   m g sin(gamma)``, and shifts load between the axles as an acceleration does; the normal
   load ``N = m (g cos(gamma) cos(phi) - a_y sin(phi))`` replaces ``m g`` (``a_y = v^2
   kappa``), and each axle's side force ``F_y = m (a_y cos(phi) + g cos(gamma) sin(phi))
   l_other / L`` (the bank's lateral component of the weight included) takes its share of
   the friction circle::

       N_f = (N l_r - m (a + g sin(gamma)) h) / L,   N_r = (N l_f + m (a + g sin(gamma)) h) / L
       traction: F <= sqrt((mu N_driven)^2 - F_y,driven^2)
       braking:  beta F_b <= sqrt((mu N_f)^2 - F_y,f^2), (1 - beta) F_b <= ... rear,
                 F_b = m d - F_roll - F_drag - m g sin(gamma)

   checked wherever the car moves and the force is positive (a climb at constant speed
   needs traction too), at every station of the route a trace segment covers and at both
   of the segment's end speeds (each demand is monotonic in the speed over a segment).
2. While a model runs, :func:`check_states`: a wheel load below zero (a wheel that lifts off
   in a model without lift-off, or off the road in one with it) and a pitch beyond
   :data:`MAX_PITCH_DEG`.

A violation stops the run with :class:`mjroll.errors.InfeasibleError` (exit status 3) naming
the simulated time and the physical cause in words, or, where the user allows it
(``--allow-infeasible``, option ``allow_infeasible``), the run goes on and the samples are
flagged (:meth:`Feasibility.flags_at`, the time-series column ``infeasible``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mjroll.errors import InfeasibleError

GRAVITY_MPS2 = 9.81  # as mjroll.vehicle (the paper's value)

#: Tyre-road friction used when the tyre model has none of its own: the EBM's default, dry
#: asphalt (mjroll.tyre.ebm.EBMParams.mu; Wong 2008, *Theory of Ground Vehicles*, 4th ed.,
#: Table 1.3 gives 0.8-0.9 peak for dry asphalt: 1.0 errs on the side of letting a trace
#: through, so what is refused is surely impossible).
DEFAULT_MU = 1.0
#: Rolling resistance coefficient of the road-load estimate when the tyre has none (the
#: ISO 28580 value of the shipped tyre, docs/ebm.md).
DEFAULT_RRC = 0.009
#: Largest pitch of the body a model may report [deg]. +-80 mm of wheel travel (the range
#: `mjroll kinematics` tabulates) over the 2.774 m wheelbase is about +-3.3 deg; steady 1 g
#: braking pitches the paper's half-car m g h / (2 k_f l_f^2 + 2 k_r l_r^2) = 3.1 deg; the
#: half-car's small-angle equations (sin x = x within 0.13 % at 5 deg) hold up to here.
MAX_PITCH_DEG = 5.0
# Demand within this fraction of a limit is not a violation (the trace's km/h rounding).
_REL_TOL = 1e-6

KINDS = ("traction", "braking", "power", "torque", "lift_off", "pitch")


@dataclass(frozen=True)
class Limits:
    """What the vehicle can do (SI). Accelerations are at standstill (the road load grows
    with speed and takes away from the traction limit)."""

    mu: float
    driven_axle: str
    brake_front_share: float
    accel_max_mps2: float            # traction limit at standstill
    decel_max_mps2: float            # braking limit (> 0) at standstill
    wheel_power_max_W: float
    engine_power_max_W: float
    driveline_efficiency: float
    wheel_torque_max_Nm: float
    wheel_radius_m: float

    def to_dict(self) -> dict:
        return {
            "mu": self.mu, "driven_axle": self.driven_axle,
            "traction_accel_max_mps2": self.accel_max_mps2,
            "brake_decel_max_mps2": self.decel_max_mps2,
            "wheel_power_max_W": self.wheel_power_max_W,
            "wheel_torque_max_Nm": self.wheel_torque_max_Nm,
        }


@dataclass
class Violation:
    """The first time a check fails, its kind (:data:`KINDS`), and the words for the user."""

    time_s: float
    kind: str
    message: str


@dataclass
class Feasibility:
    """The result of :func:`check_trace`: flags per trace segment, the first violation of
    each kind (in time order) and the limits used."""

    limits: Limits
    time_s: np.ndarray                          # the trace's samples (segment k: [t_k, t_k+1))
    segment_flags: dict[str, np.ndarray] = field(default_factory=dict)
    violations: list[Violation] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.violations

    def first(self) -> Violation | None:
        return min(self.violations, key=lambda v: v.time_s) if self.violations else None

    def flags_at(self, t_s) -> dict[str, np.ndarray]:
        """Per kind, whether each time of ``t_s`` lies in a flagged segment (right-continuous
        like :meth:`mjroll.cycles.Cycle.accel_at`; after the trace's end: not flagged)."""
        t = np.asarray(t_s, dtype=float)
        idx = np.searchsorted(self.time_s, t, side="right") - 1
        inside = (idx >= 0) & (idx < self.time_s.size - 1)
        k = np.clip(idx, 0, max(self.time_s.size - 2, 0))
        return {kind: inside & flags[k] for kind, flags in self.segment_flags.items()}

    def raise_if_infeasible(self) -> None:
        v = self.first()
        if v is not None:
            raise InfeasibleError(v.message + _HINT, time_s=v.time_s)


#: What the command line adds to an infeasible run's message (a command without the option
#: takes it out).
ALLOW_HINT = " (--allow-infeasible runs on and flags such samples)"
_HINT = ALLOW_HINT


def _g(x: float) -> str:
    """A number for a person: three significant digits, thousands written out."""
    return f"{x:,.0f}" if abs(x) >= 1000 else f"{x:.3g}"


def tyre_mu(tyre) -> float:
    """The friction coefficient of a tyre model: the EBM's ``mu``, a Magic Formula file's
    PDX1 x LMUX, else :data:`DEFAULT_MU`."""
    params = getattr(tyre, "params", None)
    mu = getattr(params, "mu", None)
    if mu is None:
        tir = getattr(tyre, "tir", None)
        if tir is not None and tir.has("PDX1"):
            mu = abs(tir.number("PDX1")) * tir.number("LMUX", default=1.0)
    return float(mu) if mu is not None else DEFAULT_MU


def tyre_rrc(tyre) -> float:
    try:
        rrc = float(getattr(tyre, "rrc_iso", DEFAULT_RRC))
    except Exception:  # noqa: BLE001 - an estimate for the road load only
        return DEFAULT_RRC
    return rrc if math.isfinite(rrc) and rrc >= 0 else DEFAULT_RRC


def vehicle_limits(vehicle, mu: float = DEFAULT_MU, rrc: float = DEFAULT_RRC) -> Limits:
    """The :class:`Limits` of ``vehicle`` (a :class:`mjroll.vehicle.Vehicle`) on a road of
    friction ``mu``."""
    pt = vehicle.powertrain
    road0 = rrc * vehicle.mass_kg * GRAVITY_MPS2
    return Limits(mu=mu, driven_axle=vehicle.driven_axle,
                  brake_front_share=vehicle.brake_front_share,
                  accel_max_mps2=float(_traction_accel(vehicle, mu, road0)),
                  decel_max_mps2=float(_braking_decel(vehicle, mu, road0)),
                  wheel_power_max_W=pt.driveline_efficiency * pt.max_power_W,
                  engine_power_max_W=pt.max_power_W,
                  driveline_efficiency=pt.driveline_efficiency,
                  wheel_torque_max_Nm=pt.max_wheel_torque_Nm,
                  wheel_radius_m=vehicle.tyre.unloaded_radius_m)


def _contact_mass_kg(vehicle) -> float:
    n_undriven = {"front": 2, "rear": 2, "all": 0}[vehicle.driven_axle]
    r = vehicle.tyre.unloaded_radius_m
    return vehicle.mass_kg + n_undriven * vehicle.wheel_spin_inertia_kgm2 / r**2


def _traction_accel(vehicle, mu: float, road_N):
    """Largest acceleration the driven axle's tyres transmit against the road load
    ``road_N`` (array or float): ``m_c a + road <= mu F_z,driven(a)``."""
    m, g, h, L = vehicle.mass_kg, GRAVITY_MPS2, vehicle.cg_height_m, vehicle.wheelbase_m
    mc = _contact_mass_kg(vehicle)
    if vehicle.driven_axle == "front":      # F_z = m (g l_r - a h) / L
        a = (mu * m * g * vehicle.lr_m / L - road_N) / (mc + mu * m * h / L)
    elif vehicle.driven_axle == "rear":     # F_z = m (g l_f + a h) / L
        a = (mu * m * g * vehicle.lf_m / L - road_N) / (mc - mu * m * h / L) \
            if mc > mu * m * h / L else np.inf
    else:
        a = (mu * m * g - road_N) / mc
    return a


def _braking_limits(vehicle, mu: float, road_N):
    """Largest deceleration (> 0) before the front and before the rear axle locks, with the
    fixed brake balance ``beta``: ``beta (m d - road) <= mu m (g l_r + d h) / L`` and
    ``(1 - beta) (m d - road) <= mu m (g l_f - d h) / L``. Returns ``(front, rear)``."""
    m, g, h, L = vehicle.mass_kg, GRAVITY_MPS2, vehicle.cg_height_m, vehicle.wheelbase_m
    b = vehicle.brake_front_share
    den_f = b * m - mu * m * h / L
    road_N = np.asarray(road_N, dtype=float)
    front = ((mu * m * g * vehicle.lr_m / L + b * road_N) / den_f if den_f > 0
             else np.full(road_N.shape, np.inf))
    rear = (mu * m * g * vehicle.lf_m / L + (1.0 - b) * road_N) / ((1.0 - b) * m
                                                                    + mu * m * h / L)
    return front, rear


def _braking_decel(vehicle, mu: float, road_N):
    return np.minimum(*_braking_limits(vehicle, mu, road_N))


def _axle_words(vehicle) -> str:
    return {"front": "the driven front axle", "rear": "the driven rear axle",
            "all": "the four driven wheels"}[vehicle.driven_axle]


def check_trace(cycle, vehicle, *, mu: float = DEFAULT_MU, rrc: float = DEFAULT_RRC,
                road=None) -> Feasibility:
    """Check every segment of ``cycle`` (anything with ``time_s`` and ``speed_mps``) against
    what ``vehicle`` can do on a road of friction ``mu`` (see the module docstring): flat
    and straight, or ``road`` (a :class:`mjroll.road.Route`, the trace mapped onto it by
    distance: its ``grade``, ``bank`` and ``curvature_1pm`` by station ``ds_m`` apart)."""
    t = np.asarray(cycle.time_s, dtype=float)
    v = np.asarray(cycle.speed_mps, dtype=float)
    lim = vehicle_limits(vehicle, mu, rrc)
    feas = Feasibility(limits=lim, time_s=t)
    if t.size < 2:
        return feas
    if road is not None:
        return _check_on_road(feas, t, v, vehicle, mu, rrc, road)
    a = np.diff(v) / np.diff(t)
    m, g = vehicle.mass_kg, GRAVITY_MPS2
    cd = (0.5 * vehicle.aero.air_density_kgpm3 * vehicle.aero.cda_m2
          if vehicle.aero.enabled else 0.0)
    r = vehicle.tyre.unloaded_radius_m
    m_eff = m + 4.0 * vehicle.wheel_spin_inertia_kgm2 / r**2
    v0, v1 = v[:-1], v[1:]
    # the road load at each end of a segment; the worse end decides
    ends = (("start", v0), ("end", v1))
    road = {e: rrc * m * g + cd * vv * vv for e, vv in ends}

    acc = a > 0
    a_lim = np.minimum(*(_traction_accel(vehicle, mu, road[e]) for e, _ in ends))
    trac = acc & (a > a_lim * (1 + _REL_TOL) + 1e-9)
    brk = a < 0
    d_lim = np.minimum(*(_braking_decel(vehicle, mu, road[e]) for e, _ in ends))
    braking = brk & (-a > d_lim * (1 + _REL_TOL) + 1e-9)
    force = {e: m_eff * a + road[e] for e, _ in ends}                 # tractive force, N
    power = np.maximum(force["start"] * v0, force["end"] * v1)        # W (F v is linear-ish)
    pw = power > lim.wheel_power_max_W * (1 + _REL_TOL)
    f_max = np.maximum(force["start"], force["end"])
    tq = f_max * r > lim.wheel_torque_max_Nm * (1 + _REL_TOL)
    feas.segment_flags = {"traction": trac, "braking": braking, "power": pw, "torque": tq}

    def first(mask):
        k = int(np.argmax(mask))
        return k, float(t[k])

    if trac.any():
        k, tk = first(trac)
        feas.violations.append(Violation(tk, "traction", (
            f"the trace demands {_g(a[k])} m/s2 of acceleration; the tyres of "
            f"{_axle_words(vehicle)} can give at most {_g(max(float(a_lim[k]), 0.0))} m/s2 "
            f"there (mu = {mu:.2f}, with the load transfer m a h / L)")))
    if braking.any():
        k, tk = first(braking)
        front, rear = _braking_limits(vehicle, mu, float(road["end"][k]))
        axle = "front" if front < rear else "rear"
        feas.violations.append(Violation(tk, "braking", (
            f"the trace demands {_g(-a[k])} m/s2 of deceleration; the tyres can give at "
            f"most {_g(float(d_lim[k]))} m/s2 (mu = {mu:.2f}, brake balance "
            f"{100 * vehicle.brake_front_share:.0f} % front: the {axle} wheels lock first)")))
    if pw.any():
        k, tk = first(pw)
        vk = max(v0[k], v1[k])
        feas.violations.append(Violation(tk, "power", (
            f"the trace demands {_g(power[k] / 1e3)} kW at the wheels ({_g(a[k])} m/s2 at "
            f"{vk * 3.6:.0f} km/h); the powertrain gives at most "
            f"{_g(lim.wheel_power_max_W / 1e3)} kW ({_g(lim.engine_power_max_W / 1e3)} kW x "
            f"{100 * lim.driveline_efficiency:.0f} % driveline efficiency, "
            "[powertrain] of the vehicle file)")))
    if tq.any():
        k, tk = first(tq)
        feas.violations.append(Violation(tk, "torque", (
            f"the trace demands {_g(f_max[k] * r)} N m at the driven wheels ({_g(a[k])} "
            f"m/s2); the powertrain gives at most {_g(lim.wheel_torque_max_Nm)} N m "
            "([powertrain] max_wheel_torque_Nm of the vehicle file)")))
    feas.violations.sort(key=lambda x: x.time_s)
    return feas


def _segment_stations(road, s_m, k0: int, k1: int):
    """The route's stations that trace segments ``k0 <= k < k1`` (``[s_k, s_k+1]``) cover,
    with the one before and the one after: the ``(segment, station)`` index of every pair."""
    n = road.grade.size
    ds = float(road.ds_m)
    i0 = np.clip(np.floor(s_m[k0:k1] / ds).astype(int), 0, n - 1)
    i1 = np.maximum(np.minimum(np.ceil(s_m[k0 + 1:k1 + 1] / ds).astype(int) + 1, n), i0 + 1)
    counts = i1 - i0
    starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
    seg = np.repeat(np.arange(counts.size), counts)
    return k0 + seg, i0[seg] + np.arange(seg.size) - starts[seg]


#: Trace segments evaluated at once on a road (their station pairs' arrays, about 200 bytes
#: a pair: a few tens of MB however long the route).
_ROAD_CHUNK = 20_000


def _road_pairs(c: dict, k0: int, k1: int) -> dict:
    """The statics of the module docstring for every (segment, station) pair of segments
    ``k0..k1-1`` at the segment's start speed, then at its end speed (``c``: the vehicle's
    and the trace's figures); each kind's flag per pair."""
    m, g, h, L, lf, lr, mu = (c[k] for k in ("m", "g", "h", "L", "lf", "lr", "mu"))
    v, road = c["v"], c["road"]
    seg, sta = _segment_stations(road, c["s"], k0, k1)
    seg2 = np.concatenate((seg, seg))
    sta2 = np.concatenate((sta, sta))
    ve = np.concatenate((v[:-1][seg], v[1:][seg]))
    a = c["a_seg"][seg2]
    gam = np.arctan(np.asarray(road.grade, dtype=float)[sta2])
    phi = np.arctan(np.asarray(road.bank, dtype=float)[sta2])
    kap = np.asarray(road.curvature_1pm, dtype=float)[sta2]
    road_N = c["rrc"] * m * g + c["cd"] * ve * ve
    ay = ve * ve * kap
    lat = np.abs(ay * np.cos(phi) + g * np.cos(gam) * np.sin(phi))
    n_load = m * (g * np.cos(gam) * np.cos(phi) - ay * np.sin(phi))
    slope = m * g * np.sin(gam)
    nf = (n_load * lr - m * (a + g * np.sin(gam)) * h) / L
    nr = (n_load * lf + m * (a + g * np.sin(gam)) * h) / L
    cf = np.sqrt(np.clip((mu * np.maximum(nf, 0.0)) ** 2 - (m * lat * lr / L) ** 2, 0.0, None))
    cr = np.sqrt(np.clip((mu * np.maximum(nr, 0.0)) ** 2 - (m * lat * lf / L) ** 2, 0.0, None))
    driven = c["driven"]
    cap = {"front": cf, "rear": cr, "all": cf + cr}[driven]
    load = {"front": nf, "rear": nr, "all": nf + nr}[driven]
    need = c["mc"] * a + road_N + slope
    moving = np.maximum(v[:-1], v[1:])[seg2] > 0.0
    beta = c["beta"]
    fb = m * (-a) - road_N - slope
    cap_f = cf / beta if beta > 0.0 else np.full(cf.shape, np.inf)
    cap_r = cr / (1.0 - beta) if beta < 1.0 else np.full(cr.shape, np.inf)
    cap_b = np.minimum(cap_f, cap_r)
    force = c["m_eff"] * a + road_N + slope
    power = force * ve
    flags = {"traction": moving & (need > 0.0) & (need > cap * (1 + _REL_TOL) + 1e-6),
             "braking": moving & (fb > 0.0) & (fb > cap_b * (1 + _REL_TOL) + 1e-6),
             "power": power > c["power_max"] * (1 + _REL_TOL),
             "torque": force * c["r"] > c["torque_max"] * (1 + _REL_TOL)}
    return {"seg": seg2, "flags": flags, "ve": ve, "a": a, "gam": gam, "phi": phi,
            "kap": kap, "cap": cap, "load": load, "need": need, "fb": fb, "cap_f": cap_f,
            "cap_r": cap_r, "cap_b": cap_b, "force": force, "power": power}


def _check_on_road(feas, t, v, vehicle, mu, rrc, road) -> Feasibility:
    """:func:`check_trace` on a route: the statics of the module docstring at every station
    a segment covers, at both of its end speeds; a segment fails where any of them does."""
    lim = feas.limits
    r = vehicle.tyre.unloaded_radius_m
    c = {"m": vehicle.mass_kg, "g": GRAVITY_MPS2, "h": vehicle.cg_height_m,
         "L": vehicle.wheelbase_m, "lf": vehicle.lf_m, "lr": vehicle.lr_m, "mu": mu,
         "rrc": rrc, "v": v, "road": road, "a_seg": np.diff(v) / np.diff(t),
         "s": np.concatenate(([0.0], np.cumsum(0.5 * (v[:-1] + v[1:]) * np.diff(t)))),
         "cd": (0.5 * vehicle.aero.air_density_kgpm3 * vehicle.aero.cda_m2
                if vehicle.aero.enabled else 0.0),
         "r": r, "mc": _contact_mass_kg(vehicle),
         "m_eff": vehicle.mass_kg + 4.0 * vehicle.wheel_spin_inertia_kgm2 / r**2,
         "beta": vehicle.brake_front_share, "driven": vehicle.driven_axle,
         "power_max": lim.wheel_power_max_W, "torque_max": lim.wheel_torque_max_Nm}
    nseg = t.size - 1
    feas.segment_flags = {k: np.zeros(nseg, dtype=bool) for k in KINDS[:4]}
    for k0 in range(0, nseg, _ROAD_CHUNK):
        q = _road_pairs(c, k0, min(k0 + _ROAD_CHUNK, nseg))
        for kind, f in q["flags"].items():
            np.logical_or.at(feas.segment_flags[kind], q["seg"], f)
    s = c["s"]
    mg = c["m"] * c["g"]
    beta = c["beta"]

    def worst(kind, margin):
        """The first flagged segment and, within it, the pair with the smallest margin:
        ``(k, j, pairs)`` (``pairs`` the figures of that segment's pairs)."""
        k = int(np.argmax(feas.segment_flags[kind]))
        q = _road_pairs(c, k, k + 1)
        m = margin(q)
        sel = np.flatnonzero(q["flags"][kind])
        return k, int(sel[np.argmin(m[sel])]), q

    def where(k, j, q):
        kap, phi, gam, ve = q["kap"], q["phi"], q["gam"], q["ve"]
        curve = f", radius {1.0 / abs(kap[j]):.0f} m" if abs(kap[j]) > 1e-4 else ""
        bank = f", cross slope {100 * math.tan(phi[j]):+.1f} %" if abs(phi[j]) > 5e-4 else ""
        return (f"at {ve[j] * 3.6:.1f} km/h, s = {s[k]:.1f}-{s[k + 1]:.1f} m of the road "
                f"(grade {100 * math.tan(gam[j]):+.1f} %{curve}{bank})")

    if feas.segment_flags["traction"].any():
        k, j, q = worst("traction", lambda q: q["cap"] - q["need"])
        feas.violations.append(Violation(float(t[k]), "traction", (
            f"traction: the trace demands {_g(q['a'][j])} m/s2 {where(k, j, q)}: "
            f"{q['need'][j] / mg:.2f} m g from {_axle_words(vehicle)}, whose tyres give at "
            f"most {max(float(q['cap'][j]), 0.0) / mg:.2f} m g there (mu = {mu:.2f} on its "
            f"load of {q['load'][j] / mg:.2f} m g, with the load transfer of the grade and the "
            "acceleration, less the curve's and the bank's side force)")))
    if feas.segment_flags["braking"].any():
        k, j, q = worst("braking", lambda q: q["cap_b"] - q["fb"])
        axle = "front" if q["cap_f"][j] < q["cap_r"][j] else "rear"
        feas.violations.append(Violation(float(t[k]), "braking", (
            f"braking: the trace demands {_g(-q['a'][j])} m/s2 of deceleration "
            f"{where(k, j, q)}: {q['fb'][j] / mg:.2f} m g of brake force; the tyres give at "
            f"most {q['cap_b'][j] / mg:.2f} m g with the brake balance {100 * beta:.0f} % "
            f"front (mu = {mu:.2f}: the {axle} wheels lock first)")))
    if feas.segment_flags["power"].any():
        k, j, q = worst("power", lambda q: -q["power"])
        feas.violations.append(Violation(float(t[k]), "power", (
            f"the trace demands {_g(q['power'][j] / 1e3)} kW at the wheels "
            f"({_g(q['a'][j])} m/s2 {where(k, j, q)}); the powertrain gives at most "
            f"{_g(lim.wheel_power_max_W / 1e3)} kW ({_g(lim.engine_power_max_W / 1e3)} kW x "
            f"{100 * lim.driveline_efficiency:.0f} % driveline efficiency, "
            "[powertrain] of the vehicle file)")))
    if feas.segment_flags["torque"].any():
        k, j, q = worst("torque", lambda q: -q["force"])
        feas.violations.append(Violation(float(t[k]), "torque", (
            f"the trace demands {_g(q['force'][j] * r)} N m at the driven wheels "
            f"({_g(q['a'][j])} m/s2 {where(k, j, q)}); the powertrain gives at most "
            f"{_g(lim.wheel_torque_max_Nm)} N m ([powertrain] max_wheel_torque_Nm of the "
            "vehicle file)")))
    feas.violations.sort(key=lambda x: x.time_s)
    return feas


@dataclass
class StateCheck:
    """Flags of :func:`check_states` per sample, by kind (``lift_off``, ``pitch``)."""

    flags: dict[str, np.ndarray]
    violations: list[Violation]


def check_states(time_s, wheel_loads_N: dict, pitch_rad, *, model: str,
                 allow: bool = False, lift_off_words: str | None = None) -> StateCheck:
    """Check a model's states at its samples: every wheel load >= 0 and |pitch| at most
    :data:`MAX_PITCH_DEG`. Unless ``allow``, the first violation raises
    :class:`InfeasibleError` naming the time, the wheel and the value.

    ``wheel_loads_N``: corner name (or ``"front"``/``"rear"`` for both wheels of an axle)
    -> load array of one wheel [N]; ``lift_off_words`` says
    what a negative load means in this model (default: it has no lift-off).
    """
    t = np.asarray(time_s, dtype=float)
    pitch = np.asarray(pitch_rad, dtype=float)
    lift = np.zeros(t.size, dtype=bool)
    worst = None   # (time index, corner, load)
    for corner, fz in wheel_loads_N.items():
        fz = np.asarray(fz, dtype=float)
        neg = fz < 0.0
        if neg.any():
            k = int(np.argmax(neg))
            if worst is None or k < worst[0]:
                worst = (k, corner, float(np.min(fz)))
            lift |= neg
    bound = math.radians(MAX_PITCH_DEG)
    over = np.abs(pitch) > bound
    violations = []
    if worst is not None:
        k, corner, fz_min = worst
        words = lift_off_words or f"the {model} model has no lift-off"
        who = f"the {corner} wheels lift" if corner in ("front", "rear") else \
            f"wheel {corner} lifts"
        violations.append(Violation(float(t[k]), "lift_off", (
            f"{who} off the road (the wheel load falls to {_g(fz_min / 1e3)} kN; "
            f"{words}, so its loads and losses are not a car's from here on)")))
    if over.any():
        k = int(np.argmax(over))
        peak = float(np.degrees(pitch[np.argmax(np.abs(pitch))]))
        violations.append(Violation(float(t[k]), "pitch", (
            f"the body pitches beyond {MAX_PITCH_DEG:g} deg (up to {_g(peak)} deg), more than "
            f"the suspension travel allows and beyond the {model} model's small-angle "
            "range")))
    violations.sort(key=lambda x: x.time_s)
    if violations and not allow:
        raise InfeasibleError(violations[0].message + _HINT, time_s=violations[0].time_s)
    return StateCheck({"lift_off": lift, "pitch": over}, violations)


def combine_flags(n: int, *flag_sets: dict[str, np.ndarray]) -> tuple[np.ndarray, dict]:
    """OR of flag dicts: ``(any-flag array, {kind: count})`` (kinds with no sample left out)."""
    total = np.zeros(n, dtype=bool)
    counts = {}
    for flags in flag_sets:
        for kind, arr in flags.items():
            arr = np.asarray(arr, dtype=bool)
            if arr.any():
                counts[kind] = counts.get(kind, 0) + int(arr.sum())
            total |= arr
    return total, counts
