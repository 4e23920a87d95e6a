"""The general .tir reader and the MF6.1 / PAC2002 rolling-resistance model."""

import math

import numpy as np
import pytest

from mjroll.errors import InputError
from mjroll.tyre import get_model
from mjroll.tyre.tir import parse_tir, read_tir

MF61 = """$ test tyre written by the test
[MDI_HEADER]
FILE_TYPE = 'tir'   $ trailing comment
[MODEL]
PROPERTY_FILE_FORMAT = 'MF_61'
FITTYP = 61
LONGVL = 16.7 ! trailing bang comment
[DIMENSION]
UNLOADED_RADIUS = 0.35
[OPERATING_CONDITIONS]
INFLPRES = 250000
NOMPRES = 220000
[VERTICAL]
FNOMIN = 4000
[SCALING_COEFFICIENTS]
LMY = 1.1
[ROLLING_COEFFICIENTS]
QSY1 = 0.01
QSY2 = 0
QSY3 = 0.0008
QSY4 = 6.0D-5
QSY5 = 0.02
QSY6 = 0.01
QSY7 = 0.87
QSY8 = -0.4
[SHAPE]
{radial width}
 1.0 0.0
 1.1 0.4
"""


def write(tmp_path, text, name="t.tir"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_reader_sections_comments_rows(tmp_path):
    tir = read_tir(write(tmp_path, MF61))
    assert tir.string("FILE_TYPE") == "tir"
    assert tir.number("LONGVL") == 16.7
    assert tir.number("QSY4", "ROLLING_COEFFICIENTS") == 6.0e-5
    assert tir.rows["SHAPE"] == [[1.0, 0.0], [1.1, 0.4]]
    assert tir.find("qsy7").line == 24
    assert tir.number("QSY9", default=0.0) == 0.0


def test_mf61_equals_formula_by_hand(tmp_path):
    m = get_model("mf61", tir_path=write(tmp_path, MF61))
    fz, v, g = 5000.0, 25.0, 0.03
    r = m.evaluate(fz, v, 0.0, g)
    vr = v / 16.7
    my = -0.35 * 4000 * 1.1 * (0.01 + 0.0008 * vr + 6e-5 * vr ** 4 + (0.02 + 0.01 * fz / 4000)
                               * g * g) * (fz / 4000) ** 0.87 * (250000 / 220000) ** -0.4
    frr = -my / 0.35 * math.tanh(v / 0.1)
    assert r.rolling_resistance_N == pytest.approx(frr, rel=1e-12)
    assert r.loss_power_W == pytest.approx(frr * v, rel=1e-12)
    assert r.lateral_force_N == 0.0                    # no lateral coefficients in the file
    f = m.fast()
    assert f(fz, v, 0.0, g)[0] == pytest.approx(frr, rel=1e-12)
    assert m.evaluate(fz, 0.0).loss_power_W == 0.0
    assert m.evaluate(-1.0, 10.0).rolling_resistance_N == 0.0


def test_pac2002_form(tmp_path):
    text = MF61.replace("'MF_61'", "'PAC2002'").replace("FITTYP = 61", "FITTYP = 6")
    m = get_model("mf61", tir_path=write(tmp_path, text))
    fz, v = 6000.0, 30.0
    vr = v / 16.7
    frr = fz * 1.1 * (0.01 + 0.0008 * vr + 6e-5 * vr ** 4) * math.tanh(v / 0.1)
    assert m.evaluate(fz, v).rolling_resistance_N == pytest.approx(frr, rel=1e-12)


@pytest.mark.parametrize("text, match", [
    (MF61.replace("QSY1 = 0.01\n", ""),
     r"t\.tir, key QSY1: missing key \[ROLLING_COEFFICIENTS\] QSY1"),
    (MF61.replace("QSY7 = 0.87", "QSY7 = abc"), r"t\.tir, line 24, key QSY7: .*not a number"),
    (MF61.replace("QSY7 = 0.87", "QSY7 = 0.87 0.9"), r"line 24, key QSY7"),
    (MF61.replace("FNOMIN = 4000", "FNOMIN = -4000"), r"line 14, key FNOMIN: .*must be > 0"),
    (MF61.replace("[VERTICAL]", "[VERTICAL"), r"line 13: malformed section header"),
    (MF61.replace("QSY3 = 0.0008", "QSY3 = 0.0008\nQSY3 = 0.001"), r"line 21, key QSY3: duplicate"),
    (MF61.replace("FILE_TYPE = 'tir'", "FILE_TYPE = 'tir"), r"line 3, key FILE_TYPE: unterminated"),
    (MF61.replace(" 1.1 0.4", "this is junk"), r"line 29: cannot read"),
    (MF61.replace("FITTYP = 61", "FITTYP = 99").replace("'MF_61'", "'XX'"),
     r"line 6, key FITTYP: cannot tell"),
])
def test_malformed_files_name_file_line_key(tmp_path, text, match):
    with pytest.raises(InputError, match=match):
        get_model("mf61", tir_path=write(tmp_path, text))


def test_missing_file_and_not_a_tir(tmp_path):
    with pytest.raises(InputError, match="cannot read tyre property file"):
        read_tir(tmp_path / "nope.tir")
    with pytest.raises(InputError, match="no \\[SECTION\\]"):
        parse_tir("$ only a comment\n", "x.tir")


def test_shipped_tir_fits_the_ebm_at_static_loads():
    """The shipped file reproduces the ebm's free-rolling F_rr at the static loads (the fit)
    and its coefficients are typical for passenger tyres (reference note)."""
    mf = get_model("mf61")
    ebm = get_model("ebm")
    assert 0.85 <= mf.qsy[6] <= 0.95
    assert 0.006 <= mf.qsy[0] <= 0.01
    for fz in (5043.0, 4453.0):
        v = np.array([20.0, 50.0, 80.0, 120.0]) / 3.6
        np.testing.assert_allclose(mf.evaluate(fz, v).rolling_resistance_N,
                                   ebm.evaluate(fz, v).rolling_resistance_N, rtol=0.005)
    # lateral pure slip: cornering stiffness within 3 % of the ebm's at the front load
    a = 0.1 * math.pi / 180
    ky_mf = mf.evaluate(5043.0, 20.0, a).lateral_force_N
    ky_ebm = ebm.evaluate(5043.0, 20.0, a).lateral_force_N
    assert ky_mf == pytest.approx(ky_ebm, rel=0.03)
    assert mf.evaluate(5043.0, 20.0, a).aligning_moment_Nm < 0
    # MF sign conventions mapped: F_y odd in (alpha, gamma), camber thrust to the lean side
    r1 = mf.evaluate(5043.0, 20.0, a, 0.02)
    r2 = mf.evaluate(5043.0, 20.0, -a, -0.02)
    assert r2.lateral_force_N == pytest.approx(-r1.lateral_force_N, rel=1e-12)
    assert mf.evaluate(5043.0, 20.0, 0.0, 0.02).lateral_force_N > 0


def test_mf61_fast_path_equals_vectorised():
    m = get_model("mf61")
    f = m.fast()
    rng = np.random.default_rng(3)
    for fz, v, a, g in zip(rng.uniform(500, 12000, 50), rng.uniform(0, 40, 50),
                           rng.uniform(-0.1, 0.1, 50), rng.uniform(-0.06, 0.06, 50)):
        r = m.evaluate(fz, v, a, g)
        out = f(fz, v, a, g)
        assert out[0] == pytest.approx(float(r.rolling_resistance_N), rel=1e-10)
        assert out[1] == pytest.approx(float(r.lateral_force_N), rel=1e-10, abs=1e-9)
        assert out[2] == pytest.approx(float(r.aligning_moment_Nm), rel=1e-10, abs=1e-9)
        assert out[3] == pytest.approx(float(r.loss_power_W), rel=1e-10, abs=1e-9)


def test_mf61_lateral_force_by_hand(tmp_path):
    text = MF61 + """[LATERAL_COEFFICIENTS]
PCY1 = 1.3
PDY1 = 0.95
PEY1 = -0.5
PKY1 = -20.0
PKY2 = 2.0
PKY4 = 2.0
"""
    m = get_model("mf61", tir_path=write(tmp_path, text))
    fz0, fz, alpha = 4000.0, 4000.0, 0.03          # at Fz = Fz0 (dfz = 0); p != p0 but no PPY
    kya = -20.0 * fz0 * math.sin(2.0 * math.atan(fz / (2.0 * fz0)))
    c, d = 1.3, 0.95 * fz
    b = kya / (c * d)
    x = b * math.tan(-alpha)                       # MF slip angle = -alpha of mjroll
    e = -0.5
    fy = d * math.sin(c * math.atan(x - e * (x - math.atan(x))))
    r = m.evaluate(fz, 20.0, alpha, 0.0)
    assert fy > 0 and float(r.lateral_force_N) == pytest.approx(fy, rel=1e-12)
    assert float(r.loss_power_W) == pytest.approx(
        float(r.rolling_resistance_N) * 20.0 * math.cos(alpha) + fy * 20.0 * math.sin(alpha))
