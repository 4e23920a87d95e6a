"""Tyre maps in the form of the paper's Fig. 5 and Fig. 6 (data frames and figures).

Fig. 5(a): rolling-loss coefficient against vertical load (zero alignment) at several speeds;
Fig. 5(b): the coefficient against toe (slip) angle and against camber at the front static
load; Fig. 6: dissipated power against wheel alignment (toe x camber) at constant load.
The coefficient is ``rrc`` = loss / (Fz V), so alignment losses are included.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from mjroll.output import save_figure, write_csv
from mjroll.tyre.base import STATIC_LOAD_FRONT_N

DEG = math.pi / 180.0
FIG5A_SPEEDS_KMH = (30.0, 50.0, 80.0, 120.0)
MAP_SPEED_KMH = 80.0


def fig5_data(model, fz_N=STATIC_LOAD_FRONT_N, speed_kmh=MAP_SPEED_KMH):
    fz = np.linspace(1000.0, 10000.0, 37)
    rows_a = []
    for vk in FIG5A_SPEEDS_KMH:
        r = model.evaluate(fz, vk / 3.6, 0.0, 0.0)
        rows_a.append(pd.DataFrame({"speed_kmh": vk, "fz_N": fz, "rrc": r.rrc,
                                    "rolling_resistance_N": r.rolling_resistance_N,
                                    "loss_power_W": r.loss_power_W}))
    ang = np.linspace(-3.0, 3.0, 49)
    rt = model.evaluate(fz_N, speed_kmh / 3.6, ang * DEG, 0.0)
    rc = model.evaluate(fz_N, speed_kmh / 3.6, 0.0, ang * DEG)
    b = pd.concat([
        pd.DataFrame({"kind": "toe", "angle_deg": ang, "fz_N": fz_N, "speed_kmh": speed_kmh,
                      "rrc": rt.rrc, "loss_power_W": rt.loss_power_W}),
        pd.DataFrame({"kind": "camber", "angle_deg": ang, "fz_N": fz_N, "speed_kmh": speed_kmh,
                      "rrc": rc.rrc, "loss_power_W": rc.loss_power_W}),
    ], ignore_index=True)
    return pd.concat(rows_a, ignore_index=True), b


def fig6_data(model, fz_N=STATIC_LOAD_FRONT_N, speed_kmh=MAP_SPEED_KMH):
    toe = np.linspace(-1.0, 1.0, 21)
    cam = np.linspace(-3.0, 3.0, 25)
    T, C = np.meshgrid(toe, cam, indexing="ij")
    r = model.evaluate(fz_N, speed_kmh / 3.6, T * DEG, C * DEG)
    return pd.DataFrame({"slip_angle_deg": T.ravel(), "camber_deg": C.ravel(), "fz_N": fz_N,
                         "speed_kmh": speed_kmh, "loss_power_W": r.loss_power_W.ravel(),
                         "rrc": r.rrc.ravel()})


def plot_fig5(a: pd.DataFrame, b: pd.DataFrame, title: str):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4.4), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    for vk, grp in a.groupby("speed_kmh"):
        ax1.plot(grp["fz_N"] / 1e3, grp["rrc"], label=f"{vk:.0f} km/h")
    ax1.set_xlabel("vertical load Fz [kN]")
    ax1.set_ylabel("rolling resistance coefficient [-]")
    ax1.set_title("(a) load sensitivity, zero alignment", fontsize=10)
    ax1.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, title="speed",
               title_fontsize=8)
    ax1.grid(alpha=0.3)
    for kind, grp in b.groupby("kind"):
        ax2.plot(grp["angle_deg"], grp["rrc"], label=f"{kind} only")
    fz, vk = b["fz_N"].iloc[0], b["speed_kmh"].iloc[0]
    ax2.set_xlabel("slip (toe) angle / camber angle [deg]")
    ax2.set_ylabel("rolling resistance coefficient [-]")
    ax2.set_title(f"(b) alignment, Fz = {fz:.0f} N, {vk:.0f} km/h", fontsize=10)
    ax2.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax2.grid(alpha=0.3)
    fig.suptitle(title)
    return fig


def plot_fig6(d: pd.DataFrame, title: str):
    from matplotlib.figure import Figure

    toe = np.unique(d["slip_angle_deg"])
    cam = np.unique(d["camber_deg"])
    Z = d["loss_power_W"].to_numpy().reshape(len(toe), len(cam))
    fig = Figure(figsize=(6.5, 5.2), layout="constrained")
    ax = fig.subplots()
    span = float(np.ptp(Z))
    if span <= 1e-9 * max(float(np.max(np.abs(Z))), 1.0):
        # a tyre model without an alignment dependence: a contour map would show noise
        ax.text(0.5, 0.5, f"no dependence on toe or camber:\n{float(np.mean(Z)):.1f} W "
                "everywhere", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlim(cam.min(), cam.max())
        ax.set_ylim(toe.min(), toe.max())
    else:
        cs = ax.contourf(cam, toe, Z, levels=20, cmap="viridis")
        ax.contour(cam, toe, Z, levels=10, colors="k", linewidths=0.4)
        cb = fig.colorbar(cs, ax=ax, label="dissipated power [W]")
        cb.formatter.set_useOffset(False)
    ax.set_xlabel("camber angle [deg] (tyre axes: + top leans to +y)")
    ax.set_ylabel("slip (toe) angle [deg]\n(tyre axes: + heading left of travel)")
    ax.set_title(f"{title}\nFz = {d['fz_N'].iloc[0]:.0f} N, {d['speed_kmh'].iloc[0]:.0f} km/h",
                 fontsize=10)
    return fig


def write_maps(out_dir, model=None) -> list[Path]:
    """Write fig5.png, fig6.png and their CSV data into ``out_dir`` for ``model`` (a tyre
    model; default the ``ebm``); return the paths."""
    if model is None:
        from mjroll.tyre import get_model

        model = get_model("ebm")
    out = Path(out_dir)
    a, b = fig5_data(model)
    d = fig6_data(model)
    for frame in (a, b, d):   # a map of inf or NaN is no map: the model's parameters are off
        values = frame.select_dtypes("number").to_numpy(dtype=float)
        if not np.isfinite(values).all():
            from mjroll.errors import SimulationError

            raise SimulationError(f"tyre model {model.name} gives non-finite values over the "
                                  "map's operating range: check its parameters")
    title = f"tyre model '{model.name}' (235/75 R15)"
    paths = [out / "fig5a_rrc_vs_load.csv", out / "fig5b_rrc_vs_alignment.csv",
             out / "fig6_loss_vs_alignment.csv", out / "fig5.png", out / "fig6.png"]
    write_csv(paths[0], a)
    write_csv(paths[1], b)
    write_csv(paths[2], d)
    save_figure(paths[3], plot_fig5(a, b, title))
    save_figure(paths[4], plot_fig6(d, title))
    return paths
