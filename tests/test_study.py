"""``mjroll study routes`` on the first 400 m of the rural road (7 short multibody runs)."""

import json

import numpy as np
import pandas as pd
import pytest

from mjroll.cli import main
from mjroll.study import ROUGHNESS_CLASSES, roughness_fit


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "o"
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["study", "routes", "--length-m", "400", "--out", str(out), "--json",
                   "--quiet"])
    assert rc == 0
    return json.loads(buf.getvalue()), out


def test_straight_route_gives_the_flat_road(study):
    """The route machinery on the flat road's geometry (road under every wheel, path
    follower, Newton solver) must give the flat road's figures."""
    cases = study[0]["cases"]
    for k in ("rolling_loss_kJ", "drive_work_kJ", "brakes_kJ", "aero_kJ"):
        assert cases["straight"][k] == pytest.approx(cases["flat"][k], rel=2e-4), k


def test_roughness_feeds_the_dampers_and_the_drive_work(study):
    res = study[0]
    cases = res["cases"]
    iri = [cases[f"iso {c}"]["iri_m_per_km"] for c in ROUGHNESS_CLASSES]
    damp = [cases[f"iso {c}"]["suspension_damping_kJ"] for c in ROUGHNESS_CLASSES]
    work = [cases[f"iso {c}"]["drive_work_kJ"] for c in ROUGHNESS_CLASSES]
    # ISO 8608: each class has 4 times the PSD, so twice the amplitude and the IRI
    assert np.all(np.diff(iri) > 0) and iri[1] / iri[0] == pytest.approx(2.0, rel=0.25)
    assert np.all(np.diff(damp) > 0) and damp[0] > cases["straight"]["suspension_damping_kJ"]
    assert np.all(np.diff(work) > 0) and work[0] > cases["straight"]["drive_work_kJ"]
    # the dissipated power goes with the profile's variance: class C (4 times B's PSD)
    # feeds the dampers about 4 times what class B does
    assert damp[2] / damp[1] == pytest.approx(4.0, rel=0.3)
    for q in cases.values():
        assert abs(q["energy_residual_rel"]) < 5e-4


def test_roughness_fit_is_the_least_squares_through_zero(study):
    r = study[0]["roughness"]
    iri = np.array([c["iri_m_per_km"] for c in r["classes"].values()])
    dw = np.array([c["drive_work_change_pct"] for c in r["classes"].values()])
    a, *_ = np.linalg.lstsq((iri ** 2)[:, None], dw, rcond=None)
    assert r["fit_pct_per_iri2"] == pytest.approx(float(a[0]), rel=1e-12)
    assert roughness_fit(iri, dw) == pytest.approx(float(a[0]), rel=1e-12)
    assert r["marginal_pct_per_iri"]["4"] == pytest.approx(8.0 * a[0], rel=1e-12)


def test_outputs_are_the_table_the_figure_and_the_summary(study):
    res, out = study
    frame = pd.read_csv(out / "routes.csv")
    assert list(frame["case"]) == list(res["cases"])
    assert frame["rolling_loss_kJ"].to_numpy() == pytest.approx(
        [q["rolling_loss_kJ"] for q in res["cases"].values()])
    assert json.loads((out / "summary.json").read_text()) == res
    assert (out / "routes.png").stat().st_size > 10_000


@pytest.mark.parametrize("argv,what", [
    (["--length-m", "50"], "--length-m"),
    (["--route", "no_such_route.csv"], "no_such_route.csv"),
])
def test_bad_input_exit_2_nothing_written(tmp_path, capsys, argv, what):
    try:
        rc = main(["study", "routes", *argv, "--out", str(tmp_path / "o"), "--quiet"])
    except SystemExit as e:
        rc = e.code
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and what in err, err
    assert not (tmp_path / "o" / "summary.json").exists()
