"""``mjroll tyre eval`` / ``mjroll tyre map``."""

import json

import pandas as pd
import pytest

from mjroll.cli import main
from mjroll.tyre import get_model

KEYS = {"model", "wheel", "fz_N", "speed_mps", "toe_deg", "camber_deg", "slip_angle_deg",
        "rolling_resistance_N", "lateral_force_N", "aligning_moment_Nm", "loss_power_W", "rrc"}


def test_eval_json_keys_and_values(capsys):
    assert main(["tyre", "eval", "--fz", "5043", "--speed-kmh", "80", "--toe", "0.5",
                 "--camber", "-1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == KEYS | {"loss_breakdown_W", "contact_half_length_m"}
    # a left wheel: toe-in 0.5 deg is the tyre's slip angle -0.5 deg, camber top inboard
    # -1 deg is -1 deg about the tyre's x axis (mjroll.vehicle.Alignment.tyre_angles_rad)
    assert (out["toe_deg"], out["slip_angle_deg"], out["camber_deg"]) == (0.5, -0.5, -1.0)
    r = get_model("ebm").evaluate(5043.0, 80 / 3.6, -0.5 * 3.141592653589793 / 180,
                                  -3.141592653589793 / 180)
    assert out["loss_power_W"] == pytest.approx(float(r.loss_power_W), rel=1e-9)
    assert out["lateral_force_N"] == pytest.approx(float(r.lateral_force_N), rel=1e-9)
    assert out["speed_mps"] == pytest.approx(80 / 3.6)
    assert sum(out["loss_breakdown_W"].values()) == pytest.approx(out["loss_power_W"], rel=1e-9)
    for model in ("constant", "j2452", "mf61"):
        assert main(["tyre", "eval", "--fz", "4000", "--speed-kmh", "50", "--model", model,
                     "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert KEYS <= set(out) and out["model"] == model
        assert "contact_half_length_m" not in out


@pytest.mark.parametrize("argv, msg", [
    (["--fz", "5000", "--speed-kmh", "nan"], "--speed-kmh"),
    (["--fz", "5000", "--speed-kmh", "-3"], "--speed-kmh"),
    (["--fz", "5000", "--speed-kmh", "50", "--model", "xx"], "--model"),
    (["--fz", "5000", "--speed-kmh", "50", "--tir", "a.tir"], "--tir"),
    (["--fz", "5000", "--speed-kmh", "50", "--model", "mf61", "--tir", "/nonexistent.tir"],
     "/nonexistent.tir"),
])
def test_eval_bad_input_one_line_exit_2(capsys, argv, msg):
    assert main(["tyre", "eval", *argv]) == 2
    err = capsys.readouterr().err
    assert msg in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_map_writes_figures_and_data(tmp_path, capsys):
    assert main(["tyre", "map", "--out", str(tmp_path), "--model", "j2452"]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert names == {"fig5.png", "fig6.png", "fig5a_rrc_vs_load.csv",
                     "fig5b_rrc_vs_alignment.csv", "fig6_loss_vs_alignment.csv", "inputs.json"}
    a = pd.read_csv(tmp_path / "fig5a_rrc_vs_load.csv")
    m = get_model("j2452")
    row = a.iloc[5]
    assert row["rrc"] == pytest.approx(float(m.evaluate(row["fz_N"], row["speed_kmh"] / 3.6).rrc))
    assert (tmp_path / "fig5.png").read_bytes()[:4] == b"\x89PNG"
