"""docs/api.md: every ```python block runs as written (in order, one namespace, as in a
notebook), and what the blocks compute holds against independent computations."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "api.md"


def blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", DOC.read_text(encoding="utf-8"),
                      flags=re.S | re.M)


def test_import_mjroll_is_light():
    """`import mjroll` loads none of the heavy packages: they come with the first call."""
    code = ("import sys, mjroll; heavy = ('numpy', 'pandas', 'mujoco', 'numba', "
            "'matplotlib', 'importlib.metadata', 'mjroll.run'); "
            "print(' '.join(m for m in heavy if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == ""
    code = "import mjroll; print(mjroll.__version__, callable(mjroll.simulate))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[1] == "True" and out[0][0].isdigit()


def test_every_entry_point_the_page_names_exists():
    import mjroll

    named = set(re.findall(r"mjroll\.([a-z_A-Z]+)\(", DOC.read_text(encoding="utf-8")))
    assert {"simulate", "sweep_grid", "kc_rig", "tyre_point"} <= named
    for name in named | {"load_cycle", "load_vehicle", "Alignment"}:
        assert hasattr(mjroll, name), name
    with pytest.raises(AttributeError):
        mjroll.no_such_thing


def test_the_page_runs_as_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    code = blocks()
    assert len(code) >= 6
    ns: dict = {}
    for i, block in enumerate(code):
        exec(compile(block, f"docs/api.md block {i + 1}", "exec"), ns)
    printed = capsys.readouterr().out
    assert "kJ of rolling loss" in printed

    # one run: a dict and a DataFrame whose loss power integrates to the summary's loss
    run = ns["run"]
    assert isinstance(run.summary, dict) and isinstance(run.timeseries, pd.DataFrame)
    ts = run.timeseries
    power = sum(ts[f"loss_power_{w}_W"].to_numpy() for w in ("FL", "FR", "RL", "RR"))
    t = ts["time_s"].to_numpy()
    energy = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))
    assert energy == pytest.approx(run.summary["rolling_loss_J"], rel=1e-9)
    assert run.summary["toe_front_deg"] == pytest.approx(0.2)
    assert run.summary["thermal_mode"] == "off"

    # the study: the reference is zero, each camber's loss rises with toe-in, and the
    # toe-0.2 run of the grid is the single run above
    table = ns["table"]
    assert table.loc[0.0, 0.0] == 0.0
    assert all(np.all(np.diff(table[c].to_numpy()) > 0) for c in table.columns)
    row = ns["study"].results.query("toe_front_deg == 0.2 and camber_front_deg == 0")
    assert float(row["rolling_loss_J"].iloc[0]) == pytest.approx(
        run.summary["rolling_loss_J"], rel=1e-11)
    assert (tmp_path / "toe_camber.png").read_bytes()[:4] == b"\x89PNG"

    # the route block drove the route it names
    assert ns["rough"].summary["route_length_m"] == pytest.approx(400.0, abs=1.0)

    # the tyre point is the front-left wheel of the run (same load, speed and angles)
    from mjroll.tyre import get_model

    point = ns["point"]
    direct = get_model("ebm").evaluate(5043.0, 80 / 3.6, np.radians(-0.2), 0.0)
    assert point["loss_power_W"] == pytest.approx(float(direct.loss_power_W), rel=1e-12)
    assert point["lateral_force_N"] < 0.0       # toe-in pushes a left wheel inboard
    loads = ns["loads"]
    assert isinstance(loads, pd.DataFrame) and len(loads) == 7
    assert np.all(np.diff(loads["rolling_resistance_N"].to_numpy()) > 0)

    # the K&C rig: a dict, and the curves its bump steer [deg/m] is the central slope of
    # (toe in degrees over the pad's travel in metres)
    kc = ns["kc"]
    assert isinstance(kc.summary, dict) and isinstance(kc.curves, pd.DataFrame)
    bounce = ns["bounce"].sort_values("value")
    z, toe = bounce["value"].to_numpy(), bounce["toe_deg"].to_numpy()
    i = int(np.argmin(np.abs(z)))
    slope = np.polyfit(z[i - 1:i + 2], toe[i - 1:i + 2], 1)[0]
    assert slope == pytest.approx(kc.summary["compliance"]["front"]["bump_steer_deg_per_m"],
                                  rel=1e-6)
