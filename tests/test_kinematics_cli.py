"""``mjroll kinematics``: files, JSON, bad input."""

import json

import pandas as pd
import pytest

from mjroll.cli import main
from mjroll.multibody import hardpoints as hp


def test_writes_csv_png_and_summary(tmp_path, capsys):
    out = tmp_path / "kin"
    assert main(["kinematics", "--travel-mm", "20", "--toe", "0.2", "--camber-rear", "-1",
                 "--out", str(out)]) == 0
    frame = pd.read_csv(out / "kinematics.csv")
    assert frame["travel_mm"].iloc[0] == pytest.approx(-20.0)
    assert frame["travel_mm"].iloc[-1] == pytest.approx(20.0)
    ride = frame[frame["travel_mm"].abs() < 1e-9].iloc[0]
    assert ride["toe_deg_FL"] == pytest.approx(0.2, abs=0.01)
    assert ride["toe_deg_RR"] == pytest.approx(0.2, abs=0.01)
    assert ride["camber_deg_RL"] == pytest.approx(-1.0, abs=0.01)
    assert ride["camber_deg_FR"] == pytest.approx(0.0, abs=0.01)
    assert ride["wheel_force_N_FL"] == pytest.approx(hp.static_wheel_load_N("FL"), rel=0.005)
    assert (out / "kinematics.png").stat().st_size > 10_000
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["corners"]) == set(hp.CORNERS)
    printed = capsys.readouterr().out
    assert "wrote" in printed and "anti-dive" in printed and "roll centre" in printed


def test_json_prints_ride_values_and_slopes(tmp_path, capsys):
    assert main(["kinematics", "--travel-mm", "10", "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)  # JSON only
    for c in hp.CORNERS:
        r = data["corners"][c]
        for key in ("bump_steer_deg_per_m", "camber_gain_deg_per_m", "toe_deg", "camber_deg",
                    "caster_deg", "kingpin_deg", "motion_ratio", "wheel_rate_N_per_m",
                    "trail_mm", "scrub_radius_mm", "roll_centre_height_mm",
                    "side_view_swing_arm_mm"):
            assert key in r
        assert ("anti_dive_pct" in r) if c[0] == "F" else ("anti_lift_brake_pct" in r)
        assert r["wheel_rate_N_per_m"] == pytest.approx(
            hp.WHEEL_RATE_NPM[hp.axle_of(c)], rel=0.03)
    # the front toes out slightly in bump, the rear toes in (see docs/multibody.md)
    assert data["corners"]["RL"]["bump_steer_deg_per_m"] > 0.0


@pytest.mark.parametrize("argv, text", [
    (["--travel-mm", "500"], "--travel-mm"),
    (["--travel-mm", "0"], "--travel-mm"),
    (["--toe", "nan"], "--toe"),
    (["--camber", "x"], "--camber"),
])
def test_bad_values_exit_2_with_one_line(argv, text, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["kinematics", "--out", str(tmp_path / "o"), *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and text in err[0]
    assert not (tmp_path / "o").exists()


def test_out_is_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["kinematics", "--travel-mm", "10", "--out", str(f)]) == 2
    assert "--out" in capsys.readouterr().err
