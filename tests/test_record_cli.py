"""`mjroll run ... --rerun FILE.rrd`: the recording agrees with timeseries.parquet."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("rerun")
from rerun.chunk import RrdReader

from mjroll.cli import main
from mjroll.record import WHEELS


@pytest.fixture(scope="module")
def short_cycle(tmp_path_factory):
    # 40 s: stand, accelerate to 50 km/h, cruise, brake, stand.
    d = tmp_path_factory.mktemp("cyc")
    path = d / "short.csv"
    rows = ["time_s,speed_kmh", "0,0", "3,0", "13,50", "25,50", "35,0", "40,0"]
    path.write_text("\n".join(rows) + "\n")
    return path


def scalars(path, entity):
    times, vals = [], []
    for ch in RrdReader(path).stream():
        if ch.entity_path == entity and not ch.is_static:
            rb = ch.to_record_batch()
            times += list(rb.column("sim_time").to_numpy().astype("int64") * 1e-9)
            vals += rb.column("Scalars:scalars").to_pylist()
    order = np.argsort(times)
    return np.asarray(times)[order], np.asarray(vals)[order]


def test_halfcar_run_recording_matches_parquet(short_cycle, tmp_path, capsys):
    out = tmp_path / "run"
    rrd = tmp_path / "rec" / "halfcar.rrd"
    status = main(["run", str(short_cycle), "--model", "halfcar", "--toe-front", "0.3",
                   "--toe-rear", "0.1", "--camber", "-0.5", "--out", str(out), "--json",
                   "--rerun", str(rrd), "--rerun-rate", "25", "--rerun-exaggerate", "20"])
    assert status == 0
    ts = pd.read_parquet(out / "timeseries.parquet")
    t, toe = scalars(rrd, "/series/toe_deg")
    assert len(t) == len(ts)
    np.testing.assert_allclose(t, ts["time_s"], atol=1e-9)
    for k, w in enumerate(WHEELS):
        np.testing.assert_array_equal(toe[:, k], ts[f"toe_{w}_deg"].to_numpy())
    assert toe[0, 0] == pytest.approx(0.3) and toe[0, 2] == pytest.approx(0.1)
    # The cumulative conventional loss ends at the summary's conventional rolling loss.
    import json
    summary = json.loads((out / "summary.json").read_text())
    _, loss = scalars(rrd, "/series/rolling_loss_kJ")
    assert loss[-1, 0] * 1e3 == pytest.approx(summary["rolling_loss_J"], rel=2e-3)
    assert loss[-1, 1] * 1e3 == pytest.approx(summary["rolling_loss_conventional_J"], rel=2e-3)
    # 3D frames at 25 Hz over 40 s (1001). The wheel spin changes every frame while the car
    # moves (32 s); while it stands at the start (body at rest) a repeated frame is dropped.
    times = np.concatenate([
        ch.to_record_batch().column("sim_time").to_numpy().astype("int64") * 1e-9
        for ch in RrdReader(rrd).stream()
        if ch.entity_path == "/world/chassis/wheel_FL" and not ch.is_static])
    assert 32 * 25 <= len(times) < 1001
    assert np.sum(times < 2.9) == 1
    # --json: stdout is the summary alone.
    assert json.loads(capsys.readouterr().out)["cycle"]


@pytest.mark.parametrize("args, message", [
    (["--rerun-rate", "0"], "--rerun-rate"),
    (["--rerun-exaggerate", "-2"], "--rerun-exaggerate"),
    (["--rerun-rate", "abc"], "not a number"),
])
def test_bad_rerun_options_exit_2(short_cycle, tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        main(["run", str(short_cycle), "--out", str(tmp_path / "o"),
              "--rerun", str(tmp_path / "x.rrd")] + args)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (tmp_path / "x.rrd").exists()


@pytest.mark.parametrize("target", ["dir", "name.txt", "afile/x.rrd"])
def test_bad_rerun_path_exit_2_before_running(short_cycle, tmp_path, capsys, target):
    dest = tmp_path / target
    if target == "dir":
        dest.mkdir()
    if target.startswith("afile"):
        (tmp_path / "afile").write_text("not a directory\n")
    status = main(["run", str(short_cycle), "--out", str(tmp_path / "o"), "--rerun", str(dest)])
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--rerun" in err[0]
    assert not (tmp_path / "o" / "summary.json").exists()


def test_multibody_run_recording_has_the_suspension(short_cycle, tmp_path, capsys):
    out = tmp_path / "run"
    rrd = tmp_path / "mb.rrd"
    status = main(["run", str(short_cycle), "--model", "multibody", "--toe", "0.2",
                   "--out", str(out), "--json", "--quiet", "--rerun", str(rrd),
                   "--rerun-rate", "20"])
    assert status == 0
    ts = pd.read_parquet(out / "timeseries.parquet")
    t, toe = scalars(rrd, "/series/toe_deg")
    np.testing.assert_allclose(t, ts["time_s"], atol=1e-9)
    for k, w in enumerate(WHEELS):   # the dynamic toe of the linkage, as in the parquet
        np.testing.assert_array_equal(toe[:, k], ts[f"toe_{w}_deg"].to_numpy())
    assert np.ptp(toe[:, 0]) > 0.0
    entities = {ch.entity_path for ch in RrdReader(rrd).stream()}
    assert {"/world/chassis/suspension", "/world/chassis/tyre_force",
            "/world/chassis/wheel_FL"} <= entities
    # the 3D scene comes from the simulation's own frames (20 Hz over the 40 s cycle; the
    # wheel turns in every frame while the car moves, 3-35 s)
    times = np.concatenate([
        ch.to_record_batch().column("sim_time").to_numpy().astype("int64") * 1e-9
        for ch in RrdReader(rrd).stream()
        if ch.entity_path == "/world/chassis/wheel_FL" and not ch.is_static])
    assert 32 * 20 <= len(times) <= 40 * 20 + 1
    moving = (times > 3.5) & (times < 34.5)
    assert np.all(np.diff(times[moving]) < 0.06)   # no gap in the 20 Hz frames
