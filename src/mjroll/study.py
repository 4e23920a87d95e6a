"""Studies beyond the certification cycles: one speed trace over different roads.

:func:`route_study` drives the multibody SUV (or the K&C-map vehicle) with one speed trace (a route's own driver
profile: speed limits and a comfort lateral acceleration, :func:`mjroll.road.route.route_cycle`)
over the cases of :func:`route_cases`:

* ``flat``: the flat straight road of the regulated cycles (no route at all);
* ``straight``: a straight smooth route of the same length, the route machinery on the flat
  road's geometry; it must give the flat road's figures (a check of the machinery);
* ``curves``: the route's curvature only, no grade or bank;
* ``route``: the route as it is (curves, grades, superelevation);
* ``iso A`` .. ``iso C``: the straight route with an ISO 8608 random surface of that class
  (:func:`mjroll.road.roughness.roughness_for_route`: isotropic coherence between the wheel
  tracks, a seed).

Each case reports the tyre model's rolling loss against the conventional approach (the fixed
coefficient times the static load, :func:`mjroll.run.conventional_reference`) and the drive
work split by mechanism (:data:`mjroll.energy.MECHANISMS`). The roughness effect is the
change of the drive work against the smooth straight route, fitted as
``dW = a IRI^2`` through the smooth road (the dissipated power goes with the profile's
variance, which for ISO 8608's waviness w = 2 goes with IRI^2), and set beside the field
result for passenger cars, about +2 % fuel per m/km of IRI (Chatti and Zaabar, NCHRP Report
720, 2012, :data:`NCHRP720_FUEL_PCT_PER_IRI`). docs/roads.md, "Study", discusses why the two
differ.

The study's own conditions (:data:`CONDITIONS`, stated in its output and figure): a warm
start (the tyres start at their operating condition, the ISO 28580 state, and then follow
the trace with the thermal model), where ``mjroll run`` starts cold, because the study
compares roads with one trace and sets the roughness effect beside field data taken with
warmed-up cars, and a cold start, a larger effect than any road's (docs/thermal.md), would
dominate every case alike; and aero drag on, where the paper's vehicle file has it off,
because it is part of the drive work on a real road. docs/glossary.md lists every
command's defaults.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

# Chatti, K. and Zaabar, I. (2012), "Estimating the effects of pavement condition on vehicle
# operating costs", NCHRP Report 720, Transportation Research Board: for a medium car about
# +2 % fuel consumption per m/km of IRI (at 88 km/h; Table 5 and the summary's figures).
NCHRP720_FUEL_PCT_PER_IRI = 2.0

ROUGHNESS_CLASSES = ("A", "B", "C")

# A study road shorter than this has no IRI worth the name (the golden car's response settles
# over tens of metres) and leaves the driver no room to reach speed.
MIN_STUDY_LENGTH_M = 100.0

# The study's tyre state and drag (module docstring), as its output states them.
THERMAL = "warm"
CONDITIONS = {
    "tyres": "warm start: the tyres start at their operating condition (the ISO 28580 "
             "state) and follow the trace with the thermal model; mjroll run starts cold "
             "(mjroll run ROUTE --warm-start is this study's route case)",
    "aero": "aero drag on (the vehicle file's [aero] enabled is overridden: drag is part of "
            "the drive work on a real road)",
}

# The mechanisms shown in the table and the figure, in the order of mjroll.energy.MECHANISMS.
MECHANISMS_SHOWN = ("rolling_resistance_J", "longitudinal_slip_J", "lateral_slip_J",
                    "tyre_vertical_J", "suspension_damping_J", "grade_J", "aero_J",
                    "brakes_J", "integrator_J", "residual_J")

# The share of the drive work that a rough road feeds: the tyres' rolling and radial losses
# and the dampers.
_ROUGHNESS_SINKS = ("rolling_loss_kJ", "tyre_vertical_kJ", "suspension_damping_kJ")


def head(route, length_m: float | None):
    """The first ``length_m`` of ``route`` (the whole route for None), smooth, without its
    recorded speed trace: a shorter study on the same geometry."""
    if length_m is None or length_m >= route.length_m:
        return route
    from mjroll.errors import InputError

    if not (math.isfinite(length_m) and length_m >= MIN_STUDY_LENGTH_M):
        raise InputError(f"must be at least {MIN_STUDY_LENGTH_M:g} m, got {length_m:g}",
                         source="--length-m")
    return route.head(length_m)


def route_cases(route, seed: int = 1) -> dict:
    """The study's roads for ``route`` (module docstring): name -> Route, or None for the
    flat road of the regulated cycles."""
    from mjroll.road.roughness import roughness_for_route
    from mjroll.road.route import route_from_rows

    s = np.arange(route.n) * route.ds_m
    straight = route_from_rows("straight", [0.0, route.length_m], ds_m=route.ds_m)
    curves = dataclasses.replace(
        route_from_rows("curves", s, curvature_1pm=route.curvature_1pm, ds_m=route.ds_m),
        source=f"{route.name}, curves only")
    out = {"flat": None, "straight": straight, "curves": curves,
           "route": dataclasses.replace(route, surface=None)}
    for cls in ROUGHNESS_CLASSES:
        out[f"iso {cls}"] = straight.with_surface(roughness_for_route(straight, cls, seed=seed))
    return out


def roughness_fit(iri_m_per_km, change_pct) -> float:
    """``a`` of the least-squares fit ``change_pct = a IRI^2`` through the smooth road's 0.

    Parameters: ``iri_m_per_km`` [m/km] and ``change_pct`` [%], one value per surface.
    The marginal effect at an IRI is ``2 a IRI`` per m/km."""
    iri = np.asarray(iri_m_per_km, dtype=float)
    dw = np.asarray(change_pct, dtype=float)
    return float(np.sum(iri ** 2 * dw) / np.sum(iri ** 4))


#: What a user of ``mjroll study routes`` can do about a route without a speed of its own.
STUDY_SPEED_REMEDY = ("study routes drives the route's own speed: give a route with a "
                      "speed_kmh or speed_limit_kmh column, or a GPS track with time stamps")


def route_study(route="rural", *, length_m: float | None = None, seed: int = 1,
                vehicle=None, progress=None, model: str = "multibody") -> dict:
    """Run the study (module docstring) and return its figures.

    Parameters
    ----------
    route : a route (:class:`mjroll.road.route.Route`, a file or a shipped example name);
        default the rural road (``roads/rural_road.csv``: 5 km, radii 120-600 m, limits
        100/70 km/h).
    length_m : study only the first ``length_m`` metres [m] (None: the whole route).
    seed : the seed of the ISO 8608 surfaces.
    vehicle : TOML path, Vehicle or None (the paper's SUV); aero drag is switched on.
    progress : ``progress(fraction)`` over the whole study, or None.
    model : the vehicle model that drives the roads: ``"multibody"`` (default) or
        ``"kcmap"`` (the K&C-map vehicle; any registered model that drives curves).

    Returns a dict: ``trace`` (name, duration, distance), ``cases`` (name -> figures, kJ),
    ``roughness`` (per class: IRI, drive-work change, the tyres' and dampers' share, the
    effect per m/km; the fit ``a`` and its marginal effects; the NCHRP 720 figure).
    """
    from mjroll.errors import InfeasibleError
    from mjroll.feasibility import ALLOW_HINT
    from mjroll.road import load_route
    from mjroll.road.iri import surface_report
    from mjroll.road.route import route_cycle
    from mjroll.run import run_cycle
    from mjroll.vehicle import load_vehicle

    base_route = head(load_route(route), length_m)
    cases = route_cases(base_route, seed)
    cyc = route_cycle(base_route, remedy=STUDY_SPEED_REMEDY)
    veh = load_vehicle(vehicle) if not hasattr(vehicle, "aero") else vehicle
    veh = dataclasses.replace(veh, aero=dataclasses.replace(veh.aero, enabled=True))
    # the trace on the route itself, the most demanding case, checked before any run
    from mjroll import feasibility
    from mjroll.run import make_tyre

    tyre = make_tyre(veh)[1]
    first = feasibility.check_trace(cyc, veh, mu=feasibility.tyre_mu(tyre),
                                    rrc=feasibility.tyre_rrc(tyre), road=base_route).first()
    if first is not None:
        raise InfeasibleError(f"{first.message} (study routes drives the route's own speed "
                              "trace: try another route or --length-m)", time_s=first.time_s)
    rows = {}
    for i, (name, rt) in enumerate(cases.items()):
        opts = {} if rt is None else {"route": rt}
        if progress is not None:
            opts["progress"] = (lambda f, i=i: progress((i + f) / len(cases)))
        try:
            s = run_cycle(cyc, model, vehicle=veh, options=opts, thermal=THERMAL).summary
        except InfeasibleError as exc:
            # the study has no --allow-infeasible: say what it does have
            exc.args = (f"{str(exc).replace(ALLOW_HINT, '')} ({name} case; study routes "
                        "drives the route's own speed trace: try another route or "
                        "--length-m)",)
            raise
        m = s["energy_by_mechanism_J"]
        cause = s["rolling_loss_vs_conventional_by_cause_J"]
        iri = None
        if rt is not None and rt.surface is not None:
            iri = float(np.mean([t["iri_m_per_km"] for t in surface_report(rt.surface)]))
        rows[name] = {
            "rolling_loss_kJ": s["rolling_loss_J"] / 1e3,
            "conventional_kJ": s["rolling_loss_conventional_J"] / 1e3,
            "vs_conventional_pct": 100.0 * s["rolling_loss_rel_diff"],
            "thermal_off_kJ": s["rolling_loss_thermal_off_J"] / 1e3,
            "thermal_off_vs_conventional_pct": 100.0 * s["thermal_off_vs_conventional_rel"],
            "warm_start_temperature_kJ": cause["temperature"] / 1e3,
            "warm_start_pressure_kJ": cause["pressure"] / 1e3,
            "drive_work_kJ": s["energy_audit_J"]["drive_work_J"] / 1e3,
            "energy_residual_rel": s["energy_balance_residual_rel"],
            "iri_m_per_km": iri,
            "lateral_offset_max_m": s.get("lateral_offset_max_m"),
            **{k[:-2] + "_kJ": m[k] / 1e3 for k in MECHANISMS_SHOWN},
        }
    base = rows["straight"]
    per_class = {}
    for cls in ROUGHNESS_CLASSES:
        q = rows[f"iso {cls}"]
        dw = 100.0 * (q["drive_work_kJ"] / base["drive_work_kJ"] - 1.0)
        sinks = 100.0 * sum(q[k] - base[k] for k in _ROUGHNESS_SINKS) / base["drive_work_kJ"]
        per_class[cls] = {"iri_m_per_km": q["iri_m_per_km"], "drive_work_change_pct": dw,
                          "tyres_and_dampers_pct": sinks,
                          "change_pct_per_iri": dw / q["iri_m_per_km"]}
    a = roughness_fit([p["iri_m_per_km"] for p in per_class.values()],
                      [p["drive_work_change_pct"] for p in per_class.values()])
    cs = cyc.stats()
    return {
        "trace": {"name": cyc.name, "duration_s": cs.duration_s, "distance_m": cs.distance_m,
                  "mean_speed_kmh": cs.mean_speed_kmh, "max_speed_kmh": cs.max_speed_kmh},
        "route": {"name": base_route.name, "source": base_route.source,
                  "length_m": base_route.length_m},
        "seed": seed,
        "vehicle": f"{model} SUV, aero drag on, tyres: warm start",
        "model": model,
        "conditions": dict(CONDITIONS),
        "cases": rows,
        "roughness": {
            "classes": per_class,
            "fit_pct_per_iri2": a,
            "marginal_pct_per_iri": {str(x): 2.0 * a * x for x in (2, 4, 8)},
            "nchrp720_fuel_pct_per_iri": NCHRP720_FUEL_PCT_PER_IRI,
        },
    }


def study_frame(result: dict):
    """The study's table: one row per case (kJ, %, m/km)."""
    import pandas as pd

    frame = pd.DataFrame.from_dict(result["cases"], orient="index")
    frame.index.name = "case"
    return frame.reset_index()


def study_figure(result: dict):
    """Two panels: the drive work by mechanism per case (the rolling resistance's warm-start
    temperature and pressure share hatched); the roughness effect against IRI with the fit
    and the NCHRP 720 field figure."""
    from matplotlib import colormaps
    from matplotlib.figure import Figure

    cases = result["cases"]
    names = list(cases)
    fig = Figure(figsize=(13, 5.6), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2, width_ratios=[3, 2])
    x = np.arange(len(names))
    bottom_pos = np.zeros(len(names))
    bottom_neg = np.zeros(len(names))
    cmap = colormaps["tab10"]
    for j, k in enumerate(MECHANISMS_SHOWN):
        vals = np.array([cases[n][k[:-2] + "_kJ"] for n in names])
        base = np.where(vals >= 0.0, bottom_pos, bottom_neg)
        ax1.bar(x, vals, bottom=base, color=cmap(j % 10), label=k[:-2].replace("_", " "))
        if k == "rolling_resistance_J":
            extra = np.array([cases[n].get("warm_start_temperature_kJ", 0.0)
                              + cases[n].get("warm_start_pressure_kJ", 0.0) for n in names])
            shown = np.clip(extra, 0.0, np.maximum(vals, 0.0))
            ax1.bar(x, shown, bottom=base + np.maximum(vals, 0.0) - shown, facecolor="none",
                    edgecolor="0.1", hatch="///", lw=0.0,
                    label="of it: tyre temperature and pressure (warm start)")
        bottom_pos += np.where(vals >= 0.0, vals, 0.0)
        bottom_neg += np.where(vals < 0.0, vals, 0.0)
    ax1.set_xticks(x, names)
    # room above the tallest stack and below the lowest (nothing cut off)
    hi, lo = float(bottom_pos.max()), float(min(bottom_neg.min(), 0.0))
    ax1.set_ylim(lo - 0.02 * (hi - lo), hi + 0.05 * (hi - lo))
    ax1.set_ylabel("drive work by mechanism [kJ]")
    tr = result["trace"]
    ax1.set_title(f"{result['route']['name']}: {tr['distance_m'] / 1e3:.1f} km, "
                  f"{tr['duration_s']:.0f} s; {result.get('model', 'multibody')} SUV, aero "
                  "drag on, tyres: warm start", fontsize=10)
    ax1.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0),
               title="mechanism", title_fontsize=8)
    ax1.grid(axis="y", alpha=0.3)
    r = result["roughness"]
    iri = np.array([c["iri_m_per_km"] for c in r["classes"].values()])
    dw = np.array([c["drive_work_change_pct"] for c in r["classes"].values()])
    xs = np.linspace(0.0, max(8.0, float(iri.max()) * 1.1), 100)
    ax2.plot(iri, dw, "o", color="C0", label="mjroll: drive work, ISO 8608 A, B, C")
    for cls, xi, yi in zip(r["classes"], iri, dw):
        ax2.annotate(cls, (xi, yi), textcoords="offset points", xytext=(6, -12))
    ax2.plot(xs, r["fit_pct_per_iri2"] * xs ** 2, "-", color="C0",
             label=f"fit {r['fit_pct_per_iri2']:.4f} % IRI$^2$")
    ax2.plot(xs, r["nchrp720_fuel_pct_per_iri"] * xs, "--", color="0.4",
             label="NCHRP 720: about +2 % fuel per m/km")
    ax2.set_xlabel("IRI [m/km]")
    ax2.set_ylabel("change against the smooth straight road [%]")
    ax2.set_title("roughness effect (drive work; field data: fuel)", fontsize=10)
    ax2.legend(fontsize=8, loc="upper left")
    ax2.grid(alpha=0.3)
    return fig


def write_route_study(result: dict, out_dir) -> list:
    """``routes.csv``, ``routes.png`` and ``summary.json`` into ``out_dir`` (each atomically;
    inside :func:`mjroll.output.transaction` they appear together)."""
    from mjroll.output import write_table_figure_summary

    return write_table_figure_summary(out_dir, "routes", study_frame(result),
                                      study_figure(result), result)
