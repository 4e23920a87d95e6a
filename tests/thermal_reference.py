"""The thermal model over a recorded grid as it was before it was optimised for issue 14's
speed budget (mjroll 6eecd3d, mjroll.tyre.thermal: ThermalSeries, integrate_modes,
interval_conductances, _integrate_chain): numpy on the grid, WheelThermal's own steps.
Kept unchanged as an independent check of mjroll.tyre.thermal.integrate_modes
(tests/test_thermal_reference.py: the same numbers to round-off)."""

from __future__ import annotations

import math

import numpy as np

from mjroll.tyre.thermal import (
    P_ATM_PA,
    TREAD_WIDTH_M,
    ThermalConditions,
    ThermalParams,
    WheelThermal,
    contact_half_length_m,
)


class ThermalSeries:
    """What :func:`integrate` returns. Per wheel (rows), over the input grid (arrays made on
    first use from the per-step results): ``scale`` (multiplier on the rolling part, held
    on each thermal step), ``temperature_factor``, ``pressure_factor``, ``tread_temp_K``,
    ``gas_temp_K``, ``wheel_temp_K``, ``pressure_Pa`` (linear between the steps),
    ``segment_scale`` (the multiplier of each grid segment); and per wheel ``loss_J`` (the
    thermal model's heat input = the loss), ``loss_rolling_base_J`` (the rolling part at
    s = 1), ``extra_temperature_J`` / ``extra_pressure_J`` (the loss beyond s = 1 by cause,
    a log split of s = f_T f_p), ``heat_stored_J``, ``heat_rejected_J``, ``heat_to_road_J``
    (None for a counterfactual integrated with ``full=False``).
    """

    def __init__(self, *, t, k, rows, s_k, ft_k, fp_k, tt, tw, pressure, ambient_K, r_t, r_w,
                 p_g0, p_slope, loss, base, extra_t, extra_p, stored=None, rejected=None,
                 to_road=None):
        self._t, self._k, self._rows = t, k, rows
        self._s_k, self._ft_k, self._fp_k = s_k, ft_k, fp_k
        self._tt, self._tw, self._p = tt, tw, pressure       # at the step boundaries
        self._amb, self._r = ambient_K, (r_t, r_w)
        self._p_slope, self._p_intercept = p_slope, np.full(len(tt), p_g0)
        self.loss_J, self.loss_rolling_base_J = loss[rows], base[rows]
        self.extra_temperature_J, self.extra_pressure_J = extra_t[rows], extra_p[rows]
        self.heat_stored_J = None if stored is None else stored[rows]
        self.heat_rejected_J = None if rejected is None else rejected[rows]
        self.heat_to_road_J = None if to_road is None else to_road[rows]
        self._cache: dict = {}

    def _held(self, name, x):
        if name not in self._cache:
            k = self._k
            self._cache[name] = x[:, np.concatenate([k, k[-1:]])][self._rows]
        return self._cache[name]

    def _linear(self, name, x):
        if name not in self._cache:
            t, k = self._t, self._k
            t_b = np.concatenate([t[np.flatnonzero(np.concatenate(([True], k[1:] != k[:-1])))],
                                  t[-1:]])
            self._cache[name] = np.stack([np.interp(t, t_b, row) for row in x])[self._rows]
        return self._cache[name]

    scale = property(lambda self: self._held("scale", self._s_k))
    temperature_factor = property(lambda self: self._held("ft", self._ft_k))
    pressure_factor = property(lambda self: self._held("fp", self._fp_k))
    tread_temp_K = property(lambda self: self._amb + self._linear("tt", self._tt))
    wheel_temp_K = property(lambda self: self._amb + self._linear("tw", self._tw))

    @property
    def gas_temp_K(self):
        r_t, r_w = self._r
        return self._amb + r_t * self._linear("tt", self._tt) + r_w * self._linear("tw", self._tw)

    @property
    def pressure_Pa(self):
        # linear in the gas temperature (constant volume): from the same interpolation
        r_t, r_w = self._r
        th_g = r_t * self._linear("tt", self._tt) + r_w * self._linear("tw", self._tw)
        return self._p_intercept[self._rows, None] + self._p_slope * th_g

    @property
    def segment_scale(self):
        if "seg" not in self._cache:
            self._cache["seg"] = self._s_k[:, self._k][self._rows]
        return self._cache["seg"]

    # the state at the end and the peak, without the grid (per wheel)
    def tread_temp_end_K(self):
        return self._amb + self._tt[self._rows, -1]

    def tread_temp_max_K(self):
        return self._amb + float(np.max(self._tt))

    def pressure_end_Pa(self):
        return self._p[self._rows, -1]


def thermal_intervals(time_s: np.ndarray, rate_hz: float) -> np.ndarray:
    """Index of the thermal interval of each grid segment [t_i, t_i+1] (floor of the start
    time in thermal periods, renumbered from 0 without gaps)."""
    t = np.asarray(time_s, float)
    k = np.floor((t[:-1] - t[0]) * rate_hz + 1e-9)
    return np.concatenate(([0], np.cumsum(k[1:] != k[:-1]))).astype(np.int64)


def integrate(time_s, p_rolling_W, p_other_W, speed_mps, fz_N, conditions: ThermalConditions,
              iso_heat_W: float, pressure_exponent: float,
              params: ThermalParams | None = None) -> ThermalSeries:
    """The thermal model over a recorded grid, with its feedback on the loss (one mode; see
    :func:`integrate_modes`, which takes several sets of conditions at once)."""
    return integrate_modes(time_s, p_rolling_W, p_other_W, speed_mps, fz_N, [conditions],
                           iso_heat_W, pressure_exponent, params)[0]


def integrate_modes(time_s, p_rolling_W, p_other_W, speed_mps, fz_N, conditions_list,
                    iso_heat_W: float, pressure_exponent: float,
                    params: ThermalParams | None = None, full=None) -> list[ThermalSeries]:
    """The thermal model over a recorded grid, with its feedback on the loss.

    Parameters
    ----------
    time_s : (N,) grid [s] (increasing); p_rolling_W : (n, N) the rolling part of each
        wheel's loss at s = 1 (F_rr V_x) [W]; p_other_W : (n, N) the rest (slip) [W];
    speed_mps, fz_N : (n, N) or (N,) speed [m/s] and load [N];
    conditions_list : resolved :class:`ThermalConditions` (modes cold or warm), one result
        each (they share the rate: the intervals and conductances are computed once);
    iso_heat_W, pressure_exponent : as for :class:`WheelThermal`;
    full : per conditions, whether the whole :class:`ThermalSeries` is wanted (default all);
        False gives only the loss, its split and ``segment_scale`` (a counterfactual).

    The grid's segments are grouped into thermal intervals of 1/rate_hz. On an interval the
    multiplier is held (the midpoint value of :class:`WheelThermal`), the interval's loss
    energy (trapezoids of s P_rolling + P_other on its segments) is the heat input of one
    trapezoidal step, and the conductances are their interval means (they enter the balance
    linearly, G theta, and are far from linear in V near standstill). So the loss the run
    reports and the heat the thermal masses receive are the same number. Wheels with the
    same inputs (an axle's two wheels driving straight) are integrated once.
    """
    rate = conditions_list[0].rate_hz
    if any(c.rate_hz != rate for c in conditions_list):
        raise ValueError("integrate_modes: the conditions must share one rate")
    t = np.asarray(time_s, float)
    n_all = np.asarray(p_rolling_W).shape[0]
    prr_all = np.asarray(p_rolling_W, float).reshape(n_all, -1)
    shape = prr_all.shape
    poth_all = np.broadcast_to(np.asarray(p_other_W, float), shape)
    v_all = np.broadcast_to(np.asarray(speed_mps, float), shape)
    fz_all = np.broadcast_to(np.asarray(fz_N, float), shape)
    # the distinct wheels (an axle's two wheels driving straight share their inputs)
    rows: list[int] = []
    pick: list[int] = []
    for i in range(n_all):
        for j, q in enumerate(pick):
            if all(np.array_equal(x[i], x[q]) for x in (prr_all, poth_all, v_all, fz_all)):
                rows.append(j)
                break
        else:
            rows.append(len(pick))
            pick.append(i)
    prr, poth, fz = (x[pick] for x in (prr_all, poth_all, fz_all))
    dt_seg = np.diff(t)
    e_rr = 0.5 * (prr[:, 1:] + prr[:, :-1]) * dt_seg          # (n, N-1)
    e_ot = 0.5 * (poth[:, 1:] + poth[:, :-1]) * dt_seg
    k = thermal_intervals(t, rate)
    starts_seg = np.flatnonzero(np.concatenate(([True], k[1:] != k[:-1])))
    dur = np.add.reduceat(dt_seg, starts_seg)
    k_grid = np.concatenate([k, k[-1:]])            # the interval of each grid sample

    def mean(x):                 # interval means of grid values (trapezoid)
        return np.add.reduceat(0.5 * (x[..., 1:] + x[..., :-1]) * dt_seg, starts_seg,
                               axis=-1) / dur

    E_rr = np.add.reduceat(e_rr, starts_seg, axis=1)
    E_ot = np.add.reduceat(e_ot, starts_seg, axis=1)
    prm = params or ThermalParams()
    # interval-mean conductances: the trapezoid of their grid values (they enter the balance
    # linearly, G theta; the means of V^q and sqrt(V) alone, put through the series
    # formulas, move an FTP-75 loss by 3e-4 at 0.25 Hz: launches from standstill)
    # formulas, move an FTP-75 loss by 3e-4 at 0.25 Hz: launches from standstill). Only the
    # series combination G_out needs the grid: the wheel's and the road's conductances are
    # linear in V^q and sqrt(V); the load enters through a(Fz)^(1/2) ~ Fz^(1/6), taken at
    # the interval's mean load (the load changes by a few per cent within an interval).
    sp = np.abs(np.asarray(speed_mps, float))
    sp = sp if sp.ndim == 1 else sp.reshape(n_all, -1)[pick]
    vq, vs = sp ** prm.convection_exponent, np.sqrt(sp)
    fz_k = mean(fz)
    g_tc, g_sc, _, _, _ = prm.fixed_conductances()
    h = prm.h0_W_per_m2K + prm.convection_beta * vq
    road_k = (4.0 * TREAD_WIDTH_M * prm.tread_net_fraction * prm.effusivity_pair
              * np.sqrt(contact_half_length_m(fz_k, prm) / (2.0 * math.pi)))   # (n, n_k)
    g_surf = h * prm.tread_area_m2 + road_k[:, k_grid] * vs
    g_sa = h * prm.side_area_m2
    g = interval_conductances(mean(vq), mean(vs), fz_k, prm)
    g["out"] = mean(g_tc * g_surf / (g_tc + g_surf) + g_sc * g_sa / (g_sc + g_sa))
    out = []
    full = [True] * len(conditions_list) if full is None else list(full)
    for conditions, want in zip(conditions_list, full):
        state = WheelThermal(1, conditions, iso_heat_W, pressure_exponent, prm)
        out.append(_integrate_chain(state, t, k, dur, E_rr, E_ot, e_rr, e_ot, g, rows, want))
    return out


def interval_conductances(vq_mean, vsqrt_mean, fz_mean, params: ThermalParams) -> dict:
    """The conductances of :func:`conductances` [W/K] from |V|^q, sqrt(|V|) and the load
    (arrays broadcast; given the speed's powers, the grid's pow and sqrt are taken once for
    all wheels): h = h0 + beta V^q; road 4 w f e* sqrt(a / 2 pi) sqrt(V)
    (:func:`road_contact_conductance`)."""
    g_tc, g_sc, _, _, wheel_ha = params.fixed_conductances()
    h = params.h0_W_per_m2K + params.convection_beta * np.asarray(vq_mean, float)
    a = contact_half_length_m(fz_mean, params)
    g_road = (4.0 * TREAD_WIDTH_M * params.tread_net_fraction * params.effusivity_pair
              * np.sqrt(a / (2.0 * math.pi)) * np.asarray(vsqrt_mean, float))
    g_ta = h * params.tread_area_m2
    g_surf = g_ta + g_road
    g_tread = g_tc * g_surf / (g_tc + g_surf)
    g_sa = h * params.side_area_m2
    return {"out": g_tread + g_sc * g_sa / (g_sc + g_sa), "wheel_air": h * wheel_ha,
            "tread": g_tread, "tread_air": g_ta, "road": g_road}


def _integrate_chain(state, t, k, dur, E_rr, E_ot, e_rr, e_ot, g, rows,
                     full: bool = True):
    """The trapezoidal steps of :class:`WheelThermal` on precomputed interval sums.

    ``full=False`` returns only what a counterfactual needs (``segment_scale``, ``loss_J``,
    the split by cause); the other fields are None.
    """
    prm = state.params
    n_w, n_k = E_rr.shape
    g = {name: np.broadcast_to(x, E_rr.shape) for name, x in g.items()}
    hh = 0.5 * state._fixed[2]
    kt, kw = state.c_t / dur, state.c_w / dur
    a11 = kt + 0.5 * g["out"] + hh
    a22 = kw + hh + 0.5 * g["wheel_air"]
    b11 = kt - 0.5 * g["out"] - hh
    b22 = kw - hh - 0.5 * g["wheel_air"]
    idet = 1.0 / (a11 * a22 - hh * hh)
    amb = state.ambient_K
    a_s = prm.rr_sensitivity_per_K
    lead = math.exp(-a_s * (amb - state.ref.tyre_temp_K))      # exp(-a (T_amb - T_ref))
    p_abs_per_K = state._p_abs_per_K
    r_t, r_w = state.r_t, state.r_w
    p_g0 = p_abs_per_K * amb - P_ATM_PA                          # gauge at th_g = 0
    p_ref, beta_p = state.ref.pressure_Pa, state.beta_p
    exp = math.exp
    tt, tw = (np.empty((n_w, n_k + 1)) for _ in range(2))
    idt = (1.0 / dur).tolist()
    for i in range(n_w):
        th_t, th_w = state.th_t[0], state.th_w[0]
        pt, pw = th_t, th_w                      # the previous state (none yet: the same)
        cols = zip(E_rr[i].tolist(), E_ot[i].tolist(), idt, a11[i].tolist(), a22[i].tolist(),
                   b11[i].tolist(), b22[i].tolist(), idet[i].tolist())
        lt, lw = [th_t], [th_w]
        for er, eo, idt_k, a1, a2, b1c, b2c, idt2 in cols:
            # the multiplier at the step's midpoint, extrapolated (WheelThermal._midpoint)
            mt = 1.5 * th_t - 0.5 * pt
            pg = p_g0 + p_abs_per_K * (r_t * mt + r_w * (1.5 * th_w - 0.5 * pw))
            sc = lead * exp(-a_s * mt) * ((pg / p_ref) ** beta_p if pg > 0.0 else 1.0)
            b1 = b1c * th_t + hh * th_w + (sc * er + eo) * idt_k
            b2 = hh * th_t + b2c * th_w
            pt, pw = th_t, th_w
            th_t = (b1 * a2 + hh * b2) * idt2
            th_w = (a1 * b2 + hh * b1) * idt2
            lt.append(th_t)
            lw.append(th_w)
        tt[i], tw[i] = lt, lw
    # the multipliers the steps used, again (vectorised: same formulas, same state)
    prev_t = np.concatenate([tt[:, :1], tt[:, :-2]], axis=1)
    prev_w = np.concatenate([tw[:, :1], tw[:, :-2]], axis=1)
    mt = 1.5 * tt[:, :-1] - 0.5 * prev_t
    mw = 1.5 * tw[:, :-1] - 0.5 * prev_w
    ft_k = lead * np.exp(-a_s * mt)
    pg = p_g0 + p_abs_per_K * (r_t * mt + r_w * mw)
    fp_k = np.where(pg > 0.0, (np.maximum(pg, 1e-300) / p_ref) ** beta_p, 1.0)
    s_k = ft_k * fp_k
    loss = np.sum(s_k * E_rr + E_ot, axis=1)       # the heat the steps took in
    # split of the extra loss (s - 1) P_rr by cause: ln s = ln f_T + ln f_p, each cause its
    # share of the logarithm (exact, additive)
    extra_k = (s_k - 1.0) * E_rr
    ln_s = np.log(s_k)
    with np.errstate(invalid="ignore", divide="ignore"):
        share_t = np.where(np.abs(ln_s) > 1e-15, np.log(ft_k) / ln_s, 0.5)
    extra_t = np.sum(extra_k * share_t, axis=1)
    extra_p = np.sum(extra_k, axis=1) - extra_t
    pressure = p_g0 + p_abs_per_K * (r_t * tt + r_w * tw)
    common = dict(t=t, k=k, rows=rows, s_k=s_k, ft_k=ft_k, fp_k=fp_k, tt=tt, tw=tw,
                  pressure=pressure, ambient_K=amb, r_t=r_t, r_w=r_w, p_g0=p_g0,
                  p_slope=p_abs_per_K, loss=loss,
                  base=np.sum(E_rr, axis=1), extra_t=extra_t, extra_p=extra_p)
    if not full:
        return ThermalSeries(**common)
    # energy bookkeeping of the steps (vectorised; the loop above is the steps themselves)
    tm_ = 0.5 * (tt[:, 1:] + tt[:, :-1])
    wm_ = 0.5 * (tw[:, 1:] + tw[:, :-1])
    rejected = np.sum(dur * (g["out"] * tm_ + g["wheel_air"] * wm_), axis=1)
    # road share with the interval-mean conductances (an estimate: the surface temperature's
    # variation within an interval is not resolved)
    g_surf = g["tread_air"] + g["road"]
    surf = np.divide(g["tread"] * tm_, g_surf, out=np.zeros_like(tm_), where=g_surf > 0)
    to_road = np.sum(dur * g["road"] * surf, axis=1)
    stored = state.c_t * (tt[:, -1] - tt[:, 0]) + state.c_w * (tw[:, -1] - tw[:, 0])
    return ThermalSeries(**common, stored=stored, rejected=rejected, to_road=to_road)

