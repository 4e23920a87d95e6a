"""The paper's figures for one run (Davari et al. 2017, Figs. 3, 8-13) and the run's tyre
temperature figures, as PNG files.

Each ``fig*`` function takes a :class:`mjroll.run.RunResult` and returns a matplotlib
``Figure`` (no pyplot, so no display is needed); :func:`run_figures` writes them all
atomically.

The paper's figures are drawn as the paper has its tyres: at their operating condition
(thermal off, docs/glossary.md), whatever the run's own thermal mode; a cold or warm
start's rolling resistance is the thermal-off one times the thermal model's multiplier, so
the thermal-off series come out of the run's own (:func:`mjroll.run.operating_condition_series`).
``tyres="run"`` asks otherwise: the run's own series beside the thermal-off ones. A run
with the thermal model gets its own figures as well: the tyres' temperatures
(:func:`fig_tyre_thermal`) and its loss against the conventional approach split into the
loads and alignment, the tyre temperature and the inflation pressure
(:func:`fig_thermal_split`).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from mjroll.vehicle import CORNERS

# The paper numbers the rolling-resistance figure by cycle (Fig. 9 NEDC, 10 FTP-75, 11
# HWFET); the file has one name for every cycle, the paper's number is in its title.
_RR_FIGURE_NUMBER = {"nedc": "9", "ftp75": "10", "hwfet": "11"}
PAPER_CYCLES = tuple(_RR_FIGURE_NUMBER)
RR_FIGURE_NAME = "fig09-11_rolling_resistance.png"
PROPOSED_COLOUR = "tab:blue"      # the paper: blue = proposed, red = conventional
CONVENTIONAL_COLOUR = "tab:red"
RUN_COLOUR = "tab:purple"         # the run's own tyre state (cold or warm start)
TEMPERATURE_COLOUR = "tab:orange"
PRESSURE_COLOUR = "tab:olive"

# The reference levels' names in every figure (docs/glossary.md).
CONVENTIONAL_LABEL = "conventional: static loads, no alignment"
THERMAL_OFF_LABEL = "proposed: dynamic loads and alignment, thermal off"
LOADS_LABEL = "dynamic loads and alignment"
TEMPERATURE_LABEL = "tyre temperature"
PRESSURE_LABEL = "inflation pressure"

CYCLE_NAMES = {"nedc": "NEDC", "ftp75": "FTP-75", "hwfet": "HWFET", "udds": "UDDS",
               "us06": "US06", "wltc3b": "WLTC class 3b"}
MODEL_NAMES = {"halfcar": "half-car", "multibody": "multibody", "kcmap": "K&C map",
               "conventional": "conventional"}
#: the vehicle models whose toe and camber come from a suspension (the multibody car's
#: linkages, or its K&C maps, mjroll.kcmap): the others' are static by construction
DYNAMIC_ALIGNMENT_MODELS = ("multibody", "kcmap")
TYRES_CHOICES = ("operating", "run")


def _figure(rows: int, height: float = 2.1, width: float = 9.0):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(width, 0.9 + height * rows), layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, axes


def cycle_label(summary: dict) -> str:
    """The cycle as a person names it ("NEDC", "FTP-75"), or "route NAME (trace)"."""
    name = str(summary.get("cycle", ""))
    if summary.get("route") is not None:
        return f"route {name}"
    return CYCLE_NAMES.get(name.lower(), name)


def is_paper_cycle(summary: dict) -> bool:
    return summary.get("route") is None and str(summary.get("cycle", "")).lower() in PAPER_CYCLES


def thermal_label(summary: dict) -> str:
    """The run's tyre state in the glossary's words: "thermal off", "warm start at 25 degC
    ambient", "cold start from 25 degC at 25 degC ambient"."""
    mode = summary.get("thermal_mode", "off")
    if mode == "off":
        return "thermal off"
    amb = summary.get("ambient_degC")
    amb = f" at {amb:.0f} degC ambient" if amb is not None else ""
    if mode == "warm":
        return f"warm start{amb}"
    start = summary.get("tyre_start_degC")
    start = f" from {start:.0f} degC" if start is not None else ""
    return f"cold start{start}{amb}"


def run_line(summary: dict) -> str:
    """The run's inputs on one line: cycle or route, model, tyre, static alignment."""
    s = summary
    return (f"{cycle_label(s)}, {MODEL_NAMES.get(s.get('model'), s.get('model'))} model, "
            f"tyre {s.get('tyre_model')}, toe {s['toe_front_deg']:+.2f}/"
            f"{s['toe_rear_deg']:+.2f} deg, camber {s['camber_front_deg']:+.2f}/"
            f"{s['camber_rear_deg']:+.2f} deg (front/rear)")


def title(fig, what: str, detail: str, fontsize: float = 9.0) -> None:
    """A suptitle of two parts: ``what`` the figure shows, then ``detail`` wrapped to the
    figure's width (a title longer than the figure would be cut off at both edges)."""
    width_in = fig.get_figwidth()
    # a character of DejaVu Sans is about 0.58 em wide on average
    chars = max(40, int(width_in * 72.0 / (0.6 * fontsize)) - 4)
    lines = textwrap.wrap(what, chars) + textwrap.wrap(detail, chars)
    fig.suptitle("\n".join(lines), fontsize=fontsize)


def _paper_title(fig, result, number: str | None, what: str, tyres: str) -> None:
    s = result.summary
    head = f"Fig. {number}: {what}" if number and is_paper_cycle(s) else what[:1].upper() + what[1:]
    if s.get("thermal_mode", "off") == "off":
        state = "tyres at their operating condition (thermal off, the paper's assumption)"
    elif tyres == "operating":
        state = ("tyres at their operating condition (thermal off, the paper's assumption; "
                 f"this run's {thermal_label(s)}: tyre_thermal_split.png)")
    else:
        state = f"thermal off and this run's {thermal_label(s)}"
    title(fig, head, f"{run_line(s)}; {state}")


def _axle(cols, pattern: str, axle: str) -> np.ndarray:
    a, b = ("FL", "FR") if axle == "front" else ("RL", "RR")
    return (np.asarray(cols[pattern.format(w=a)], dtype=float)
            + np.asarray(cols[pattern.format(w=b)], dtype=float))


def _check_tyres(tyres: str) -> None:
    if tyres not in TYRES_CHOICES:
        raise ValueError(f"tyres must be one of {TYRES_CHOICES}, got {tyres!r}")


def _has_thermal(result) -> bool:
    return (result.summary.get("thermal_mode", "off") != "off"
            and "rr_scale_FL" in result.timeseries)


def _cumulative(t: np.ndarray, p: np.ndarray, total: float | None = None) -> np.ndarray:
    """The trapezoid integral of ``p`` from the start; with ``total`` it is scaled to end
    there (the run's own integral: a multibody run integrates at its time step, finer than
    the stored series, and the figure shows the summary's number)."""
    e = np.concatenate(([0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(t))))
    if total is not None and e[-1] != 0.0:
        e = e * (total / e[-1])
    return e


def _pct(v: float, sign: bool = True) -> str:
    """A per-cent number for a figure: one decimal; two significant digits below 0.05."""
    if abs(v) < 0.05 and v != 0.0:
        return f"{v:+.2g}" if sign else f"{v:.2g}"
    return f"{v:+.1f}" if sign else f"{v:.1f}"


def _legend_right(ax, **kw):
    """A legend beside the axes, outside the data (constrained layout makes room)."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                     fontsize=8, **kw)


# --- Fig. 3 ----------------------------------------------------------------------------------
# left and right wheels closer than this are drawn as one line, named for both
_SAME_ANGLE_DEG = 1e-3


def fig03_dynamic_alignment(result):
    """Fig. 3: speed, dynamic camber and toe of each wheel over the run (multibody model:
    its toe and camber come out of the linkages; right wheels dashed)."""
    from matplotlib.figure import Figure

    ts = result.timeseries
    t = ts["time_s"].to_numpy()
    fig = Figure(figsize=(9.0, 7.6), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    ax[0].plot(t, ts["speed_mps"].to_numpy() * 3.6, color="k", lw=1.0, label="vehicle")
    if "speed_target_mps" in ts.columns:
        ax[0].plot(t, ts["speed_target_mps"].to_numpy() * 3.6, color="tab:red", ls="--",
                   lw=0.8, label="speed trace")
    ax[0].set_ylabel("(a) speed [km/h]")
    _legend_right(ax[0])
    styles = {"FL": ("tab:blue", "-"), "FR": ("tab:cyan", "--"), "RL": ("tab:red", "-"),
              "RR": ("tab:orange", "--")}
    for a, q, label in ((ax[1], "camber", "(b) camber [deg]\n(top inboard -)"),
                        (ax[2], "toe", "(c) toe [deg]\n(toe-in +)")):
        for left, right in (("FL", "FR"), ("RL", "RR")):
            # in straight-line driving the right wheels mirror the left ones: one line
            same = np.max(np.abs(ts[f"{q}_{left}_deg"].to_numpy()
                                 - ts[f"{q}_{right}_deg"].to_numpy())) <= _SAME_ANGLE_DEG
            for c in ((left,) if same else (left, right)):
                colour, ls = styles[c]
                a.plot(t, ts[f"{q}_{c}_deg"].to_numpy(), color=colour, ls=ls, lw=0.9,
                       label=f"{left} = {right} (within {_SAME_ANGLE_DEG:g} deg)" if same
                       else c)
        a.set_ylabel(label)
        _legend_right(a)
    for a in ax:
        a.grid(alpha=0.3)
    ax[-1].set_xlabel("time [s]")
    s = result.summary
    number = "3" if str(s.get("cycle", "")).lower() in PAPER_CYCLES + ("eudc+ece15",) else None
    head = "dynamic wheel alignment (toe and camber from the linkages)"
    title(fig, f"Fig. {number}: {head}" if number else head[:1].upper() + head[1:],
          run_line(s), fontsize=10)
    return fig


# --- Fig. 8 ----------------------------------------------------------------------------------
def fig08_body_dynamics(result):
    """Fig. 8: speed and acceleration, pitch, heave and the axle loads over the cycle."""
    ts = result.timeseries
    t = ts["time_s"].to_numpy()
    fig, ax = _figure(4)
    ax[0].plot(t, ts["speed_mps"] * 3.6, color="k", lw=0.8)
    ax[0].set_ylabel("speed [km/h]")
    twin = ax[0].twinx()
    twin.plot(t, ts["accel_mps2"], color="tab:green", lw=0.6)
    twin.set_ylabel("accel. [m/s$^2$]", color="tab:green")
    ax[1].plot(t, np.degrees(ts["pitch_rad"]), lw=0.8)
    ax[1].set_ylabel("pitch [deg]\n(nose-down +)")
    ax[2].plot(t, ts["heave_m"] * 1e3, lw=0.8)
    ax[2].set_ylabel("heave [mm]\n(up +)")
    front, rear = _axle(ts, "fz_{w}_N", "front"), _axle(ts, "fz_{w}_N", "rear")
    ax[3].plot(t, front, lw=0.8, color="tab:blue", label="front axle")
    ax[3].plot(t, rear, lw=0.8, color="tab:orange", label="rear axle")
    if result.vehicle is not None:
        f0, r0 = result.vehicle.static_axle_loads_N()
        ax[3].axhline(f0, color="tab:blue", ls=":", lw=0.8, label="front, static")
        ax[3].axhline(r0, color="tab:orange", ls=":", lw=0.8, label="rear, static")
    ax[3].set_ylabel("axle load [N]")
    _legend_right(ax[3])
    ax[-1].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
    s = result.summary
    what = "Fig. 8: body dynamics and axle loads" if is_paper_cycle(s) else \
        "Body dynamics and axle loads"
    title(fig, what, f"{run_line(s)}; tyres: {thermal_label(s)} (the motion as run)")
    return fig


# --- Figs. 9-11 ------------------------------------------------------------------------------
def fig09_rolling_resistance(result, tyres: str = "operating"):
    """Figs. 9-11: front and rear axle rolling resistance, proposed (thermal off) against
    conventional; with ``tyres="run"`` also the run's own (cold or warm start)."""
    _check_tyres(tyres)
    ts = result.timeseries
    t = ts["time_s"].to_numpy()
    op = _operating(result)
    fig, ax = _figure(2, height=2.6)
    own = tyres == "run" and _has_thermal(result)
    for a, axle in zip(ax, ("front", "rear")):
        a.plot(t, _axle(ts, "rolling_resistance_conv_{w}_N", axle), color=CONVENTIONAL_COLOUR,
               lw=0.8, label=CONVENTIONAL_LABEL)
        a.plot(t, _axle(op, "rolling_resistance_{w}_N", axle), color=PROPOSED_COLOUR,
               lw=0.6, label=THERMAL_OFF_LABEL)
        if own:
            a.plot(t, _axle(ts, "rolling_resistance_{w}_N", axle), color=RUN_COLOUR, lw=0.6,
                   label=f"proposed, {thermal_label(result.summary)}: + tyre temperature "
                   "and pressure")
        a.set_ylabel(f"{axle} axle $F_r$ [N]")
        a.grid(alpha=0.3)
    handles, labels = ax[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=1 if own else 2, fontsize=8)
    ax[-1].set_xlabel("time [s]")
    number = _RR_FIGURE_NUMBER.get(str(result.summary.get("cycle", "")).lower())
    _paper_title(fig, result, number, "axle rolling resistance, proposed against "
                 "conventional", tyres)
    return fig


def _operating(result) -> dict:
    from mjroll.run import operating_condition_series

    return operating_condition_series(result.timeseries)


# --- Fig. 12 ---------------------------------------------------------------------------------
def fig12_load_sensitivity(result, tyres: str = "operating"):
    """Fig. 12: load sensitivity -- rolling resistance change against load change.

    For every sample with the car moving, the relative change of an axle's rolling
    resistance (proposed over conventional, minus 1) is plotted against the relative change
    of its load. A load-proportional tyre (constant RRC) lies on the diagonal; the tyre's
    load sensitivity bends the cloud away from it, and toe/camber shift it. Drawn at the
    operating condition (thermal off) unless ``tyres="run"``: a cold start would lift the
    whole cloud by its multiplier, which is no load sensitivity.
    """
    from matplotlib.figure import Figure

    _check_tyres(tyres)
    ts = result.timeseries
    series = ts if tyres == "run" else _operating(result)
    moving = ts["speed_target_mps"].to_numpy() > 1.0
    fig = Figure(figsize=(9.0, 4.6), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    own = tyres == "run" and _has_thermal(result)
    for a, axle in zip(axes, ("front", "rear")):
        fz = _axle(ts, "fz_{w}_N", axle)[moving]
        frr = _axle(series, "rolling_resistance_{w}_N", axle)[moving]
        conv = _axle(ts, "rolling_resistance_conv_{w}_N", axle)[moving]
        if result.vehicle is not None:
            f0, r0 = result.vehicle.static_axle_loads_N()
            fz0 = f0 if axle == "front" else r0
        else:
            fz0 = float(np.median(fz)) if fz.size else 1.0
        dfz = fz / fz0 - 1.0
        ok = conv > 0
        drr = frr[ok] / conv[ok] - 1.0
        what = (f"proposed ({thermal_label(result.summary)}) / conventional" if own
                else "proposed (thermal off) / conventional")
        a.scatter(dfz[ok] * 100, drr * 100, s=2, color=RUN_COLOUR if own else PROPOSED_COLOUR,
                  alpha=0.4, label=what)
        if dfz.size:
            lim = np.array([dfz.min(), dfz.max()]) * 100
            a.plot(lim, lim, color="k", lw=0.8, ls="--", label="load-proportional tyre")
        if drr.size:
            a.set_title(f"{axle} axle: max |F_r / F_r,conv - 1| {np.abs(drr).max():.1%}",
                        fontsize=9)
        a.set_xlabel("axle load change against static [%]")
        a.grid(alpha=0.3)
    axes[0].set_ylabel("rolling resistance change\nagainst conventional [%]")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize=8,
               markerscale=4)
    _paper_title(fig, result, "12", "load sensitivity", tyres)
    return fig


# --- Fig. 13 ---------------------------------------------------------------------------------
def fig13_power_loss_difference(result, tyres: str = "operating"):
    """Fig. 13: loss power of the proposed approach minus the conventional one, and the
    running relative difference of the cumulated rolling loss (thermal off unless
    ``tyres="run"``); the end value is the summary's."""
    _check_tyres(tyres)
    ts = result.timeseries
    s = result.summary
    t = ts["time_s"].to_numpy()
    own = tyres == "run" and _has_thermal(result)
    op = _operating(result)
    conv = sum(ts[f"loss_power_conv_{c}_W"].to_numpy() for c in CORNERS)
    curves = [("thermal off", sum(op[f"loss_power_{c}_W"] for c in CORNERS), PROPOSED_COLOUR,
               s.get("rolling_loss_thermal_off_J", s["rolling_loss_J"]))]
    if own:
        curves.append((thermal_label(s), sum(ts[f"loss_power_{c}_W"].to_numpy()
                                             for c in CORNERS), RUN_COLOUR, s["rolling_loss_J"]))
    fig, ax = _figure(2, height=2.6)
    e_c = _cumulative(t, conv, s.get("rolling_loss_conventional_J"))
    for name, prop, colour, total in curves:
        label = f"proposed, {name}"
        if own and name != "thermal off":
            label += ": + tyre temperature and pressure"
        ax[0].plot(t, prop - conv, lw=0.6, color=colour, label=label)
        e_p = _cumulative(t, prop, total)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(e_c > 0, e_p / e_c - 1.0, np.nan) * 100
        end = (total / s["rolling_loss_conventional_J"] - 1.0) * 100 \
            if s.get("rolling_loss_conventional_J") else rel[-1]
        ax[1].plot(t, rel, lw=0.8, color=colour, label=f"{label}: {_pct(end)} % at the end")
    ax[0].axhline(0.0, color="0.5", lw=0.5)
    ax[1].axhline(0.0, color="0.5", lw=0.5)
    ax[0].set_ylabel("$P_{prop} - P_{conv}$ [W]")
    ax[1].set_ylabel("cumulative loss,\nproposed vs conv. [%]")
    finite = np.isfinite(rel)
    if finite.any():
        # the first seconds divide by a loss near zero: scale the axis to the rest
        late = rel[finite][int(0.05 * finite.sum()):]
        lo, hi = float(np.min(late)), float(np.max(late))
        pad = max(0.1, 0.1 * (hi - lo))
        if own:
            first = curves[0]
            e0 = _cumulative(t, first[1], first[3])
            with np.errstate(divide="ignore", invalid="ignore"):
                r0 = np.where(e_c > 0, e0 / e_c - 1.0, np.nan)
            r0 = r0[finite][int(0.05 * finite.sum()):]
            lo, hi = min(lo, float(np.nanmin(r0)) * 100), max(hi, float(np.nanmax(r0)) * 100)
        ax[1].set_ylim(lo - pad, hi + pad)
    ax[-1].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
    handles, labels = ax[1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=1, fontsize=8)
    _paper_title(fig, result, "13", "loss power and cumulative rolling loss, proposed minus "
                 "conventional", tyres)
    return fig


# --- the run's tyre state --------------------------------------------------------------------
# Left and right tyres that agree to these (the half-car's always do; the multibody car's
# do within round-off in straight-line driving) are drawn as one line, named for both.
_SAME = {"tread_temp_{w}_degC": 0.01, "gas_temp_{w}_degC": 0.01,
         "inflation_pressure_{w}_kPa": 0.01, "rr_scale_{w}": 1e-4}


def _pairs_coincide(ts, left: str, right: str) -> bool:
    return all(np.max(np.abs(ts[p.format(w=left)].to_numpy(dtype=float)
                             - ts[p.format(w=right)].to_numpy(dtype=float))) <= tol
               for p, tol in _SAME.items())


def fig_tyre_thermal(result):
    """The tyres' warm-up: tread and gas temperature, inflation pressure and the rolling
    resistance multiplier of each wheel (runs with the thermal model, mjroll.tyre.thermal).
    Left and right tyres that coincide (within :data:`_SAME`) are one line, "FL = FR"."""
    ts = result.timeseries
    t = ts["time_s"].to_numpy()
    fig, ax = _figure(5, height=1.7)
    ax[0].plot(t, ts["speed_mps"] * 3.6, color="k", lw=0.7)
    ax[0].set_ylabel("speed\n[km/h]")
    ax[0].grid(alpha=0.3)
    ax = ax[1:]
    colours = {"FL": "tab:blue", "FR": "tab:cyan", "RL": "tab:red", "RR": "tab:orange"}
    lines = []
    for left, right in (("FL", "FR"), ("RL", "RR")):
        if _pairs_coincide(ts, left, right):
            lines.append((left, f"{left} = {right} (within 0.01 degC, 0.01 kPa)", "-"))
        else:
            lines += [(left, left, "-"), (right, right, "--")]
    for c, label, ls in lines:
        style = {"color": colours[c], "lw": 0.9, "ls": ls, "label": label}
        ax[0].plot(t, ts[f"tread_temp_{c}_degC"], **style)
        ax[1].plot(t, ts[f"gas_temp_{c}_degC"], **style)
        ax[2].plot(t, ts[f"inflation_pressure_{c}_kPa"], **style)
        ax[3].plot(t, ts[f"rr_scale_{c}"], **style)
    s = result.summary
    for a, label in zip(ax, ("tread and carcass\n[degC]", "inflation gas\n[degC]",
                             "inflation pressure\n[kPa, gauge]",
                             "RR multiplier\n$s = f_T f_p$ [-]")):
        a.set_ylabel(label)
        a.grid(alpha=0.3)
    ref = ax[3].axhline(1.0, color="k", lw=0.6, ls=":", label="operating condition (s = 1)")
    ax[3].set_xlabel("time [s]")
    _legend_right(ax[0])
    _legend_right(ax[3], handles=[ref])
    what = f"Tyre temperature and pressure: {thermal_label(s)}"
    detail = run_line(s)
    if s.get("cold_start_penalty_rel") is not None and s.get("thermal_mode") == "cold":
        detail += (f"; rolling loss {s['cold_start_penalty_rel']:+.1%} against the warm start, "
                   f"{s['cold_vs_thermal_off_rel']:+.1%} against thermal off")
    elif s.get("rolling_loss_thermal_off_J"):
        rel = s["rolling_loss_J"] / s["rolling_loss_thermal_off_J"] - 1.0
        detail += f"; rolling loss {rel:+.1%} against thermal off"
    title(fig, what, detail)
    return fig


def thermal_split(summary: dict) -> list[tuple[str, float, float, float, float]]:
    """The loss of each reference level against the conventional approach, by cause:
    ``(level, loads_and_alignment, temperature, pressure, total)`` in J for thermal off,
    the warm start and the cold start (those the summary has), from the summary's
    ``rolling_loss_thermal_off_J`` and ``*_extra_by_cause_J`` (docs/glossary.md)."""
    s = summary
    conv = s["rolling_loss_conventional_J"]
    off = s.get("rolling_loss_thermal_off_J", s["rolling_loss_J"])
    rows = [("thermal off", off - conv, 0.0, 0.0, off - conv)]
    for mode, key in (("warm", "rolling_loss_warm_J"), ("cold", "rolling_loss_cold_J")):
        cause = s.get(f"{mode}_extra_by_cause_J")
        if cause is None or s.get(key) is None:
            continue
        name = "warm start" if mode == "warm" else "cold start"
        if mode == "cold" and s.get("tyre_start_degC") is not None:
            name += f"\nfrom {s['tyre_start_degC']:.0f} degC"
        rows.append((name, off - conv, float(cause["temperature"]), float(cause["pressure"]),
                     float(s[key]) - conv))
    return rows


def fig_thermal_split(result):
    """A run with the thermal model: the cumulative rolling loss of the conventional
    approach, of thermal off and of the run (left), and each level's difference from the
    conventional split into loads and alignment, tyre temperature and inflation pressure
    (right: stacked bars, per cent of the conventional loss; the numbers are the summary's)."""
    from matplotlib.figure import Figure

    ts = result.timeseries
    s = result.summary
    t = ts["time_s"].to_numpy()
    op = _operating(result)
    fig = Figure(figsize=(10.0, 4.6), layout="constrained")
    ax_e, ax_b = fig.subplots(1, 2, width_ratios=(1.3, 1.0))
    conv_J = s["rolling_loss_conventional_J"]
    for label, p, colour, total in (
            (CONVENTIONAL_LABEL, sum(ts[f"loss_power_conv_{c}_W"].to_numpy() for c in CORNERS),
             CONVENTIONAL_COLOUR, conv_J),
            (THERMAL_OFF_LABEL, sum(op[f"loss_power_{c}_W"] for c in CORNERS), PROPOSED_COLOUR,
             s.get("rolling_loss_thermal_off_J")),
            (f"proposed, {thermal_label(s)}", sum(ts[f"loss_power_{c}_W"].to_numpy()
                                                  for c in CORNERS), RUN_COLOUR,
             s["rolling_loss_J"])):
        ax_e.plot(t, _cumulative(t, p, total) / 1e3, color=colour, lw=1.0, label=label)
    ax_e.set_xlabel("time [s]")
    ax_e.set_ylabel("cumulative rolling loss [kJ]")
    ax_e.grid(alpha=0.3)
    ax_e.set_title("rolling loss over the run", fontsize=9)

    rows = thermal_split(s)
    y = np.arange(len(rows))[::-1]
    for j, (label, colour) in enumerate(((LOADS_LABEL, PROPOSED_COLOUR),
                                         (TEMPERATURE_LABEL, TEMPERATURE_COLOUR),
                                         (PRESSURE_LABEL, PRESSURE_COLOUR))):
        vals = np.array([r[1 + j] for r in rows]) / conv_J * 100
        left = (np.zeros(len(rows)) if j == 0 else
                np.array([sum(max(r[1 + k], 0.0) for k in range(j)) for r in rows]) / conv_J * 100)
        ax_b.barh(y, vals, left=np.where(vals >= 0, left, 0.0), height=0.6, color=colour,
                  label=label)
    totals = np.array([r[4] for r in rows]) / conv_J * 100
    for yi, tot, r in zip(y, totals, rows):
        parts = " + ".join(_pct(100 * v / conv_J, sign=False) for v in r[1:4])
        text = f"{_pct(tot)} %" if r[2] == r[3] == 0.0 else f"{_pct(tot)} %\n({parts})"
        ax_b.annotate(text, (max(tot, 0.0), yi), xytext=(4, 0),
                      textcoords="offset points", va="center", fontsize=8)
    ax_b.set_yticks(y, [r[0] for r in rows])
    ax_b.axvline(0.0, color="k", lw=0.8)
    hi = max(float(np.max(totals)), 1.0)
    lo = min(float(np.min([r[1] for r in rows])) / conv_J * 100, 0.0)
    ax_b.set_xlim(lo - 0.05 * (hi - lo), hi + 0.35 * (hi - lo))
    ax_b.set_ylim(-0.6, len(rows) - 0.4)
    ax_b.set_xlabel("rolling loss against conventional [%]")
    ax_b.set_title(f"by cause (conventional {conv_J / 1e3:.1f} kJ)", fontsize=9)
    ax_b.grid(axis="x", alpha=0.3)
    h1, l1 = ax_e.get_legend_handles_labels()
    h2, l2 = ax_b.get_legend_handles_labels()
    fig.legend(h1 + h2, l1 + l2, loc="outside lower center", ncol=2, fontsize=8)
    title(fig, f"Rolling loss by cause: {thermal_label(s)} against thermal off and the "
          "conventional approach", run_line(s))
    return fig


def run_figures(result, out_dir, tyres: str = "operating") -> list[Path]:
    """Write the paper's Figs. 3 (multibody runs), 8-13 of a run into ``out_dir`` as PNG,
    drawn at the tyres' operating condition (thermal off) unless ``tyres="run"``; and a
    run with the thermal model's own figures, ``tyre_thermal.png`` (temperatures) and
    ``tyre_thermal_split.png`` (the loss by cause). Returns the paths. The names are the
    same for every cycle (the rolling-resistance figure is :data:`RR_FIGURE_NAME`, the
    paper's number for the cycle in its title)."""
    from mjroll.output import save_figure

    _check_tyres(tyres)
    out = Path(out_dir)
    # (file, function, whether it takes ``tyres``)
    figures = [
        ("fig08_body_dynamics.png", fig08_body_dynamics, False),
        (RR_FIGURE_NAME, fig09_rolling_resistance, True),
        ("fig12_load_sensitivity.png", fig12_load_sensitivity, True),
        ("fig13_power_loss_difference.png", fig13_power_loss_difference, True),
    ]
    if (result.summary.get("model") in DYNAMIC_ALIGNMENT_MODELS
            and "toe_FL_deg" in result.timeseries):
        figures.insert(0, ("fig03_dynamic_alignment.png", fig03_dynamic_alignment, False))
    if _has_thermal(result) and "tread_temp_FL_degC" in result.timeseries:
        figures.append(("tyre_thermal.png", fig_tyre_thermal, False))
        figures.append(("tyre_thermal_split.png", fig_thermal_split, False))
    paths = []
    for name, make, takes_tyres in figures:
        path = out / name
        save_figure(path, make(result, tyres=tyres) if takes_tyres and tyres != "operating"
                    else make(result))
        paths.append(path)
    return paths
