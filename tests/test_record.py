"""Rerun recordings (mjroll.record): read back with rerun.chunk.RrdReader and check values."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

rr = pytest.importorskip("rerun")
from rerun.chunk import RrdReader

from mjroll import record
from mjroll.record import WHEELS


def read_back(path):
    """{entity: {"static": [record batches], "temporal": [record batches]}} of a .rrd file."""
    out: dict[str, dict[str, list]] = {}
    for ch in RrdReader(path).stream():
        slot = out.setdefault(ch.entity_path, {"static": [], "temporal": []})
        slot["static" if ch.is_static else "temporal"].append(ch.to_record_batch())
    return out


def column(batches, name):
    """Concatenate one column of an entity's temporal chunks, sorted by sim_time."""
    times = np.concatenate([b.column("sim_time").to_numpy().astype("int64") for b in batches])
    values = [v for b in batches for v in b.column(name).to_pylist()]
    order = np.argsort(times, kind="stable")
    return times[order] * 1e-9, [values[i] for i in order]


def synthetic_timeseries(duration_s=20.0, dt_s=0.1):
    t = np.arange(0.0, duration_s + 1e-9, dt_s)
    v = np.minimum(t, 10.0) * 1.2
    ts = {"time_s": t, "speed_target_mps": v, "speed_mps": v * 0.995,
          "accel_mps2": np.gradient(v, t), "pitch_rad": 0.004 * np.sin(0.7 * t),
          "heave_m": 0.003 * np.cos(0.7 * t)}
    for k, w in enumerate(WHEELS):
        ts[f"toe_{w}_deg"] = 0.1 * (k + 1) + 0.02 * np.sin(t + k)
        ts[f"camber_{w}_deg"] = -0.3 * (k + 1) + 0.01 * np.cos(t)
        ts[f"slip_angle_{w}_deg"] = 0.05 * np.sin(t)
        ts[f"fz_{w}_N"] = 5000.0 - 500.0 * k + 50.0 * np.sin(t)
        ts[f"rolling_resistance_{w}_N"] = 50.0 + 0.01 * ts[f"fz_{w}_N"]
        ts[f"loss_power_{w}_W"] = ts[f"rolling_resistance_{w}_N"] * v
    return pd.DataFrame(ts)


class _Veh:
    """A minimal vehicle (duck-typed like mjroll.vehicle.Vehicle) for the schematic scene."""

    class _Axle:
        def __init__(self, track_m):
            self.track_m = track_m

    class _Tyre:
        unloaded_radius_m = 0.367

    lf_m, lr_m, cg_height_m = 1.301, 1.473, 0.506
    front, rear, tyre = _Axle(1.6), _Axle(1.62), _Tyre()


@pytest.fixture(scope="module")
def halfcar_recording(tmp_path_factory):
    ts = synthetic_timeseries()
    conv = 40.0 * ts["speed_target_mps"].to_numpy()
    frames = record.halfcar_frames(ts, _Veh(), rate_hz=50.0)
    path = tmp_path_factory.mktemp("rec") / "run.rrd"
    stats = record.record_run(path, ts, frames=frames, conventional_loss_power_W=conv,
                              exaggerate=10.0)
    return ts, conv, frames, path, stats, read_back(path)


def test_entity_paths(halfcar_recording):
    *_, data = halfcar_recording
    expected = {"/series/speed_kmh", "/series/toe_deg", "/series/camber_deg",
                "/series/slip_angle_deg", "/series/wheel_load_N",
                "/series/rolling_resistance_N", "/series/loss_power_W",
                "/series/rolling_loss_kJ", "/series/pitch_deg", "/series/heave_mm",
                "/world/road", "/world/chassis", "/world/chassis/body",
                "/world/chassis/suspension", "/world/chassis/tyre_force"}
    expected |= {f"/world/chassis/wheel_{w}" for w in WHEELS}
    expected |= {f"/world/chassis/wheel_{w}/tyre" for w in WHEELS}
    assert expected <= set(data)


def test_series_sample_counts(halfcar_recording):
    ts, _, frames, _, stats, data = halfcar_recording
    t, _ = column(data["/series/toe_deg"]["temporal"], "Scalars:scalars")
    assert len(t) == len(ts) == stats.n_series_samples == 201
    # The 3D frames are on a 50 Hz grid over the 20 s run: 1001 samples.
    t3, _ = column(data["/world/chassis"]["temporal"], "Transform3D:translation")
    assert len(t3) == len(frames) == 1001
    assert t3[-1] == pytest.approx(20.0)


def test_toe_equals_timeseries(halfcar_recording):
    ts, *_, data = halfcar_recording
    t, vals = column(data["/series/toe_deg"]["temporal"], "Scalars:scalars")
    np.testing.assert_allclose(t, ts["time_s"], atol=1e-9)
    got = np.array(vals)
    for k, w in enumerate(WHEELS):
        np.testing.assert_array_equal(got[:, k], ts[f"toe_{w}_deg"].to_numpy())
    names = data["/series/toe_deg"]["static"][0].column("SeriesLines:names").to_pylist()[0]
    assert names == list(WHEELS)


def test_speed_in_kmh_and_cumulative_loss(halfcar_recording):
    ts, *_, data = halfcar_recording
    _, speed = column(data["/series/speed_kmh"]["temporal"], "Scalars:scalars")
    np.testing.assert_allclose(np.array(speed)[:, 0], ts["speed_target_mps"] * 3.6)
    t, loss = column(data["/series/rolling_loss_kJ"]["temporal"], "Scalars:scalars")
    loss = np.array(loss)
    # Conventional: P = 40 v with v = 1.2 t up to 10 s, then 12 m/s: E = 40 * distance and
    # the distance of that trace is 1.2 * 10^2 / 2 + 12 * 10 = 180 m (trapezoid is exact
    # for a piecewise-linear trace sampled at its corners).
    assert loss[-1, 1] == pytest.approx(40.0 * 180.0 / 1e3, rel=1e-12)
    proposed = sum(ts[f"loss_power_{w}_W"] for w in WHEELS).to_numpy()
    np.testing.assert_allclose(loss[:, 0] * 1e3, record.cumulative_energy_J(t, proposed))
    assert np.all(np.diff(loss[:, 0]) >= 0)


def test_halfcar_scene_pitch_heave_and_wheel_spin(halfcar_recording):
    ts, _, frames, _, _, data = halfcar_recording
    t, quat = column(data["/world/chassis"]["temporal"], "Transform3D:quaternion")
    q = np.array([x[0] for x in quat])  # xyzw
    pitch = 2 * np.arctan2(q[:, 1], q[:, 3])
    np.testing.assert_allclose(pitch, np.interp(t, ts["time_s"], ts["pitch_rad"]), atol=2e-7)
    _, trans = column(data["/world/chassis"]["temporal"], "Transform3D:translation")
    z = np.array([x[0][2] for x in trans])
    np.testing.assert_allclose(z, 0.506 + np.interp(t, ts["time_s"], ts["heave_m"]), atol=1e-6)
    # The wheel spin angle is distance / radius; the wheels do not follow the body's pitch,
    # so in the chassis frame they are rotated by -pitch about y on top of their spin.
    _, wq = column(data["/world/chassis/wheel_FL"]["temporal"], "Transform3D:quaternion")
    m = record.quat_to_matrix(np.array([[x[0][3], *x[0][:3]] for x in wq]))
    r_c = record.quat_to_matrix(frames.chassis_quat_wxyz)
    world = r_c @ m
    # Undo the (exaggerated) toe/camber: the wheel's x axis in the world, projected on x-z.
    ex = world[:, :, 0]
    spin = np.unwrap(np.arctan2(-ex[:, 2], ex[:, 0]))
    dist = frames.chassis_pos_m[:, 0]
    np.testing.assert_allclose(spin, dist / 0.367, atol=5e-3)


def test_exaggeration_scales_toe_and_camber():
    toe, camber, k = math.radians(0.15), math.radians(-0.4), 10.0
    spin = np.linspace(0, 6, 7)
    # Left wheel, toe-in (heading turned right: negative yaw), negative camber (top to -y).
    r = record._rot("z", np.full(7, -toe)) @ record._rot("x", np.full(7, -camber)) @ \
        record._rot("y", spin)
    drawn = record.exaggerate_wheel_rotation(r[:, None], np.array([0.0, 1.0, 0.0]), k)[:, 0]
    axis = drawn[:, :, 1]
    np.testing.assert_allclose(np.arctan2(axis[:, 0], axis[:, 1]) / toe, k, rtol=2e-3)
    np.testing.assert_allclose(np.arcsin(-axis[:, 2]) / camber, k, rtol=2e-3)
    # The spin angle survives: the rotation that exaggerates is the same for every spin.
    delta = drawn @ np.swapaxes(r, 1, 2)
    np.testing.assert_allclose(delta, np.broadcast_to(delta[0], delta.shape), atol=1e-12)
    assert record.exaggerate_wheel_rotation(r[:, None], np.array([0, 1.0, 0]), 1.0) is not None
    np.testing.assert_array_equal(
        record.exaggerate_wheel_rotation(r[:, None], np.array([0, 1.0, 0]), 1.0)[:, 0], r)


def test_quaternion_round_trip():
    rng = np.random.default_rng(3)
    q = rng.standard_normal((500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q_back = record.matrix_to_quat_xyzw(record.quat_to_matrix(q))
    q_back = np.concatenate([q_back[:, 3:], q_back[:, :3]], axis=1)
    sign = np.sign(np.sum(q * q_back, axis=1))[:, None]
    np.testing.assert_allclose(q_back * sign, q, atol=1e-12)


def test_bad_input_leaves_no_file(tmp_path):
    ts = synthetic_timeseries(2.0)
    frames = record.halfcar_frames(ts, _Veh(), rate_hz=10.0)
    frames.wheel_pos_m[3, 1, 2] = np.nan
    path = tmp_path / "bad.rrd"
    with pytest.raises(ValueError, match="wheel_pos_m"):
        record.record_run(path, ts, frames=frames)
    with pytest.raises(ValueError, match="exaggerate"):
        record.record_run(path, ts, exaggerate=0.0)
    assert list(tmp_path.iterdir()) == []


def test_timeseries_only_recording(tmp_path):
    ts = synthetic_timeseries(3.0)
    stats = record.record_run(tmp_path / "ts.rrd", ts)
    data = read_back(tmp_path / "ts.rrd")
    assert not any(e.startswith("/world") for e in data)
    assert stats.n_frames == 0 and stats.file_size_bytes == (tmp_path / "ts.rrd").stat().st_size
    # Without a conventional trace the loss series carry the proposed line alone.
    names = data["/series/rolling_loss_kJ"]["static"][0].column("SeriesLines:names")
    assert names.to_pylist()[0] == ["proposed"]


def test_recording_has_blueprint(halfcar_recording):
    _, _, _, path, _, _ = halfcar_recording
    reader = RrdReader(path)
    assert len(reader.recordings()) == 1
    assert len(reader.blueprints()) == 1
    views = {}
    for ch in reader.stream(store=reader.blueprints()[0]):
        rb = ch.to_record_batch()
        if "ViewBlueprint:class_identifier" in rb.schema.names:
            kind = rb.column("ViewBlueprint:class_identifier").to_pylist()[0][0]
            origin = rb.column("ViewBlueprint:space_origin").to_pylist()[0][0]
            views[origin] = kind
    # One 3D view of the world and a time-series view for every series entity recorded.
    assert views.pop("/world") == "3D"
    series = {e for e in read_back(path) if e.startswith("/series/")}
    assert views == {e: "TimeSeries" for e in series}


def test_road_follows_the_car_in_whole_dash_periods(halfcar_recording):
    _, _, frames, _, _, data = halfcar_recording
    t, trans = column(data["/world/road"]["temporal"], "Transform3D:translation")
    road_x = np.array([x[0][0] for x in trans])
    period = record.ROAD_DASH_PERIOD_M
    np.testing.assert_allclose(road_x % period, 0.0, atol=1e-3)
    # At each road update the car is within one period ahead of the road piece's origin.
    car_x = np.interp(t, frames.time_s, frames.chassis_pos_m[:, 0])
    assert np.all((car_x - road_x >= -1e-6) & (car_x - road_x < period))
    # 179.1 m travelled (0.995 x 180 m) at 4 m a period: 44 jumps after the first row.
    assert frames.chassis_pos_m[-1, 0] == pytest.approx(0.995 * 180.0)
    assert len(t) == 44 + 1
