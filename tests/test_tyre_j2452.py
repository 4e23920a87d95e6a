"""SAE J2452 model: the law by hand, and its default fit to the ebm."""

import math

import numpy as np
import pytest

from mjroll.tyre import get_model
from mjroll.tyre.fit import fit_j2452


def test_j2452_by_hand():
    m = get_model("j2452", pressure_kPa=240.0, a=-0.4, b=0.9, A=0.1, B=1e-3, C=2e-6)
    fz, v = 5000.0, 25.0
    vk = v * 3.6
    frr = 240.0 ** -0.4 * fz ** 0.9 * (0.1 + 1e-3 * vk + 2e-6 * vk * vk) * math.tanh(v / 0.1)
    r = m.evaluate(fz, v, 0.01, 0.02)
    assert r.rolling_resistance_N == pytest.approx(frr, rel=1e-12)
    assert r.loss_power_W == pytest.approx(frr * v, rel=1e-12)
    assert m.fast()(fz, v, 0.0, 0.0)[0] == pytest.approx(frr, rel=1e-12)
    assert m.evaluate(0.0, v).rolling_resistance_N == 0.0


def test_j2452_defaults_are_the_ebm_fit():
    fit = fit_j2452()
    m = get_model("j2452")
    for key in ("b", "A", "B"):
        assert m.p[key] == pytest.approx(fit[key], rel=1e-4)
    ebm = get_model("ebm")
    v = np.array([30.0, 80.0, 130.0]) / 3.6
    np.testing.assert_allclose(m.evaluate(5043.0, v).rolling_resistance_N,
                               ebm.evaluate(5043.0, v).rolling_resistance_N, rtol=0.005)
