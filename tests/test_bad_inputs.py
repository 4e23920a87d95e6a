"""A battery of bad inputs across every file kind (cycle CSV, vehicle TOML, .tir) and the
options of every command: each ends with exit status 2, exactly one line on stderr that
names the input (file, line or key, or the option) and no traceback, and nothing is
written anywhere (the whole temporary folder, inputs included, is unchanged).

Most cases call the command line's ``main()`` in this process (stderr captured): a
subprocess costs a second of imports each. A handful go through ``python -m mjroll`` to
show the same from the outside.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from mjroll.cli import main
from mjroll.tyre.mf61 import DEFAULT_TIR
from mjroll.vehicle import default_vehicle

GOOD_CYCLE = "time_s,speed_kmh\n0,0\n10,36\n20,36\n30,0\n"
BASE_TOML = default_vehicle().to_toml()
BASE_TIR = Path(DEFAULT_TIR).read_text()


def vehicle(old: str, new: str) -> str:
    """The built-in vehicle's TOML with one text replaced (the replacement must happen)."""
    assert old in BASE_TOML, old
    return BASE_TOML.replace(old, new, 1)


def tyre_params(model: str, lines: str) -> str:
    text = vehicle('[tyre]\nmodel = "ebm"', f'[tyre]\nmodel = "{model}"')
    return text.replace("[tyre.params]\n", f"[tyre.params]\n{lines}\n", 1)


def tir(key: str, value: str) -> str:
    lines = BASE_TIR.splitlines()
    hits = [i for i, ln in enumerate(lines) if ln.split("=")[0].strip() == key]
    assert hits, key
    lines[hits[0]] = f"{key} = {value}"
    return "\n".join(lines) + "\n"


# name -> file content (str, or bytes for non-text files); written into IN/.
FILES = {
    # cycle CSV files
    "no_time.csv": "t,speed_kmh\n0,0\n1,1\n",
    "no_speed.csv": "time_s,velocity\n0,0\n1,1\n",
    "fps.csv": "time_s,speed_fps\n0,0\n1,1\n",
    "two_speeds.csv": "time_s,speed_kmh,speed_mps\n0,0,0\n1,1,1\n",
    "empty.csv": "",
    "comments.csv": "# only a comment\n\n# and another\n",
    "header_only.csv": "time_s,speed_kmh\n",
    "one_row.csv": "time_s,speed_kmh\n0,0\n",
    "time_text.csv": "time_s,speed_kmh\n0,0\nx,1\n",
    "speed_text.csv": "time_s,speed_kmh\n0,0\n1,fast\n",
    "time_nan.csv": "time_s,speed_kmh\n0,0\nnan,1\n",
    "speed_inf.csv": "time_s,speed_kmh\n0,0\n1,inf\n",
    "time_huge.csv": "time_s,speed_kmh\n0,0\n1e400,1\n",
    "negative.csv": "time_s,speed_kmh\n0,0\n1,-5\n",
    "backwards.csv": "time_s,speed_kmh\n0,0\n2,5\n1,5\n",
    "repeated.csv": "time_s,speed_kmh\n0,0\n1,5\n1,6\n",
    "few_cells.csv": "time_s,speed_kmh\n0,0\n1\n",
    "many_cells.csv": "time_s,speed_kmh\n0,0\n1,2,3\n",
    "empty_cell.csv": "time_s,speed_kmh\n0,0\n1,\n",
    "binary.csv": b"\xff\xfe\x00t\x00i\x00m\x00e\x00\n\x00\x80\x81",
    "bad_last_line.csv": GOOD_CYCLE + "40,oops\n",
    "good.csv": GOOD_CYCLE,
    # vehicle TOML files
    "syntax.toml": "[body\nmass_kg = 1\n",
    "no_body.toml": "name = 'x'\n",
    "no_mass.toml": vehicle("mass_kg = 1936.0\n", ""),
    "mass_text.toml": vehicle("mass_kg = 1936.0", 'mass_kg = "heavy"'),
    "mass_negative.toml": vehicle("mass_kg = 1936.0", "mass_kg = -1936.0"),
    "mass_bool.toml": vehicle("mass_kg = 1936.0", "mass_kg = true"),
    "mass_nan.toml": vehicle("mass_kg = 1936.0", "mass_kg = nan"),
    "mass_huge.toml": vehicle("mass_kg = 1936.0", "mass_kg = 1936000.0"),
    "top_key.toml": "colour = 'red'\n" + BASE_TOML,
    "body_key.toml": vehicle("mass_kg = 1936.0", "mass_kg = 1936.0\nwings = 2"),
    "axle_value.toml": vehicle("stiffness_N_per_m = 16500.0", "stiffness_N_per_m = -16500.0"),
    "damping_negative.toml": vehicle("damping_Ns_per_m = 3500.0", "damping_Ns_per_m = -1.0"),
    "track_zero.toml": vehicle("track_m = 1.6", "track_m = 0.0"),
    "cg_50.toml": vehicle("cg_height_m = 0.506", "cg_height_m = 50.0"),
    "cg_above_track.toml": vehicle("cg_height_m = 0.506", "cg_height_m = 1.7"),
    "unsprung.toml": vehicle("unsprung_mass_kg = 45.0", "unsprung_mass_kg = 1000.0"),
    "driven.toml": vehicle('driven_axle = "front"', 'driven_axle = "middle"'),
    "brake_share.toml": vehicle("brake_front_share = 0.65", "brake_front_share = 1.5"),
    "aero_bool.toml": vehicle("enabled = false", 'enabled = "no"'),
    "tyre_model.toml": vehicle('model = "ebm"', 'model = "slick"'),
    "mu_text.toml": tyre_params("ebm", 'mu = "abc"'),
    "mu_quoted.toml": tyre_params("ebm", 'mu = "1.0"'),
    "mu_zero.toml": tyre_params("ebm", "mu = 0.0"),
    "kz_negative.toml": tyre_params("ebm", "kz_N_per_m2 = -5"),
    "grip.toml": tyre_params("ebm", "grip = 1.0"),
    "n_lines.toml": tyre_params("ebm", "n_lines = 2.5"),
    "rrc_text.toml": tyre_params("constant", 'rrc = "abc"'),
    "rrc_big.toml": tyre_params("constant", "rrc = 0.5"),
    "param_table.toml": tyre_params("constant", "[tyre.params.rrc]\nvalue = 1"),
    "j2452_key.toml": tyre_params("j2452", "pressure = 2.1"),
    "tir_missing.toml": tyre_params("mf61", 'tir_path = "missing.tir"'),
    "power_negative.toml": vehicle("max_power_W = 179000.0", "max_power_W = -1.0"),
    "efficiency.toml": vehicle("driveline_efficiency = 0.9", "driveline_efficiency = 1.5"),
    "powertrain_key.toml": vehicle("max_power_W = 179000.0",
                                   "max_power_W = 179000.0\nmax_rpm = 6500"),
    "binary.toml": b"\xff\xfe\x00\x81mass",
    # .tir files
    "qsy7.tir": tir("QSY7", "1e308"),
    "qsy1_negative.tir": tir("QSY1", "-0.01"),
    "qsy1_text.tir": tir("QSY1", "abc"),
    "no_qsy1.tir": BASE_TIR.replace("QSY1 ", "QSY9 ", 1),
    "fnomin.tir": tir("FNOMIN", "0"),
    "radius.tir": tir("UNLOADED_RADIUS", "50"),
    "longvl.tir": tir("LONGVL", "nan"),
    "inflpres.tir": tir("INFLPRES", "0"),
    "pky1.tir": tir("PKY1", "1e20") if "PKY1" in BASE_TIR else tir("PCY1", "1e20"),
    "duplicate.tir": BASE_TIR.replace("[ROLLING_COEFFICIENTS]\n",
                                      "[ROLLING_COEFFICIENTS]\nQSY3 = 0.001\n", 1),
    "before_section.tir": "QSY1 = 0.01\n" + BASE_TIR,
    "bad_section.tir": BASE_TIR.replace("[VERTICAL]", "[VERTICAL", 1),
    "garbage.tir": BASE_TIR.replace("[VERTICAL]", "[VERTICAL]\nthis is not a tir line", 1),
    "unterminated.tir": BASE_TIR.replace("FILE_FORMAT              = 'ASCII'",
                                         "FILE_FORMAT = 'ASCII", 1),
    "no_sections.tir": "$ nothing here\n",
    "fittyp.tir": tir("FITTYP", "99").replace("'MF_61'", "'XX'", 1),
}
FILES["mf61_bad_tir.toml"] = tyre_params("mf61", 'tir_path = "qsy7.tir"')

# (id, argv with {IN} = input folder, {OUT} = output folder, {FILE} = an existing file,
#  expected text in the one stderr line; {IN} and {FILE} are substituted there too)
CASES = [
    # --- cycle files, through every command that reads one --------------------------------
    *[(f"cycle-{name}", ["run", "{IN}/" + name, "--model", "halfcar", "--out", "{OUT}"],
       "{IN}/" + name) for name in (
        "no_time.csv", "no_speed.csv", "fps.csv", "two_speeds.csv", "empty.csv",
        "comments.csv", "header_only.csv", "one_row.csv", "time_text.csv", "speed_text.csv",
        "time_nan.csv", "speed_inf.csv", "time_huge.csv", "negative.csv", "backwards.csv",
        "repeated.csv", "few_cells.csv", "many_cells.csv", "empty_cell.csv", "binary.csv",
        "bad_last_line.csv")],
    ("cycle-line-number", ["run", "{IN}/time_text.csv", "--out", "{OUT}"], "line 3"),
    ("cycle-last-line", ["run", "{IN}/bad_last_line.csv", "--out", "{OUT}"], "line 6"),
    ("cycle-missing", ["run", "{IN}/nope.csv", "--out", "{OUT}"], "{IN}/nope.csv"),
    ("cycle-not-text", ["cycles", "{IN}/binary.csv"], "{IN}/binary.csv: not a text (UTF-8)"),
    ("cycle-directory", ["run", "{IN}/", "--out", "{OUT}"], "{IN}"),
    ("cycle-unknown-name", ["run", "nedcx", "--out", "{OUT}"], "nedcx"),
    ("cycle-via-cycles", ["cycles", "nedc", "{IN}/negative.csv"], "{IN}/negative.csv"),
    ("cycle-via-sweep", ["sweep", "--cycles", "nedc,{IN}/backwards.csv", "--out", "{OUT}"],
     "{IN}/backwards.csv"),
    ("cycle-via-compare", ["compare", "{IN}/fps.csv", "--out", "{OUT}"], "{IN}/fps.csv"),
    # --- vehicle files -------------------------------------------------------------------
    *[(f"vehicle-{name}", ["run", "{IN}/good.csv", "--model", "halfcar", "--vehicle",
                           "{IN}/" + name, "--out", "{OUT}"], "{IN}/" + name) for name in (
        "syntax.toml", "no_body.toml", "no_mass.toml", "mass_text.toml", "mass_negative.toml",
        "mass_bool.toml", "mass_nan.toml", "mass_huge.toml", "top_key.toml", "body_key.toml",
        "axle_value.toml", "damping_negative.toml", "track_zero.toml", "cg_50.toml",
        "cg_above_track.toml", "unsprung.toml", "driven.toml", "brake_share.toml",
        "aero_bool.toml", "tyre_model.toml", "mu_text.toml", "mu_quoted.toml", "mu_zero.toml",
        "kz_negative.toml", "grip.toml", "n_lines.toml", "rrc_text.toml", "rrc_big.toml",
        "param_table.toml", "j2452_key.toml", "power_negative.toml", "efficiency.toml",
        "powertrain_key.toml", "binary.toml")],
    ("vehicle-key-named", ["run", "nedc", "--vehicle", "{IN}/mu_text.toml", "--out", "{OUT}"],
     "key tyre.params.mu"),
    ("vehicle-cg-key", ["run", "nedc", "--vehicle", "{IN}/cg_50.toml", "--out", "{OUT}"],
     "key body.cg_height_m"),
    ("vehicle-tir-missing", ["run", "nedc", "--model", "halfcar", "--vehicle",
                             "{IN}/tir_missing.toml", "--out", "{OUT}"],
     "{IN}/tir_missing.toml, key tyre.params.tir_path: no such file"),
    ("vehicle-tir-bad", ["run", "nedc", "--model", "halfcar", "--vehicle",
                         "{IN}/mf61_bad_tir.toml", "--out", "{OUT}"], "key QSY7"),
    ("vehicle-missing", ["run", "nedc", "--vehicle", "{IN}/nope.toml", "--out", "{OUT}"],
     "{IN}/nope.toml"),
    ("vehicle-directory", ["run", "nedc", "--vehicle", "{IN}", "--out", "{OUT}"], "{IN}"),
    *[(f"vehicle-show-{name}", ["vehicle", "show", "--vehicle", "{IN}/" + name],
       "{IN}/" + name) for name in (
        "mu_text.toml", "mu_quoted.toml", "kz_negative.toml", "grip.toml", "rrc_text.toml",
        "rrc_big.toml", "cg_50.toml", "efficiency.toml")],
    ("vehicle-via-sweep", ["sweep", "--cycles", "nedc", "--vehicle", "{IN}/grip.toml",
                           "--out", "{OUT}"], "{IN}/grip.toml"),
    ("vehicle-via-compare", ["compare", "nedc", "--vehicle", "{IN}/mass_text.toml",
                             "--out", "{OUT}"], "{IN}/mass_text.toml"),
    # --- .tir files ------------------------------------------------------------------------
    *[(f"tir-{name}", ["tyre", "eval", "--fz", "5000", "--speed-kmh", "50", "--model", "mf61",
                       "--tir", "{IN}/" + name], "{IN}/" + name) for name in (
        "qsy7.tir", "qsy1_negative.tir", "qsy1_text.tir", "no_qsy1.tir", "fnomin.tir",
        "radius.tir", "longvl.tir", "inflpres.tir", "pky1.tir", "duplicate.tir",
        "before_section.tir", "bad_section.tir", "garbage.tir", "unterminated.tir",
        "no_sections.tir", "fittyp.tir")],
    ("tir-line-and-key", ["tyre", "eval", "--fz", "5000", "--speed-kmh", "50", "--model",
                          "mf61", "--tir", "{IN}/qsy7.tir", "--json"], "line 54, key QSY7"),
    ("tir-missing", ["tyre", "eval", "--fz", "5000", "--speed-kmh", "50", "--model", "mf61",
                     "--tir", "{IN}/nope.tir"], "{IN}/nope.tir"),
    ("tir-via-map", ["tyre", "map", "--out", "{OUT}", "--model", "mf61", "--tir",
                     "{IN}/radius.tir"], "{IN}/radius.tir"),
    # --- options of `run` ------------------------------------------------------------------
    ("run-toe-text", ["run", "nedc", "--toe", "abc", "--out", "{OUT}"], "--toe"),
    ("run-toe-range", ["run", "nedc", "--toe", "45", "--out", "{OUT}"], "--toe"),
    ("run-camber-nan", ["run", "nedc", "--camber-front", "nan", "--out", "{OUT}"],
     "--camber-front: not a finite number"),
    ("run-camber-range", ["run", "nedc", "--camber-rear", "-99", "--out", "{OUT}"],
     "--camber-rear"),
    ("run-rate-zero", ["run", "nedc", "--rate", "0", "--out", "{OUT}"], "--rate"),
    ("run-rate-negative", ["run", "nedc", "--rate", "-1", "--out", "{OUT}"], "--rate"),
    ("run-rate-huge", ["run", "nedc", "--rate", "20000", "--out", "{OUT}"], "--rate"),
    ("run-rate-memory", ["run", "ftp75", "--model", "halfcar", "--rate", "10000", "--out",
                         "{OUT}"], "--rate"),
    ("run-rate-above-step", ["run", "{IN}/good.csv", "--rate", "300", "--out", "{OUT}"],
     "--rate"),
    ("run-model", ["run", "nedc", "--model", "bicycle", "--out", "{OUT}"], "--model"),
    ("run-tyre-model", ["run", "nedc", "--tyre-model", "slick", "--out", "{OUT}"],
     "--tyre-model"),
    ("run-conventional-toe", ["run", "nedc", "--model", "conventional", "--toe", "0.1",
                              "--out", "{OUT}"], "--model"),
    ("run-rerun-suffix", ["run", "nedc", "--rerun", "{OUT}/x.txt", "--out", "{OUT}"],
     "--rerun"),
    ("run-rerun-dir", ["run", "nedc", "--rerun", "{IN}", "--out", "{OUT}"], "--rerun"),
    ("run-rerun-under-file", ["run", "nedc", "--rerun", "{FILE}/x.rrd", "--out", "{OUT}"],
     "--rerun"),
    ("run-rerun-rate", ["run", "nedc", "--rerun", "{OUT}/x.rrd", "--rerun-rate", "0",
                        "--out", "{OUT}"], "--rerun-rate"),
    ("run-rerun-exaggerate", ["run", "nedc", "--rerun", "{OUT}/x.rrd", "--rerun-exaggerate",
                              "-1", "--out", "{OUT}"], "--rerun-exaggerate"),
    ("run-out-file", ["run", "nedc", "--out", "{FILE}"], "--out {FILE}"),
    ("run-out-under-file", ["run", "nedc", "--model", "halfcar", "--out", "{FILE}/sub"],
     "--out {FILE}/sub"),
    ("run-out-proc", ["run", "hwfet", "--out", "/proc/mjroll-x"], "--out /proc/mjroll-x"),
    ("run-out-readonly", ["run", "nedc", "--out", "/sys/mjroll-x"], "--out /sys/mjroll-x"),
    ("run-no-cycle", ["run", "--out", "{OUT}"], "CYCLE"),
    ("run-unknown-option", ["run", "nedc", "--tir", "x.tir", "--out", "{OUT}"], "--tir"),
    # --- options of `sweep` and `paper` ---------------------------------------------------
    ("sweep-toe-text", ["sweep", "--cycles", "nedc", "--toe", "a,b", "--out", "{OUT}"],
     "--toe"),
    ("sweep-toe-range", ["sweep", "--cycles", "nedc", "--toe", "0,99", "--out", "{OUT}"],
     "--toe"),
    ("sweep-toe-empty-item", ["sweep", "--cycles", "nedc", "--toe", "0,,1", "--out", "{OUT}"],
     "--toe"),
    ("sweep-camber-range", ["sweep", "--cycles", "nedc", "--camber", "-20", "--out", "{OUT}"],
     "--camber"),
    ("sweep-model", ["sweep", "--cycles", "nedc", "--model", "xx", "--out", "{OUT}"],
     "--model"),
    ("sweep-tyre-model", ["sweep", "--cycles", "nedc", "--tyre-model", "slick", "--out",
                          "{OUT}"], "--tyre-model"),
    ("sweep-workers-zero", ["sweep", "--cycles", "nedc", "--workers", "0", "--out", "{OUT}"],
     "--workers"),
    ("sweep-workers-text", ["sweep", "--cycles", "nedc", "--workers", "x", "--out", "{OUT}"],
     "--workers"),
    ("sweep-cycles-empty", ["sweep", "--cycles", "", "--out", "{OUT}"], "--cycles"),
    ("sweep-unknown-cycle", ["sweep", "--cycles", "nedc,hwfetx", "--out", "{OUT}"], "hwfetx"),
    ("sweep-scheduler-garbage", ["sweep", "--cycles", "nedc", "--scheduler", "not an address",
                                 "--out", "{OUT}"], "--scheduler"),
    ("sweep-scheduler-port", ["sweep", "--cycles", "nedc", "--scheduler", "tcp://host:99999",
                              "--out", "{OUT}"], "--scheduler"),
    ("sweep-out-file", ["sweep", "--cycles", "nedc", "--out", "{FILE}"], "--out {FILE}"),
    ("sweep-out-readonly", ["sweep", "--cycles", "nedc", "--out", "/sys/mjroll-s"],
     "--out /sys/mjroll-s"),
    ("paper-out-file", ["paper", "--out", "{FILE}"], "--out {FILE}"),
    ("paper-out-proc", ["paper", "--out", "/proc/mjroll-p", "--quick"], "--out /proc/mjroll-p"),
    ("paper-workers", ["paper", "--out", "{OUT}", "--workers", "0"], "--workers"),
    ("paper-scheduler", ["paper", "--out", "{OUT}", "--scheduler", "::"], "--scheduler"),
    # --- options of `tyre` ------------------------------------------------------------------
    ("eval-fz-negative", ["tyre", "eval", "--fz", "-500", "--speed-kmh", "50"], "--fz"),
    ("eval-fz-zero", ["tyre", "eval", "--fz", "0", "--speed-kmh", "50"], "--fz"),
    ("eval-fz-text", ["tyre", "eval", "--fz", "abc", "--speed-kmh", "50"], "--fz"),
    ("eval-fz-huge", ["tyre", "eval", "--fz", "1e9", "--speed-kmh", "50"], "--fz"),
    ("eval-fz-inf", ["tyre", "eval", "--fz", "inf", "--speed-kmh", "50"], "--fz"),
    ("eval-speed-negative", ["tyre", "eval", "--fz", "5000", "--speed-kmh", "-3"],
     "--speed-kmh"),
    ("eval-speed-nan", ["tyre", "eval", "--fz", "5000", "--speed-kmh", "nan"], "--speed-kmh"),
    ("eval-toe", ["tyre", "eval", "--fz", "5000", "--speed-kmh", "50", "--toe", "45"], "--toe"),
    ("eval-camber", ["tyre", "eval", "--fz", "5000", "--speed-kmh", "50", "--camber", "nan"],
     "--camber"),
    ("eval-model", ["tyre", "eval", "--fz", "5000", "--speed-kmh", "50", "--model", "xx"],
     "--model"),
    ("eval-tir-without-mf61", ["tyre", "eval", "--fz", "5000", "--speed-kmh", "50", "--tir",
                               "{IN}/qsy7.tir"], "--tir"),
    ("eval-no-fz", ["tyre", "eval", "--speed-kmh", "50"], "--fz"),
    ("map-out-file", ["tyre", "map", "--out", "{FILE}"], "--out {FILE}"),
    ("map-out-readonly", ["tyre", "map", "--out", "/sys/mjroll-m"], "--out /sys/mjroll-m"),
    ("map-model", ["tyre", "map", "--out", "{OUT}", "--model", "xx"], "--model"),
    # --- options of `kinematics`, `compare`, `cycles`, `vehicle` ---------------------------
    ("kin-travel-zero", ["kinematics", "--travel-mm", "0", "--out", "{OUT}"], "--travel-mm"),
    ("kin-travel-huge", ["kinematics", "--travel-mm", "500", "--out", "{OUT}"], "--travel-mm"),
    ("kin-toe", ["kinematics", "--toe", "99", "--out", "{OUT}"], "--toe"),
    ("kin-out-file", ["kinematics", "--out", "{FILE}"], "--out {FILE}"),
    ("kin-out-readonly", ["kinematics", "--out", "/sys/mjroll-k/x"], "--out /sys/mjroll-k/x"),
    ("compare-out-readonly", ["compare", "hwfet", "--out", "/sys/mjroll-c"],
     "--out /sys/mjroll-c"),
    ("compare-out-under-file", ["compare", "hwfet", "--out", "{FILE}/c"], "--out {FILE}/c"),
    ("compare-toe", ["compare", "nedc", "--toe", "99", "--out", "{OUT}"], "--toe"),
    ("cycles-plot-suffix", ["cycles", "nedc", "--plot", "{OUT}/x.txt"], "--plot"),
    ("cycles-plot-under-file", ["cycles", "nedc", "--plot", "{FILE}/x.png"],
     "--plot {FILE}/x.png"),
    ("cycles-plot-readonly", ["cycles", "nedc", "--plot", "/sys/mjroll-x.png"],
     "--plot /sys/mjroll-x.png"),
    ("cycles-plot-dir", ["cycles", "nedc", "--plot", "{IN}"], "--plot"),
    ("cycles-vehicle", ["cycles", "nedc", "--vehicle", "{IN}/driven.toml"],
     "{IN}/driven.toml"),
    ("vehicle-show-no-action", ["vehicle"], "ACTION"),
    ("unknown-command", ["fly"], "fly"),
]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad_inputs")
    folder = root / "IN"
    folder.mkdir()
    for name, content in FILES.items():
        path = folder / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content)
    existing = root / "FILE"
    existing.write_text("an ordinary file in the way\n")
    return root


def _snapshot(root: Path) -> dict:
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            out[str(p.relative_to(root))] = p.stat().st_size if p.is_file() else -1
    return out


def _status(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:   # argparse's own errors
        return exc.code


def _fill(text: str, root: Path) -> str:
    return (text.replace("{IN}", str(root / "IN")).replace("{OUT}", str(root / "OUT"))
            .replace("{FILE}", str(root / "FILE")))


def test_the_battery_is_large_and_covers_every_kind():
    assert len(CASES) >= 100
    ids = [c[0] for c in CASES]
    assert len(ids) == len(set(ids))
    for prefix in ("cycle-", "vehicle-", "tir-", "run-", "sweep-", "paper-", "eval-", "map-",
                   "kin-", "compare-", "cycles-"):
        assert any(i.startswith(prefix) for i in ids), prefix


@pytest.mark.parametrize("case_id, argv, expected", CASES, ids=[c[0] for c in CASES])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(inputs, capsys, monkeypatch,
                                                           case_id, argv, expected):
    monkeypatch.chdir(inputs)        # default output folders (runs/...) would land here
    before = _snapshot(inputs)
    status = _status([_fill(a, inputs) for a in argv])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert status == 2, captured.err
    assert len(lines) == 1, lines
    assert "Traceback" not in captured.err
    assert lines[0].startswith("mjroll")
    assert _fill(expected, inputs) in lines[0]
    assert _snapshot(inputs) == before        # no output, no temporary file, no folder


SUBPROCESS_CASES = ["cycle-negative.csv", "vehicle-mu_quoted.toml", "tir-qsy7.tir",
                    "run-out-proc", "sweep-scheduler-garbage"]


@pytest.mark.parametrize("case_id", SUBPROCESS_CASES)
def test_bad_input_through_the_console(run_cli, inputs, case_id):
    argv, expected = next((c[1], c[2]) for c in CASES if c[0] == case_id)
    before = _snapshot(inputs)
    proc = run_cli(*[_fill(a, inputs) for a in argv], cwd=inputs)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and _fill(expected, inputs) in lines[0], proc.stderr
    assert proc.stdout == ""
    assert _snapshot(inputs) == before
