"""The cases of issue 11, each through the command line where a user meets it: output
locations checked before any work, a result's files together or not at all, SIGTERM and
Ctrl-C, byte-order marks, non-finite results, sample rates and memory, help texts."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mjroll import cycles, output
from mjroll.cli import main

GENTLE = "time_s,speed_kmh\n0,0\n10,36\n20,36\n30,0\n"


def _status(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


# --- output locations -----------------------------------------------------------------------
@pytest.mark.parametrize("argv", [
    ["run", "hwfet", "--out", "/proc/mjroll-x"],
    ["compare", "hwfet", "--out", "{FILE}/c"],
    ["kinematics", "--out", "/sys/mjroll-k/x"],
    ["tyre", "map", "--out", "{FILE}"],
])
def test_output_location_checked_before_any_work(tmp_path, capsys, monkeypatch, argv):
    import mjroll.compare
    import mjroll.multibody.kinematics
    import mjroll.run
    import mjroll.tyre.maps

    def no_work(*a, **k):
        raise AssertionError("the work started before the output location was checked")

    for mod, name in ((mjroll.run, "run_cycle"), (mjroll.compare, "compare"),
                      (mjroll.multibody.kinematics, "kinematics_report"),
                      (mjroll.tyre.maps, "fig5_data")):
        monkeypatch.setattr(mod, name, no_work)
    (tmp_path / "FILE").write_text("x")
    argv = [a.replace("{FILE}", str(tmp_path / "FILE")) for a in argv]
    assert _status(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0]


def test_check_output_dir_creates_nothing(tmp_path):
    target = tmp_path / "a" / "b" / "c"
    assert output.check_output_dir(target) == target
    assert list(tmp_path.iterdir()) == []


# --- a result's files together or not at all ---------------------------------------------------
def test_interrupt_while_plotting_leaves_the_folder_as_it_was(tmp_path, capsys, monkeypatch):
    import mjroll.figures

    out = tmp_path / "o"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")

    def ctrl_c(result):
        raise KeyboardInterrupt   # Ctrl-C after some figures (and before the others)

    monkeypatch.setattr(mjroll.figures, "fig13_power_loss_difference", ctrl_c)
    assert main(["run", "nedc", "--model", "halfcar", "--out", str(out), "--plot"]) == 130
    assert capsys.readouterr().err.strip() == "mjroll: interrupted; nothing was written"
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]   # no figure, no summary


def test_transaction_commits_together_and_aborts_cleanly(tmp_path):
    with output.transaction():
        output.write_text(tmp_path / "new" / "a.txt", "a")
        output.write_text(tmp_path / "new" / "b.txt", "b")
        assert not (tmp_path / "new" / "a.txt").exists()   # not before the end
    assert (tmp_path / "new" / "a.txt").read_text() == "a"
    with pytest.raises(RuntimeError):
        with output.transaction():
            output.write_text(tmp_path / "new" / "a.txt", "A")
            output.write_text(tmp_path / "other" / "deep" / "c.txt", "c")
            raise RuntimeError
    assert (tmp_path / "new" / "a.txt").read_text() == "a"             # old file kept
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new"]        # made dirs removed
    assert sorted(p.name for p in (tmp_path / "new").iterdir()) == ["a.txt", "b.txt"]


def _catches(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler installed for ``sig`` (Linux /proc)."""
    for line in (Path("/proc") / str(pid) / "status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            return bool(int(line.split()[1], 16) >> (sig - 1) & 1)
    return False


def _sigint_default():
    """In the child before exec: a shell's background job starts with SIGINT ignored, which
    Python keeps (no KeyboardInterrupt); a user's terminal does not, so undo it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _run_and_signal(args, sig, after_s, cwd, group=False):
    proc = subprocess.Popen([sys.executable, "-m", "mjroll", *map(str, args)], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=_sigint_default)
    deadline = time.monotonic() + 60.0     # the command has started (however loaded the
    while time.monotonic() < deadline:     # machine): its SIGTERM handler is in place
        if proc.poll() is not None or _catches(proc.pid, signal.SIGTERM):
            break
        time.sleep(0.02)
    time.sleep(after_s)
    (os.killpg if group else os.kill)(proc.pid, sig)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, out, err


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_sigterm_during_a_run_exits_143_and_leaves_nothing(tmp_path):
    out = tmp_path / "D"
    # a multibody run takes ~10 s: 2 s after the command started, it loads and simulates
    code, _, err = _run_and_signal(["run", "hwfet", "--out", out, "--quiet"],
                                   signal.SIGTERM, 2.0, tmp_path)
    assert code == 143, err
    assert err.strip().splitlines() == ["mjroll: terminated (SIGTERM); nothing was written"]
    assert not out.exists() and list(tmp_path.iterdir()) == []


def _children_of(pid: int) -> list[int]:
    kids = []
    for d in Path("/proc").glob("[0-9]*"):
        try:
            if int((d / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                kids.append(int(d.name))
        except (OSError, ValueError, IndexError):
            continue
    return kids


def _alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_ctrl_c_while_sweep_workers_start_is_one_line_and_leaves_no_process(tmp_path):
    out = tmp_path / "S"
    proc = subprocess.Popen(
        # multibody runs: long enough that the sweep is still starting when Ctrl-C comes
        [sys.executable, "-m", "mjroll", "sweep", "--cycles", "nedc,hwfet", "--toe", "0,0.5",
         "--model", "multibody", "--out", str(out), "--workers", "2", "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        preexec_fn=_sigint_default)
    workers = []
    for _ in range(200):          # until both workers exist (they are starting up now)
        time.sleep(0.02)
        workers = _children_of(proc.pid)
        if len(workers) >= 2:
            break
    os.killpg(proc.pid, signal.SIGINT)     # what a terminal's Ctrl-C does
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mjroll: interrupted"), err
    assert len(workers) >= 2
    time.sleep(0.2)
    assert not [w for w in workers if _alive(w)]


def test_dask_connect_fails_fast_with_one_line_and_nothing_left(tmp_path, capsys):
    pytest.importorskip("distributed")
    from mjroll.sweep import DASK_CONNECT_TIMEOUT_S

    out = tmp_path / "S"
    t0 = time.monotonic()
    assert main(["sweep", "--cycles", "nedc", "--scheduler", "tcp://127.0.0.1:9", "--out",
                 str(out), "--quiet"]) == 2
    assert time.monotonic() - t0 < DASK_CONNECT_TIMEOUT_S
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["mjroll: error: --scheduler: cannot connect to the Dask scheduler at "
                   "127.0.0.1:9 (Connection refused)"]
    assert not out.exists()


# --- byte-order marks, non-finite results, --fz ----------------------------------------------
def test_a_byte_order_mark_is_accepted_in_every_text_input(tmp_path):
    from mjroll.tyre.mf61 import DEFAULT_TIR, MF61Model
    from mjroll.vehicle import default_vehicle, load_vehicle

    bom = "\ufeff"
    (tmp_path / "c.csv").write_text(bom + GENTLE, encoding="utf-8")
    (tmp_path / "plain.csv").write_text(GENTLE)
    a, b = cycles.load_cycle(tmp_path / "c.csv"), cycles.load_cycle(tmp_path / "plain.csv")
    assert np.array_equal(a.speed_mps, b.speed_mps) and np.array_equal(a.time_s, b.time_s)
    (tmp_path / "t.tir").write_text(bom + Path(DEFAULT_TIR).read_text(), encoding="utf-8")
    assert MF61Model(tmp_path / "t.tir").qsy == MF61Model().qsy
    (tmp_path / "v.toml").write_text(bom + default_vehicle().to_toml(), encoding="utf-8")
    assert load_vehicle(tmp_path / "v.toml").mass_kg == default_vehicle().mass_kg


def test_non_finite_tyre_result_is_an_error_never_a_number(capsys, monkeypatch):
    from mjroll.tyre.constant import ConstantModel
    from mjroll.tyre.base import TyreResult

    def overflow(self, fz_N, speed_mps, slip_angle_rad=0.0, camber_rad=0.0):
        inf, zero = np.array(np.inf), np.array(0.0)
        return TyreResult(inf, zero, zero, inf, inf)

    monkeypatch.setattr(ConstantModel, "evaluate", overflow)
    assert main(["tyre", "eval", "--fz", "5000", "--speed-kmh", "50", "--model", "constant",
                 "--json"]) == 3
    captured = capsys.readouterr()
    assert captured.out == "" and "Infinity" not in captured.err
    assert "rolling_resistance_N = inf" in captured.err


# --- sample rates, memory --------------------------------------------------------------------
def test_multibody_reports_the_rate_of_its_samples(tmp_path, capsys):
    from mjroll.multibody.sim import DEFAULT_TIMESTEP_S

    trace = tmp_path / "gentle.csv"
    trace.write_text(GENTLE)
    # a rate whose period is not a whole number of steps: samples every round(...) steps
    asked = 0.7 / DEFAULT_TIMESTEP_S
    every = max(1, round(1.0 / (asked * DEFAULT_TIMESTEP_S)))
    assert every * DEFAULT_TIMESTEP_S != pytest.approx(1.0 / asked)
    assert main(["run", str(trace), "--rate", f"{asked:.6g}", "--out", str(tmp_path / "o"),
                 "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    ts = pd.read_parquet(tmp_path / "o" / "timeseries.parquet")
    dt = float(np.median(np.diff(ts["time_s"])))
    assert s["sample_rate_hz"] == pytest.approx(1.0 / dt) \
        == pytest.approx(1.0 / (every * DEFAULT_TIMESTEP_S))
    assert s["sample_rate_requested_hz"] == pytest.approx(asked)


def test_a_long_cycle_file_is_read_in_little_memory(tmp_path):
    rows = 200_000
    path = tmp_path / "long.csv"
    t = np.arange(rows)      # at 10 Hz: 20 000 s, within the longest trace (cycles.MAX_DURATION_S)
    np.savetxt(path, np.column_stack([t * 0.1, (t % 100) * 0.5]), delimiter=",", fmt="%.1f",
               header="time_s,speed_kmh", comments="")
    tracemalloc.start()
    c = cycles.read_cycle_csv(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert c.time_s.size == rows
    # two float arrays (3.2 MB) and their copies; a list of lines and Python floats would
    # take ~50 MB at this size (the 3-million-line case of the issue took 810 MB)
    assert peak < 15e6


# --- what a new user reads ---------------------------------------------------------------------
def test_help_texts_name_the_cycles_and_describe_vehicle_show(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = capsys.readouterr().out
    for name in cycles.BUILTIN_CYCLES:
        assert name in text
    assert "--allow-infeasible" in text
    with pytest.raises(SystemExit):
        main(["vehicle", "show", "--help"])
    text = capsys.readouterr().out
    assert "validated" in text and "[powertrain]" in text


def test_rerun_hint_points_at_the_viewer_of_this_environment(monkeypatch, capsys):
    from types import SimpleNamespace

    from mjroll.cli.record_opts import report_rerun

    monkeypatch.setenv("PATH", "/nonexistent")
    stats = SimpleNamespace(path=Path("x.rrd"), file_size_bytes=1e6, n_frames=10)
    report_rerun(stats)
    line = capsys.readouterr().out      # a 'wrote' line: on stdout, as every command's
    beside = Path(sys.executable).parent / "rerun"
    if beside.exists():
        # relative to the working directory when below it (.venv/bin/rerun from the clone)
        shown = line.split("open it with: ")[1].split()[0]
        assert Path(shown).resolve() == beside.resolve()
    else:
        assert "open it with: rerun x.rrd" in line


def test_progress_is_written_into_a_log_too():
    from mjroll.cli.common import PROGRESS_INTERVAL_S, Progress

    now = [0.0]
    stream = io.StringIO()
    p = Progress("run nedc (multibody)", stream=stream, tty=False, clock=lambda: now[0])
    for k in range(101):
        now[0] = 0.2 * k              # 20 s in 1 % steps
        p(k / 100)
    lines = stream.getvalue().splitlines()
    assert len(lines) == int(20 // PROGRESS_INTERVAL_S)
    assert lines[0].startswith("mjroll: run nedc (multibody)  25.0%, 5 s, about 15 s left")
    assert "\r" not in stream.getvalue()
