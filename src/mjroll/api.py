"""The Python entry points that ``import mjroll`` gives (docs/api.md).

Each is a thin layer over the library functions the command line uses too, with the
command line's conventions: a cycle or a route by name or file, angles in degrees in the
car's convention (toe-in positive, camber negative when the wheel's top leans inboard,
ISO 8855), results whose series are pandas DataFrames and whose summaries are dicts.

- :func:`simulate`: one cycle or route with any vehicle model (:func:`mjroll.run.run_cycle`,
  :func:`mjroll.run.run_route`) -> :class:`mjroll.run.RunResult` (``summary`` dict,
  ``timeseries`` DataFrame).
- :func:`sweep_grid`: a grid of runs (:mod:`mjroll.sweep`) -> :class:`mjroll.sweep.
  SweepResult` (``results`` DataFrame, one row per run).
- :func:`kc_rig`: the multibody SUV on the virtual K&C rig (:mod:`mjroll.multibody.kc`) ->
  :class:`KCResult` (``summary`` dict, ``curves`` DataFrame).
- :func:`tyre_point`: a tyre model at an operating point (:mod:`mjroll.tyre`) -> dict.

Nothing here is imported by ``import mjroll`` until it is used.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Callable

from mjroll.errors import InputError


def _pair(value, name: str) -> tuple[float, float]:
    """A front/rear pair of angles [deg] from one number (both axles) or two."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value), float(value)
    try:
        front, rear = value
        return float(front), float(rear)
    except (TypeError, ValueError):
        raise InputError(f"expected a number or a (front, rear) pair, got {value!r}",
                         source=name) from None


def alignment(toe_deg=0.0, camber_deg=0.0):
    """The :class:`mjroll.vehicle.Alignment` of ``toe_deg`` and ``camber_deg`` [deg]: a
    number for both axles or a ``(front, rear)`` pair; toe-in positive, camber negative when
    the top leans inboard."""
    from mjroll.sweep import CAMBER_LIMIT_DEG, TOE_LIMIT_DEG
    from mjroll.vehicle import Alignment

    toe, camber = _pair(toe_deg, "toe_deg"), _pair(camber_deg, "camber_deg")
    for name, pair, limit in (("toe_deg", toe, TOE_LIMIT_DEG),
                              ("camber_deg", camber, CAMBER_LIMIT_DEG)):
        for v in pair:
            if not math.isfinite(v) or abs(v) > limit:
                raise InputError(f"{v:g} deg is outside -{limit:g}..{limit:g} deg", source=name)
    return Alignment.from_deg(toe_front_deg=toe[0], toe_rear_deg=toe[1],
                              camber_front_deg=camber[0], camber_rear_deg=camber[1])


def _is_route(subject) -> bool:
    from mjroll.cycles import Cycle
    from mjroll.road import Route, is_route

    if isinstance(subject, Route):
        return True
    return not isinstance(subject, Cycle) and is_route(subject)


def simulate(cycle, model: str = "multibody", *, toe_deg=0.0, camber_deg=0.0,
             tyre_model: str | None = None, vehicle=None, suspension: str | None = None,
             thermal: str = "cold", ambient_c: float | None = None,
             tyre_start_c: float | None = None, rate_hz: float | None = None,
             allow_infeasible: bool = False, speed_cycle=None,
             speed_limit_kmh: float | None = None, roughness: str | None = None,
             seed: int = 1, surface=None, mu: float | None = None,
             progress: Callable[[float], None] | None = None):
    """Drive ``model`` through a cycle or along a route; returns a :class:`mjroll.run.
    RunResult` with ``summary`` (dict: the rolling loss ``rolling_loss_J``, the
    conventional one, the thermal counterfactuals, ...) and ``timeseries`` (DataFrame).

    Parameters
    ----------
    cycle : a built-in cycle (``"nedc"``, ``"ftp75"``, ...), a cycle CSV, a
        :class:`mjroll.cycles.Cycle`; or a route: a shipped example (``"rural"``, ...), a
        route CSV, GPX or OpenCRG file, a :class:`mjroll.road.Route`.
    model : ``"multibody"`` (the MuJoCo SUV), ``"halfcar"`` (the paper's 2-DOF model) or
        ``"conventional"`` (static loads, no alignment).
    toe_deg, camber_deg : static toe and camber [deg], a number for both axles or a
        ``(front, rear)`` pair; toe-in positive, camber negative top inboard.
    tyre_model : ``"ebm"``, ``"constant"``, ``"j2452"``, ``"mf61"`` (default: the vehicle's).
    vehicle : a vehicle TOML file or :class:`mjroll.vehicle.Vehicle` (default: the SUV).
    suspension : multibody ``"compliant"`` or ``"rigid"`` (default: the vehicle's).
    thermal : ``"cold"`` (tyres soaked at ``tyre_start_c``, default the ambient),
        ``"warm"`` (the ISO 28580 warm-up state) or ``"off"`` (the paper's constant
        operating condition).
    ambient_c : ambient temperature [degC] (default: the cycle's regulatory one).
    rate_hz : time-series sample rate [Hz] (default 10).
    allow_infeasible : run on through samples the car cannot follow, flagging them.
    speed_cycle, speed_limit_kmh, roughness, seed, surface, mu : a route's speed trace (a
        cycle mapped onto it by distance, or a speed limit; default the route's own), an
        ISO 8608 class laid on it (and its seed) or a surface file, and the friction of the
        grip check (:func:`mjroll.run.run_route`).
    progress : called with the fraction done (0..1) during a multibody run.
    """
    from mjroll.run import run_cycle, run_route

    options: dict[str, Any] = {"allow_infeasible": bool(allow_infeasible)}
    if rate_hz is not None:
        options["rate_hz"] = float(rate_hz)
    if suspension is not None:
        options["suspension"] = suspension
    if progress is not None:
        options["progress"] = progress
    conditions = thermal
    if isinstance(thermal, str):
        conditions = {"mode": thermal, "ambient_c": ambient_c, "tyre_start_c": tyre_start_c}
    elif ambient_c is not None or tyre_start_c is not None:
        raise InputError("give the temperatures inside the ThermalConditions", source="thermal")
    common = dict(vehicle=vehicle, tyre_model=tyre_model,
                  alignment=alignment(toe_deg, camber_deg), options=options,
                  thermal=conditions)
    if _is_route(cycle):
        from mjroll.road import prepare_route

        rt = prepare_route(cycle, roughness=roughness, seed=seed, surface=surface)
        return run_route(rt, model, cycle=speed_cycle, speed_limit_kmh=speed_limit_kmh,
                         mu=mu, **common)
    for name, value in (("speed_cycle", speed_cycle), ("speed_limit_kmh", speed_limit_kmh),
                        ("roughness", roughness), ("surface", surface), ("mu", mu)):
        if value is not None:
            raise InputError(f"applies to a route, and {cycle!r} is a cycle", source=name)
    return run_cycle(cycle, model, **common)


def _axis(values, default) -> list:
    if values is None:
        return list(default)
    if isinstance(values, (str, int, float, os.PathLike)) and not isinstance(values, bool):
        return [values]
    return list(values)


def sweep_grid(cycles=("nedc",), models=("halfcar",), *, toe_deg=(0.0,),
               camber_deg=(0.0,), thermal=("cold",), ambient_c=None, tyre_models=None,
               vehicles=None, out: str | os.PathLike | None = None, workers: int | None = 1,
               keep_timeseries: bool = False,
               progress: Callable[[int, int, int], None] | None = None):
    """Every combination of cycle, model, tyre model, vehicle, thermal mode, ambient, toe
    and camber (toe and camber on both axles, [deg]); each axis a value or a list. Returns
    a :class:`mjroll.sweep.SweepResult` whose ``results`` DataFrame has a row per run: its
    inputs, its summary (``rolling_loss_J``, ...) and ``rel_change_vs_reference`` against
    the same run at zero alignment (added to the grid when missing).

    ``out``: the sweep folder (``mjroll sweep --out``: resumable, each run kept under its
    key); None runs in a temporary folder that is removed afterwards. ``workers``: 1 runs
    in this process, N in N worker processes, None one per CPU. ``progress(done, total,
    failed)`` after each run.
    """
    import tempfile
    from pathlib import Path

    from mjroll import sweep

    angles = {}
    for name, values, limit in (("toe_deg", toe_deg, sweep.TOE_LIMIT_DEG),
                                ("camber_deg", camber_deg, sweep.CAMBER_LIMIT_DEG)):
        vals = [float(v) for v in _axis(values, (0.0,))]
        for v in vals:
            if not math.isfinite(v) or abs(v) > limit:
                raise InputError(f"{v:g} deg is outside -{limit:g}..{limit:g} deg", source=name)
        angles[name] = list(dict.fromkeys(v + 0.0 for v in vals))
    specs = sweep.expand_grid(
        [str(c) for c in _axis(cycles, ())], _axis(models, ()), angles["toe_deg"],
        angles["camber_deg"], tyre_models=_axis(tyre_models, (None,)),
        vehicles=[None if v is None else str(v) for v in _axis(vehicles, (None,))],
        keep_timeseries=keep_timeseries, thermal=_axis(thermal, ("cold",)),
        ambient_c=_axis(ambient_c, (None,)))
    if out is not None:
        return sweep.run_sweep(specs, out, workers=workers, progress=progress)
    with tempfile.TemporaryDirectory(prefix="mjroll-sweep-") as tmp:
        res = sweep.run_sweep(specs, Path(tmp), workers=workers, progress=progress)
    res.out_dir = None
    return res


@dataclass
class KCResult:
    """The K&C rig's outcome: ``summary`` (dict: ``kinematics`` and ``compliance`` figures
    per axle, ``vehicle`` figures, ``ranges``: each figure beside its published range) and
    ``curves`` (DataFrame: test, load step, corner, toe, camber, wheel-centre motion)."""

    summary: dict
    curves: Any


def kc_rig(*, suspension: str | None = None, vehicle=None) -> KCResult:
    """The multibody SUV on the virtual kinematics-and-compliance rig (``mjroll kc``):
    ``suspension`` ``"compliant"`` or ``"rigid"`` (default: the vehicle's), ``vehicle`` a
    TOML file (its ``[suspension]`` overrides) or None for the built-in SUV."""
    from mjroll.multibody.kc import kc_frame, kc_report
    from mjroll.vehicle import load_vehicle

    veh = load_vehicle(vehicle)
    report = kc_report(suspension or veh.suspension.model, veh.suspension.overrides(),
                       brake_front_share=veh.brake_front_share, driven=veh.driven_axle)
    return KCResult({k: v for k, v in report.items() if k != "curves"}, kc_frame(report))


def tyre_point(fz_N, speed_mps, *, toe_deg=0.0, camber_deg=0.0, model="ebm",
               tir: str | os.PathLike | None = None):
    """A tyre model at one operating point of a left wheel of the car (``mjroll tyre
    eval``); returns a dict, or with array inputs a DataFrame with a row per point.

    ``fz_N`` vertical load [N] (> 0), ``speed_mps`` [m/s], ``toe_deg`` and ``camber_deg``
    [deg] as :func:`simulate` takes them (toe-in positive, camber negative top inboard: the
    front-left wheel of a run with the same settings). The tyre model sees the slip angle
    ``-toe`` and the camber in its own axes (``slip_angle_deg`` in the result). Forces and
    moments are in the tyre's axes (y left, z up): toe-in and negative camber give a
    negative lateral force (towards the car's centre line). ``model`` a name (``"ebm"``,
    ``"constant"``, ``"j2452"``, ``"mf61"`` with its ``tir`` file) or a tyre model object.
    """
    import numpy as np

    from mjroll.tyre import MODEL_NAMES, get_model
    from mjroll.vehicle import Alignment

    if isinstance(model, str):
        name = model.strip().lower()
        if name not in MODEL_NAMES:
            raise InputError(f"unknown tyre model {model!r} (choose from "
                             f"{', '.join(MODEL_NAMES)})", source="model")
        if tir is not None and name != "mf61":
            raise InputError("applies to the mf61 model only", source="tir")
        model = get_model(name, tir_path=tir) if name == "mf61" else get_model(name)
    arrays = [np.asarray(v, dtype=float) for v in (fz_N, speed_mps, toe_deg, camber_deg)]
    fz, v, toe, cam = np.broadcast_arrays(*arrays)
    # the run's mapping of a front-left wheel (mjroll.vehicle.Alignment.tyre_angles_rad)
    sign_alpha, sign_gamma = Alignment.from_deg(1.0, 1.0, 1.0, 1.0).tyre_angles_rad("FL")
    alpha = np.radians(toe) * math.copysign(1.0, sign_alpha) + 0.0    # + 0.0: no -0.0
    gamma = np.radians(cam) * math.copysign(1.0, sign_gamma) + 0.0
    r = model.evaluate(fz, v, alpha, gamma)
    out = {"model": model.name, "wheel": "left", "fz_N": fz, "speed_mps": v, "toe_deg": toe,
           "camber_deg": cam, "slip_angle_deg": np.degrees(alpha),
           "rolling_resistance_N": r.rolling_resistance_N, "lateral_force_N": r.lateral_force_N,
           "aligning_moment_Nm": r.aligning_moment_Nm, "loss_power_W": r.loss_power_W,
           "rrc": r.rrc}
    if r.contact_half_length_m is not None:
        out["contact_half_length_m"] = r.contact_half_length_m
    breakdown = r.loss_breakdown_W or {}
    if fz.ndim == 0:
        point = {k: (float(x) if isinstance(x, np.ndarray) else x) for k, x in out.items()}
        if breakdown:
            point["loss_breakdown_W"] = {k: float(x) for k, x in breakdown.items()}
        return point
    import pandas as pd

    frame = {k: np.broadcast_to(x, fz.shape).ravel() if isinstance(x, np.ndarray) else x
             for k, x in out.items()}
    frame.update({f"loss_{k}_W": np.broadcast_to(x, fz.shape).ravel()
                  for k, x in breakdown.items()})
    return pd.DataFrame(frame)


__all__ = ["KCResult", "alignment", "kc_rig", "simulate", "sweep_grid", "tyre_point"]

