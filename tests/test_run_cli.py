"""`mjroll run`: files written, JSON output, one-line errors with exit status 2."""

import json

import pandas as pd
import pytest

from mjroll.cli import main


def test_run_writes_outputs_and_figures(tmp_path, capsys):
    out = tmp_path / "hw"
    rc = main(["run", "hwfet", "--model", "halfcar", "--tyre-model", "constant", "--toe", "0.3",
               "--camber-rear", "-1.2", "--out", str(out), "--json", "--plot"])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    assert s["toe_front_deg"] == pytest.approx(0.3) and s["toe_rear_deg"] == pytest.approx(0.3)
    assert s["camber_rear_deg"] == pytest.approx(-1.2) and s["camber_front_deg"] == 0.0
    assert json.loads((out / "summary.json").read_text()) == s
    ts = pd.read_parquet(out / "timeseries.parquet")
    assert ts["toe_FL_deg"].iloc[5] == pytest.approx(0.3)
    names = sorted(p.name for p in out.iterdir())
    assert "fig08_body_dynamics.png" in names and "fig09-11_rolling_resistance.png" in names
    assert "fig12_load_sensitivity.png" in names
    assert all((out / n).stat().st_size > 10_000 for n in names if n.endswith(".png"))


def test_human_summary(tmp_path, capsys):
    assert main(["run", "nedc", "--model", "halfcar", "--tyre-model", "constant", "--out",
                 str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "rolling loss" in text and "conventional" in text


def _status(argv) -> int:
    """Exit status of the CLI, whether argparse exits or main returns."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


@pytest.mark.parametrize("argv, words", [
    (["--toe", "abc"], "--toe"),
    (["--camber-front", "45"], "--camber-front"),
    (["--model", "bicycle"], "--model"),
    (["--tyre-model", "slick"], "tyre model"),
    (["--rate", "0"], "--rate"),
    (["--model", "conventional", "--toe", "0.1"], "--model"),
])
def test_bad_values_exit_2_one_line(tmp_path, capsys, argv, words):
    out = tmp_path / "o"
    assert _status(["run", "nedc", "--tyre-model", "constant", "--out", str(out)] + argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]
    assert not out.exists()


def test_bad_cycle_file(tmp_path, capsys):
    bad = tmp_path / "c.csv"
    bad.write_text("time_s,speed_kmh\n0,0\n1,-5\n")
    rc = main(["run", str(bad), "--tyre-model", "constant", "--out", str(tmp_path / "o")])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0]


def test_bad_vehicle_file_names_the_key(tmp_path, capsys):
    bad = tmp_path / "v.toml"
    bad.write_text("[body]\nmass_kg = 1936\n")
    out = tmp_path / "o"
    rc = main(["run", "nedc", "--vehicle", str(bad), "--tyre-model", "constant", "--out", str(out)])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "key body.ixx_kgm2" in err[0] and str(bad) in err[0]
    assert not out.exists()


def test_default_out_dir():
    from mjroll.cli import build_parser, locations as loc
    from mjroll.cli.run_cmd import identity

    def default(*argv):
        ident = identity(build_parser().parse_args(["run", *argv]), False)
        return str(loc.default_dir(ident, ("cycle", "model")))

    assert default("ftp75", "--model", "halfcar") == "runs/ftp75_halfcar"
    # a file by its stem and (in the hash) its content, readable or not
    assert default("/data/My Trace.csv", "--model", "halfcar").startswith(
        "runs/my_trace_halfcar-")
