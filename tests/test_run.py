"""mjroll.run: summary keys, time-series columns, the constant-model energy closed form."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from mjroll.errors import InputError
from mjroll.output import rounded
from mjroll.run import MODELS, required_columns, run_cycle, write_outputs
from mjroll.vehicle import CORNERS, GRAVITY_MPS2, Alignment, default_vehicle

SUMMARY_KEYS = [
    "cycle", "model", "tyre_model", "toe_front_deg", "toe_rear_deg", "camber_front_deg",
    "camber_rear_deg", "duration_s", "distance_m", "rolling_loss_J", "rolling_loss_by_wheel_J",
    "rolling_loss_conventional_J", "rolling_loss_rel_diff", "mean_rrc", "speed_error_max_kmh",
    "speed_error_rms_kmh", "wall_time_s", "mjroll_version",
]


@pytest.mark.parametrize("model", ["halfcar", "conventional"])
@pytest.mark.parametrize("cycle", ["nedc", "ftp75", "hwfet"])
def test_constant_model_loss_is_rrc_m_g_distance(model, cycle):
    rrc = 0.0123
    r = run_cycle(cycle, model, tyre_model="constant", tyre_params={"rrc": rrc}, thermal="off")
    s = r.summary
    closed = rrc * default_vehicle().mass_kg * GRAVITY_MPS2 * s["distance_m"]
    assert s["rolling_loss_J"] == pytest.approx(closed, rel=1e-3)
    assert s["rolling_loss_conventional_J"] == pytest.approx(closed, rel=1e-9)
    assert s["mean_rrc"] == pytest.approx(rrc, rel=1e-3)
    assert abs(s["rolling_loss_rel_diff"]) < 1e-3


def test_summary_and_timeseries_format(tmp_path):
    align = Alignment.from_deg(toe_front_deg=0.2, toe_rear_deg=0.1, camber_front_deg=-1.0,
                               camber_rear_deg=-1.5)
    r = run_cycle("hwfet", "halfcar", tyre_model="constant", alignment=align)
    s = r.summary
    for k in SUMMARY_KEYS:
        assert k in s, k
    assert set(s["rolling_loss_by_wheel_J"]) == set(CORNERS)
    assert s["toe_front_deg"] == pytest.approx(0.2) and s["camber_rear_deg"] == pytest.approx(-1.5)
    assert s["speed_error_max_kmh"] == 0.0  # the half-car follows the trace exactly
    ts = r.timeseries
    for c in required_columns():
        assert c in ts.columns, c
    # Alignment.tyre_angles_rad: left alpha = -toe, right alpha = +toe
    assert ts["slip_angle_FL_deg"].iloc[0] == pytest.approx(-0.2)
    assert ts["slip_angle_FR_deg"].iloc[0] == pytest.approx(0.2)
    assert ts["toe_RL_deg"].iloc[0] == pytest.approx(0.1)
    assert ts["camber_RR_deg"].iloc[0] == pytest.approx(-1.5)
    # axle load split equally
    assert np.allclose(ts["fz_FL_N"], ts["fz_FR_N"]) and np.allclose(
        ts["fz_FL_N"] + ts["fz_FR_N"], ts["fz_front_N"])
    paths = write_outputs(r, tmp_path / "out")
    back = json.loads(paths["summary"].read_text())
    # the file holds the number to JSON_DIGITS significant digits (no round-off noise)
    assert back["rolling_loss_J"] == rounded(s["rolling_loss_J"])
    assert back["rolling_loss_J"] == pytest.approx(s["rolling_loss_J"], rel=1e-14)
    tb = pd.read_parquet(paths["timeseries"])
    assert list(tb.columns) == list(ts.columns) and len(tb) == len(ts)
    assert not any(p.name.startswith(".") for p in (tmp_path / "out").iterdir())  # no temp left


def test_conventional_reference_independent_of_model_and_rate():
    a = run_cycle("nedc", "halfcar", tyre_model="constant", options={"rate_hz": 20})
    b = run_cycle("nedc", "conventional", tyre_model="constant")
    assert a.summary["rolling_loss_conventional_J"] == b.summary["rolling_loss_conventional_J"]
    assert b.summary["rolling_loss_J"] == b.summary["rolling_loss_conventional_J"]
    assert len(a.timeseries) == 2 * (len(b.timeseries) - 1) + 1


def test_front_axle_carries_more_in_nedc():
    s = run_cycle("nedc", "halfcar", tyre_model="constant", thermal="off").summary
    f0, r0 = default_vehicle().static_axle_loads_N()
    assert s["rolling_loss_front_share"] == pytest.approx(f0 / (f0 + r0), abs=1e-4)


def test_bad_inputs():
    with pytest.raises(InputError, match="unknown vehicle model"):
        run_cycle("nedc", "bicycle")
    with pytest.raises(InputError, match="unknown tyre model"):
        run_cycle("nedc", tyre_model="slick")
    with pytest.raises(InputError, match="zero toe and camber"):
        run_cycle("nedc", "conventional", tyre_model="constant",
                  alignment={"toe_front_rad": math.radians(0.2)})
    with pytest.raises(InputError, match="unknown key"):
        run_cycle("nedc", tyre_model="constant", alignment={"toe": 0.1})
    assert "halfcar" in MODELS and MODELS["halfcar"] == "mjroll.halfcar:simulate"


def test_toe_in_lateral_forces_point_inboard_and_cancel():
    # EBM (its table): toe-in makes the left tyre push right (-y) and the right tyre left
    # (+y); the pair cancels, and the two losses are equal (loss is even in the angles).
    align = Alignment.from_deg(toe_front_deg=0.3, toe_rear_deg=0.3)
    r = run_cycle("nedc", "halfcar", tyre_model="ebm", alignment=align)
    ts = r.timeseries
    moving = ts["speed_mps"] > 5.0
    assert (ts.loc[moving, "lateral_force_FL_N"] < 0).all()
    assert (ts.loc[moving, "lateral_force_FR_N"] > 0).all()
    assert np.allclose(ts["lateral_force_FL_N"], -ts["lateral_force_FR_N"], atol=1e-6)
    w = r.summary["rolling_loss_by_wheel_J"]
    assert w["FL"] == pytest.approx(w["FR"], rel=1e-9)
    # toe adds a loss over the zero-alignment (conventional) case
    assert r.summary["rolling_loss_rel_diff"] > 0.01


def test_rolling_resistance_change_of_a_load_proportional_tyre_is_the_load_change():
    r = run_cycle("ftp75", "halfcar", tyre_model="constant", thermal="off")
    ts = r.timeseries
    f0, r0 = default_vehicle().static_axle_loads_N()
    moving = ts["speed_target_mps"] > 1.0
    dev = max((ts.loc[moving, "fz_front_N"] / f0 - 1).abs().max(),
              (ts.loc[moving, "fz_rear_N"] / r0 - 1).abs().max())
    assert r.summary["rolling_resistance_change_max_rel"] == pytest.approx(dev, rel=1e-9)
    assert 0.03 < dev < 0.1  # FTP-75: load transfer of a few per cent
