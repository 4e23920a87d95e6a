"""One convention across the commands: ``--plot [FILE]``, results and ``wrote`` lines on
stdout, JSON without round-off noise, booleans as booleans, one unit for bump steer and
camber gain, the tyre's toe and camber as a run's, cycle aliases, the viewer commands."""

import ast
import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mjroll.cli import build_parser, main
from mjroll.output import JSON_DIGITS, rounded

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def short_cycle(tmp_path_factory):
    # 30 s: stand, accelerate to 40 km/h, cruise, brake, stand
    path = tmp_path_factory.mktemp("cyc") / "short.csv"
    path.write_text("time_s,speed_kmh\n0,0\n2,0\n10,40\n20,40\n28,0\n30,0\n")
    return path


def commands(parser, path=()):
    """(command words, parser) of every sub-command, recursively."""
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from commands(sub, path + (name,))
            return
    yield " ".join(path), parser


def option(parser, flag):
    return next((a for a in parser._actions if flag in a.option_strings), None)


# --- --plot [FILE] ------------------------------------------------------------------------
def test_every_plot_option_takes_an_optional_file():
    found = {}
    for name, p in commands(build_parser()):
        a = option(p, "--plot")
        if a is not None:
            found[name] = (a.nargs, a.const, a.metavar)
    assert set(found) == {"cycles", "road show", "run"}
    assert set(found.values()) == {("?", "", "FILE")}


@pytest.mark.parametrize("argv, default", [
    (["cycles", "nedc", "ftp-75"], "runs/cycles_nedc_ftp75.png"),
    (["road", "show", "rural"], "runs/road_rural.png"),
])
def test_plot_without_a_file_draws_into_the_default_location(argv, default, tmp_path,
                                                             monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main([*argv, "--plot"]) == 0
    wrote = written(capsys)
    assert len(wrote) == 1 and wrote[0].parent == Path("runs")
    assert (tmp_path / wrote[0]).read_bytes()[:4] == b"\x89PNG"
    if default:
        assert wrote[0] == Path(default)
    assert main([*argv, "--plot", "mine.svg"]) == 0
    assert written(capsys) == [Path("mine.svg")]
    assert (tmp_path / "mine.svg").read_text().lstrip().startswith("<?xml")


def test_run_plot_file_names_each_figure_after_it(short_cycle, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(short_cycle), "--model", "halfcar", "--quiet", "--out", "b",
                 "--plot", "figs/x.pdf"]) == 0
    pdfs = [p for p in written(capsys) if p.suffix == ".pdf"]
    names = {p.name for p in pdfs}
    assert "x_fig09-11_rolling_resistance.pdf" in names and len(names) >= 4
    assert all(p.parent == Path("figs") and p.name.startswith(("x_fig", "x_tyre_thermal"))
               for p in pdfs)
    assert {"x_tyre_thermal.pdf", "x_tyre_thermal_split.pdf"} <= names
    assert all((tmp_path / p).read_bytes()[:4] == b"%PDF" for p in pdfs)
    assert not list((tmp_path / "b").glob("*.png"))      # FILE given: not into --out


# --- stdout: results and the files written ---------------------------------------------
def written(capsys) -> list[Path]:
    """The files of the ``wrote`` lines (stdout); no ``wrote`` line may be on stderr."""
    cap = capsys.readouterr()
    assert "wrote" not in cap.err, cap.err
    return [Path(m.group(1)) for m in re.finditer(r"^wrote (\S+)", cap.out, flags=re.M)]


@pytest.mark.parametrize("argv", [
    ["tyre", "map", "--model", "j2452", "--out", "tm"],
    ["kinematics", "--travel-mm", "10"],
    ["road", "profile", "--class", "C", "--length-m", "50", "--out", "p.crg"],
    ["run", "{CYCLE}", "--model", "halfcar", "--rerun", "r.rrd", "--quiet"],
    ["sweep", "--cycles", "{CYCLE}", "--model", "halfcar", "--out", "sw", "--workers", "1",
     "--quiet"],
], ids=lambda a: " ".join(a[:2]))
def test_wrote_lines_are_on_stdout_and_name_the_files(argv, short_cycle, tmp_path,
                                                      monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    rc = main([str(short_cycle) if a == "{CYCLE}" else a for a in argv])
    assert rc == 0
    paths = written(capsys)
    if argv[0] == "sweep":     # --quiet: no messages; its results still tell what it wrote
        assert paths == []
        assert main([str(short_cycle) if a == "{CYCLE}" else a for a in argv[:-1]]) == 0
        paths = written(capsys)
    assert paths and all((tmp_path / p).is_file() for p in paths)
    if argv[0] == "run":
        assert "r.rrd" in {p.name for p in paths}


def test_no_command_writes_its_wrote_line_to_stderr():
    """Every ``print`` in the command modules that announces a file is on stdout."""
    for path in sorted((ROOT / "src" / "mjroll" / "cli").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "print":
                text = ast.unparse(node.args[0]) if node.args else ""
                if "wrote" in text:
                    to = [k for k in node.keywords if k.arg == "file"]
                    assert not to, f"{path.name}:{node.lineno} prints 'wrote' to {to}"


# --- JSON: one writer, floats without round-off noise --------------------------------------
def floats(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from floats(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from floats(v)
    elif isinstance(obj, float):
        yield obj


def test_rounding_drops_the_noise_and_nothing_else():
    assert rounded(120.00000000000001) == 120.0
    assert rounded(91.24980480000002) == 91.2498048
    assert rounded({"a": [0.1 + 0.2, -0.0, True, 7]}) == {"a": [0.3, 0.0, True, 7]}
    assert math.copysign(1.0, rounded(-0.0)) == 1.0
    rng = np.random.default_rng(1)
    for x in rng.standard_normal(2000) * 10.0 ** rng.integers(-30, 30, 2000):
        r = rounded(float(x))
        assert rounded(r) == r                            # stable when written again
        assert abs(r - x) <= 0.5 * 10.0 ** (1 - JSON_DIGITS) * abs(x)


@pytest.mark.parametrize("argv", [
    ["cycles", "--json"],
    ["tyre", "eval", "--fz", "5043", "--speed-kmh", "80", "--toe", "0.2", "--json"],
    ["road", "show", "iso-c", "--speed-limit-kmh", "40", "--json"],
    ["vehicle", "show", "--json"],
    ["run", "{CYCLE}", "--model", "halfcar", "--out", "o", "--json"],
], ids=lambda a: " ".join(a[:2]))
def test_json_output_has_no_round_off_noise(argv, short_cycle, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main([str(short_cycle) if a == "{CYCLE}" else a for a in argv]) == 0
    text = capsys.readouterr().out
    values = list(floats(json.loads(text)))
    assert values and all(rounded(v) == v for v in values)
    assert not re.search(r"\d(0{6,}|9{6,})\d\b", text)
    if argv[0] == "run":      # summary.json is the same text as --json
        assert json.loads((tmp_path / "o" / "summary.json").read_text()) == json.loads(text)


# --- booleans, zeros, units -----------------------------------------------------------------
def test_table_cells_print_booleans_as_booleans_and_zero_without_a_sign():
    from mjroll.cli.kc_cmd import cell

    assert (cell(True), cell(False), cell(None)) == ("yes", "no", "-")
    assert cell(-0.0) == "0" and cell(-1e-9) == "-1e-09" and cell(-0.00001) == "-1e-05"
    assert cell(1.23456) == "+1.235" and cell(-3.2296) == "-3.23"


def test_bump_steer_and_camber_gain_in_deg_per_m_as_in_kc(tmp_path, capsys):
    """The kinematics summary's slopes are the curve's (deg over mm of travel) x 1000, and
    kinematics and kc name them with one unit."""
    from mjroll.multibody import kc

    out = tmp_path / "k"
    assert main(["kinematics", "--travel-mm", "10", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "deg/m " in text and "deg/mm" not in text and "-0.000" not in text
    summary = json.loads((out / "summary.json").read_text())
    frame = pd.read_csv(out / "kinematics.csv")
    i = int(np.argmin(frame["travel_mm"].abs().to_numpy()))
    z = frame["travel_mm"].to_numpy()[i - 1:i + 2]
    for c in ("FL", "RL"):
        r = summary["corners"][c]
        for key, col in (("bump_steer_deg_per_m", f"toe_deg_{c}"),
                         ("camber_gain_deg_per_m", f"camber_deg_{c}")):
            slope_per_mm = np.polyfit(z, frame[col].to_numpy()[i - 1:i + 2], 1)[0]
            assert r[key] == pytest.approx(1e3 * slope_per_mm, rel=0.02, abs=0.05), (c, key)
        assert not [k for k in r if k.endswith("_per_mm") and "deg" in k]
    kc_names = {name for _, name, _ in kc._UNITS}
    assert {"bump_steer_deg_per_m", "camber_gain_deg_per_m"} <= kc_names


# --- the tyre's toe and camber are a run's ------------------------------------------------
@pytest.mark.parametrize("toe, camber", [(0.0, -1.0), (0.3, 0.0)])
def test_tyre_eval_angles_mean_the_wheel_of_a_run(toe, camber, short_cycle, tmp_path, capsys):
    """``tyre eval --camber -1`` is the front-left wheel of ``run --camber -1`` (and the
    same for toe): at one sample of a half-car run, the same load and speed give that
    wheel's lateral force and loss (the run uses the EBM's table: within 0.5 %)."""
    out = tmp_path / "r"
    assert main(["run", str(short_cycle), "--model", "halfcar", "--thermal", "off",
                 "--toe", str(toe), "--camber", str(camber), "--out", str(out),
                 "--quiet"]) == 0
    capsys.readouterr()
    ts = pd.read_parquet(out / "timeseries.parquet")
    row = ts.iloc[int(np.argmax(ts["speed_mps"].to_numpy()))]
    assert main(["tyre", "eval", "--fz", repr(float(row["fz_FL_N"])), "--speed-kmh",
                 repr(float(row["speed_mps"]) * 3.6), "--toe", str(toe), "--camber",
                 str(camber), "--json"]) == 0
    point = json.loads(capsys.readouterr().out)
    assert point["slip_angle_deg"] == pytest.approx(row["slip_angle_FL_deg"], abs=1e-12)
    assert point["camber_deg"] == pytest.approx(row["camber_FL_deg"], abs=1e-12)
    fy = float(row["lateral_force_FL_N"])
    assert abs(fy) > 10.0 and point["lateral_force_N"] == pytest.approx(fy, rel=0.01)
    assert point["loss_power_W"] == pytest.approx(float(row["loss_power_FL_W"]), rel=0.01)
    assert point["lateral_force_N"] < 0.0      # toe-in, camber top inboard: pushed inboard


# --- cycle names ----------------------------------------------------------------------------
def test_unknown_cycle_lists_the_aliases(capsys):
    assert main(["run", "ftp76", "--model", "halfcar"]) == 2
    err = capsys.readouterr().err
    assert "ftp75 (or ftp, ftp-75)" in err and "wltc3b (or wltc, wltc_class3b)" in err


@pytest.mark.parametrize("alias", ["FTP", "ftp-75"])
def test_outputs_are_named_by_the_canonical_cycle(alias):
    from mjroll.cli import locations as loc

    stem, inputs = loc.cycle_subject(alias)
    assert (stem, inputs) == ("ftp75", {"cycle": "ftp75"})
    args = build_parser().parse_args(["run", alias, "--model", "halfcar"])
    from mjroll.cli.run_cmd import identity

    assert loc.default_dir(identity(args, False), ("cycle", "model")) == Path(
        "runs/ftp75_halfcar")


# --- the viewers as they work after the README's install ------------------------------------
def test_viewer_commands_work_from_the_clone():
    from mjroll.cli.record_opts import rerun_command

    cmd = rerun_command()
    assert cmd == "rerun" or Path(cmd).name == "rerun" and Path(cmd).exists()
    run = next(p for n, p in commands(build_parser()) if n == "run")
    assert f"{cmd} FILE.rrd" in option(run, "--rerun").help
    readme = (ROOT / "README.md").read_text()
    # outside the command table (synopses), a command to type is written as it works after
    # the README's main line, from the clone: .venv/bin/mjroll, .venv/bin/rerun, ...
    prose = "\n".join(line for line in readme.splitlines() if not line.startswith("|"))
    typed = re.findall(r"`((?:\.venv/bin/)?(?:mjroll|rerun|python3?)\s[^`]*)`", prose)
    assert typed
    bare = [t for t in typed if not t.startswith((".venv/bin/", "python3 -m venv"))]
    assert not bare, bare
