"""Figures are for people: the layout checker (mjroll.figure_layout) finds what it must, and
every figure of ``run --plot``, ``road show --plot``, ``study routes``, ``compare``,
``sweep`` and ``paper`` passes it (cheaply: the half-car on short traces, small grids, and
the study's and comparison's figure functions fed small valid results; the suite's own
multibody, study, compare and paper runs check theirs too, through save_figure, since
conftest sets MJROLL_CHECK_FIGURES)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from mjroll import figures
from mjroll.cycles import Cycle
from mjroll.figure_layout import FigureLayoutError, check_figure, layout_problems
from mjroll.output import save_figure
from mjroll.run import operating_condition_series, run_cycle, run_route


def _fig(**kw):
    return Figure(figsize=kw.pop("figsize", (6.0, 4.0)), layout="constrained", **kw)


# --- the checker finds what it must ------------------------------------------------------------
def test_a_clean_figure_passes():
    fig = _fig()
    ax = fig.subplots()
    ax.plot([0, 1], [0, 1], label="line")
    ax.set_title("title")
    ax.set_xlabel("x [m]")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    assert layout_problems(fig) == []


def test_a_title_wider_than_the_canvas_is_cut():
    fig = _fig(figsize=(3.0, 2.0))
    fig.subplots().plot([0, 1])
    fig.suptitle("a title far too long for a figure three inches wide, cut at both edges")
    problems = layout_problems(fig)
    assert any("suptitle" in p and "leaves the canvas" in p for p in problems), problems


def test_a_legend_over_a_line_between_its_vertices():
    """A two-point line crossing the legend box has no vertex inside it: the segment
    test must still see it."""
    fig = _fig()
    ax = fig.subplots()
    ax.plot([0, 1], [0.5, 0.5], label="flat")
    ax.plot([0, 1], [0, 0.1], label="low")
    ax.set_ylim(0, 1)
    ax.legend(loc="center")
    problems = layout_problems(fig)
    assert problems == ["legend ('flat', 'low') covers data: line 'flat'"], problems


def test_a_legend_over_bars_and_over_points():
    fig = _fig(figsize=(8.0, 3.0))
    a, b = fig.subplots(1, 2)
    a.bar([0, 1, 2], [1, 1, 10], label="bars")
    a.legend(loc="upper right")
    b.scatter(np.linspace(0, 1, 50), np.linspace(0, 1, 50), label="points")
    b.legend(loc="upper left", bbox_to_anchor=(0.4, 0.6))
    problems = layout_problems(fig)
    assert any("covers data: bar" in p or "covers data: a bar" in p for p in problems), problems
    assert any("covers data: scatter points" in p for p in problems), problems


def test_data_clipped_away_is_not_covered():
    """A line beyond the axes' view is not drawn there: a legend outside the axes does not
    cover it."""
    fig = _fig()
    ax = fig.subplots()
    ax.plot([0, 10], [0, 10], label="long")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    assert layout_problems(fig) == []


def test_overlapping_texts_and_a_legend_on_the_title():
    fig = _fig()
    ax = fig.subplots()
    ax.plot([0, 1], [0, 1], label="a")
    ax.text(0.2, 0.8, "first note")
    ax.text(0.22, 0.8, "second note")
    # matplotlib's "outside upper center" legend lands on a suptitle: the checker says so
    fig.legend(loc="outside upper center")
    fig.suptitle("title")
    problems = layout_problems(fig)
    assert "text 'first note' overlaps text 'second note'" in problems, problems
    assert any(p.startswith("legend ('a')") and "suptitle 'title'" in p for p in problems)
    with pytest.raises(FigureLayoutError, match="x.png: .* layout problem"):
        check_figure(fig, "x.png")


def test_checking_changes_nothing_in_the_file(tmp_path, monkeypatch):
    def make():
        fig = _fig()
        ax = fig.subplots()
        ax.plot([0, 1, 2], [1, 0, 2], label="l")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
        fig.suptitle("same bytes")
        return fig

    monkeypatch.setenv("MJROLL_CHECK_FIGURES", "0")
    save_figure(tmp_path / "plain.png", make())
    monkeypatch.setenv("MJROLL_CHECK_FIGURES", "1")
    save_figure(tmp_path / "checked.png", make())
    assert (tmp_path / "plain.png").read_bytes() == (tmp_path / "checked.png").read_bytes()


# --- mjroll's figures pass it ------------------------------------------------------------------
def _assert_clean(fig, name):
    problems = layout_problems(fig)
    assert problems == [], f"{name}: " + "; ".join(problems)


def _short():
    t = np.arange(0.0, 61.0)
    v = np.interp(t, [0, 4, 16, 40, 52, 56, 60], [0, 0, 50, 50, 0, 0, 0]) / 3.6
    return Cycle("short", t, v)


@pytest.fixture(scope="module")
def cold_run():
    return run_cycle(_short(), "halfcar", alignment={"toe_front_rad": 0.004})


def test_the_thermal_off_series_are_the_thermal_off_run(cold_run):
    """The paper's figures of a cold run are drawn from its thermal-off series: those are
    what a thermal-off run gives (the half-car's motion ignores the multiplier)."""
    off = run_cycle(_short(), "halfcar", alignment={"toe_front_rad": 0.004}, thermal="off")
    op = operating_condition_series(cold_run.timeseries)
    for c in ("FL", "RR"):
        assert op[f"rolling_resistance_{c}_N"] == pytest.approx(
            off.timeseries[f"rolling_resistance_{c}_N"].to_numpy(), rel=1e-9, abs=1e-9)
        assert op[f"loss_power_{c}_W"] == pytest.approx(
            off.timeseries[f"loss_power_{c}_W"].to_numpy(), rel=1e-9, abs=1e-9)
    s = cold_run.summary
    cause = s["rolling_loss_vs_conventional_by_cause_J"]
    assert sum(cause.values()) == pytest.approx(
        s["rolling_loss_J"] - s["rolling_loss_conventional_J"], rel=1e-9)
    assert cause["loads_and_alignment"] == pytest.approx(
        off.summary["rolling_loss_J"] - off.summary["rolling_loss_conventional_J"], rel=1e-9)
    assert s["thermal_off_vs_conventional_rel"] == pytest.approx(
        off.summary["rolling_loss_rel_diff"], rel=1e-9)


def test_run_plot_figures(cold_run, tmp_path, monkeypatch):
    monkeypatch.setenv("MJROLL_CHECK_FIGURES", "1")
    paths = figures.run_figures(cold_run, tmp_path)        # each checked as it is saved
    assert {p.name for p in paths} == {
        "fig08_body_dynamics.png", figures.RR_FIGURE_NAME, "fig12_load_sensitivity.png",
        "fig13_power_loss_difference.png", "tyre_thermal.png", "tyre_thermal_split.png"}
    for make in (figures.fig09_rolling_resistance, figures.fig12_load_sensitivity,
                 figures.fig13_power_loss_difference):
        _assert_clean(make(cold_run, tyres="run"), f"{make.__name__}, tyres='run'")
    # Fig. 3 is the multibody car's: fed the same series, named a multibody run
    mb = dataclasses.replace(cold_run, summary={**cold_run.summary, "model": "multibody"})
    _assert_clean(figures.fig03_dynamic_alignment(mb), "fig03")


def test_the_paper_figures_name_the_tyre_state(cold_run):
    """Drawn at the operating condition the rolling-resistance figure shows thermal off and
    the conventional approach only, and says so; asked for the run's tyres it adds the cold
    start, named."""
    fig = figures.fig09_rolling_resistance(cold_run)
    labels = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert labels == [figures.CONVENTIONAL_LABEL, figures.THERMAL_OFF_LABEL]
    assert "thermal off, the paper's assumption" in fig.get_suptitle().replace("\n", " ")
    own = figures.fig09_rolling_resistance(cold_run, tyres="run")
    labels = [t.get_text() for leg in own.legends for t in leg.get_texts()]
    assert len(labels) == 3 and labels[2].startswith("proposed, cold start from 25 degC")
    # the split's bars are the summary's numbers
    split = figures.thermal_split(cold_run.summary)
    s = cold_run.summary
    cold = [r for r in split if r[0].startswith("cold start")][0]
    assert cold[4] == pytest.approx(s["rolling_loss_J"] - s["rolling_loss_conventional_J"])
    assert cold[2] == s["cold_extra_by_cause_J"]["temperature"]


def test_a_route_run_is_titled_as_a_route(tmp_path):
    from mjroll.road.route import route_from_rows

    rt = route_from_rows("hill", [0, 300, 600], elevation_m=[0.0, 9.0, 3.0],
                         speed_limit_mps=[50 / 3.6] * 3)
    res = run_route(rt, "halfcar")
    for make in (figures.fig08_body_dynamics, figures.fig09_rolling_resistance,
                 figures.fig13_power_loss_difference):
        fig = make(res)
        _assert_clean(fig, make.__name__)
        text = fig.get_suptitle().replace("\n", " ")
        assert "route hill" in text and "Fig." not in text and "NEDC" not in text


def test_road_show_plot(tmp_path):
    """A straight rough road with a speed limit and a short OpenCRG grid (the rural road
    with roughness: test_road_cli, checked as it is saved)."""
    from mjroll.cli import main

    for argv in (["iso-c", "--speed-limit-kmh", "60"], ["crg-sample"]):
        out = tmp_path / f"{argv[0]}.png"
        assert main(["road", "show", *argv, "--plot", str(out)]) == 0   # checked on save
        assert out.stat().st_size > 10_000


def test_sweep_figures(tmp_path):
    from mjroll import sweep, sweep_figures as sf

    cyc = tmp_path / "short.csv"
    c = _short()
    pd.DataFrame({"time_s": c.time_s, "speed_mps": c.speed_mps}).to_csv(cyc, index=False)
    specs = sweep.expand_grid([str(cyc)], ["halfcar"], [0.0, 0.5], [0.0, -1.0],
                              thermal=["cold", "off"])
    res = sweep.run_sweep(specs, tmp_path / "s", workers=1)
    assert res.n_failed == 0
    table = res.results
    for name, fig in (("fig13", sf.fig13_reference_difference(table)),
                      ("fig14", sf.fig14_loss_rate(table, tmp_path / "s", "halfcar", "short")),
                      ("fig15", sf.fig15_relative_change(table)),
                      ("thermal split", sf.fig_thermal_split(table))):
        _assert_clean(fig, name)
    # at the operating condition a cold run's numbers are the thermal-off run's
    op, exact = sf.at_operating_condition(table)
    assert exact and len(op) == 4
    off = table[table["thermal"] == "off"].set_index(["toe_front_deg", "camber_front_deg"])
    cold = table[table["thermal"] == "cold"].set_index(["toe_front_deg", "camber_front_deg"])
    for r in op.itertuples():
        key = (r.toe_front_deg, r.camber_front_deg)
        assert r.loss_off_J == off.loc[key, "rolling_loss_J"]
        assert cold.loc[key, "rolling_loss_thermal_off_J"] == pytest.approx(r.loss_off_J,
                                                                             rel=1e-9)
    written = {p.rsplit("/", 1)[1] for p in sf.write_sweep_figures(table, tmp_path / "s")}
    assert written == {"fig13_reference_difference.png", "fig15_relative_change.png",
                       "thermal_split.png"}


def _study_result():
    mech = {"rolling_resistance_kJ": 930.0, "longitudinal_slip_kJ": 36.0,
            "lateral_slip_kJ": 0.1, "tyre_vertical_kJ": 0.0, "suspension_damping_kJ": 0.1,
            "grade_kJ": 0.0, "aero_kJ": 1587.6, "brakes_kJ": 1108.0, "integrator_kJ": 0.0,
            "residual_kJ": 0.0}
    cases = {}
    for i, name in enumerate(("flat", "straight", "curves", "route", "iso A", "iso B",
                              "iso C")):
        m = dict(mech)
        m["grade_kJ"] = 460.0 if name == "route" else 0.0
        m["suspension_damping_kJ"] = 0.1 + 30.0 * max(i - 3, 0) ** 2
        cases[name] = {"rolling_loss_kJ": 932.0, "conventional_kJ": 899.9,
                       "vs_conventional_pct": 3.6, "thermal_off_kJ": 905.0,
                       "thermal_off_vs_conventional_pct": 0.6,
                       "warm_start_temperature_kJ": 24.0, "warm_start_pressure_kJ": 3.0,
                       "drive_work_kJ": sum(m.values()), "energy_residual_rel": 0.0,
                       "iri_m_per_km": 2.17 * 2 ** (i - 4) if i >= 4 else None,
                       "lateral_offset_max_m": 0.1, **m}
    classes = {c: {"iri_m_per_km": 2.17 * 2 ** k, "drive_work_change_pct": 0.26 * 4 ** k,
                   "tyres_and_dampers_pct": 0.24 * 4 ** k, "change_pct_per_iri": 0.1}
               for k, c in enumerate("ABC")}
    return {"trace": {"name": "rural_road (speed limits)", "duration_s": 237.0,
                      "distance_m": 5000.0, "mean_speed_kmh": 76.0, "max_speed_kmh": 100.0},
            "route": {"name": "rural_road", "source": "x", "length_m": 5000.0},
            "cases": cases,
            "roughness": {"classes": classes, "fit_pct_per_iri2": 0.0576,
                          "marginal_pct_per_iri": {"2": 0.23, "4": 0.46, "8": 0.92},
                          "nchrp720_fuel_pct_per_iri": 2.0}}


def test_study_routes_figure():
    from mjroll.study import MECHANISMS_SHOWN, study_figure

    result = _study_result()
    fig = study_figure(result)
    _assert_clean(fig, "routes.png")
    # the tallest stack is inside the axes (it was cut off)
    tallest = max(sum(max(q[k[:-2] + "_kJ"], 0.0) for k in MECHANISMS_SHOWN)
                  for q in result["cases"].values())
    assert fig.axes[0].get_ylim()[1] > tallest


def test_compare_figure():
    from mjroll.compare import comparison_figure

    t = np.linspace(0.0, 30.0, 301)
    series = {"time_s": t}
    for k, (key, gain) in enumerate((("halfcar_paper", 1.0), ("halfcar_reduced", 1.05),
                                     ("multibody", 0.95))):
        a = np.sin(0.4 * t) * gain
        series.update({f"pitch_{key}_rad": 0.005 * a, f"heave_{key}_m": 0.002 * a,
                       f"fz_front_{key}_N": 10085 + 300 * a, f"fz_rear_{key}_N": 8907 - 300 * a,
                       f"rolling_loss_{key}_J": 800.0 * t * (1 + 1e-4 * k)})
    rows = [{"model": m, "rolling_loss_J": float(series[f"rolling_loss_{m}_J"][-1])}
            for m in ("halfcar_paper", "halfcar_reduced", "multibody")]
    fig = comparison_figure({"cycle": "short", "series": series, "rows": rows,
                             "tyres": "cold start from 25 degC at 25 degC ambient"})
    _assert_clean(fig, "comparison.png")
    # the total in the figure is the table's number
    assert "multibody 24.00 kJ" in fig.axes[6].get_title()


def test_paper_figures_beyond_the_runs():
    """Fig. 2 (the cycles), Figs. 5-6 (the tyre maps): the paper's figures that no run
    draws (the rest: test_run_plot_figures, test_sweep_figures, and the paper's own test)."""
    from mjroll.cycles import load_cycle, plot_traces
    from mjroll.tyre import get_model, maps

    _assert_clean(plot_traces([load_cycle(c) for c in ("nedc", "ftp75", "hwfet")]), "fig02")
    for name in ("constant", "j2452"):
        tyre = get_model(name)
        a, b = maps.fig5_data(tyre)
        _assert_clean(maps.plot_fig5(a, b, name), f"fig5 {name}")
        _assert_clean(maps.plot_fig6(maps.fig6_data(tyre), name), f"fig6 {name}")
