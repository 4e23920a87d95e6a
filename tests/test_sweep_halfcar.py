"""Sweeps of the real half-car: local processes, Dask, resume, failures, the command line."""

from __future__ import annotations

import json
import os

import pandas as pd
import pytest

from mjroll import sweep
from mjroll.cycles import load_cycle
from mjroll.output import rounded
from mjroll.run import run_cycle
from mjroll.tyre.constant import DEFAULT_RRC
from mjroll.vehicle import GRAVITY_MPS2, Alignment, default_vehicle

# A short cycle (60 s: accelerate, cruise, brake, stand) keeps every run cheap.
CYCLE_TEXT = "time_s,speed_kmh\n0,0\n10,40\n35,40\n45,0\n60,0\n"
NUMBERS = ["run_key", "status", "rolling_loss_J", "rolling_loss_conventional_J",
           "rel_change_vs_reference", "rolling_loss_by_wheel_FL_J", "pitch_max_deg"]


@pytest.fixture
def short_cycle(tmp_path):
    path = tmp_path / "short.csv"
    path.write_text(CYCLE_TEXT)
    return str(path)


def halfcar_grid(cycle, tyre="ebm", toe=(0.0, 0.5), camber=(0.0, -1.0), model="halfcar",
                 thermal=("cold",)):
    return sweep.expand_grid([cycle], [model], list(toe), list(camber), tyre_models=[tyre],
                             thermal=list(thermal))


def test_sweep_equals_direct_runs_and_is_deterministic_across_executors(short_cycle, tmp_path):
    specs = halfcar_grid(short_cycle)
    inline = sweep.run_sweep(specs, tmp_path / "inline", workers=1)
    procs = sweep.run_sweep(specs, tmp_path / "procs", workers=2)
    assert (procs.n_ran, procs.n_failed) == (4, 0)
    # bit-identical numbers from spawned worker processes and from this process
    pd.testing.assert_frame_equal(procs.results[NUMBERS], inline.results[NUMBERS])
    for spec, row in zip(specs, inline.results.itertuples()):
        direct = run_cycle(short_cycle, "halfcar", tyre_model="ebm", alignment=Alignment.from_deg(
            spec.toe_front_deg, spec.toe_rear_deg, spec.camber_front_deg, spec.camber_rear_deg))
        # the table holds the run's record as written (15 significant digits, as every
        # JSON file), the same numbers whether fresh or read back by a resumed sweep
        assert row.rolling_loss_J == rounded(direct.summary["rolling_loss_J"])
    ref = inline.results.iloc[0]
    for row in inline.results.itertuples():
        assert row.rel_change_vs_reference == pytest.approx(
            row.rolling_loss_J / ref.rolling_loss_J - 1.0, rel=1e-12, abs=1e-15)
    # toe-in costs energy in every tyre model built on slip (the EBM's lateral sliding/damping)
    toe_only = inline.results[(inline.results.toe_front_deg == 0.5)
                              & (inline.results.camber_front_deg == 0.0)]
    assert float(toe_only.rel_change_vs_reference.iloc[0]) > 0.0


def test_constant_tyre_closed_form(short_cycle, tmp_path):
    # With the constant model the loss is RRC m g distance whatever the alignment and load
    # transfer, so every relative change is zero (the half-car's own 0.1 % tolerance).
    res = sweep.run_sweep(halfcar_grid(short_cycle, tyre="constant", thermal=("off",)),
                          tmp_path / "c", workers=1)
    veh = default_vehicle()
    expected = DEFAULT_RRC * veh.mass_kg * GRAVITY_MPS2 * load_cycle(short_cycle).distance_m
    for row in res.results.itertuples():
        assert row.rolling_loss_J == pytest.approx(expected, rel=1e-3)
        assert abs(row.rel_change_vs_reference) < 1e-3


def test_dask_local_cluster_matches_local_processes(short_cycle, tmp_path):
    distributed = pytest.importorskip("distributed")
    specs = halfcar_grid(short_cycle)
    inline = sweep.run_sweep(specs, tmp_path / "inline", workers=1)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp://", host="127.0.0.1",
                                  dashboard_address=":0") as cluster:
        res = sweep.run_sweep(specs, tmp_path / "dask", scheduler=cluster.scheduler_address)
        again = sweep.run_sweep(specs, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert (res.n_ran, res.n_failed) == (4, 0)
    assert (again.n_skipped, again.n_ran) == (4, 0)
    pd.testing.assert_frame_equal(res.results[NUMBERS], inline.results[NUMBERS])


def test_conventional_model_rejects_alignment_as_a_failed_run(short_cycle, tmp_path):
    # The conventional model refuses non-zero toe/camber: those runs fail, the others finish.
    specs = halfcar_grid(short_cycle, model="conventional", toe=(0.0, 0.5), camber=(0.0,))
    res = sweep.run_sweep(specs, tmp_path / "f", workers=1)
    assert res.results["status"].tolist() == ["ok", "failed"]
    assert "zero toe and camber" in res.results["error"].iloc[1]
    assert res.results["rel_change_vs_reference"].iloc[0] == 0.0


def _cli(run_cli, *args):
    return run_cli("sweep", *args)


def test_cli_sweep_resume_and_json(run_cli, short_cycle, tmp_path):
    out = tmp_path / "cli"
    args = ["--cycles", short_cycle, "--toe", "0,0.5", "--camber", "0,-1", "--model",
            "halfcar", "--tyre-model", "ebm", "--out", out, "--workers", "1"]
    first = _cli(run_cli, *args)
    assert first.returncode == 0, first.stderr
    assert "4 runs: 4 ran, 0 skipped" in first.stdout
    for name in ("results.csv", "results.parquet", "fig15_relative_change.png",
                 "fig13_reference_difference.png"):
        assert (out / name).is_file(), name
    # delete one finished run: the repeat redoes exactly that one and says it skipped three
    table = pd.read_csv(out / "results.csv")
    (out / "runs" / table.run_key[3] / "run.json").unlink()
    second = _cli(run_cli, *args, "--json")
    assert second.returncode == 0, second.stderr
    outcome = json.loads(second.stdout)
    assert (outcome["runs"], outcome["skipped"], outcome["ran"], outcome["failed"]) == (4, 3, 1, 0)
    third = _cli(run_cli, *args)
    assert "skipping 4 of 4 runs already finished with identical inputs" in third.stderr
    pd.testing.assert_frame_equal(pd.read_csv(out / "results.csv")[NUMBERS], table[NUMBERS])


@pytest.mark.parametrize("bad, message", [
    (["--toe", "0,abc"], "--toe: 'abc' is not a number"),
    (["--camber", "45"], "--camber: 45 deg is outside"),
    (["--model", "warpdrive"], "--model: unknown model 'warpdrive'"),
    (["--tyre-model", "slick"], "--tyre-model: unknown tyre model 'slick'"),
    (["--cycles", "nosuchcycle"], "nosuchcycle"),
    (["--workers", "0"], "--workers"),
])
def test_cli_bad_input_is_one_line_exit_2(run_cli, tmp_path, bad, message):
    out = tmp_path / "bad"
    proc = _cli(run_cli, "--out", out, *bad)
    assert proc.returncode == 2
    assert message in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert not out.exists()


def test_cli_out_is_a_file(run_cli, short_cycle, tmp_path):
    out = tmp_path / "taken"
    out.write_text("not a directory")
    proc = _cli(run_cli, "--cycles", short_cycle, "--out", out, "--workers", "1")
    assert proc.returncode == 2
    assert f"{out}: exists and is not a directory" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert out.read_text() == "not a directory"


def test_cli_failed_run_exit_status_1(run_cli, short_cycle, tmp_path):
    proc = _cli(run_cli, "--cycles", short_cycle, "--model", "conventional", "--toe", "0,0.5",
                "--out", tmp_path / "f", "--workers", "1", "--no-figures")
    assert proc.returncode == 1
    assert "2 runs: 2 ran, 0 skipped (finished before), 1 failed" in proc.stdout
    assert "zero toe and camber" in proc.stderr


def test_user_files_travel_with_the_runs(short_cycle, tmp_path):
    # Workers on other machines cannot read the driver's files: the loaded cycle and
    # vehicle go with each run, so deleting the files after planning changes nothing.
    vehicle = tmp_path / "heavier.toml"
    vehicle.write_text(default_vehicle().to_toml().replace("mass_kg = 1936.0", "mass_kg = 2200.0"))
    specs = sweep.expand_grid([short_cycle], ["halfcar"], [0.0, 0.5], [0.0],
                              tyre_models=["constant"], vehicles=[str(vehicle)],
                              thermal=["off"])
    vehicle.unlink()
    os.unlink(short_cycle)
    res = sweep.run_sweep(specs, tmp_path / "s", workers=2)  # two spawned processes
    expected = DEFAULT_RRC * 2200.0 * GRAVITY_MPS2 * specs[0].cycle_obj.distance_m
    for row in res.results.itertuples():
        assert row.status == "ok", row.error
        assert row.rolling_loss_J == pytest.approx(expected, rel=1e-3)


def test_interrupt_with_worker_processes_then_resume(short_cycle, tmp_path):
    specs = halfcar_grid(short_cycle, toe=(0.0, 0.25, 0.5), camber=(0.0, -1.0))

    def ctrl_c_after_two(done, total, failed):
        if done == 2:
            raise KeyboardInterrupt

    out = tmp_path / "s"
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(specs, out, workers=2, progress=ctrl_c_after_two)
    finished = {p.parent.name for p in (out / "runs").glob("*/run.json")}
    assert len(finished) == 2
    res = sweep.run_sweep(specs, out, workers=2)
    assert (res.n_skipped, res.n_ran, res.n_failed) == (2, len(specs) - 2, 0)
    fresh = sweep.run_sweep(specs, tmp_path / "fresh", workers=1)
    pd.testing.assert_frame_equal(res.results[NUMBERS], fresh.results[NUMBERS])
