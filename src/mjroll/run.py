"""One run: a vehicle model driven through a cycle, its rolling loss against the conventional one.

Vehicle models are registered by name in :data:`MODELS` as ``"module:function"`` strings,
imported only when used. Every model function has the same signature::

    simulate(cycle: Cycle, vehicle: Vehicle, tyre, alignment: Alignment,
             options: dict) -> ModelResult

``tyre`` is a model of :mod:`mjroll.tyre` (``get_model``); ``options`` holds model options
(``rate_hz`` output rate, ``progress`` callback taking a fraction 0..1, ``tyre_exact``
to evaluate long series with the full tyre model instead of its ``evaluate_fast`` table,
``allow_infeasible`` to run on through physically impossible samples and flag them, and
whatever a model adds; unknown options are ignored). :func:`run_cycle` adds what every
model shares: the check that the vehicle can follow the trace (:mod:`mjroll.feasibility`,
before the model runs), the conventional reference (speed-only rolling resistance at static
loads and zero alignment, along the cycle's target speed), the common summary keys, the
conventional columns and the ``infeasible`` flags of the time series. A model checks its
own states (:func:`mjroll.feasibility.check_states`) and may add a boolean column
``infeasible_<kind>`` per kind of violation it flags. A model function may carry a
``prepare(cycle, vehicle, tyre, alignment, options)`` attribute: called once the inputs are
checked and before the reference is computed (the multibody model checks its own inputs
there and starts compiling its kernels in the background), its result is passed on as
``options["prepared"]``. :func:`write_outputs` writes ``timeseries.parquet`` and
``summary.json`` atomically (the summary last, so its presence marks a finished run).

Everything :func:`run_cycle` takes is plain data (names, paths, floats, dicts), so it can
be called in worker processes.
"""

from __future__ import annotations

import functools
import importlib
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from mjroll.cycles import MAX_DURATION_S
from mjroll.errors import InfeasibleError, InputError, SimulationError
from mjroll.timeseries import (  # noqa: F401  (the model functions' contract, importable here)
    BASE_COLUMNS,
    WHEEL_COLUMNS,
    ModelResult,
    expected_samples,
    fine_grid,
    required_columns,
    wheel_columns,
)
from mjroll.tyre.base import evaluate_tyre
from mjroll.vehicle import CORNERS, GRAVITY_MPS2, Alignment, Vehicle, load_vehicle

# name -> "module:function"; a new model is a one-line addition.
MODELS: dict[str, str] = {
    "conventional": "mjroll.run:simulate_conventional",
    "halfcar": "mjroll.halfcar:simulate",
    "multibody": "mjroll.multibody.sim:simulate",
    "kcmap": "mjroll.kcmap.sim:simulate",
}
# The project's main job: the multibody car, whose toe, camber and loads come from its linkages.
DEFAULT_MODEL = "multibody"

# The conventional reference is integrated on its own fixed grid, so that it is the same
# number whatever vehicle model (and output rate) a run uses.
CONVENTIONAL_RATE_HZ = 10.0

# Output rate bounds: the command line refuses rates above MAX_RATE_HZ, and a run keeps at
# most MAX_SAMPLES rows in memory (a half-car row with its conventional columns costs about
# 1.3 kB in the frame and its intermediates, so the bound is about 0.7 GB; FTP-75 at 250 Hz
# is 468 500 rows).
MAX_RATE_HZ = 10000.0
MAX_SAMPLES = 500_000

KMH_PER_MPS = 3.6

@dataclass
class RunResult:
    """A run's outcome: ``summary`` (a JSON-ready dict, the keys of ``summary.json``) and
    ``timeseries`` (a pandas DataFrame, the columns of ``timeseries.parquet``)."""

    summary: dict
    timeseries: Any
    vehicle: Vehicle | None = None
    route: Any = None       # the mjroll.road.Route a route run drove


# --- helpers -------------------------------------------------------------------------------
def resolve_model(name: str) -> Callable:
    """The model function registered as ``name`` (imported on first use)."""
    key = str(name).lower()
    if key not in MODELS:
        raise InputError(f"unknown vehicle model {name!r} (known: {', '.join(MODELS)})",
                         source="model")
    module, _, func = MODELS[key].partition(":")
    return getattr(importlib.import_module(module), func)


def resolve_cycle(cycle):
    from mjroll.cycles import Cycle, load_cycle
    return cycle if isinstance(cycle, Cycle) else load_cycle(cycle)


def make_tyre(vehicle: Vehicle, tyre_model: str | None = None,
              tyre_params: Mapping[str, Any] | None = None):
    """The tyre model of a run: ``tyre_model`` (default the vehicle's) with its parameters.

    The vehicle file's ``[tyre.params]`` apply only to the vehicle's own tyre model;
    ``tyre_params`` (if given) replace them.
    """
    from mjroll.tyre import MODEL_NAMES, get_model
    name = (tyre_model or vehicle.tyre.model).lower()
    if name not in MODEL_NAMES:
        raise InputError(f"unknown tyre model {tyre_model!r} (known: {', '.join(MODEL_NAMES)})",
                         source="--tyre-model")
    if tyre_params is not None:
        params = dict(tyre_params)
    else:
        params = vehicle.tyre.kwargs() if name == vehicle.tyre.model else {}
    key = _tyre_key(name, params)
    if key is None:
        return name, get_model(name, **params)
    if key not in _TYRE_CACHE:
        model = get_model(name, **params)
        if getattr(model, "stateful", False):
            return name, model      # carries state from run to run: never shared
        if len(_TYRE_CACHE) >= _TYRE_CACHE_SIZE:
            _TYRE_CACHE.pop(next(iter(_TYRE_CACHE)))
        _TYRE_CACHE[key] = model
    return name, _TYRE_CACHE[key]


# Tyre models built in this process, by model and parameters: a sweep worker builds each
# once (the EBM's calibration is a quarter of a half-car run) and reuses it. A model is not
# changed by evaluating it, so reuse cannot change a number (a model that keeps state from
# call to call, e.g. a tyre temperature, says so with ``stateful = True`` and is built
# afresh); a parameter naming a file enters the key with the file's size and mtime.
_TYRE_CACHE: dict = {}
_TYRE_CACHE_SIZE = 16


def _tyre_key(name: str, params: Mapping[str, Any]):
    import os

    items = []
    for k, v in sorted(params.items()):
        if not isinstance(v, (str, int, float, bool, type(None))):
            return None   # unhashable or mutable: build afresh
        if isinstance(v, str) and k.endswith("_path"):
            try:
                st = os.stat(v)
            except OSError:
                return None
            v = (v, st.st_size, st.st_mtime_ns)
        items.append((k, v))
    return name, tuple(items)


def _trapz(y, t) -> float:
    y = np.asarray(y, dtype=float)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def check_rate(cycle, rate_hz: float | None) -> None:
    """Refuse an output rate whose time series would exceed :data:`MAX_SAMPLES` rows."""
    if rate_hz is None:
        return
    n = expected_samples(cycle, rate_hz)
    if n > MAX_SAMPLES:
        best = MAX_SAMPLES / max(n / rate_hz, 1e-9)
        raise InputError(
            f"{rate_hz:g} Hz over the {cycle.duration_s:g} s of {cycle.name} is {n:,} "
            f"samples; a run keeps at most {MAX_SAMPLES:,} in memory (about 0.7 GB): use "
            f"--rate {math.floor(best):g} or less", source="--rate")


# --- the conventional approach -------------------------------------------------------------
def conventional_reference(cycle, vehicle: Vehicle, tyre, rate_hz: float = CONVENTIONAL_RATE_HZ,
                           exact: bool = False):
    """The conventional rolling loss: static wheel loads, zero toe and camber, target speed.

    This is the paper's "conventional approach": a rolling resistance that depends on the
    speed only (the tyre model evaluated at the static wheel load ``m g l_r / 2L`` front,
    ``m g l_f / 2L`` rear, alpha = gamma = 0). Returns ``(t_s, per-corner dict of
    (rolling_resistance_N, loss_power_W) arrays, per-corner energy_J dict)``.
    """
    loads = vehicle.static_wheel_loads_N()
    key = (id(cycle.time_s), id(cycle.speed_mps), loads["FL"], loads["RL"], id(tyre),
           float(rate_hz), bool(exact))
    got = _CONVENTIONAL.get(key)
    if (got is not None and got[0] is cycle.time_s and got[1] is cycle.speed_mps
            and got[2] is tyre):
        return got[3]
    t = fine_grid(cycle.time_s, rate_hz)
    v = np.interp(t, cycle.time_s, cycle.speed_mps)
    # Both wheels of an axle have the same input (static load, zero angles): one row each.
    fz = np.array([[loads["FL"]], [loads["RL"]]])
    res = evaluate_tyre(tyre, fz, v[None, :], 0.0, 0.0, exact)
    back = [0, 0, 1, 1]
    frr = np.broadcast_to(res.rolling_resistance_N, (2, t.size))[back]
    loss = np.broadcast_to(res.loss_power_W, (2, t.size))[back]
    series = {c: (frr[i], loss[i]) for i, c in enumerate(CORNERS)}
    energy = {c: _trapz(loss[i], t) for i, c in enumerate(CORNERS)}
    if not getattr(tyre, "stateful", False):
        # kept for the next run with the same trace, static loads and tyre (every run of a
        # study over alignments, temperatures and the thermal parameters shares it: a fifth
        # of a half-car run); read-only, since every caller gets the same arrays
        for x in (t, frr, loss):
            x.setflags(write=False)
        if len(_CONVENTIONAL) >= 8:
            _CONVENTIONAL.pop(next(iter(_CONVENTIONAL)))
        # the trace's arrays and the tyre are kept with the entry, so their ids stay theirs
        _CONVENTIONAL[key] = (cycle.time_s, cycle.speed_mps, tyre, (t, series, energy))
    return t, series, energy


_CONVENTIONAL: dict = {}


def simulate_conventional(cycle, vehicle: Vehicle, tyre, alignment: Alignment,
                          options: Mapping[str, Any] | None = None) -> ModelResult:
    """The conventional approach as a vehicle model (registered as ``"conventional"``).

    No body motion: static loads, target speed. It is defined at zero alignment, so a
    non-zero toe or camber is an input error rather than silently ignored.
    """
    import pandas as pd

    if not alignment.is_zero:
        raise InputError("the conventional model is defined at zero toe and camber; "
                         "use --model halfcar for alignment studies", source="--model")
    rate = float((options or {}).get("rate_hz") or CONVENTIONAL_RATE_HZ)
    t, series, energy = conventional_reference(cycle, vehicle, tyre, rate,
                                               bool((options or {}).get("tyre_exact")))
    v = np.interp(t, cycle.time_s, cycle.speed_mps)
    a = np.asarray(cycle.accel_at(t), dtype=float)
    n = t.size
    cols = {"time_s": t, "speed_target_mps": v, "speed_mps": v, "accel_mps2": a,
            "pitch_rad": np.zeros(n), "heave_m": np.zeros(n)}
    loads = vehicle.static_wheel_loads_N()
    for c in CORNERS:
        frr, loss = series[c]
        cols.update(wheel_columns(c, fz_N=np.full(n, loads[c]), rolling_resistance_N=frr,
                                  loss_power_W=loss, toe_deg=np.zeros(n), camber_deg=np.zeros(n),
                                  slip_angle_deg=np.zeros(n)))
    return ModelResult(pd.DataFrame(cols), energy, {"sample_rate_hz": rate})


# --- a run ---------------------------------------------------------------------------------
def run_cycle(cycle, model: str = DEFAULT_MODEL, *, vehicle=None, tyre_model: str | None = None,
              tyre_params: Mapping[str, Any] | None = None, alignment=None,
              options: Mapping[str, Any] | None = None, thermal=None) -> RunResult:
    """Run ``model`` over ``cycle`` and compare with the conventional approach.

    Parameters
    ----------
    cycle : built-in name, CSV path or :class:`mjroll.cycles.Cycle`.
    model : a key of :data:`MODELS` (``"halfcar"``, ``"conventional"``, ...).
    vehicle : TOML path, :class:`~mjroll.vehicle.Vehicle` or None (the paper's SUV).
    tyre_model, tyre_params : tyre model name (default: the vehicle's) and its parameters.
    alignment : :class:`~mjroll.vehicle.Alignment` [rad], a dict of its fields, or None.
    options : model options (``rate_hz``, ``progress``, ...).
    thermal : tyre temperature and pressure, :class:`mjroll.tyre.thermal.ThermalConditions`,
        a mode (``"cold"``, ``"warm"``, ``"off"``), a dict of its fields, or None (cold start
        soaked at the cycle's regulatory temperature). The ``conventional`` model is always
        ``"off"`` (it is the fixed-coefficient approach).
    """
    from mjroll.resources import package_version
    from mjroll.tyre.thermal import ThermalConditions

    from mjroll import feasibility

    t0 = time.perf_counter()
    func = resolve_model(model)
    cyc = resolve_cycle(cycle)
    veh = load_vehicle(vehicle)
    align = Alignment.coerce(alignment)
    tyre_name, tyre = make_tyre(veh, tyre_model, tyre_params)
    opts = dict(options or {})
    conditions = ThermalConditions.coerce(thermal)
    if str(model).lower() == "conventional":
        conditions = ThermalConditions(mode="off")
    conditions = conditions.resolved(cyc.name)
    opts["thermal"] = conditions
    # the tyre's thermal parameters (the vehicle file's [tyre.thermal], default the shipped)
    opts["thermal_params"] = veh.tyre.thermal_params()
    allow = bool(opts.get("allow_infeasible"))
    if cyc.duration_s > MAX_DURATION_S:
        raise InputError(f"the trace lasts {cyc.duration_s / 3600:.4g} h; mjroll runs traces "
                         f"up to {MAX_DURATION_S:g} s ({MAX_DURATION_S / 3600:.1f} h)",
                         source=cyc.source or cyc.name)
    check_rate(cyc, opts.get("rate_hz"))

    # Can the vehicle follow this trace at all? Checked before any work. On a route, on its
    # grades, banks and curves, with the lower of the tyre's and the road's friction.
    route = opts.get("route")
    mu = feasibility.tyre_mu(tyre)
    if route is not None and opts.get("route_mu") is not None:
        mu = min(mu, float(opts["route_mu"]))
    feas = feasibility.check_trace(cyc, veh, mu=mu, rrc=feasibility.tyre_rrc(tyre),
                                   road=route)
    if not allow:
        feas.raise_if_infeasible()
    # A model that must compile or load something first starts it now, so that it runs
    # while the reference below is computed (its own input checks come first).
    prepare = getattr(func, "prepare", None)
    if prepare is not None:
        opts["prepared"] = prepare(cyc, veh, tyre, align, opts)
    # The conventional reference first: it is independent of the model, and the tyre
    # evaluation's temporaries (several MB) are then freed before the model's results
    # exist, so a run's peak memory, and the pages the allocator fetches anew each run,
    # do not grow with what the model returns (computed after a half-car run with the
    # thermal model, it fetched 440 pages more than after one without: 1-2 ms on FTP-75).
    exact = bool(opts.get("tyre_exact"))
    t_ref, series, conv_by_wheel = conventional_reference(cyc, veh, tyre, exact=exact)
    try:
        res = func(cyc, veh, tyre, align, opts)
    except InfeasibleError:
        raise
    except SimulationError as exc:
        first = feas.first()
        if first is not None and (exc.time_s is None or first.time_s <= exc.time_s):
            # the model broke down where the trace asked the impossible: say so
            raise SimulationError(f"{exc}; the trace is physically impossible from t = "
                                  f"{first.time_s:.3f} s: {first.message}") from None
        raise
    ts = res.timeseries
    missing = [c for c in required_columns() if c not in ts.columns]
    if missing:
        raise RuntimeError(f"model {model!r} left out time-series columns: {', '.join(missing)}")
    t = ts["time_s"].to_numpy()
    flag_cols = [c for c in ts.columns if c.startswith("infeasible_")]
    model_flags = {c[len("infeasible_"):]: ts[c].to_numpy(dtype=bool) for c in flag_cols}
    flags, by_cause = feasibility.combine_flags(t.size, feas.flags_at(t), model_flags)
    added = {"infeasible": flags}
    for c in CORNERS:
        frr, loss = series[c]
        added[f"rolling_resistance_conv_{c}_N"] = np.interp(t, t_ref, frr)
        added[f"loss_power_conv_{c}_W"] = np.interp(t, t_ref, loss)
    # the model's flags out and these columns in, each as one operation on the frame
    # (pandas deletes and inserts a column in a time that grows with the frame's columns:
    # one by one they cost about 2 ms of a 30 ms half-car run)
    import pandas as pd

    if any(k in ts.columns for k in added):
        ts = ts.drop(columns=flag_cols)
        for k, x in added.items():
            ts[k] = x
    else:
        ts = pd.concat([ts.drop(columns=flag_cols) if flag_cols else ts,
                        pd.DataFrame(added, index=ts.index, copy=False)], axis=1)

    by_wheel = res.rolling_loss_by_wheel_J
    if by_wheel is None:
        by_wheel = {c: _trapz(ts[f"loss_power_{c}_W"].to_numpy(), t) for c in CORNERS}
    by_wheel = {c: float(by_wheel[c]) for c in CORNERS}
    loss_J = sum(by_wheel.values())
    conv_J = sum(conv_by_wheel.values())
    distance = cyc.distance_m
    mg = veh.mass_kg * GRAVITY_MPS2
    err = (ts["speed_mps"].to_numpy() - ts["speed_target_mps"].to_numpy()) * KMH_PER_MPS
    work = sum(_trapz(ts[f"rolling_resistance_{c}_N"].to_numpy() * ts["speed_mps"].to_numpy(), t)
               for c in CORNERS)

    # Largest relative change of an axle's rolling resistance against the conventional one
    # while moving (the paper's Fig. 12 figure of merit, "about 12 %"), with the tyres at
    # their operating condition as the paper has them (a cold start's multiplier, tens of
    # per cent, would otherwise be all it measures; docs/glossary.md).
    moving = ts["speed_target_mps"].to_numpy() > 1.0
    rr_dev = 0.0
    at_op = operating_condition_series(ts)
    for a, b in (("FL", "FR"), ("RL", "RR")):
        prop = (at_op[f"rolling_resistance_{a}_N"] + at_op[f"rolling_resistance_{b}_N"])
        conv = (ts[f"rolling_resistance_conv_{a}_N"]
                + ts[f"rolling_resistance_conv_{b}_N"]).to_numpy()
        ok = moving & (conv > 0)
        if ok.any():
            rr_dev = max(rr_dev, float(np.max(np.abs(prop[ok] / conv[ok] - 1.0))))

    summary = {
        "cycle": cyc.name,
        "model": str(model).lower(),
        "tyre_model": tyre_name,
        "vehicle": veh.name,
        "vehicle_source": veh.source,
        **align.to_deg_dict(),
        "duration_s": cyc.duration_s,
        "distance_m": distance,
        "distance_driven_m": _trapz(ts["speed_mps"].to_numpy(), t),
        "rolling_loss_J": loss_J,
        "rolling_loss_by_wheel_J": by_wheel,
        "rolling_loss_front_share": (by_wheel["FL"] + by_wheel["FR"]) / loss_J if loss_J else 0.0,
        "rolling_resistance_work_J": work,
        "rolling_loss_conventional_J": conv_J,
        "rolling_loss_conventional_by_wheel_J": conv_by_wheel,
        "rolling_loss_rel_diff": (loss_J - conv_J) / conv_J if conv_J else 0.0,
        "rolling_resistance_change_max_rel": rr_dev,
        "mean_rrc": loss_J / (mg * distance) if distance > 0 else 0.0,
        "mean_rrc_conventional": conv_J / (mg * distance) if distance > 0 else 0.0,
        "speed_error_max_kmh": float(np.max(np.abs(err))) if err.size else 0.0,
        "speed_error_rms_kmh": float(np.sqrt(np.mean(err**2))) if err.size else 0.0,
        "tyre_evaluation": "full" if exact or not hasattr(tyre, "evaluate_fast") else "fast",
        "infeasible_samples": int(flags.sum()),
        "infeasible_samples_by_cause": by_cause,
        "infeasible_causes": sorted(by_cause),
        "infeasible_first_time_s": float(t[np.argmax(flags)]) if flags.any() else None,
        "vehicle_limits": feas.limits.to_dict(),
    }
    if conditions.enabled:
        t_th = time.perf_counter()
        summary.update(thermal_outcomes(ts, cyc, conditions, tyre, loss_J, conv_J,
                                        precomputed=res.thermal,
                                        params=opts["thermal_params"]))
        # time spent in the thermal model (the model's own share and the counterfactuals)
        summary["thermal_wall_time_s"] = (float(res.summary.get("thermal_wall_time_s", 0.0))
                                          + time.perf_counter() - t_th)
    else:
        summary["thermal_mode"] = "off"
    summary.update(vs_conventional_by_cause(summary))
    for k, v in res.summary.items():
        summary.setdefault(k, v)
    _true_rate(summary, t)
    summary["wall_time_s"] = time.perf_counter() - t0
    summary["mjroll_version"] = package_version()
    _check_finite(summary)
    return RunResult(summary=summary, timeseries=ts, vehicle=veh)


@functools.lru_cache(maxsize=256)
def _phase_key(name: str) -> str:
    import re
    return re.sub(r"[^A-Za-z0-9]+", "_", str(name).strip().lower()).strip("_")


def thermal_outcomes(ts, cycle, conditions, tyre, loss_J: float, conv_J: float,
                     precomputed: dict | None = None, params=None) -> dict:
    """Cold start, warm start and thermal off for one run, the split by cause, per phase.

    The run itself is one of the three (its ``conditions.mode``, ``loss_J`` its own loss);
    the others are counterfactuals. A model may hand them over (``precomputed``, the half-car
    does: exact); otherwise they are computed from the run's time series: the rolling part
    of each wheel's loss at s = 1, P_rr = F_rr / s V cos(alpha), and the rest, run through
    :func:`mjroll.tyre.thermal.integrate` (the vehicle's motion does not depend on the
    multiplier: the speed follows the trace). A counterfactual is the run's loss plus the
    difference of the two series integrals, so the run's own number is never re-estimated.
    ``params``: the tyre's :class:`mjroll.tyre.thermal.ThermalParams` (default the shipped).
    """
    t = (precomputed["time_s"] if precomputed is not None and "time_s" in precomputed
         else ts["time_s"].to_numpy(dtype=float))
    if t.size < 2:
        return {"thermal_mode": conditions.mode}
    mode = conditions.mode
    other = "warm" if mode == "cold" else "cold"
    if precomputed is not None:
        cum = precomputed["cumulative_J"]
        split = dict(precomputed["extra_by_cause_J"])
    else:
        from dataclasses import replace

        from mjroll.tyre import thermal as tm

        dt = np.diff(t)
        v = ts["speed_mps"].to_numpy(dtype=float)
        n = t.size
        scale, f_t = np.ones((4, n)), np.ones((4, n))
        p_rr, p_oth, fz = np.empty((4, n)), np.empty((4, n)), np.empty((4, n))
        prm = params if params is not None else tm.DEFAULT_PARAMS
        ref = tm.iso_reference(prm, tm.iso_heat_W(tyre),
                               float(tyre.pressure_exponent), conditions.rate_hz)
        for i, c in enumerate(CORNERS):
            scale[i] = ts[f"rr_scale_{c}"].to_numpy(dtype=float)
            # the temperature factor: the multiplier over its pressure factor
            f_p = tm.rr_pressure_factor(ts[f"inflation_pressure_{c}_kPa"].to_numpy(dtype=float)
                                        * 1e3, ref.pressure_Pa, float(tyre.pressure_exponent))
            f_t[i] = scale[i] / f_p
            vx = np.abs(v) * np.cos(np.radians(ts[f"slip_angle_{c}_deg"].to_numpy(dtype=float)))
            rolling = ts[f"rolling_resistance_{c}_N"].to_numpy(dtype=float) * vx
            p_rr[i] = rolling / scale[i]
            p_oth[i] = ts[f"loss_power_{c}_W"].to_numpy(dtype=float) - rolling
            fz[i] = ts[f"fz_{c}_N"].to_numpy(dtype=float)
        e_rr = 0.5 * (p_rr[:, 1:] + p_rr[:, :-1]) * dt
        e_oth = 0.5 * (p_oth[:, 1:] + p_oth[:, :-1]) * dt
        seg_s = scale[:, :-1]
        with np.errstate(invalid="ignore", divide="ignore"):
            share = np.where(np.abs(np.log(seg_s)) > 1e-15,
                             np.log(f_t[:, :-1]) / np.log(seg_s), 0.5)
        extra = (seg_s - 1.0) * e_rr
        ser = tm.integrate_modes(t, p_rr, p_oth, v, fz,
                                 [replace(conditions, mode=other, tyre_start_c=None)],
                                 tm.iso_heat_W(tyre), float(tyre.pressure_exponent),
                                 params=prm, full=[False])[0]
        seg = {mode: np.sum(seg_s * e_rr + e_oth, axis=0),
               other: np.sum(ser.segment_scale * e_rr + e_oth, axis=0),
               "off": np.sum(e_rr + e_oth, axis=0)}
        cums = {m: np.concatenate(([0.0], np.cumsum(e))) for m, e in seg.items()}

        def cum(index):
            return {m: c[index] for m, c in cums.items()}

        split = {mode: (float(np.sum(extra * share)), float(np.sum(extra * (1.0 - share)))),
                 other: (float(np.sum(ser.extra_temperature_J)),
                         float(np.sum(ser.extra_pressure_J)))}
    phases = [(_phase_key(p.name), p.start_s - cycle.start_s, p.end_s - cycle.start_s)
              for p in getattr(cycle, "phases", ())]
    # the phases' first and last segments (a phase's segments start inside it)
    bounds = np.searchsorted(t[:-1] - t[0] if t[0] else t[:-1],
                             [(a - 1e-9, b - 1e-9) for _, a, b in phases]).reshape(-1, 2)
    # the loss from the start to the end and to the phases' bounds, per mode
    at = cum(np.concatenate(([t.size - 1], bounds.ravel())))
    run_series = float(at[mode][0])
    total = {m: loss_J + float(e[0]) - run_series for m, e in at.items()}
    total[mode] = loss_J
    cold, warm, off = total["cold"], total["warm"], total["off"]
    out = {
        "thermal_mode": mode,
        "ambient_degC": conditions.ambient_c,
        "tyre_start_degC": ((conditions.tyre_start_c if conditions.tyre_start_c is not None
                             else conditions.ambient_c) if mode == "cold" else None),
        "thermal_rate_hz": conditions.rate_hz,
        "rolling_loss_cold_J": cold, "rolling_loss_warm_J": warm,
        "rolling_loss_thermal_off_J": off,
        "cold_start_penalty_rel": cold / warm - 1.0 if warm else 0.0,
        "cold_vs_thermal_off_rel": cold / off - 1.0 if off else 0.0,
        "cold_vs_conventional_rel": cold / conv_J - 1.0 if conv_J else 0.0,
        "cold_extra_by_cause_J": {"temperature": split["cold"][0], "pressure": split["cold"][1]},
        "warm_extra_by_cause_J": {"temperature": split["warm"][0], "pressure": split["warm"][1]},
    }
    if phases:
        for m, key in (("cold", "rolling_loss_cold_by_phase_J"),
                       ("warm", "rolling_loss_warm_by_phase_J"),
                       ("off", "rolling_loss_thermal_off_by_phase_J")):
            e = at[m][1:].reshape(-1, 2).tolist()
            out[key] = {k: e1 - e0 for (k, _, _), (e0, e1) in zip(phases, e)}
        out["cold_start_penalty_by_phase_rel"] = {
            k: (out["rolling_loss_cold_by_phase_J"][k] / w - 1.0 if w else 0.0)
            for k, w in out["rolling_loss_warm_by_phase_J"].items()}
    if precomputed is not None and "state" in precomputed:
        out.update(precomputed["state"])
    elif "tread_temp_FL_degC" in ts:
        out["tread_temp_end_degC"] = {c: float(ts[f"tread_temp_{c}_degC"].iloc[-1])
                                      for c in CORNERS}
        out["tread_temp_max_degC"] = float(max(ts[f"tread_temp_{c}_degC"].max()
                                               for c in CORNERS))
        out["inflation_pressure_end_kPa"] = {
            c: float(ts[f"inflation_pressure_{c}_kPa"].iloc[-1]) for c in CORNERS}
    return out


def operating_condition_series(ts) -> dict[str, np.ndarray]:
    """Each wheel's rolling resistance and loss power as they are with the tyres at their
    operating condition (thermal off: the multiplier s = 1), from a run's time series.

    Without the thermal model's ``rr_scale_<w>`` columns the series are the run's own.
    With them: ``F_rr / s`` and ``P - P_rr (1 - 1 / s)``, where ``P_rr = F_rr V cos(alpha)``
    is the rolling part of the loss that the multiplier scales (docs/thermal.md, section 1),
    the same estimate :func:`thermal_outcomes` integrates for the thermal-off loss of a run
    that does not hand it over (the car's motion does not depend on the multiplier: the
    speed follows the trace). Keys ``rolling_resistance_<w>_N``, ``loss_power_<w>_W``.
    """
    out = {}
    v = np.abs(ts["speed_mps"].to_numpy(dtype=float)) if "rr_scale_FL" in ts else None
    for c in CORNERS:
        frr = ts[f"rolling_resistance_{c}_N"].to_numpy(dtype=float)
        loss = ts[f"loss_power_{c}_W"].to_numpy(dtype=float)
        if v is not None:
            s = ts[f"rr_scale_{c}"].to_numpy(dtype=float)
            rolling = frr * v * np.cos(np.radians(ts[f"slip_angle_{c}_deg"].to_numpy(dtype=float)))
            frr = frr / s
            loss = loss - rolling * (1.0 - 1.0 / s)
        out[f"rolling_resistance_{c}_N"] = frr
        out[f"loss_power_{c}_W"] = loss
    return out


def vs_conventional_by_cause(summary: dict) -> dict:
    """The run's difference from the conventional approach split by cause [J]:
    ``loads_and_alignment`` (the thermal-off loss minus the conventional: dynamic loads,
    toe, camber, the vehicle model; the paper's difference), then the tyre temperature and
    the inflation pressure of the run's own thermal mode (cold or warm start; zero with the
    thermal model off). Also ``thermal_off_vs_conventional_rel``, the paper's relative
    difference, whatever the run's thermal mode. docs/glossary.md names the levels."""
    conv = summary["rolling_loss_conventional_J"]
    mode = summary.get("thermal_mode", "off")
    off = summary.get("rolling_loss_thermal_off_J", summary["rolling_loss_J"])
    cause = summary.get(f"{mode}_extra_by_cause_J") or {}
    return {
        "thermal_off_vs_conventional_rel": off / conv - 1.0 if conv else 0.0,
        "rolling_loss_vs_conventional_by_cause_J": {
            "loads_and_alignment": off - conv,
            "temperature": float(cause.get("temperature", 0.0)),
            "pressure": float(cause.get("pressure", 0.0)),
        },
    }


def _true_rate(summary: dict, t: np.ndarray) -> None:
    """``sample_rate_hz`` is the rate of the samples as stored (a model may round the
    requested rate to its own grid); the request is kept beside it when it differs."""
    if t.size < 2:
        return
    true = 1.0 / float(np.median(np.diff(t)))
    asked = summary.get("sample_rate_hz")
    if asked and abs(true - asked) > 1e-6 * asked:
        summary["sample_rate_requested_hz"] = asked
    summary["sample_rate_hz"] = round(true, 9)


def _check_finite(obj, path="summary"):
    """Raise SimulationError naming the first non-finite float in a nested summary."""
    bad = _nonfinite(obj)
    if bad is not None:
        from mjroll.errors import SimulationError

        raise SimulationError(f"{path}{bad[0]} is not finite ({bad[1]})")


def _nonfinite(obj):
    """(path suffix, value) of the first non-finite float in ``obj``, or None (the path is
    built only for it: a summary has hundreds of numbers)."""
    if isinstance(obj, dict):
        items = obj.items()
        fmt = ".{}"
    elif isinstance(obj, (list, tuple)):
        items = enumerate(obj)
        fmt = "[{}]"
    elif isinstance(obj, float) and not math.isfinite(obj):
        return "", obj
    else:
        return None
    isfinite = math.isfinite
    for k, v in items:
        if isinstance(v, float):
            if not isfinite(v):
                return fmt.format(k), v
        elif isinstance(v, (dict, list, tuple)):
            bad = _nonfinite(v)
            if bad is not None:
                return fmt.format(k) + bad[0], bad[1]
    return None


def write_outputs(result: RunResult, out_dir: str | Path) -> dict[str, Path]:
    """Write ``timeseries.parquet`` then ``summary.json`` into ``out_dir`` (atomically)."""
    from mjroll.output import write_json, write_parquet
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a directory", source=str(out))
    paths = {"timeseries": out / "timeseries.parquet", "summary": out / "summary.json"}
    write_parquet(paths["timeseries"], result.timeseries)
    write_json(paths["summary"], result.summary)
    return paths


# --- routes -------------------------------------------------------------------------
#: The half-car drives a route only if it is straight to this curvature (radius 10 km: at
#: 30 m/s a lateral acceleration of 0.09 m/s^2, what a GPS track's smoothing leaves of noise).
HALFCAR_MAX_CURVATURE_1PM = 1e-4


def check_route_model(rt, model: str) -> None:
    """What a model cannot drive on a route, as an :class:`InputError` before any work:
    the half-car no curves (no lateral dynamics, no roll)."""
    if str(model).lower() != "halfcar":
        return
    k = np.abs(rt.curvature_1pm)
    if k.size and float(k.max()) > HALFCAR_MAX_CURVATURE_1PM:
        i = int(np.argmax(k))
        raise InputError(
            f"{rt.where(i * rt.ds_m)}: radius {1.0 / float(k[i]):.0f} m; the half-car has "
            "no lateral dynamics and no roll and cannot drive curves (use --model "
            "multibody, or a straight route)", source=rt.source or rt.name)


def run_route(route, model: str = DEFAULT_MODEL, *, cycle=None,
              speed_limit_kmh: float | None = None, a_lat_mps2: float | None = None,
              mu: float | None = None, options: Mapping[str, Any] | None = None,
              **kw) -> RunResult:
    """Drive ``route`` (a :class:`mjroll.road.Route`, a route file or an example name; see
    :func:`mjroll.road.prepare_route` for its surface) with ``model``.

    The speed trace is :func:`mjroll.road.route.route_cycle`'s: ``cycle`` (a cycle's speed
    mapped onto the route by distance), ``speed_limit_kmh`` with the comfort lateral
    acceleration ``a_lat_mps2``, or the route's own speed. The trace's friction demand on the
    route (curvature, bank, grade, acceleration) is checked against ``mu`` first
    (:func:`mjroll.road.route.check_grip`): beyond it the run is refused (InputError naming
    where and by how much) unless ``options["allow_infeasible"]``. The multibody model
    drives the route itself (road under every wheel, path following); the half-car drives
    its grade and roughness and refuses curves (it has no lateral dynamics); the
    conventional approach is the route-blind reference. Other keywords go to
    :func:`run_cycle`.
    """
    from mjroll.road.route import A_LAT_COMFORT_MPS2, MU_DRY, check_grip, route_cycle

    from mjroll.road import prepare_route

    rt = prepare_route(route) if not hasattr(route, "curvature_1pm") else route
    opts = dict(options or {})
    key = str(model).lower()
    if key == "conventional":
        # The conventional approach is the flat-road, speed-only reference every run already
        # reports beside its model; run on a route it would silently drop the road.
        raise InputError("the conventional model has no road (it is the flat-road reference "
                         "every run reports beside its model); use --model multibody or "
                         "halfcar on a route", source=rt.source or rt.name)
    check_route_model(rt, key)
    cyc = route_cycle(rt, cycle, speed_limit_kmh=speed_limit_kmh,
                      a_lat_mps2=A_LAT_COMFORT_MPS2 if a_lat_mps2 is None else a_lat_mps2)
    grip = check_grip(rt, cyc, MU_DRY if mu is None else mu,
                      raise_error=not opts.get("allow_infeasible"))
    opts["route"] = rt
    opts["route_mu"] = grip.mu
    res = run_cycle(cyc, model, options=opts, **kw)
    s = res.summary
    s["route_grip_mu_required_max"] = grip.max_mu_required
    s["route_grip_mu"] = grip.mu
    s["route_grip_exceeded_m"] = grip.exceeded_m
    s.setdefault("route", rt.name)
    s.setdefault("route_source", rt.source)
    s.setdefault("route_length_m", rt.length_m)
    res.route = rt
    return res


def run_cycle_on_road(cycle, model: str = DEFAULT_MODEL, *, roughness: str | None = None,
                      seed: int = 1, surface=None, track_m: float = 1.6,
                      mu: float | None = None, iri_m_per_km: float | None = None,
                      options: Mapping[str, Any] | None = None, **kw) -> RunResult:
    """Drive ``cycle`` on a straight flat road of its length
    (:func:`mjroll.road.cycle_road`) with an ISO 8608 surface (``roughness``, ``seed``,
    ``track_m``) or a surface file (``surface``), scaled to ``iri_m_per_km`` if given, its grip checked at ``mu``
    (:func:`run_route`). The summary's ``cycle_road`` says what road the cycle was driven
    on. Other keywords go to :func:`run_route`."""
    from mjroll.road import cycle_road
    from mjroll.road.route import MU_DRY

    cyc = resolve_cycle(cycle)
    road = cycle_road(cyc, roughness=roughness, seed=seed, surface=surface, track_m=track_m,
                      iri_m_per_km=iri_m_per_km)
    res = run_route(road, model, cycle=cyc, mu=mu, options=options, **kw)
    surf = road.surface.source if road.surface is not None else "smooth"
    res.summary["cycle_road"] = (
        f"{cyc.name} on {road.source} ({surf}), the grip checked at mu "
        f"{MU_DRY if mu is None else mu:.2f}")
    return res
