"""The sweep engine (grid, run keys, resume, failures, results table, Dask) on a closed-form model.

The stand-in vehicle model here loses ``F0 (1 + K_TOE toe^2 + K_CAMBER camber^2) v`` watts
per wheel, so a run's loss is ``4 F0 factor distance`` exactly and its change against the
alignment-free run is ``factor - 1``: the engine's bookkeeping is checked against numbers it
cannot produce by accident. The half-car end-to-end tests are in ``test_sweep_halfcar.py``.
"""

from __future__ import annotations

import json
import math
import types
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mjroll import __version__, sweep
from mjroll.cycles import load_cycle
from mjroll.errors import InputError, SimulationError

F0_N = 100.0
K_TOE = 2000.0      # per rad^2
K_CAMBER = 300.0    # per rad^2
FAIL_CAMBER_DEG = -2.0  # the stand-in model "blows up" at this camber
CYCLE_FILE_TEXT = "time_s,speed_kmh\n0,0\n10,36\n40,36\n50,0\n60,0\n"


def factor(spec) -> float:
    toe = math.radians(spec.toe_front_deg)
    camber = math.radians(spec.camber_front_deg)
    return 1.0 + K_TOE * toe**2 + K_CAMBER * camber**2


def closed_form_runner(spec):
    """Stand-in for mjroll.run.run_cycle: 10 Hz series of a closed-form loss."""
    if spec.camber_front_deg == FAIL_CAMBER_DEG:
        raise SimulationError("stand-in model diverged", time_s=12.5)
    cyc = load_cycle(spec.cycle)
    t = np.arange(cyc.time_s[0], cyc.time_s[-1] + 1e-9, 0.1)
    v = cyc.speed_at(t)
    ts = pd.DataFrame({"time_s": t, "speed_mps": v})
    p = F0_N * factor(spec) * v
    for w in sweep.WHEELS:
        ts[f"loss_power_{w}_W"] = p
    energy = float(np.trapezoid(4 * p, t))
    summary = {"cycle": cyc.name, "model": spec.model, "rolling_loss_J": energy,
               "rolling_loss_by_wheel_J": {w: energy / 4 for w in sweep.WHEELS},
               "distance_m": float(cyc.distance_m), "mjroll_version": __version__}
    return types.SimpleNamespace(summary=summary, timeseries=ts)


@pytest.fixture
def cycle_csv(tmp_path):
    path = tmp_path / "short.csv"
    path.write_text(CYCLE_FILE_TEXT)
    return path


@pytest.fixture(autouse=True)
def _builtin_vehicle_fingerprint(monkeypatch):
    # The stand-in model ignores the vehicle; keep these tests independent of mjroll.vehicle.
    monkeypatch.setattr(sweep, "vehicle_fingerprint",
                        lambda v: "builtin" if v is None else sweep._sha256(Path(v).read_bytes()))


def grid(cycle, toe=(0.0, 0.5), camber=(0.0, -1.0), **kw):
    return sweep.expand_grid([str(cycle)], ["standin"], list(toe), list(camber),
                             known_models=["standin"], **kw)


def test_grid_order_and_reference_added(cycle_csv):
    specs = grid(cycle_csv, toe=(0.25, 0.5), camber=(-1.0,))
    assert [(s.toe_front_deg, s.camber_front_deg) for s in specs] == [
        (0.0, 0.0), (0.25, -1.0), (0.5, -1.0)]
    assert specs[0].is_reference and not specs[1].is_reference
    assert all(s.toe_rear_deg == s.toe_front_deg for s in specs)
    assert len({s.key for s in specs}) == 3


def test_run_key_depends_on_every_input(cycle_csv, tmp_path):
    base = grid(cycle_csv)[1]
    same = grid(cycle_csv)[1]
    assert base.key == same.key
    inputs = base.inputs()
    fp = sweep.cycle_fingerprint(str(cycle_csv))
    k0 = sweep.run_key(inputs, cycle_fp=fp, vehicle_fp="builtin")
    assert k0 == base.key
    assert sweep.run_key(dict(inputs, model="other"), cycle_fp=fp, vehicle_fp="builtin") != k0
    assert sweep.run_key(dict(inputs, tyre_model="ebm"), cycle_fp=fp, vehicle_fp="builtin") != k0
    assert sweep.run_key(dict(inputs, toe_rear_deg=0.1), cycle_fp=fp, vehicle_fp="builtin") != k0
    assert sweep.run_key(inputs, cycle_fp=fp, vehicle_fp="other") != k0
    assert sweep.run_key(inputs, cycle_fp=fp, vehicle_fp="builtin", version="9.9") != k0
    # -0.0 and 0.0 are the same setting
    ref = grid(cycle_csv)[0].inputs()
    assert (sweep.run_key(dict(ref, camber_front_deg=-0.0), cycle_fp=fp, vehicle_fp="builtin")
            == sweep.run_key(ref, cycle_fp=fp, vehicle_fp="builtin"))
    # the cycle enters by content: an edited file gives new keys
    cycle_csv.write_text(CYCLE_FILE_TEXT.replace("36", "35"))
    assert grid(cycle_csv)[1].key != base.key


def test_bad_inputs_name_the_option():
    with pytest.raises(InputError, match="--toe.*'x' is not a number"):
        sweep.parse_angles("0,x", "--toe", sweep.TOE_LIMIT_DEG)
    with pytest.raises(InputError, match="--camber.*outside"):
        sweep.parse_angles("0,-30", "--camber", sweep.CAMBER_LIMIT_DEG)
    with pytest.raises(InputError, match="--toe.*list"):
        sweep.parse_angles("0,,1", "--toe", sweep.TOE_LIMIT_DEG)
    with pytest.raises(InputError, match="--camber.*outside"):
        sweep.parse_angles("nan", "--camber", sweep.CAMBER_LIMIT_DEG)
    assert sweep.parse_angles("0, 0.5,0.5,-0", "--toe", 5) == [0.0, 0.5]
    with pytest.raises(InputError, match="--model.*unknown model 'warp'.*standin"):
        sweep.expand_grid(["nedc"], ["warp"], [0.0], [0.0], known_models=["standin"])


def test_results_closed_form_failure_and_resume(cycle_csv, tmp_path):
    out = tmp_path / "sweep"
    specs = grid(cycle_csv, camber=(0.0, -1.0, FAIL_CAMBER_DEG))
    messages = []
    res = sweep.run_sweep(specs, out, workers=1, runner=closed_form_runner, log=messages.append)
    assert (res.n_runs, res.n_ran, res.n_failed, res.n_skipped) == (6, 6, 2, 0)
    table = pd.read_csv(out / "results.csv")
    assert list(table["run_key"]) == [s.key for s in specs]
    distance_m = load_cycle(str(cycle_csv)).distance_m
    for spec, row in zip(specs, table.itertuples()):
        if spec.camber_front_deg == FAIL_CAMBER_DEG:
            assert row.status == "failed"
            assert "t = 12.500 s" in row.error and "diverged" in row.error
            assert math.isnan(row.rolling_loss_J)
            continue
        assert row.status == "ok"
        assert row.rolling_loss_J == pytest.approx(4 * F0_N * factor(spec) * distance_m,
                                                   rel=1e-12)
        assert row.rolling_loss_by_wheel_FL_J == pytest.approx(row.rolling_loss_J / 4)
        assert row.rel_change_vs_reference == pytest.approx(factor(spec) - 1.0, rel=1e-9,
                                                            abs=1e-15)
        series = sweep.load_loss_series(out, spec.key)
        # 1 s means integrate to the run's energy; front and rear add up to the total
        assert series["loss_power_W"].sum() == pytest.approx(row.rolling_loss_J, rel=1e-12)
        np.testing.assert_allclose(series["loss_power_front_W"] + series["loss_power_rear_W"],
                                   series["loss_power_W"], rtol=1e-12)
    parquet = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(parquet.reset_index(drop=True), pd.read_parquet(
        out / "results.parquet"))
    np.testing.assert_allclose(parquet["rolling_loss_J"], table["rolling_loss_J"], rtol=1e-15)
    record = json.loads((out / "runs" / specs[0].key / "run.json").read_text())
    assert record["inputs"] == specs[0].inputs() and record["status"] == "ok"
    assert not messages

    # the same command again: finished runs skipped and said so, failed ones tried again
    res2 = sweep.run_sweep(specs, out, workers=1, runner=closed_form_runner,
                           log=messages.append)
    assert (res2.n_skipped, res2.n_ran, res2.n_failed) == (4, 2, 2)
    assert any("skipping 4 of 6 runs" in m for m in messages)
    assert any("retrying 2" in m for m in messages)
    pd.testing.assert_frame_equal(pd.read_csv(out / "results.csv"), table)
    forced = sweep.run_sweep(specs, out, workers=1, runner=closed_form_runner, force=True)
    assert (forced.n_skipped, forced.n_ran) == (0, 6)


def test_interrupted_sweep_resumes(cycle_csv, tmp_path):
    out = tmp_path / "sweep"
    specs = grid(cycle_csv, toe=(0.0, 0.25, 0.5))

    def interrupt_after_two(done, total, failed):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(specs, out, workers=1, runner=closed_form_runner,
                        progress=interrupt_after_two)
    assert not (out / "results.csv").exists()
    finished = [s for s in specs if (out / "runs" / s.key / "run.json").is_file()]
    assert finished == specs[:2]
    # no temporary files left behind by the atomic writers
    assert not [p for p in out.rglob("*") if p.name.startswith(".")]
    calls = []
    res = sweep.run_sweep(specs, out, workers=1, runner=closed_form_runner,
                          progress=lambda d, t, f: calls.append((d, t)))
    assert (res.n_skipped, res.n_ran, res.n_failed) == (2, len(specs) - 2, 0)
    assert calls[-1] == (len(specs) - 2, len(specs) - 2)
    fresh = sweep.run_sweep(specs, tmp_path / "fresh", workers=1, runner=closed_form_runner)
    cols = ["run_key", "rolling_loss_J", "rel_change_vs_reference"]
    pd.testing.assert_frame_equal(res.results[cols], fresh.results[cols])


def test_missing_reference_gives_nan(cycle_csv, tmp_path):
    specs = grid(cycle_csv, toe=(0.5,), camber=(0.0,), add_reference=False)
    res = sweep.run_sweep(specs, tmp_path / "s", workers=1, runner=closed_form_runner)
    assert res.results["status"].tolist() == ["ok"]
    assert res.results["rel_change_vs_reference"].isna().all()


def test_dask_local_cluster_matches_inline(cycle_csv, tmp_path):
    distributed = pytest.importorskip("distributed")
    specs = grid(cycle_csv, camber=(0.0, FAIL_CAMBER_DEG))
    inline = sweep.run_sweep(specs, tmp_path / "inline", workers=1, runner=closed_form_runner)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp://", host="127.0.0.1",
                                  dashboard_address=":0") as cluster:
        res = sweep.run_sweep(specs, tmp_path / "dask", scheduler=cluster.scheduler_address,
                              runner=closed_form_runner)
        # several runs per task (a batch of 3 over the 6 runs)
        batched = sweep.run_sweep(specs, tmp_path / "dask3",
                                  scheduler=cluster.scheduler_address,
                                  runner=closed_form_runner, batch=3)
    assert (res.n_ran, res.n_failed) == (4, 2)
    cols = ["run_key", "status", "rolling_loss_J", "rel_change_vs_reference"]
    pd.testing.assert_frame_equal(res.results[cols], inline.results[cols])
    pd.testing.assert_frame_equal(batched.results[cols], inline.results[cols])


def test_bad_scheduler_address_is_input_error(cycle_csv, tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setattr(sweep, "DASK_CONNECT_TIMEOUT_S", 1.0)
    specs = grid(cycle_csv, toe=(0.0,), camber=(0.0,))
    with pytest.raises(InputError, match="--scheduler.*cannot connect"):
        sweep.run_sweep(specs, tmp_path / "s", scheduler="tcp://127.0.0.1:9",
                        runner=closed_form_runner)


def test_progress_bar_text():
    import io

    from mjroll.cli.sweep_cmd import ProgressBar

    stream = io.StringIO()
    bar = ProgressBar(stream=stream, width=10, tty=True)
    for done, failed in ((0, 0), (2, 1), (4, 1)):
        bar(done, 4, failed)
    text = stream.getvalue()
    assert "\r[..........] 0/4 runs" in text
    assert "\r[#####.....] 2/4 runs, 1 failed" in text
    assert "\r[##########] 4/4 runs, 1 failed" in text and text.endswith("\n")


def test_progress_lines_into_a_log_every_few_seconds():
    import io

    from mjroll.cli.common import PROGRESS_INTERVAL_S
    from mjroll.cli.sweep_cmd import ProgressBar

    now = [0.0]
    stream = io.StringIO()
    bar = ProgressBar(stream=stream, tty=False, clock=lambda: now[0])
    for done in range(10):              # one run a second
        now[0] = float(done)
        bar(done, 10, 0)
    now[0] = 10.0
    bar(10, 10, 0)
    lines = stream.getvalue().splitlines()
    # no carriage returns in a log; a line per interval and the last one
    assert "\r" not in stream.getvalue()
    assert len(lines) == int(9 // PROGRESS_INTERVAL_S) + 1
    assert lines[-1] == "mjroll sweep: 10/10 runs, 10 s"


def test_progress_estimate_weighs_each_kind_of_run(cycle_csv):
    # 20 cheap half-car runs done in 2 s of compute, 4 multibody runs left: the estimate
    # must come from the multibody runs' cost, not from the half-car runs' pace.
    from mjroll.cli.sweep_cmd import ProgressBar

    hc = sweep.expand_grid([str(cycle_csv)], ["halfcar"], [0.0, 0.1, 0.2, 0.3, 0.4],
                           [0.0, -0.1, -0.2, -0.3], add_reference=False)
    mb = sweep.expand_grid([str(cycle_csv)], ["multibody"], [0.0, 0.1], [0.0, -0.1],
                           add_reference=False)
    now = [0.0]
    bar = ProgressBar(tty=False, clock=lambda: now[0])
    bar.plan(hc + mb, workers=1)
    for spec in hc:                  # one worker, each run as long as its estimate
        now[0] += sweep.estimated_cost_s(spec)
        bar.record(spec, {"summary": {"wall_time_s": sweep.estimated_cost_s(spec)}})
    expected = sum(sweep.estimated_cost_s(s) for s in mb)   # the machine runs at the estimate
    assert bar.eta_s(len(hc), len(hc) + len(mb)) == pytest.approx(expected)
    # a naive pace (elapsed / done x left) would promise far less
    assert now[0] / len(hc) * len(mb) < 0.2 * expected
    # the estimate counts down while the runs in flight work
    now[0] += 3.0
    assert bar.eta_s(len(hc), len(hc) + len(mb)) == pytest.approx(expected - 3.0)
    # the first multibody run took twice its estimate: the other three are expected so too
    now[0] += 2 * sweep.estimated_cost_s(mb[0]) - 3.0
    bar.record(mb[0], {"summary": {"wall_time_s": 2 * sweep.estimated_cost_s(mb[0])}})
    left = 2 * sum(sweep.estimated_cost_s(s) for s in mb[1:])
    assert bar.eta_s(len(hc) + 1, len(hc) + len(mb)) == pytest.approx(left)


def test_flatten_keeps_the_unit_last():
    flat = sweep.flatten_summary({
        "rolling_loss_by_wheel_J": {"FL": 1.0, "RR": 4.0},
        "energy_audit_J": {"drive_work_J": 5.0, "residual_rel": 0.1},
        "options": {"rate": 10},
        "natural_frequencies_hz": [0.9, 1.3],
        "mean_rrc": 0.009,
    })
    assert flat == {"rolling_loss_by_wheel_FL_J": 1.0, "rolling_loss_by_wheel_RR_J": 4.0,
                    "energy_audit_drive_work_J": 5.0, "energy_audit_residual_rel": 0.1,
                    "options_rate": 10, "natural_frequencies_hz": "[0.9, 1.3]",
                    "mean_rrc": 0.009}


def test_results_name_every_cycle_alike_finished_or_failed(cycle_csv, tmp_path):
    specs = grid(cycle_csv, camber=(0.0, FAIL_CAMBER_DEG))
    res = sweep.run_sweep(specs, tmp_path / "s", workers=1, runner=closed_form_runner)
    table = pd.read_csv(tmp_path / "s" / "results.csv")
    assert sorted(set(table["status"])) == ["failed", "ok"]
    assert set(table["cycle"]) == {cycle_csv.stem}            # the stem, in every row
    assert set(table["cycle_file"]) == {str(cycle_csv.resolve())}
    assert res.results["cycle"].tolist() == table["cycle"].tolist()


def test_fig15_text_reads_on_every_cell(cycle_csv, tmp_path):
    from matplotlib.colors import to_rgba

    from mjroll.sweep_figures import fig15_relative_change, text_colour

    # dark red (RdBu_r's end) takes white, a pale cell black: WCAG contrast both >= 4.5
    assert text_colour(to_rgba("#67001f")) == "white"
    assert text_colour(to_rgba("#f7f7f7")) == "black"
    specs = grid(cycle_csv, toe=(0.0, 0.5, 1.0, 2.0), camber=(0.0, -1.0))
    res = sweep.run_sweep(specs, tmp_path / "s", workers=1, runner=closed_form_runner)
    fig = fig15_relative_change(res.results)
    seen = set()
    for ax in fig.axes:
        if not ax.images:
            continue
        im = ax.images[0]
        data = im.get_array()
        for t in ax.texts:
            x, y = (int(round(c)) for c in t.get_position())
            cell = im.cmap(im.norm(data[y, x]))
            assert to_rgba(t.get_color()) == to_rgba(text_colour(cell))
            seen.add(t.get_color())
    assert seen == {"white", "black"}   # the grid spans dark and pale cells


def test_progress_lines_keep_coming_while_a_long_run_works():
    import io

    from mjroll.cli.sweep_cmd import ProgressBar

    now = [0.0]
    stream = io.StringIO()
    bar = ProgressBar(stream=stream, tty=False, clock=lambda: now[0])
    bar(0, 3, 0)
    for second in range(1, 21):     # one run of 20 s, the pool ticks every second
        now[0] = float(second)
        bar.tick()
    lines = stream.getvalue().splitlines()
    assert lines == [f"mjroll sweep: 0/3 runs, {s} s" for s in (5, 10, 15, 20)]


RAN = []


def recording_runner(spec):
    RAN.append(spec.model)
    return closed_form_runner(spec)


def test_longest_runs_start_first_results_stay_in_grid_order(cycle_csv, tmp_path):
    specs = sweep.expand_grid([str(cycle_csv)], ["halfcar", "multibody"], [0.0, 0.5], [0.0])
    assert [s.model for s in specs] == ["halfcar", "halfcar", "multibody", "multibody"]
    RAN.clear()
    res = sweep.run_sweep(specs, tmp_path / "s", workers=1, runner=recording_runner)
    # a multibody second costs ~340 half-car seconds: those runs go first, so that the
    # short ones fill the workers at the end instead of a long run finishing alone
    assert RAN == ["multibody", "multibody", "halfcar", "halfcar"]
    assert res.results["run_key"].tolist() == [s.key for s in specs]


def test_default_workers_only_when_they_pay_for_their_start(cycle_csv, monkeypatch):
    monkeypatch.setattr(sweep.os, "cpu_count", lambda: 2)
    few = grid(cycle_csv, toe=(0.0, 0.5), camber=(0.0,))      # a fraction of a second
    assert sum(sweep.estimated_cost_s(s) for s in few) < 2 * sweep.WORKER_START_S
    assert sweep.default_workers(few) == 1
    many = sweep.expand_grid(["nedc"], ["multibody"], [0.0], [0.0])   # ~16 s
    assert sweep.default_workers(many) == 2


def test_batched_tasks_give_the_records_of_single_runs(cycle_csv, tmp_path):
    """Several runs per task on worker processes: the same records, the failures in place;
    a spec that keeps no loss series has none in its record."""
    import dataclasses

    specs = grid(cycle_csv, toe=(0.0, 0.25, 0.5), camber=(0.0, FAIL_CAMBER_DEG))
    one = sweep.run_sweep(specs, tmp_path / "one", workers=1, runner=closed_form_runner)
    lean = [dataclasses.replace(s, keep_loss_series=False) for s in specs]
    two = sweep.run_sweep(lean, tmp_path / "two", workers=2, batch=4,
                          runner="test_sweep_engine:closed_form_runner")
    assert (two.n_ran, two.n_failed) == (6, 3)
    cols = ["run_key", "status", "rolling_loss_J", "rel_change_vs_reference"]
    pd.testing.assert_frame_equal(two.results[cols], one.results[cols])
    ok = [s for s in lean if s.camber_front_deg != FAIL_CAMBER_DEG]
    assert all((tmp_path / "two" / "runs" / s.key / "run.json").is_file() for s in lean)
    assert not any((tmp_path / "two" / "runs" / s.key / sweep.LOSS_SERIES_NAME).exists()
                   for s in ok)
    assert all((tmp_path / "one" / "runs" / s.key / sweep.LOSS_SERIES_NAME).is_file()
               for s in ok)
