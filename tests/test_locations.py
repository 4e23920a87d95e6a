"""No silent overwrite: default locations named by the inputs, and a folder holding another
result replaced only with --force (mjroll.cli.locations)."""

import json
import re
from pathlib import Path

import pytest

from mjroll.cli import build_parser, locations as loc, main


@pytest.fixture(scope="module")
def short_cycle(tmp_path_factory):
    path = tmp_path_factory.mktemp("cyc") / "short.csv"
    path.write_text("time_s,speed_kmh\n0,0\n2,0\n10,40\n20,40\n28,0\n30,0\n")
    return path


def run_dir(*argv) -> Path:
    from mjroll.cli.run_cmd import identity

    args = build_parser().parse_args(["run", *argv])
    from mjroll.road import is_route

    return loc.default_dir(identity(args, is_route(args.cycle)), ("cycle", "route", "model"))


def test_every_input_of_a_run_changes_its_default_folder(tmp_path):
    v1, v2 = tmp_path / "a" / "suv.toml", tmp_path / "b" / "suv.toml"
    for v, mass in ((v1, 2000), (v2, 2100)):
        v.parent.mkdir()
        v.write_text(f"[mass]\nmass_kg = {mass}\n")
    variants = [
        [], ["--model", "halfcar"], ["--toe", "0.25"], ["--camber", "-0.5"],
        ["--toe", "0.25", "--camber", "-0.5"], ["--toe-front", "0.25"], ["--toe-rear", "0.25"],
        ["--camber-front", "-1"], ["--suspension", "rigid"], ["--thermal", "off"],
        ["--warm-start"], ["--tyre-start-c", "10"], ["--ambient-c", "-7"],
        ["--tyre-model", "j2452"], ["--vehicle", str(v1)], ["--vehicle", str(v2)],
        ["--rate", "20"], ["--allow-infeasible"],
    ]
    dirs = [run_dir("nedc", *v) for v in variants]
    assert len(set(dirs)) == len(dirs), dirs
    assert dirs[0] == Path("runs/nedc_multibody")          # every option at its default
    assert dirs[1] == Path("runs/nedc_halfcar")
    assert dirs[4].name.startswith("nedc_multibody_toe0.25_camber-0.5-")
    assert dirs[5].name.startswith("nedc_multibody_toeF0.25-")
    assert "rigid" in dirs[8].name and "amb-7C" in dirs[12].name and "j2452" in dirs[13].name
    # the same inputs find the same folder; an alias is its cycle; a zero is no setting
    assert run_dir("nedc", "--toe", "0.25") == dirs[2]
    assert run_dir("NEDC", "--toe-front", "0.25", "--toe-rear", "0.25") == dirs[2]
    assert run_dir("nedc", "--toe", "0", "--camber", "-0") == dirs[0]
    assert run_dir("ftp-75") == Path("runs/ftp75_multibody")


def test_a_cycle_or_route_file_enters_by_content(tmp_path):
    f = tmp_path / "mine.csv"
    f.write_text("time_s,speed_kmh\n0,0\n10,30\n")
    first = run_dir(str(f))
    assert first.name.startswith("mine_multibody-")
    assert run_dir(str(f)) == first
    f.write_text("time_s,speed_kmh\n0,0\n10,31\n")
    assert run_dir(str(f)) != first
    assert run_dir("rural") == Path("runs/rural_multibody")
    assert run_dir("rural", "--roughness", "B") != run_dir("rural", "--roughness", "C")


@pytest.mark.parametrize("command, variants", [
    ("compare", [["nedc"], ["nedc", "--toe", "0.2"], ["nedc", "--suspension", "rigid"],
                 ["ftp75"], ["nedc", "--tyre-model", "constant"]]),
    ("kc", [[], ["--suspension", "rigid"], ["--suspension", "compliant"]]),
    ("kinematics", [[], ["--travel-mm", "40"], ["--toe", "0.1"], ["--camber-rear", "-1"]]),
    ("study routes", [[], ["--route", "gps-drive"], ["--length-m", "400"], ["--seed", "2"]]),
])
def test_other_commands_name_their_default_folder_by_their_inputs(command, variants):
    import importlib

    module = importlib.import_module(
        f"mjroll.cli.{command.split()[0]}_cmd")
    base = ("cycle", "route")
    dirs = [loc.default_dir(module.identity(build_parser().parse_args(
        [*command.split(), *v])), base) for v in variants]
    assert len(set(dirs)) == len(dirs), dirs
    assert all(d.parent == Path("runs") for d in dirs)
    assert "-" not in dirs[0].name.replace("study_routes", "")   # defaults: no hash


def result_files(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_a_differing_result_is_not_replaced_without_force(short_cycle, tmp_path, capsys):
    out = tmp_path / "o"
    base = ["run", str(short_cycle), "--model", "halfcar", "--quiet", "--out", str(out)]
    assert main([*base, "--plot"]) == 0
    before = result_files(out)
    record = json.loads((out / "inputs.json").read_text())
    assert record["command"] == "run" and "fig08_body_dynamics.png" in record["files"]
    capsys.readouterr()
    # other inputs: refused before any work, one line naming the folder and --force
    assert main([*base, "--toe", "0.2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"--out {out}" in err[0] and "--force" in err[0]
    assert "toe_front_deg" in err[0]
    assert result_files(out) == before
    # the same inputs again: the same result in place (the figures stay, they are its own)
    assert main(base) == 0
    assert set(result_files(out)) == set(before)
    assert json.loads((out / "inputs.json").read_text())["files"] == record["files"]
    # --force: the other result replaces it whole; the first one's figures go with it
    assert main([*base, "--toe", "0.2", "--force"]) == 0
    after = json.loads((out / "inputs.json").read_text())
    assert after["inputs"]["toe_front_deg"] == 0.2
    assert sorted(p.name for p in out.iterdir()) == sorted(after["files"] + ["inputs.json"])
    assert not list(out.glob("fig*.png"))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["toe_front_deg"] == 0.2


def test_default_folders_keep_both_results(short_cycle, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    base = ["run", str(short_cycle), "--model", "halfcar", "--quiet"]
    assert main(base) == 0 and main([*base, "--toe", "0.25", "--camber", "-0.5"]) == 0
    folders = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert len(folders) == 2 and any("_toe0.25_camber-0.5-" in f for f in folders)
    toes = sorted(json.loads((tmp_path / "runs" / f / "summary.json").read_text())[
        "toe_front_deg"] for f in folders)
    assert toes == [0.0, 0.25]


@pytest.mark.parametrize("argv", [
    ["tyre", "map", "--model", "j2452"],
    ["kinematics", "--travel-mm", "10"],
])
def test_other_commands_refuse_a_differing_result(argv, tmp_path, capsys):
    out = tmp_path / "o"
    assert main([*argv, "--out", str(out)]) == 0
    before = result_files(out)
    other = ["tyre", "map", "--model", "constant"] if argv[0] == "tyre" else \
        ["kinematics", "--travel-mm", "12"]
    assert main([*other, "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert result_files(out) == before
    assert main([*other, "--out", str(out), "--force"]) == 0
    assert result_files(out) != before


def test_a_result_without_a_record_or_of_another_command_is_kept(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    ident = loc.identity("kinematics", ["kinematics"], {})
    with pytest.raises(Exception, match="inputs are not recorded"):
        loc.claim(out, ident, ("summary.json",), force=False)
    assert loc.claim(out, ident, ("summary.json",), force=True) is None
    (out / "inputs.json").write_text(json.dumps({"command": "kc", "inputs": {}}))
    with pytest.raises(Exception, match="of mjroll kc"):
        loc.claim(out, ident, ("summary.json",), force=False)
    # unrelated files only: the folder takes the result beside them
    other = tmp_path / "p"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert loc.claim(other, ident, ("summary.json",), force=False) is None


def test_a_sweep_says_when_its_tables_change_grid(short_cycle, tmp_path, capsys):
    out = tmp_path / "sw"
    base = ["sweep", "--cycles", str(short_cycle), "--model", "halfcar", "--workers", "1",
            "--out", str(out), "--no-figures"]
    assert main([*base, "--toe", "0"]) == 0
    assert "another grid" not in capsys.readouterr().err
    assert main([*base, "--toe", "0,0.5"]) == 0
    err = capsys.readouterr().err
    assert "another grid (1 run)" in err and "2 runs" in err
    assert len(list((out / "runs").glob("*/run.json"))) == 2


def test_the_folders_the_readme_and_help_name_are_the_ones_made():
    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    named = set(re.findall(r"runs/ftp75_halfcar_toe0\.25_camber-0\.5-[0-9a-f]{8}", readme))
    assert named == {str(run_dir("ftp75", "--model", "halfcar", "--toe", "0.25",
                                 "--camber", "-0.5"))}
    run = build_parser()._subparsers._group_actions[0].choices["run"]
    assert str(run_dir("ftp75", "--model", "halfcar", "--toe", "0.25")) in " ".join(
        run.description.split())
