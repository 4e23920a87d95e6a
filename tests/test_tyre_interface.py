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
