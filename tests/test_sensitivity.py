"""``mjroll study sensitivity``: the estimators against known answers, a half-car study against
an independent quadrature, a study's run against ``mjroll run``, the default table's sources,
bad input, the figures' layout.

Known answers: the Ishigami function's analytic Sobol' indices (Ishigami & Homma 1990;
Saltelli et al., Global Sensitivity Analysis: The Primer, 2008, sec. 4.9), a linear function's
elementary effects (exactly its slopes times the ranges, sigma zero). The half-car case: two
parameters (toe on both axles, the ambient of the cold start) on a short cycle; the
variance decomposition computed by Gauss-Legendre quadrature over the two parameters on the
real model, each node a run of :func:`mjroll.run.run_cycle` (the function ``mjroll run``
calls), independent of SALib, the design and the study's bookkeeping.
"""

from __future__ import annotations

import json
import math

import matplotlib
import numpy as np
import pytest

from mjroll import sensitivity as se
from mjroll.cli import main
from mjroll.errors import InputError

# the first 195 s of NEDC (one ECE-15 urban cycle): a cheap run that still warms the tyres
ECE15 = [(0, 0), (11, 0), (15, 15), (23, 15), (25, 10), (28, 0), (49, 0), (54, 15), (56, 15),
         (61, 32), (85, 32), (93, 10), (96, 0), (117, 0), (122, 15), (124, 15), (133, 35),
         (135, 35), (143, 50), (155, 50), (163, 35), (176, 35), (178, 35), (185, 10),
         (188, 0), (195, 0)]


@pytest.fixture(scope="module")
def ece15(tmp_path_factory):
    path = tmp_path_factory.mktemp("cyc") / "ece15.csv"
    path.write_text("time_s,speed_kmh\n" + "".join(f"{t},{v}\n" for t, v in ECE15))
    return path


def _params(*ranges):
    return [se.Parameter(f"x{i + 1}", lo, hi, "-", "test") for i, (lo, hi) in enumerate(ranges)]


# ---------------------------------------------------------------------------------------
# The estimators against closed forms
# ---------------------------------------------------------------------------------------

def ishigami(x, a=7.0, b=0.1):
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def ishigami_indices(a=7.0, b=0.1):
    """Analytic S1 and ST of the Ishigami function on [-pi, pi]^3."""
    pi4, pi8 = math.pi ** 4, math.pi ** 8
    v1 = 0.5 * (1.0 + b * pi4 / 5.0) ** 2
    v2 = a * a / 8.0
    v13 = b * b * pi8 * (1.0 / 18.0 - 1.0 / 50.0)
    v = v1 + v2 + v13
    return [v1 / v, v2 / v, 0.0], [(v1 + v13) / v, v2 / v, v13 / v]


def test_sobol_estimates_of_the_ishigami_function_match_the_analytic_indices():
    st = se.Study("sobol", "halfcar", _params(*[(-math.pi, math.pi)] * 3), samples=1024)
    x = se.design(st)
    assert x.shape == (1024 * 8, 3)
    rows, pairs = se.analyse(st, x, ishigami(x))
    s1, stot = ishigami_indices()
    assert (s1[0], stot[2]) == pytest.approx((0.3139, 0.2437), abs=1e-4)   # the Primer's
    for r, a1, at in zip(rows, s1, stot):
        assert abs(r["S1"] - a1) < 0.03 and abs(r["ST"] - at) < 0.03, (r, a1, at)
        assert abs(r["S1"] - a1) < 3 * r["S1_conf"] + 1e-3
        assert abs(r["ST"] - at) < 3 * r["ST_conf"] + 1e-3
    s13 = next(p for p in pairs if p["parameters"] == ["x1", "x3"])
    assert abs(s13["S2"] - (stot[0] - s1[0])) < 0.06


def test_morris_effects_of_a_linear_function_are_its_slopes_over_the_ranges():
    slopes = np.array([3.0, -0.5, 0.0])
    st = se.Study("morris", "halfcar", _params((0.0, 2.0), (10.0, 30.0), (-1.0, 1.0)),
                  samples=6)
    x = se.design(st)
    assert x.shape == (6 * 4, 3)
    rows, _ = se.analyse(st, x, x @ slopes)
    ranges = np.array([2.0, 20.0, 2.0])
    for r, c, span in zip(rows, slopes, ranges):
        assert r["mu_star"] == pytest.approx(abs(c) * span, rel=1e-9, abs=1e-12)
        assert r["mu"] == pytest.approx(c * span, rel=1e-9, abs=1e-12)
        assert r["sigma"] == pytest.approx(0.0, abs=1e-9)
    assert se.strongest("morris", rows) == ["x2", "x1"]


def test_a_larger_sobol_design_extends_the_smaller_one():
    st = se.Study("sobol", "halfcar", _params((0, 1), (0, 1)), samples=16)
    big = se.Study("sobol", "halfcar", _params((0, 1), (0, 1)), samples=64)
    a, b = se.design(st), se.design(big)
    np.testing.assert_array_equal(a, b[:a.shape[0]])
    # rows of a two-parameter design repeat (AB_2 = BA_1): the study runs each once
    assert len({tuple(r) for r in a}) == 4 * 16


def test_the_rrc_is_drawn_on_the_labels_grid():
    p = se.PARAMETERS["tyre.params.rrc_iso_target"]
    st = se.Study("morris", "halfcar", [p], samples=4)
    x = se.design(st)[:, 0]
    assert set(np.round(x * 1e4, 9)) <= {65.0, 78.0, 91.0, 104.0}
    st = se.Study("sobol", "halfcar", [p], samples=64)
    x = se.design(st)[:, 0] * 1e4
    np.testing.assert_allclose(x, np.round(x), atol=1e-9)
    assert x.min() >= 65 and x.max() <= 104


# ---------------------------------------------------------------------------------------
# A half-car study against quadrature
# ---------------------------------------------------------------------------------------

def _gauss(n, lo, hi):
    x, w = np.polynomial.legendre.leggauss(n)
    return lo + (hi - lo) * (x + 1.0) / 2.0, w / 2.0


def _decomposition(f, w1, w2):
    """First-order and total Sobol' indices of a function of two independent uniforms from
    its values f[i, j] at tensor Gauss-Legendre nodes (weights w1, w2 summing to 1)."""
    w = np.outer(w1, w2)
    mean = float(np.sum(w * f))
    var = float(np.sum(w * (f - mean) ** 2))
    v1 = float(np.sum(w1 * (f @ w2 - mean) ** 2))
    v2 = float(np.sum(w2 * (w1 @ f - mean) ** 2))
    return (v1 / var, v2 / var), (1.0 - v2 / var, 1.0 - v1 / var)


def test_halfcar_sobol_study_agrees_with_gauss_legendre_quadrature(ece15, tmp_path):
    from mjroll.run import run_cycle
    from mjroll.vehicle import Alignment

    toe, amb = se.parse_vary("toe_deg=0:0.5"), se.parse_vary("ambient_c=-7:30")
    study = se.Study("sobol", "halfcar", [toe, amb], samples=64, cycle=str(ece15))
    result = se.run_study(study, tmp_path / "study", workers=1)
    assert result.runs["distinct"] == 4 * 64 + 2 * 64    # rows, and the zero-toe partners

    n = 6          # converged: n = 4 agrees with 12 to 1e-5 in every index
    xt, wt = _gauss(n, 0.0, 0.5)
    xa, wa = _gauss(n, -7.0, 30.0)

    def loss(t, a):
        return run_cycle(ece15, "halfcar", alignment=Alignment.from_deg(t, t),
                         thermal={"mode": "cold", "ambient_c": a}).summary["rolling_loss_J"]

    f0 = np.array([loss(0.0, a) for a in xa])
    f = np.array([[loss(t, a) for a in xa] for t in xt])
    cases = {"rolling_loss_J": f, "toe_effect_rel": f / f0[None, :] - 1.0}
    for name, values in cases.items():
        (s1t, s1a), (stt, sta) = _decomposition(values, wt, wa)
        rows = {r["parameter"]: r for r in result.indices[name]}
        for pname, s1, stot in (("toe_deg", s1t, stt), ("ambient_c", s1a, sta)):
            r = rows[pname]
            # N = 64: within 0.012 of the quadrature (0.03 asked), inside 2 intervals
            assert abs(r["S1"] - s1) < min(2.0 * r["S1_conf"], 0.03), (name, pname, r, s1)
            assert abs(r["ST"] - stot) < min(2.0 * r["ST_conf"], 0.03), (name, pname, r, stot)
    # the toe effect is the toe's; the loss of a cold start, the ambient's
    assert se.strongest("sobol", result.indices["toe_effect_rel"])[0] == "toe_deg"
    assert se.strongest("sobol", result.indices["rolling_loss_J"])[0] == "ambient_c"
    # the band over the A and B rows against the quadrature's range of the loss
    band = result.outputs["rolling_loss_J"]
    assert f.min() * 0.98 < band["p5"] < band["p50"] < band["p95"] < f.max() * 1.02


# ---------------------------------------------------------------------------------------
# A study's run is mjroll run's
# ---------------------------------------------------------------------------------------

def test_a_study_run_equals_mjroll_run_with_the_same_values(ece15, tmp_path, capsys):
    from mjroll.vehicle import default_vehicle

    params = [se.parse_vary(v) for v in ("toe_front_deg=0.1:0.3", "ambient_c=0:20",
                                         "set_pressure_kPa=170:200", "body.mass_kg=1950:2200",
                                         "tyre.thermal.convection_factor=0.8:1.2")]
    study = se.Study("sobol", "halfcar", params, samples=8, cycle=str(ece15),
                     alignment_deg={"toe_front_deg": 0.0, "toe_rear_deg": 0.05,
                                    "camber_front_deg": -0.5, "camber_rear_deg": 0.0})
    pl = se.plan(study)
    spec = next(s for s in pl.specs if s.key == pl.keys[0])
    values = dict(spec.values)
    ours = se.run_sample(spec).summary

    vehicle = tmp_path / "sample.toml"
    vehicle.write_text(default_vehicle().to_toml().replace(
        "mass_kg = 1936.0", f"mass_kg = {values['body.mass_kg']!r}")
        + f"\n[tyre.thermal]\nconvection_factor = {values['tyre.thermal.convection_factor']!r}\n")
    status = main(["run", str(ece15), "--model", "halfcar", "--toe-front",
                   repr(values["toe_front_deg"]), "--toe-rear", "0.05", "--camber-front",
                   "-0.5", "--ambient-c", repr(values["ambient_c"]), "--set-pressure-kpa",
                   repr(values["set_pressure_kPa"]), "--vehicle", str(vehicle), "--json",
                   "--out", str(tmp_path / "run")])
    assert status == 0
    theirs = json.loads(capsys.readouterr().out)
    for key in ("rolling_loss_J", "rolling_loss_conventional_J", "rolling_loss_cold_J",
                "rolling_loss_warm_J", "rolling_loss_thermal_off_J", "cold_start_penalty_rel",
                "toe_front_deg", "ambient_degC"):
        assert ours[key] == pytest.approx(theirs[key], rel=1e-13, abs=1e-13), key


# ---------------------------------------------------------------------------------------
# The default table, the command line
# ---------------------------------------------------------------------------------------

def test_list_shows_every_parameter_with_a_range_and_its_source(capsys):
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "sensitivity.md").read_text()
    for args in (["--model", "halfcar"], ["--model", "multibody", "--route", "rural"]):
        assert main(["study", "sensitivity", "--list", "--json", *args]) == 0
        table = json.loads(capsys.readouterr().out)
        assert table and {"name", "low", "high", "unit", "distribution", "source"} <= set(table[0])
        for p in table:
            assert p["low"] < p["high"] and p["distribution"] == "uniform"
            assert len(p["source"]) > 40, p
            # the docs page lists the same range
            row = next(line for line in page.splitlines() if line.startswith(f"| `{p['name']}`"))
            cells = [c.strip() for c in row.split("|")]
            assert float(cells[2]) == pytest.approx(p["low"], abs=5e-4 * abs(p["high"]))
            assert float(cells[3]) == pytest.approx(p["high"], rel=1e-3)
    names = {p["name"] for p in table}
    assert "suspension.bushings.rear.LCA_B.axial_N_per_m" in names and "iri_m_per_km" in names
    assert "body.mass_kg" not in names          # the MJCF is built for one mass


@pytest.mark.parametrize("args, source", [
    (["--vary", "toe=0:1"], "--vary"),
    (["--vary", "toe_deg=0.5:0"], "--vary"),
    (["--vary", "toe_deg=0:9"], "--vary"),
    (["--vary", "body.mass_kg=1000:90000"], "--vary"),
    (["--vary", "body.cg_height_m=0.5:2"], "--vary"),          # the CG above the track
    (["--vary", "ambient_c=-7:30", "--ambient-c", "20"], "--ambient-c"),
    (["--vary", "ambient_c=-7:30", "--thermal", "off"], "--vary"),
    (["--vary", "toe_deg=0:0.5", "--toe", "0.1"], "--toe"),
    (["--samples", "100"], "--samples"),
    (["--model", "multibody", "--vary", "body.mass_kg=1900:2000"], "--vary"),
    (["--vary", "iri_m_per_km=1:2"], "--vary"),
])
def test_bad_input_is_one_line_naming_the_option_and_leaves_nothing(args, source, tmp_path,
                                                                    capsys, ece15):
    out = tmp_path / "study"
    status = main(["study", "sensitivity", "--cycle", str(ece15), "--out", str(out), *args])
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and source in lines[0], captured.err
    assert not out.exists()


def test_vehicle_file_thermal_keys_are_checked(tmp_path):
    from mjroll.vehicle import default_vehicle, load_vehicle

    base = default_vehicle().to_toml()
    for text, key in (("[tyre.thermal]\nh0 = 10\n", "tyre.thermal.h0"),
                      ("[tyre.thermal]\ntyre_mass_kg = 80.0\n", "tyre.thermal.tyre_mass_kg")):
        path = tmp_path / "v.toml"
        path.write_text(base + "\n" + text)
        with pytest.raises(InputError, match=key.replace(".", r"\.")):
            load_vehicle(path)
    path.write_text(base + "\n[tyre.thermal]\nconvection_factor = 1.1\n")
    veh = load_vehicle(path)
    assert veh.tyre.thermal_params().convection_factor == 1.1
    assert veh.tyre.thermal_params() is load_vehicle(path).tyre.thermal_params()
    again = tmp_path / "again.toml"
    again.write_text(veh.to_toml())
    assert load_vehicle(again).tyre.thermal == veh.tyre.thermal


def test_a_surface_scaled_to_an_iri_has_that_iri():
    from mjroll.road import prepare_route
    from mjroll.road.iri import surface_report

    rt = prepare_route("iso-c", roughness="B", iri_m_per_km=1.7)
    iri = [r["iri_m_per_km"] for r in surface_report(rt.surface)]
    assert np.mean(iri) == pytest.approx(1.7, rel=1e-9)
    with pytest.raises(InputError, match="--iri"):
        prepare_route("iso-c", iri_m_per_km=1.7)         # nothing to scale


def test_the_halfcar_mirrors_a_wheel_pair_bit_for_bit(ece15):
    from mjroll.run import make_tyre, run_cycle
    from mjroll.vehicle import Alignment, default_vehicle

    _, tyre = make_tyre(default_vehicle())
    al = Alignment.from_deg(0.3, 0.1, -1.0, 0.5)
    try:
        tyre.mirror_symmetric_fast = False
        plain = run_cycle(ece15, "halfcar", alignment=al).timeseries
    finally:
        del tyre.mirror_symmetric_fast           # back to the class's True
    mirrored = run_cycle(ece15, "halfcar", alignment=al).timeseries
    for col in plain.columns:
        np.testing.assert_array_equal(plain[col].to_numpy(), mirrored[col].to_numpy(), col)


# ---------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("method", ["sobol", "morris"])
def test_figures_keep_their_text_inside_and_apart(method):
    """mjroll.figure_layout's check: no text or legend cut off or covering another, or the
    data."""
    import pandas as pd

    matplotlib.use("Agg")
    params = [se.PARAMETERS[n] for n in ("toe_front_deg", "ambient_c",
                                         "tyre.thermal.convection_factor",
                                         "tyre.params.rrc_iso_target")]
    st = se.Study(method, "halfcar", params, samples=16 if method == "sobol" else 4,
                  cycle="nedc")
    x = se.design(st)
    y = {"rolling_loss_J": 1e6 * (2.0 + x[:, 1] / 30 + 50 * x[:, 3]),
         "toe_effect_rel": 0.1 * x[:, 0] ** 2 + 1e-3 * x[:, 2]}
    frame = pd.DataFrame({**{n: x[:, j] for j, n in enumerate(st.names)}, **y})
    pl = se.Plan(st, x, [str(i) for i in range(len(x))], [None] * len(x), [])
    result = se.assemble(pl, {str(i): {"rolling_loss_J": y["rolling_loss_J"][i]}
                              for i in range(len(x))}, {})
    result.samples = frame
    result.outputs["toe_effect_rel"] = dict(result.outputs["rolling_loss_J"])
    result.indices["toe_effect_rel"] = se.analyse(st, x, y["toe_effect_rel"])[0]
    for k in ("p5", "p50", "p95"):
        result.outputs["toe_effect_rel"][k] = float(np.percentile(y["toe_effect_rel"], 50))
    from mjroll.figure_layout import check_figure

    check_figure(se.indices_figure(result), "indices")
    check_figure(se.outputs_figure(result), "outputs")
