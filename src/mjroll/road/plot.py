"""The figure of ``mjroll road show --plot``: a route's map and profiles."""

from __future__ import annotations

import numpy as np

KMH_PER_MPS = 3.6
MAP_MIN_ASPECT = 0.25
# the roughness panel shows the surface's first stretch: enough to see the waviness
ROUGHNESS_SHOWN_M = 200.0


def _figures_text(route, cycle, surface) -> str:
    """The route's figures as ``mjroll road show`` prints them, a line each."""
    st = route.stats()
    lines = [f"length       {st.length_m / 1000:.2f} km",
             ("min radius   " + (f"{st.min_radius_m:.0f} m at {st.min_radius_at_m:.0f} m"
                                 if np.isfinite(st.min_radius_m) else "straight")),
             f"curved       {st.curved_share:.0%} (radius < 1 km)",
             f"grade        {st.min_grade_pct:+.1f} .. {st.max_grade_pct:+.1f} %",
             f"climb        {abs(st.elevation_gain_m):.0f} m, descent "
             f"{abs(st.elevation_loss_m):.0f} m",
             f"bank         {st.min_bank_pct:+.1f} .. {st.max_bank_pct:+.1f} %"]
    if cycle is not None:
        cs = cycle.stats()
        lines += [f"speed trace  {cs.duration_s:.0f} s, mean {cs.mean_speed_kmh:.0f} km/h,",
                  f"             max {cs.max_speed_kmh:.0f} km/h"]
    for r in surface or ():
        if r.get("iri_m_per_km") is not None:
            cls = f", class {r['iso8608_class']}" if r.get("iso8608_class") else ""
            lines.append(f"{r['track']:<5} track  IRI {r['iri_m_per_km']:.2f} m/km{cls}")
    return "\n".join(lines)


def plot_route(route, cycle=None, surface=None):
    """Map and the route's figures; curvature, elevation, grade, bank and speed against
    distance; and (with a surface) the roughness of both wheel tracks over the first
    :data:`ROUGHNESS_SHOWN_M`. ``surface``: the surface's
    :func:`mjroll.road.roughness.surface_report` if already computed. Returns a matplotlib
    Figure."""
    from matplotlib.figure import Figure

    rough = route.surface is not None
    if rough and surface is None:
        from mjroll.road.roughness import surface_report

        surface = surface_report(route.surface)
    rows = 6 if rough else 5
    fig = Figure(figsize=(10.0, 1.7 * rows + 1.2), layout="constrained")
    # two sub-figures, so the map's labels do not space out the profiles' rows
    left, right = fig.subfigures(1, 2, width_ratios=(1.0, 1.7))
    ax_map, ax_info = left.subplots(2, 1, height_ratios=(1.0, 1.4))
    ax_info.set_axis_off()
    ax_info.text(0.0, 1.0, _figures_text(route, cycle, surface), va="top", ha="left",
                 family="monospace", fontsize=8, transform=ax_info.transAxes)
    ax_map.plot(route.x_m, route.y_m, color="k", lw=1.2, label="centre line")
    ax_map.plot(route.x_m[0], route.y_m[0], "o", color="tab:green", label="start")
    ax_map.plot(route.x_m[-1], route.y_m[-1], "s", color="tab:red", label="end")
    # the route's own shape, the axes shrunk to it (not stretched over the column), but
    # never flatter than MAP_MIN_ASPECT: a straight road would be a line without height
    x0, x1 = float(np.min(route.x_m)), float(np.max(route.x_m))
    y0, y1 = float(np.min(route.y_m)), float(np.max(route.y_m))
    w, h = max(x1 - x0, 1e-3), max(y1 - y0, 1e-3)
    w, h = max(w, MAP_MIN_ASPECT * h), max(h, MAP_MIN_ASPECT * w)
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    ax_map.set_xlim(cx - 0.55 * w, cx + 0.55 * w)
    ax_map.set_ylim(cy - 0.55 * h, cy + 0.55 * h)
    ax_map.set_aspect("equal", adjustable="box", anchor="N")
    ax_map.set_xlabel("x [m]")
    ax_map.set_ylabel("y [m]")
    km = route.length_m >= 2000.0
    length = f"{route.length_m / 1000:.2f} km" if km else f"{route.length_m:.0f} m"
    ax_map.set_title(f"{route.name}: {length}", fontsize=10)
    ax_map.grid(True, alpha=0.3)
    s_km = route.s_m / (1000.0 if km else 1.0)
    panels = right.subplots(rows, 1)
    first = panels[0]
    axes = list(panels[:5])
    for ax in axes[1:]:
        ax.sharex(first)
    axes[0].plot(s_km, route.curvature_1pm * 1000.0, lw=0.9)
    axes[0].set_ylabel("curvature\n[1/km] (left +)")
    axes[1].plot(s_km, route.z_m + route.elevation0_m, lw=0.9, color="tab:brown")
    axes[1].set_ylabel("elevation\n[m]")
    axes[2].plot(s_km, 100 * route.grade, lw=0.9, color="0.35")
    axes[2].set_ylabel("grade [%]\n(uphill +)")
    axes[3].plot(s_km, 100 * route.bank, lw=0.9, color="tab:purple")
    axes[3].set_ylabel("bank [%]\n(left up +)")
    speed = axes[4]
    if cycle is not None:
        ss = cycle.distance_at(cycle.time_s)
        speed.plot(ss / (1000.0 if km else 1.0), cycle.speed_mps * KMH_PER_MPS, lw=0.9,
                   color="tab:orange",
                   label=f"speed trace: {cycle.name}")
    if route.speed_limit_mps is not None:
        speed.plot(s_km, route.speed_limit_mps * KMH_PER_MPS, lw=0.8, ls="--", color="0.4",
                   label="speed limit")
    if cycle is None and route.speed_limit_mps is None:
        speed.text(0.5, 0.5, "no speed trace (give --cycle or --speed-limit-kmh)",
                   ha="center", va="center", transform=speed.transAxes, fontsize=8)
    speed.set_ylabel("speed\n[km/h]")
    speed.set_xlabel("distance [km]" if km else "distance [m]")
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
    if rough:
        srf = route.surface
        ax_r = panels[5]
        show = (srf.s_m >= 0.0) & (srf.s_m <= ROUGHNESS_SHOWN_M)
        # v_m increases to the left (ISO 8855): the first track is the right one
        for k, lab, colour in ((srf.v_m.size - 1, "left wheel track", "tab:blue"),
                               (0, "right wheel track", "tab:red")):
            ax_r.plot(srf.s_m[show], srf.z_m[show, k] * 1000.0, lw=0.6, color=colour,
                      label=lab)
        end = min(ROUGHNESS_SHOWN_M, float(srf.s_m[show][-1]) if show.any()
                  else ROUGHNESS_SHOWN_M)
        ax_r.set_xlim(0.0, end)
        ax_r.set_ylabel("roughness\n[mm]")
        ax_r.set_xlabel(f"distance [m] (the first {end:.0f} m of the surface)")
        axes.append(ax_r)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    # one legend for every panel, below them all (inside a panel it would cover the data)
    handles, labels = [], []
    for ax in [ax_map] + axes:
        h, lab = ax.get_legend_handles_labels()
        handles += h
        labels += lab
    fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=8)
    return fig
