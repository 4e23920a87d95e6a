"""mjroll compare: the half-cars and the multibody model on a short cycle, the reduction's
derivation (the ladder's K&C-map rung: tests/test_kcmap.py, interpreted: its compiled step
takes minutes to compile on a cold cache)."""

import json

import mujoco
import numpy as np
import pandas as pd
import pytest

from mjroll.cli import main
from mjroll.compare import compare, multibody_mass_properties, reduced_halfcar_vehicle
from mjroll.vehicle import load_vehicle

HALF_AND_MB = ("halfcar_paper", "halfcar_reduced", "multibody")


@pytest.fixture(scope="module")
def short_csv(tmp_path_factory):
    p = tmp_path_factory.mktemp("cyc") / "short.csv"
    p.write_text("time_s,speed_kmh\n0,0\n3,0\n11,30\n16,30\n24,0\n26,0\n")
    return p


def test_mass_properties_of_two_point_masses():
    xml = """<mujoco><worldbody>
      <body pos="1 0 0"><inertial pos="0 0 0" mass="2" diaginertia="0.1 0.2 0.3"/></body>
      <body pos="-1 0 1"><inertial pos="0 0 0" mass="2" diaginertia="0.1 0.4 0.3"/></body>
      </worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    mp = multibody_mass_properties(m, d)
    assert mp["mass_kg"] == pytest.approx(4.0)
    assert mp["cg_m"] == pytest.approx([0.0, 0.0, 0.5])
    # own inertias + parallel axis: 2 * 2 * (1^2 + 0.5^2)
    assert mp["iyy_kgm2"] == pytest.approx(0.6 + 4.0 * 1.25)


def test_reduced_halfcar_is_close_to_the_paper_one():
    """The MJCF was sized to the paper's Table 2, so the reduction lands near it: wheel rates
    within 2 % before the tyre, mass and CG exact, the tyre in series softens the rate."""
    paper = load_vehicle(None)
    red, der = reduced_halfcar_vehicle(paper)
    assert red.mass_kg == pytest.approx(paper.mass_kg, rel=1e-6)
    assert red.lf_m == pytest.approx(paper.lf_m, abs=0.01)
    assert red.cg_height_m == pytest.approx(paper.cg_height_m, abs=0.01)
    for axle, k in (("front", paper.front.stiffness_N_per_m), ("rear", paper.rear.stiffness_N_per_m)):
        a = der["axles"][axle]
        assert a["suspension_wheel_rate_Npm"] == pytest.approx(k, rel=0.02)
        kt = der["tyre_radial_stiffness_Npm"]
        kw = a["suspension_wheel_rate_Npm"]
        assert a["ride_rate_Npm"] == pytest.approx(1.0 / (1.0 / kw + 1.0 / kt))
    assert red.front.damping_Ns_per_m == pytest.approx(paper.front.damping_Ns_per_m, rel=0.05)


def test_compare_rows_and_self_consistency(short_csv):
    res = compare(str(short_csv), tyre_model="constant", models=HALF_AND_MB)
    rows = {r["model"]: r for r in res["rows"]}
    assert set(rows) == {"halfcar_paper", "halfcar_reduced", "multibody"}
    mb = rows["multibody"]
    assert mb["rms_front_axle_load_diff_N"] == 0.0 and mb["rolling_loss_rel_diff_to_multibody"] == 0.0
    for key in ("halfcar_paper", "halfcar_reduced"):
        r = rows[key]
        # an independent recomputation of the RMS axle-load difference from the series
        s = res["series"]
        diff = s[f"fz_front_{key}_N"] - s["fz_front_multibody_N"]
        assert r["rms_front_axle_load_diff_N"] == pytest.approx(np.sqrt(np.mean(diff**2)))
        # the same physics to first order: axle loads within a few per cent of the static
        assert r["rms_front_axle_load_diff_N"] < 0.03 * 10085.0
        assert abs(r["rolling_loss_rel_diff_to_multibody"]) < 0.01


def test_cli_writes_the_three_files(short_csv, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(short_csv), "--out", str(out), "--tyre-model", "constant",
                 "--ladder", ",".join(HALF_AND_MB), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [m["model"] for m in doc["models"]] == ["halfcar_paper", "halfcar_reduced", "multibody"]
    table = pd.read_csv(out / "comparison.csv")
    assert len(table) == 3 and "rms_rear_axle_load_diff_N" in table.columns
    assert (out / "comparison.png").stat().st_size > 10_000
    saved = json.loads((out / "comparison.json").read_text())
    assert saved["reduced_halfcar"]["axles"]["front"]["damper_motion_ratio"] > 0.5


def test_cli_bad_cycle_is_one_line_exit_2(tmp_path, capsys):
    assert main(["compare", str(tmp_path / "nope.csv"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nope.csv" in err[0]


def test_comparison_figure_draws_the_differences_where_the_curves_coincide(short_csv):
    from mjroll.compare import comparison_figure

    res = compare(str(short_csv), tyre_model="constant", models=HALF_AND_MB)
    fig = comparison_figure(res)
    s = res["series"]
    axes = fig.axes
    # the front-load panel against the multibody, the two half-cars against each other,
    # the cumulative loss and the toe against the multibody: the curves are those
    # differences
    d_load = [np.asarray(line.get_ydata()) for line in axes[4].lines[:2]]
    assert np.allclose(d_load[0], s["fz_front_halfcar_paper_N"] - s["fz_front_multibody_N"])
    assert np.allclose(d_load[1], s["fz_front_halfcar_reduced_N"] - s["fz_front_multibody_N"])
    assert np.allclose(axes[5].lines[0].get_ydata(),
                       s["fz_front_halfcar_reduced_N"] - s["fz_front_halfcar_paper_N"])
    assert np.allclose(axes[7].lines[0].get_ydata(),
                       s["toe_FL_halfcar_paper_deg"] - s["toe_FL_multibody_deg"])
    d_loss = np.asarray(axes[6].lines[0].get_ydata())
    assert np.allclose(d_loss, s["rolling_loss_halfcar_paper_J"] - s["rolling_loss_multibody_J"])
    # the paper's half-car is drawn wider than the reduced one, so it shows beneath it
    paper, reduced = axes[0].lines[0], axes[0].lines[1]
    assert paper.get_linewidth() > 2 * reduced.get_linewidth()
    import matplotlib.pyplot as plt
    plt.close(fig)
