"""The paper's Fig. 3: dynamic toe and camber per wheel over an exemplary cycle.

Davari et al. (2017) show, from an ADAMS model of the same layout, how toe and camber move
during "an exemplary driving cycle that is extracted from the NEDC by considering the Extra
Urban driving cycle and the first part of the Urban driving cycle": (a) the speed, (b) the
camber, (c) the toe of each wheel. :func:`exemplary_cycle` builds that cycle (EUDC, then
the first ECE-15), :func:`dynamic_alignment_figure` draws the three panels from any
multibody time series (``toe_<w>_deg``, ``camber_<w>_deg`` columns of ``mjroll run
--model multibody``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

CORNERS = ("FL", "FR", "RL", "RR")


def exemplary_cycle():
    """EUDC (NEDC 780-1180 s) followed by the first ECE-15 (NEDC 0-195 s), 1 Hz, as a
    :class:`mjroll.cycles.Cycle` named ``eudc+ece15``."""
    from mjroll.cycles import Cycle, load_cycle

    nedc = load_cycle("nedc")
    eudc = nedc.phase("EUDC")
    ece = nedc.phase("ECE-15 #1")
    t, v = nedc.time_s, nedc.speed_mps
    a = (t >= eudc.start_s) & (t <= eudc.end_s)
    b = (t >= ece.start_s) & (t <= ece.end_s)
    t_a = t[a] - eudc.start_s
    t_b = t[b] - ece.start_s + t_a[-1] + 1.0
    return Cycle("eudc+ece15", np.concatenate([t_a, t_b]), np.concatenate([v[a], v[b]]),
                 source="NEDC EUDC followed by the first ECE-15 (Davari et al. 2017, Fig. 3)")


def dynamic_alignment_figure(timeseries, title: str = ""):
    """Three panels: speed [km/h], camber [deg] and toe [deg] of each wheel over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ts = timeseries
    t = ts["time_s"].to_numpy()
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    axes[0].plot(t, ts["speed_mps"].to_numpy() * 3.6, "k", lw=1.0, label="vehicle")
    if "speed_target_mps" in ts.columns:
        axes[0].plot(t, ts["speed_target_mps"].to_numpy() * 3.6, "C3--", lw=0.8, label="trace")
    axes[0].set_ylabel("(a) speed [km/h]")
    axes[0].legend(loc="upper right", fontsize=8)
    styles = {"FL": ("C0", "-"), "FR": ("C1", "--"), "RL": ("C2", "-"), "RR": ("C3", "--")}
    for ax, q, label in ((axes[1], "camber", "(b) camber [deg]"), (axes[2], "toe", "(c) toe [deg]")):
        for c in CORNERS:
            col, ls = styles[c]
            ax.plot(t, ts[f"{q}_{c}_deg"].to_numpy(), color=col, ls=ls, lw=0.9, label=c)
        ax.set_ylabel(label)
        ax.legend(loc="upper right", fontsize=8, ncol=4)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title or "Dynamic wheel alignment (toe-in +, camber - top inboard)")
    fig.tight_layout()
    return fig


#: the vehicle models whose toe and camber come from a suspension (the multibody car's
#: linkages, or its K&C maps): the others' are static by construction
DYNAMIC_ALIGNMENT_MODELS = ("multibody", "kcmap")


def write_dynamic_alignment_figure(result, out_dir) -> list[Path]:
    """``fig03_dynamic_alignment.png`` of a :class:`mjroll.run.RunResult` of a model of
    :data:`DYNAMIC_ALIGNMENT_MODELS` in ``out_dir``; nothing for another model (its toe and
    camber are static)."""
    import matplotlib.pyplot as plt

    from mjroll.output import save_figure

    model = result.summary.get("model")
    if model not in DYNAMIC_ALIGNMENT_MODELS:
        return []
    path = Path(out_dir) / "fig03_dynamic_alignment.png"
    fig = dynamic_alignment_figure(result.timeseries,
                                   f"{result.summary.get('cycle', '')}: dynamic toe and camber "
                                   f"({model})")
    save_figure(path, fig)
    plt.close(fig)
    return [path]
