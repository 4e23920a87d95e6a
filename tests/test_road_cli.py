"""`mjroll road show` / `mjroll road profile`: output, JSON, plots, one-line errors (exit 2)."""

import json

import pytest

from mjroll.cli import main
from mjroll.road.crg import read_crg
from mjroll.road.roughness import read_profiles_csv


def _status(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def test_show_rural_json(capsys):
    assert main(["road", "show", "rural", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["route"]["length_m"] == pytest.approx(5000.0)
    assert out["route"]["min_radius_m"] == pytest.approx(120.0, rel=1e-6)
    assert out["route"]["max_grade_pct"] == pytest.approx(5.0)
    assert out["grip"]["ok"] and out["grip"]["max_mu_required"] < 0.4
    # the driver slows to sqrt(a_lat R) on the 120 m curve
    assert out["speed_trace"]["max_speed_kmh"] == pytest.approx(100.0)


def test_show_with_roughness_reports_iri_and_class(capsys, tmp_path):
    png = tmp_path / "r.png"
    assert main(["road", "show", "rural", "--roughness", "C", "--seed", "3",
                 "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert "ISO 8608 class C" in text and "IRI" in text and "min radius        120.0 m" in text
    assert png.stat().st_size > 20_000


def test_show_grip_failure_is_one_line_exit_2(capsys, tmp_path):
    # 130 km/h held over the rural road: 36 m/s on the 120 m curve needs 10.9 m/s^2
    c = tmp_path / "fast.csv"
    c.write_text("time_s,speed_kmh\n0,0\n30,130\n145,130\n160,0\n")
    rc = _status(["road", "show", "rural", "--cycle", str(c)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert "rural_road.csv: line 19, s = 23" in err and "radius 120 m" in err
    assert "the tyres hold 0.90" in err and "130.0 km/h" in err


@pytest.mark.parametrize("argv,what", [
    (["road", "show", "nowhere.csv"], "cannot read route file"),
    (["road", "show", "rural", "--cycle", "nedc"], "covers 11013 m, the route only 5000 m"),
    (["road", "show", "rural", "--roughness", "Q"], "unknown ISO 8608 class"),
    (["road", "show", "rural", "--roughness", "C", "--surface", "x.csv"], "not both"),
    (["road", "show", "mystery"], "unknown route 'mystery'"),
    (["road", "profile", "--class", "C", "--length-m", "10", "--out", "x.txt"], ".csv or .crg"),
])
def test_bad_input_exit_2(capsys, argv, what):
    assert _status(argv) == 2
    err = capsys.readouterr().err
    assert what in err and len(err.strip().splitlines()) == 1


def test_show_short_surface_is_refused(capsys, tmp_path):
    f = tmp_path / "p.csv"
    assert main(["road", "profile", "--class", "B", "--length-m", "100", "--out", str(f)]) == 0
    capsys.readouterr()
    assert _status(["road", "show", "rural", "--surface", str(f)]) == 2
    assert "covers 0.0-100.0 m, the route 0-5000.0 m" in capsys.readouterr().err


@pytest.mark.parametrize("suffix", [".csv", ".crg"])
def test_profile_writes_file(capsys, tmp_path, suffix):
    f = tmp_path / f"c{suffix}"
    assert main(["road", "profile", "--class", "C", "--length-m", "300", "--seed", "2",
                 "--out", str(f), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    p = read_crg(f) if suffix == ".crg" else read_profiles_csv(f)
    z = p.z_m
    assert z.shape == (6001, 2)
    for t in out["tracks"]:
        assert 5.0 < t["iri_m_per_km"] < 12.0


def test_show_gpx_and_crg_examples(capsys):
    assert main(["road", "show", "gps-drive", "--json"]) == 0
    g = json.loads(capsys.readouterr().out)
    assert g["speed_trace"]["duration_s"] > 60 and g["route"]["length_m"] == pytest.approx(
        2000.0, abs=10.0)
    assert main(["road", "show", "crg-sample", "--json"]) == 0
    c = json.loads(capsys.readouterr().out)
    assert c["route"]["length_m"] == pytest.approx(22.0) and "speed_trace" not in c
    assert [t["track"] for t in c["surface"]["tracks"]] == ["right", "left"]


def test_every_example_with_a_speed_trace_can_drive_the_multibody_car():
    """A user's first try is an example with the default model: its trace is one the SUV can
    follow on the example's own grades, banks and curves (mjroll.feasibility on the road),
    and the GPS example's starts at rest, as its logger did (parked before it drove)."""
    from mjroll import feasibility
    from mjroll.road import EXAMPLES, load_route
    from mjroll.road.route import MU_DRY, route_cycle
    from mjroll.vehicle import default_vehicle

    for name in EXAMPLES:
        route = load_route(name)
        if route.speed_mps is None and route.speed_limit_mps is None:
            continue
        cyc = route_cycle(route)
        assert cyc.speed_mps[0] == 0.0, name
        f = feasibility.check_trace(cyc, default_vehicle(), mu=MU_DRY, road=route)
        assert f.ok, (name, f.first())
