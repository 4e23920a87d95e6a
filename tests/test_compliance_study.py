"""``mjroll study compliance``: the cases span the production band on the K&C rig, and the
study end to end on a 45 s cut of the NEDC (the CLI, one worker process)."""

import json

import numpy as np
import pandas as pd
import pytest

from mjroll import compliance_study as cs
from mjroll.cli import main


def test_cases_span_the_production_band_on_the_rig():
    """The study's cases: the default car among them, each a vehicle whose only change is
    the element of CASE_ELEMENT; on the K&C rig their rear lateral force compliance steer
    spans 0.01-0.05 deg/kN, ordered by the element's stiffness (the default car's figure is
    the one `mjroll kc` reports: tests/test_kc.py)."""
    cases = cs.study_cases()
    assert sum(c.default for c in cases) == 1 and len(cases) >= 4
    changed = []
    for c in cases:
        keys = {(a, n, k): v for a, n, k, v in c.vehicle.suspension.bushings}
        assert set(keys) <= set(cs.CASE_ELEMENTS), keys
        changed.append(keys)
    steer = [cs.rig_task(c.vehicle, full=False)["rear"]["lateral_steer_understeer_deg_per_kN"]
             for c in cases]
    lo, hi = cs.PRODUCTION_BAND_DEG_PER_KN
    assert min(steer) <= lo + 0.005 and max(steer) >= hi - 0.005, steer
    assert all(lo - 0.003 <= s <= hi + 0.01 for s in steer), steer
    # stiffer rubber, less compliance steer
    order = np.argsort([c.value for c in cases])
    assert np.all(np.diff(np.asarray(steer)[order]) < 0), steer


def test_moved_figures_are_those_beyond_five_percent():
    base = {"front": {"a": 1.0, "lateral_toe_in_opposed_deg_per_kN": 0.001},
            "rear": {"b": -2.0}}
    fig = {"front": {"a": 1.04, "lateral_toe_in_opposed_deg_per_kN": 0.0025},
           "rear": {"b": -2.2}}
    assert cs.moved_figures(fig, base) == {"rear b": [-2.0, -2.2]}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """The CLI on a 45 s cut of the NEDC with the default car and the softest case, one
    worker process (the pool's path, as the full study runs)."""
    from mjroll.cycles import load_cycle

    out = tmp_path_factory.mktemp("compliance") / "o"
    mp = pytest.MonkeyPatch()
    mp.setattr(cs, "QUICK_CYCLES", (load_cycle("nedc").segment(0.0, 45.0, name="nedc45"),))
    mp.setattr(cs, "CASE_FACTORS", (min(cs.CASE_FACTORS),))
    import contextlib
    import io

    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf):
            rc = main(["study", "compliance", "--quick", "--out", str(out), "--json",
                       "--quiet", "--workers", "2"])
    finally:
        mp.undo()
    assert rc == 0
    return json.loads(buf.getvalue()), out


def test_the_rolling_toe_grows_with_the_compliance_steer(tiny):
    res, _ = tiny
    rows = res["rows"]
    assert [r["cycle"] for r in rows] == ["nedc45", "nedc45"]
    soft, default = sorted(rows, key=lambda r: r["factor"])
    assert default["default"] and not soft["default"]
    assert soft["rear_lateral_steer_deg_per_kN"] > default["rear_lateral_steer_deg_per_kN"]
    # static toe-in and negative camber push the rear tyres inboard (a few hundred N) and
    # the compliance steers them further in: more toe, more loss, more with more steer
    for r in rows:
        assert 100.0 < r["rear_inboard_force_mean_N"] < 600.0
        assert r["rear_toe_extra_deg"] > 0.0 and r["rolling_toe_extra_loss_rel"] > 0.0
        # the extra toe is of the size the rig predicts for that force (the rolling
        # resistance adds its brake steer, docs/findings.md): 1-1.5 times it
        want = r["rear_lateral_steer_deg_per_kN"] * r["rear_inboard_force_mean_N"] / 1e3
        assert 0.9 * want < r["rear_toe_extra_deg"] < 1.5 * want
        assert r["rolling_toe_extra_loss_rel"] == pytest.approx(
            r["rolling_loss_compliant_kJ"] / r["rolling_loss_rigid_kJ"] - 1.0, rel=1e-12)
        assert abs(r["energy_residual_rel"]) < 5e-4
    assert soft["rear_toe_extra_deg"] > default["rear_toe_extra_deg"]
    assert soft["rolling_toe_extra_loss_rel"] > default["rolling_toe_extra_loss_rel"]
    # the rigid-joint reference is one run: the same loss in both rows
    assert soft["rolling_loss_rigid_kJ"] == default["rolling_loss_rigid_kJ"]
    # the soft case: the figures that moved beyond 5 % are reported, the steer among them
    case = next(c for c in res["cases"] if not c["default"])
    assert "rear lateral_steer_understeer_deg_per_kN" in case["moved"]


def test_outputs_are_the_table_the_figure_and_the_summary(tiny):
    res, out = tiny
    frame = pd.read_csv(out / "compliance.csv")
    assert list(frame["rear_lateral_steer_deg_per_kN"]) == pytest.approx(
        [r["rear_lateral_steer_deg_per_kN"] for r in res["rows"]])
    assert list(frame["rolling_toe_extra_loss_rel"]) == pytest.approx(
        [r["rolling_toe_extra_loss_rel"] for r in res["rows"]])
    assert json.loads((out / "summary.json").read_text()) == res
    assert (out / "compliance.png").stat().st_size > 10_000


def _texts(fig):
    """The texts matplotlib draws: the figure's and the axes' titles and labels, the legend
    entries and the tick labels of the ticks inside each axis' view."""
    out = list(fig.texts)
    for ax in fig.axes:
        out += [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label]
        for labels, locs, (lo, hi) in ((ax.get_xticklabels(), ax.get_xticks(), ax.get_xlim()),
                                       (ax.get_yticklabels(), ax.get_yticks(), ax.get_ylim())):
            out += [t for t, x in zip(labels, locs) if min(lo, hi) <= x <= max(lo, hi)]
        if ax.get_legend() is not None:
            out += list(ax.get_legend().get_texts())
    return [t for t in out if t.get_visible() and t.get_text().strip()]


def test_figure_has_no_clipped_or_overlapping_text(tiny):
    """Every title, label, tick label and legend entry inside the figure and none on
    another (matplotlib's own extents, from the renderer)."""
    res, _ = tiny
    fig = cs.study_figure(res)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box = fig.bbox
    texts = _texts(fig)
    assert len(texts) > 20
    ext = [t.get_window_extent(renderer) for t in texts]
    for t, e in zip(texts, ext):
        assert box.x0 - 0.5 <= e.x0 and e.x1 <= box.x1 + 0.5, t.get_text()
        assert box.y0 - 0.5 <= e.y0 and e.y1 <= box.y1 + 0.5, t.get_text()
    for i in range(len(texts)):
        for j in range(i + 1, len(texts)):
            assert not ext[i].overlaps(ext[j]), (texts[i].get_text(), texts[j].get_text())
    import matplotlib.pyplot as plt

    plt.close(fig)


@pytest.mark.parametrize("argv,what", [
    (["--workers", "0"], "--workers"),
    (["--frobnicate"], "--frobnicate"),
])
def test_bad_input_exit_2_one_line(tmp_path, capsys, argv, what):
    try:
        rc = main(["study", "compliance", *argv, "--out", str(tmp_path / "o"), "--quiet"])
    except SystemExit as e:
        rc = e.code
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and what in err, err
    assert not (tmp_path / "o").exists()


def test_output_is_checked_before_any_work(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["study", "compliance", "--out", str(f), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0]
