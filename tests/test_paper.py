"""``mjroll paper``: the findings' verdicts on hand-made tables, and the whole report end to end."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest

from mjroll import paper


def table(rows):
    """A results table with the columns the findings read; rows: (model, cycle, toe, camber,
    loss_J, rel_diff, rr_change, front_share)."""
    out = []
    for model, cycle, toe, camber, loss, rel_diff, rr_change, share in rows:
        out.append({
            "status": "ok", "model": model, "cycle": cycle, "toe_front_deg": toe,
            "camber_front_deg": camber, "rolling_loss_J": loss,
            "rolling_loss_rel_diff": rel_diff, "rolling_resistance_change_max_rel": rr_change,
            "rolling_loss_by_wheel_FL_J": loss * share / 2,
            "rolling_loss_by_wheel_FR_J": loss * share / 2,
        })
    t = pd.DataFrame(out)
    ref = {(r.model, r.cycle): r.rolling_loss_J for r in t.itertuples()
           if r.toe_front_deg == 0 and r.camber_front_deg == 0}
    t["rel_change_vs_reference"] = [r.rolling_loss_J / ref[(r.model, r.cycle)] - 1
                                    for r in t.itertuples()]
    return t


# A table shaped like the paper's claims: FTP smallest reference difference, toe dominant,
# camber offsetting toe, front axle larger, max difference 7 %, load sensitivity 12 %.
PAPERLIKE = table([
    ("m", "nedc", 0.0, 0.0, 100.0, 0.020, 0.12, 0.56),
    ("m", "nedc", 0.5, 0.0, 105.0, 0.070, 0.10, 0.56),
    ("m", "nedc", 0.0, -1.0, 100.5, 0.025, 0.11, 0.56),
    ("m", "nedc", 0.5, -1.0, 104.0, 0.060, 0.10, 0.56),
    ("m", "ftp75", 0.0, 0.0, 200.0, 0.005, 0.08, 0.55),
    ("m", "ftp75", 0.5, 0.0, 208.0, 0.045, 0.08, 0.55),
    ("m", "ftp75", 0.0, -1.0, 200.4, 0.007, 0.08, 0.55),
    ("m", "ftp75", 0.5, -1.0, 209.0, 0.050, 0.08, 0.55),
    ("m", "hwfet", 0.0, 0.0, 150.0, 0.030, 0.05, 0.54),
    ("m", "hwfet", 0.5, 0.0, 156.0, 0.070, 0.05, 0.54),
    ("m", "hwfet", 0.0, -1.0, 150.1, 0.031, 0.05, 0.54),
    ("m", "hwfet", 0.5, -1.0, 157.0, 0.076, 0.05, 0.54),
])
DYNAMICS = {"nedc": {"accel_rms_mps2": 0.5}, "ftp75": {"accel_rms_mps2": 0.7},
            "hwfet": {"accel_rms_mps2": 0.3}}


def test_findings_hold_on_a_paperlike_table():
    findings = {f.key: f.verdicts["m"] for f in paper.all_findings(PAPERLIKE, ["m"], DYNAMICS)}
    assert all(v.holds for v in findings.values()), {k: v.detail for k, v in findings.items()}
    assert ("max +7.60 % (hwfet, toe 0.5 deg, camber -1 deg); 1.09 x the paper's 7 %"
            in findings["max_difference"].value)
    assert "max 12.0 %" in findings["load_sensitivity"].value
    assert "front share 56.0 %" in findings["front_axle"].value
    # NEDC: 104 < 105, FTP: 209 > 208, HWFET: 157 > 156
    assert "in 1 of 3 combinations" in findings["toe_camber"].value


def test_findings_fail_where_the_numbers_say_so():
    t = PAPERLIKE.copy()
    t.loc[t.cycle == "ftp75", "rolling_loss_rel_diff"] += 0.1   # FTP no longer smallest
    t[["rolling_loss_by_wheel_FL_J", "rolling_loss_by_wheel_FR_J"]] *= 0.8  # front < half
    t["rolling_resistance_change_max_rel"] = 0.03                # far from 12 %
    found = {f.key: f for f in paper.all_findings(t, ["m"], DYNAMICS, load_exponent=0.9)}
    assert found["max_difference"].verdicts["m"].holds is False  # now 14.5 % > 2 x 7 %
    assert found["dynamics"].verdicts["m"].holds is False
    assert "smallest: nedc" in found["dynamics"].verdicts["m"].detail
    assert found["front_axle"].verdicts["m"].holds is False
    assert found["load_sensitivity"].verdicts["m"].holds is False
    assert found["dynamics"].why.startswith("Does not hold for m.")
    assert "load exponent" in found["dynamics"].why
    # a number the records lack (an older mjroll wrote them) is not judged either way
    t["rolling_resistance_change_max_rel"] = np.nan
    assert paper.finding_load_sensitivity(t, ["m"]).verdicts["m"].holds is None
    # a model without runs is "not available", not a pass
    absent = paper.finding_front_axle(t, ["other"]).verdicts["other"]
    assert absent.holds is None and absent.word == "not available"


def test_load_exponent_of_constant_and_ebm_tyres():
    from mjroll.vehicle import default_vehicle

    # a constant RRC is load-proportional: exponent 1 exactly
    veh = default_vehicle().with_tyre_model("constant")
    assert paper.tyre_load_exponent(veh) == pytest.approx(1.0, abs=1e-9)
    # the EBM reconstruction is load-sensitive like real tyres (MF6.1 QSY7 0.85-0.9 typical)
    assert 0.7 < paper.tyre_load_exponent() < 1.0


def test_paper_quick_end_to_end(tmp_path, monkeypatch):
    monkeypatch.setattr(paper, "PAPER_MODELS", ("halfcar", "not-registered"))
    out = tmp_path / "paper"
    outcome = paper.make_paper(out, quick=True, workers=1)
    report = (out / "REPORT.md").read_text()
    everything = pd.read_csv(out / "sweep" / "results.csv")
    # the paper's grid (thermal off) and the cold-start grid (5 cycles x 2 ambients)
    assert len(everything) == 3 * 4 + 5 * 2 and (everything.status == "ok").all()
    results = everything[everything.thermal == "off"]
    assert len(results) == 3 * 4
    # the report's numbers are the results table's
    nedc = results[(results.cycle == "nedc") & (results.toe_front_deg == 0)
                   & (results.camber_front_deg == 0)].iloc[0]
    share = (nedc.rolling_loss_by_wheel_FL_J + nedc.rolling_loss_by_wheel_FR_J) / nedc.rolling_loss_J
    assert f"front share {100 * share:.1f} %" in report
    assert "Not run: not-registered" in report
    assert f"the runs took {everything.wall_time_s.sum():.0f} s of compute" in report
    assert report.count("| halfcar |") == 1
    rows = [line for line in report.splitlines() if re.match(r"\| \d \|", line)]
    assert len(rows) == 6  # one table row per finding, no cell breaking out of its column
    assert all(len(re.findall(r"(?<!\\)\|", row)) == 6 for row in rows)
    # each finding with its band: the sensitivity studies' numbers (their summary.json)
    summary = json.loads((out / "sensitivity" / "halfcar_thermal_off" / "summary.json")
                         .read_text())
    band = summary["outputs"]["toe_effect_rel"]
    drivers = summary["drivers"]["toe_effect_rel"]
    toe_row = next(r for r in rows if r.startswith("| 4 |"))
    assert (f"halfcar: {100 * band['p50']:.3g} % ({100 * band['p5']:.3g} .. "
            f"{100 * band['p95']:.3g} %)") in toe_row
    assert all(f"`{d}`" in toe_row for d in drivers) and drivers[0].startswith("toe_")
    section = report.split("## How far the findings move")[1].split("## Figures")[0]
    cold = json.loads((out / "sensitivity" / "halfcar_cold_start" / "summary.json").read_text())
    b = cold["outputs"]["cold_vs_thermal_off_rel"]
    assert (f"| {100 * b['p50']:.4g} % | {100 * b['p5']:.4g} .. {100 * b['p95']:.4g} % |"
            in section)
    assert cold["drivers"]["cold_vs_thermal_off_rel"][0] == "ambient_c"
    for f in outcome["findings"].values():
        assert f["halfcar"]["holds"] in (True, False)
    for name in ("fig02_driving_cycles.png", "fig5.png", "fig6.png", "fig13_reference_difference.png",
                 "fig14_nedc_loss_rate_halfcar.png", "fig15_relative_change.png",
                 "halfcar_nedc/fig08_body_dynamics.png", "halfcar_ftp75/fig09-11_rolling_resistance.png",
                 "halfcar_hwfet/fig12_load_sensitivity.png"):
        assert (out / "figures" / name).is_file(), name
        assert f"figures/{name}" in report
    assert json.loads((out / "findings.json").read_text())["n_runs"] == 22
    # the cold-start section: its numbers are cold_start.csv's, which are the runs'
    cold = pd.read_csv(out / "cold_start.csv")
    assert len(cold) == 10
    r = cold[(cold.cycle == "ftp75") & (cold.ambient_degC == -7)].iloc[0]
    run = everything[(everything.thermal == "cold") & (everything.cycle == "ftp75")
                     & (everything.ambient_degC == -7)].iloc[0]
    assert r.cold_vs_warm_rel == pytest.approx(run.cold_start_penalty_rel)
    assert f"| ftp75 | -7 degC | {100 * r.cold_vs_warm_rel:+.2f} % |" in report
    assert "bag 1" in report and (out / "figures" / "cold_start_halfcar_ftp75_-7C.png").is_file()
    # every file the report cites is in the project; figures and data listed apart
    assert "reference/" not in report
    figures_part = report.split("## Figures")[1].split("## Data")[0]
    data_part = report.split("## Data")[1]
    assert ".png" in figures_part and ".csv" not in figures_part
    assert "fig5a_rrc_vs_load.csv" in data_part and "results.csv" in data_part
    # a second call resumes: nothing re-runs
    again = paper.make_paper(out, quick=True, workers=1)
    assert again["n_runs"] == 22 and np.isfinite(again["tyre_load_exponent"])


@pytest.mark.parametrize("make_args", [
    lambda tmp: ["--out", tmp / "file.txt"],          # --out is a file
    lambda tmp: ["--out", tmp / "p", "--workers", "0"],
    lambda tmp: ["--quick"],                           # --out missing
])
def test_paper_cli_bad_input_is_one_line_exit_2(run_cli, tmp_path, make_args):
    (tmp_path / "file.txt").write_text("x")
    proc = run_cli("paper", *make_args(tmp_path))
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert (tmp_path / "file.txt").read_text() == "x" and not (tmp_path / "p").exists()
