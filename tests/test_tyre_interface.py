"""Interface checks that every tyre model must pass."""

import math

import numpy as np
import pytest

from mjroll.errors import InputError
from mjroll.tyre import MODEL_NAMES, get_model


def test_constant_closed_form():
    m = get_model("constant", rrc=0.01)
    res = m.evaluate([5000.0, -10.0, 3000.0], [20.0, 20.0, 0.0])
    np.testing.assert_allclose(res.rolling_resistance_N, [50.0, 0.0, 30.0])
    np.testing.assert_allclose(res.loss_power_W, [1000.0, 0.0, 0.0])
    np.testing.assert_allclose(res.rrc, [0.01, 0.0, 0.01])
    assert m.fast()(5000.0, -20.0, 0.0, 0.0) == (50.0, 0.0, 0.0, 1000.0)
    assert m.fast()(-1.0, 20.0, 0.0, 0.0) == (0.0, 0.0, 0.0, 0.0)


def test_unknown_model_and_nan():
    with pytest.raises(InputError, match="unknown tyre model"):
        get_model("nope")
    m = get_model("constant")
    with pytest.raises(InputError, match="speed_mps"):
        m.evaluate(5000.0, math.nan)
    with pytest.raises(ValueError):
        m.fast()(5000.0, math.nan, 0.0, 0.0)


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_every_model_honours_the_interface(name):
    m = get_model(name)
    deg = math.pi / 180
    r = m.evaluate([5000.0, 0.0, -1.0, 5000.0], [20.0, 20.0, 20.0, 0.0], 0.5 * deg, 1.0 * deg)
    assert np.all(r.loss_power_W[1:] == 0.0)                   # lifted, lifted, standstill
    assert np.all(r.rolling_resistance_N[1:3] == 0.0) and np.all(r.lateral_force_N[1:3] == 0.0)
    assert r.loss_power_W[0] > 0 and r.rolling_resistance_N[0] > 0
    assert 0.005 < m.rrc_iso < 0.015
    p = m.evaluate(5000.0, 20.0, 0.5 * deg, 1.0 * deg)
    q = m.evaluate(5000.0, 20.0, -0.5 * deg, -1.0 * deg)
    assert float(q.lateral_force_N) == pytest.approx(-float(p.lateral_force_N), abs=1e-9)
    assert float(q.loss_power_W) == pytest.approx(float(p.loss_power_W), rel=1e-9)
    ref = m.evaluate_fast(5000.0, 20.0, 0.5 * deg, 1.0 * deg)
    out = m.fast()(5000.0, 20.0, 0.5 * deg, 1.0 * deg)
    assert out[0] == pytest.approx(float(ref.rolling_resistance_N), rel=1e-9)
    assert out[1] == pytest.approx(float(ref.lateral_force_N), rel=1e-9, abs=1e-9)
    assert out[3] == pytest.approx(float(ref.loss_power_W), rel=1e-9)
    assert isinstance(m.describe(), dict) and m.describe()["model"] == name
    with pytest.raises(ValueError):
        m.evaluate([5000.0, math.nan], 20.0)
