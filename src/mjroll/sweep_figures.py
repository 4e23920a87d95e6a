"""Figures of a sweep: the paper's Figs. 13, 14 and 15 (Davari et al. 2017), and the
thermal split of the runs with the thermal model.

The paper's figures are drawn as the paper has its tyres, at their operating condition
(thermal off, docs/glossary.md), whatever thermal modes the sweep ran: a cold or warm run
records its thermal-off loss (``rolling_loss_thermal_off_J``) and its thermal-off loss
series, and a thermal-off run is its own. Only results that lack them (records of another
program) are drawn as run, and the title says so.

- Fig. 13: the reference case (no alignment): the change of the rolling loss of the
  proposed approach (dynamic loads) against the conventional one (static loads, speed-only
  rolling resistance), per cycle.
- Fig. 14: the rolling-loss rate (total power of the four tyres, 1 s means) over NEDC for
  each alignment setting, and the cumulative loss's difference from the alignment-free
  run's, where the settings separate.
- Fig. 15: the relative change of each setting's cycle loss, per cycle, as a heat map:
  against the alignment-free run of the same model and against the conventional approach.
- ``thermal_split.png`` (sweeps with cold or warm starts): each alignment-free run's
  difference from the conventional approach as a stacked bar: dynamic loads and alignment,
  tyre temperature, inflation pressure.

Each function takes the results table of :func:`mjroll.sweep.run_sweep` (and, for Fig. 14,
the sweep directory with the stored loss series) and returns a matplotlib figure; nothing is
drawn on screen.
"""

from __future__ import annotations

import os

import numpy as np
import pandas as pd

from mjroll.sweep import load_loss_series


def _figure(**kw):
    # matplotlib.figure.Figure, not pyplot: no global state, no display needed
    from matplotlib.figure import Figure

    return Figure(layout="constrained", **kw)


def _ok(results: pd.DataFrame) -> pd.DataFrame:
    return results[results["status"] == "ok"]


def _num(v: float) -> str:
    """Two decimals, or two significant digits for the tiny changes (|v| < 0.1)."""
    return f"{v:.2f}" if abs(v) >= 0.1 or v == 0 else f"{v:.2g}"


def text_colour(rgba) -> str:
    """Black or white, whichever reads better on a cell of colour ``rgba``: white when the
    cell's relative luminance (ITU-R BT.709 weights on linearised sRGB) is below 0.18,
    where the two contrast ratios (WCAG 2.1) are about equal."""
    def lin(c):
        return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4

    r, g, b = (lin(float(c)) for c in rgba[:3])
    return "white" if 0.2126 * r + 0.7152 * g + 0.0722 * b < 0.18 else "black"


def setting_label(toe_deg: float, camber_deg: float) -> str:
    """The paper's labels: alpha = toe, gamma = camber, degrees."""
    return f"\u03b1={toe_deg:g}\u00b0, \u03b3={camber_deg:g}\u00b0"


def _cycle_order(cycles) -> list[str]:
    """The paper's order (NEDC, FTP, HWFET), then any other cycle by name."""
    preferred = ["nedc", "ftp-75", "ftp75", "hwfet"]
    present = list(dict.fromkeys(cycles))
    return sorted(present, key=lambda c: (preferred.index(c.lower()) if c.lower() in preferred
                                          else 99, c))


def _cycle_names(results: pd.DataFrame) -> pd.Series:
    # the summary's name ("NEDC") when the run finished, else the name the user gave
    return results["cycle"].astype(str)


OFF_NOTE = "tyres at their operating condition (thermal off, the paper's assumption)"


def _label(row, varied: list[str]) -> str:
    """A run group's name: the model, plus the tyre model and vehicle when the sweep varies
    them."""
    parts = [str(row["model"])]
    if "tyre_model" in varied:
        parts.append(f"tyre {row['tyre_model']}")
    if "vehicle" in varied:
        parts.append(os.path.basename(str(row["vehicle"])))
    return ", ".join(parts)


def _varied(ok: pd.DataFrame) -> list[str]:
    return [c for c in ("tyre_model", "vehicle") if c in ok and ok[c].astype(str).nunique() > 1]


def at_operating_condition(results: pd.DataFrame) -> tuple[pd.DataFrame, bool]:
    """One row per finished (cycle, model, tyre model, vehicle, setting) with its loss at
    the tyres' operating condition: ``loss_off_J`` (a thermal-off run's loss, or a cold or
    warm run's ``rolling_loss_thermal_off_J``; the thermal-off run is taken where the
    sweep has it), ``rel_diff_off`` against the conventional approach and
    ``rel_change_off`` against the alignment-free run of the same group. The flag says
    whether every row is at the operating condition (False: some record lacks it and its
    loss as run stands in)."""
    ok = _ok(results).copy()
    if ok.empty:
        return ok.assign(loss_off_J=[], rel_diff_off=[], rel_change_off=[]), True
    thermal = ok["thermal"].astype(str) if "thermal" in ok else pd.Series("off", index=ok.index)
    loss = pd.to_numeric(ok["rolling_loss_J"], errors="coerce")
    off = (pd.to_numeric(ok["rolling_loss_thermal_off_J"], errors="coerce")
           if "rolling_loss_thermal_off_J" in ok else pd.Series(np.nan, index=ok.index))
    is_off = thermal == "off"
    ok["loss_off_J"] = np.where(is_off, loss, off)
    exact = bool(np.isfinite(ok["loss_off_J"]).all())
    ok["loss_off_J"] = ok["loss_off_J"].fillna(loss)
    ok["_pref"] = np.where(is_off, 0, 1)
    keys = [c for c in ("cycle", "model", "tyre_model", "vehicle", "toe_front_deg",
                        "toe_rear_deg", "camber_front_deg", "camber_rear_deg") if c in ok]
    ok = ok.sort_values("_pref", kind="stable").drop_duplicates(keys).drop(columns="_pref")
    conv = pd.to_numeric(ok["rolling_loss_conventional_J"], errors="coerce") \
        if "rolling_loss_conventional_J" in ok else np.nan
    ok["rel_diff_off"] = ok["loss_off_J"] / conv - 1.0
    ref = ok[(ok["toe_front_deg"] == 0) & (ok["toe_rear_deg"] == 0)
             & (ok["camber_front_deg"] == 0) & (ok["camber_rear_deg"] == 0)]
    group = [c for c in ("cycle", "model", "tyre_model", "vehicle") if c in ok]
    ref_loss = {tuple(r[group]): r["loss_off_J"] for _, r in ref.iterrows()}
    ok["rel_change_off"] = [r["loss_off_J"] / ref_loss[tuple(r[group])] - 1.0
                            if tuple(r[group]) in ref_loss else np.nan
                            for _, r in ok.iterrows()]
    return ok.reset_index(drop=True), exact


def _state(exact: bool) -> str:
    return OFF_NOTE if exact else "tyres as run (these records have no thermal-off loss)"


def _reference(table: pd.DataFrame) -> pd.DataFrame:
    return table[(table["toe_front_deg"] == 0) & (table["toe_rear_deg"] == 0)
                 & (table["camber_front_deg"] == 0) & (table["camber_rear_deg"] == 0)]


def fig13_reference_difference(results: pd.DataFrame):
    """Fig. 13: (proposed - conventional) / conventional of the alignment-free runs, %,
    at the tyres' operating condition."""
    table, exact = at_operating_condition(results)
    ref = _reference(table)
    fig = _figure(figsize=(6.4, 4.4))
    ax = fig.subplots()
    if ref.empty or not np.isfinite(ref["rel_diff_off"]).any():
        ax.text(0.5, 0.5, "no finished alignment-free run", ha="center", transform=ax.transAxes)
        return fig
    varied = _varied(ref)
    ref = ref.assign(series=[_label(r, varied) for _, r in ref.iterrows()])
    cycles = _cycle_order(_cycle_names(ref))
    groups = list(dict.fromkeys(ref["series"]))
    width = 0.8 / max(len(groups), 1)
    x = np.arange(len(cycles))
    every = []
    for i, name in enumerate(groups):
        sub = ref[ref["series"] == name].set_index("cycle")
        vals = [100.0 * float(sub.loc[c, "rel_diff_off"]) if c in sub.index else np.nan
                for c in cycles]
        every += vals
        bars = ax.bar(x + (i - (len(groups) - 1) / 2) * width, vals, width, label=name)
        ax.bar_label(bars, labels=[_num(v) for v in vals], fontsize=8, padding=2)
    ax.set_xticks(x, cycles)
    ax.axhline(0.0, color="k", lw=0.8)
    _pad_ylim(ax, every)
    ax.set_ylabel("rolling loss, proposed vs conventional [%]")
    ax.set_title(f"Fig. 13: reference case (no alignment)\n{_state(exact)}", fontsize=10)
    if len(groups) > 1:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    else:
        ax.set_xlabel(f"cycle (model {groups[0]})")
    return fig


def _pad_ylim(ax, values, top: float = 0.15) -> None:
    """Room above (and below) the bars for their labels."""
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if not v.size:
        return
    hi, lo = max(float(v.max()), 0.0), min(float(v.min()), 0.0)
    span = (hi - lo) or max(abs(hi), abs(lo), 1e-3)
    ax.set_ylim(lo - (top * span if lo < 0 else 0.0), hi + (top * span if hi > 0 else 0.05 * span))


# Fig. 14's settings: a colour per toe, a line style per camber (so a setting is told apart
# by either), every colour dark enough for a white background.
_TOE_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
                "tab:pink", "tab:cyan")
_CAMBER_STYLES = ("-", "--", ":", "-.")


def fig14_loss_rate(results: pd.DataFrame, sweep_dir: str | os.PathLike, model: str,
                    cycle: str = "NEDC"):
    """Fig. 14: rolling-loss rate over ``cycle`` (default NEDC) for each alignment setting.

    Top: total tyre loss power, 1 s means [W]; bottom: the cumulative loss minus the
    alignment-free run's [kJ], where the settings separate clearly. One curve per (toe,
    camber) setting of ``model``, at the tyres' operating condition (the stored thermal-off
    series of a cold or warm run).
    """
    table, _ = at_operating_condition(results)
    rows = table[(table["model"] == model) & (_cycle_names(table).str.upper() == cycle.upper())]
    fig = _figure(figsize=(9.0, 6.6))
    ax_p, ax_e = fig.subplots(2, 1, sharex=True)
    if rows.empty:
        ax_p.text(0.5, 0.5, f"no finished {cycle} run of model {model}", ha="center",
                  transform=ax_p.transAxes)
        return fig
    rows = rows.sort_values(["toe_front_deg", "camber_front_deg"], ascending=[True, False])
    toes = sorted(rows["toe_front_deg"].unique())
    cambers = sorted(rows["camber_front_deg"].unique(), reverse=True)
    series, exact = {}, True
    for row in rows.itertuples():
        s = load_loss_series(sweep_dir, row.run_key)
        if s is None:
            continue
        if getattr(row, "thermal", "off") != "off":
            if "loss_power_thermal_off_W" in s:
                s = s.assign(loss_power_W=s["loss_power_thermal_off_W"])
            else:
                exact = False
        series[(row.toe_front_deg, row.camber_front_deg)] = s
    ref = series.get((0.0, 0.0))
    ref_e = None if ref is None else np.cumsum(ref["loss_power_W"].to_numpy()) / 1e3
    for (toe, camber), s in series.items():
        label = setting_label(toe, camber)
        if toe == 0 and camber == 0:
            style = {"color": "k", "lw": 1.6, "ls": "-"}
            label += " (alignment-free)"
        else:
            style = {"color": _TOE_COLOURS[toes.index(toe) % len(_TOE_COLOURS)],
                     "ls": _CAMBER_STYLES[cambers.index(camber) % len(_CAMBER_STYLES)],
                     "lw": 1.0}
        ax_p.plot(s["time_s"], s["loss_power_W"], label=label, **style)
        e = np.cumsum(s["loss_power_W"].to_numpy()) / 1e3
        if ref_e is not None and len(e) == len(ref_e):
            ax_e.plot(s["time_s"], e - ref_e, **style)
    ax_p.set_ylabel("rolling loss rate [W]\n(1 s means)")
    ax_e.set_ylabel("cumulative loss minus\nthe alignment-free run [kJ]")
    ax_e.set_xlabel("time [s]")
    for a in (ax_p, ax_e):
        a.grid(alpha=0.3)
    ax_p.set_title(f"Fig. 14: total rolling loss rate over {cycle}, model {model}\n"
                   f"{_state(exact)}", fontsize=10)
    ax_p.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
                title="toe \u03b1, camber \u03b3", title_fontsize=8)
    return fig


def fig15_relative_change(results: pd.DataFrame):
    """Fig. 15: relative change of the cycle loss per cycle and setting, heat maps in %,
    at the tyres' operating condition.

    Row 1: against the alignment-free run of the same model; row 2: against the
    conventional approach. One column per model.
    """
    ok, exact = at_operating_condition(results)
    models = list(dict.fromkeys(ok["model"])) if len(ok) else ["(none)"]
    metrics = [("rel_change_off", "vs alignment-free run"),
               ("rel_diff_off", "vs conventional approach")]
    nrows = len(metrics)
    n_settings = len(ok.drop_duplicates(["toe_front_deg", "camber_front_deg"])) if len(ok) else 1
    fig = _figure(figsize=(4.2 * len(models) + 1.8, (0.28 * n_settings + 1.2) * nrows + 1.0))
    axes = fig.subplots(nrows, len(models), squeeze=False)
    if ok.empty:
        axes[0][0].text(0.5, 0.5, "no finished run", ha="center")
        return fig
    ok["setting"] = [setting_label(t, c) for t, c in zip(ok["toe_front_deg"],
                                                         ok["camber_front_deg"])]
    ok["cycle_name"] = _cycle_names(ok)
    cycles = _cycle_order(ok["cycle_name"])
    settings_df = ok.drop_duplicates("setting").sort_values(
        ["toe_front_deg", "camber_front_deg"], ascending=[True, False])
    settings = list(settings_df["setting"])
    for r, (metric, what) in enumerate(metrics):
        values = {m: ok[ok["model"] == m].pivot_table(index="setting", columns="cycle_name",
                                                      values=metric, aggfunc="first")
                  for m in models}
        vmax = max((np.nanmax(np.abs(v.to_numpy(dtype=float))) for v in values.values()
                    if v.size and np.isfinite(v.to_numpy(dtype=float)).any()),
                   default=0.0) * 100.0 or 1.0
        for c, model in enumerate(models):
            ax = axes[r][c]
            table = values[model].reindex(index=settings, columns=cycles) * 100.0
            data = table.to_numpy(dtype=float)
            im = ax.imshow(data, cmap="RdBu_r", vmin=-vmax, vmax=vmax, aspect="auto")
            for (i, j), v in np.ndenumerate(data):
                if np.isfinite(v):
                    ax.text(j, i, _num(v), ha="center", va="center", fontsize=7,
                            color=text_colour(im.cmap(im.norm(v))))
            ax.set_xticks(range(len(cycles)), cycles)
            ax.set_yticks(range(len(settings)), settings, fontsize=7)
            ax.set_title(f"{model}: {what}", fontsize=9)
        fig.colorbar(im, ax=list(axes[r]), label="relative change [%]")
    fig.suptitle("Fig. 15: relative change of the rolling loss per cycle and setting\n"
                 f"{_state(exact)}", fontsize=10)
    return fig


def fig_thermal_split(results: pd.DataFrame):
    """The alignment-free runs with the thermal model (cold or warm start): each one's
    difference from the conventional approach, per cent of the conventional loss, as a
    stacked bar of dynamic loads and alignment (thermal off against conventional), tyre
    temperature and inflation pressure (the summary's split by cause)."""
    from mjroll.figures import LOADS_LABEL, PRESSURE_COLOUR, PRESSURE_LABEL, \
        PROPOSED_COLOUR, TEMPERATURE_COLOUR, TEMPERATURE_LABEL

    ok = _ok(results)
    need = ("rolling_loss_thermal_off_J", "rolling_loss_conventional_J")
    rows = _reference(ok)
    rows = rows[(rows["thermal"].astype(str) != "off")] if "thermal" in rows else rows.iloc[:0]
    if not all(c in rows for c in need):
        rows = rows.iloc[:0]
    rows = rows.copy()
    fig = _figure(figsize=(9.0, 1.2 + 0.42 * max(len(rows), 2)))
    ax = fig.subplots()
    if rows.empty:
        ax.text(0.5, 0.5, "no finished run with the thermal model", ha="center",
                transform=ax.transAxes)
        return fig
    order = {c: i for i, c in enumerate(_cycle_order(_cycle_names(rows)))}
    rows["_o"] = _cycle_names(rows).map(order)
    rows = rows.sort_values(["_o", "model", "thermal", "ambient_degC"],
                            ascending=[True, True, True, False])
    conv = rows["rolling_loss_conventional_J"].to_numpy(dtype=float)
    loads = (rows["rolling_loss_thermal_off_J"].to_numpy(dtype=float) - conv) / conv * 100
    temp = np.array([r.get(f"{m}_extra_by_cause_temperature_J", np.nan)
                     for m, (_, r) in zip(rows["thermal"], rows.iterrows())]) / conv * 100
    press = np.array([r.get(f"{m}_extra_by_cause_pressure_J", np.nan)
                      for m, (_, r) in zip(rows["thermal"], rows.iterrows())]) / conv * 100
    total = rows["rolling_loss_J"].to_numpy(dtype=float) / conv * 100 - 100
    varied = _varied(rows)
    names = [f"{r['cycle']}, {_label(r, varied)}, "
             + ("warm start" if r["thermal"] == "warm" else "cold start")
             + (f", {r['ambient_degC']:g} degC" if np.isfinite(r.get("ambient_degC", np.nan))
                else "") for _, r in rows.iterrows()]
    y = np.arange(len(rows))[::-1]
    ax.barh(y, loads, height=0.6, color=PROPOSED_COLOUR, label=LOADS_LABEL)
    base = np.maximum(loads, 0.0)
    ax.barh(y, temp, left=base, height=0.6, color=TEMPERATURE_COLOUR, label=TEMPERATURE_LABEL)
    ax.barh(y, press, left=base + np.maximum(temp, 0.0), height=0.6, color=PRESSURE_COLOUR,
            label=PRESSURE_LABEL)
    for yi, t in zip(y, total):
        ax.annotate(f"{t:+.1f} %", (max(t, 0.0), yi), xytext=(4, 0), textcoords="offset points",
                    va="center", fontsize=8)
    ax.set_yticks(y, names, fontsize=8)
    ax.axvline(0.0, color="k", lw=0.8)
    hi = max(float(np.nanmax(total)), 1.0)
    lo = min(float(np.nanmin(loads)), 0.0)
    ax.set_xlim(lo - 0.05 * (hi - lo), hi + 0.15 * (hi - lo))
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ax.set_xlabel("rolling loss against the conventional approach [%]")
    ax.grid(axis="x", alpha=0.3)
    ax.set_title("Alignment-free runs with the thermal model: the difference from the "
                 "conventional approach by cause", fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return fig


def write_sweep_figures(results: pd.DataFrame, sweep_dir: str | os.PathLike,
                        out_dir: str | os.PathLike | None = None) -> list[str]:
    """Write Figs. 13, 14 (one per model, when NEDC is in the sweep) and 15 as PNG files,
    and ``thermal_split.png`` when the sweep has runs with the thermal model.

    Returns the paths written (in ``out_dir``, default ``sweep_dir``).
    """
    from pathlib import Path

    from mjroll.output import save_figure

    out = Path(out_dir if out_dir is not None else sweep_dir)
    written = []

    def save(name, fig):
        path = out / name
        save_figure(path, fig)
        written.append(str(path))

    ok = _ok(results)
    if ok.empty:
        return written
    save("fig13_reference_difference.png", fig13_reference_difference(results))
    for model in dict.fromkeys(ok["model"]):
        if (_cycle_names(ok[ok["model"] == model]).str.upper() == "NEDC").any():
            save(f"fig14_nedc_loss_rate_{model}.png", fig14_loss_rate(results, sweep_dir, model))
    save("fig15_relative_change.png", fig15_relative_change(results))
    if "thermal" in ok and (ok["thermal"].astype(str) != "off").any() \
            and "rolling_loss_thermal_off_J" in ok:
        save("thermal_split.png", fig_thermal_split(results))
    return written
