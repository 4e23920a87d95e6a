"""The EBM fast path (table) against the full marching solver over the operating range."""

import math
import os
from pathlib import Path

import numpy as np
import pytest

from mjroll.errors import InputError
from mjroll.tyre import fast as fastmod
from mjroll.tyre.ebm import EBMModel

DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    # a fresh table (not the user's disk cache), built by this code
    mp = pytest.MonkeyPatch()
    mp.setenv("MJROLL_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
    fastmod._CACHE.clear()
    m = EBMModel()
    m.table()
    yield m
    mp.undo()


def operating_points(n=400, seed=7):
    rng = np.random.default_rng(seed)
    fz = rng.uniform(1000.0, 10000.0, n)
    v = rng.uniform(0.0, 140 / 3.6, n)
    v[:20] = rng.uniform(0.0, 1.0, 20)              # the standstill ramp too
    v[20] = 0.0
    a = rng.uniform(-2.0, 2.0, n) * DEG
    g = rng.uniform(-3.0, 3.0, n) * DEG
    # the corners of the box
    cf, cv, ca, cg = np.meshgrid([1000.0, 10000.0], [1 / 3.6, 140 / 3.6], [-2 * DEG, 2 * DEG],
                                 [-3 * DEG, 3 * DEG], indexing="ij")
    return (np.concatenate([fz, cf.ravel()]), np.concatenate([v, cv.ravel()]),
            np.concatenate([a, ca.ravel()]), np.concatenate([g, cg.ravel()]))


def test_fast_agrees_with_full_model(model):
    fz, v, a, g = operating_points()
    full = model.evaluate(fz, v, a, g)
    tab = model.evaluate_fast(fz, v, a, g)
    np.testing.assert_allclose(tab.loss_power_W, full.loss_power_W, rtol=0.005, atol=1e-9)
    assert np.all(tab.loss_power_W[v == 0] == 0.0)
    np.testing.assert_allclose(tab.rolling_resistance_N, full.rolling_resistance_N,
                               rtol=0.005, atol=1e-9)
    np.testing.assert_allclose(tab.lateral_force_N, full.lateral_force_N, rtol=0.01, atol=5.0)
    np.testing.assert_allclose(tab.aligning_moment_Nm, full.aligning_moment_Nm,
                               rtol=0.02, atol=1.0)
    f = model.fast()
    out = np.array([f(*x) for x in zip(fz.tolist(), v.tolist(), a.tolist(), g.tolist())])
    np.testing.assert_allclose(out[:, 0], tab.rolling_resistance_N, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(out[:, 1], tab.lateral_force_N, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(out[:, 2], tab.aligning_moment_Nm, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(out[:, 3], tab.loss_power_W, rtol=1e-9, atol=1e-9)


def test_fast_edges(model):
    f = model.fast()
    assert f(0.0, 10.0, 0.01, 0.0) == (0.0, 0.0, 0.0, 0.0)
    assert f(-3.0, 10.0, 0.01, 0.0) == (0.0, 0.0, 0.0, 0.0)
    frr, _, _, loss = f(5000.0, 0.0, 0.01, 0.0)
    assert loss == 0.0 and frr == 0.0
    with pytest.raises(InputError):
        f(math.nan, 10.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        f(5000.0, 10.0, math.nan, 0.0)
    # reverse rolling: same loss, rolling resistance still >= 0
    assert f(5000.0, -10.0, 0.0, 0.0)[3] == pytest.approx(f(5000.0, 10.0, 0.0, 0.0)[3])


def test_table_breakdown_contact_and_disk_cache(model):
    fz, v, a, g = operating_points(60, seed=11)
    full = model.evaluate(fz, v, a, g)
    tab = model.evaluate_fast(fz, v, a, g)
    np.testing.assert_allclose(sum(tab.loss_breakdown_W.values()), tab.loss_power_W, rtol=1e-12)
    fb = full.loss_breakdown_W
    on = v > 1.0
    np.testing.assert_allclose(tab.loss_breakdown_W["hysteresis"][on], fb["hysteresis"][on],
                               rtol=0.005)
    np.testing.assert_allclose(tab.contact_half_length_m, full.contact_half_length_m, rtol=0.01)
    # the fixture's build wrote the table to its cache dir; a new build reads it back
    files = list(Path(os.environ["MJROLL_CACHE_DIR"]).glob("ebm_table_*.npz"))
    assert len(files) == 1
    fastmod._CACHE.clear()
    again = fastmod.EBMTable.build(model).evaluate(fz, v, a, g)
    np.testing.assert_array_equal(again.loss_power_W, tab.loss_power_W)


def test_outside_the_table_float_and_vector_paths_agree(model):
    """Beyond the table (slip > 4 deg, camber > 6 deg, load > 15 kN) both paths clamp slip
    and camber and extrapolate load the same way."""
    f = model.fast()
    pts = [(20000.0, 30.0, 5 * DEG, 7 * DEG), (3000.0, 10.0, -6 * DEG, -8 * DEG),
           (16000.0, 0.3, 3.9 * DEG, 5.9 * DEG)]
    for p in pts:
        r = model.evaluate_fast(*p)
        out = f(*p)
        assert out[1] == pytest.approx(float(r.lateral_force_N), rel=1e-9)
        assert out[3] == pytest.approx(float(r.loss_power_W), rel=1e-9)
    # clamped: 5 deg gives the 4 deg forces (V_x = V cos(alpha) still uses the true slip)
    assert f(5000.0, 20.0, 5 * DEG, 0.0)[1:3] == pytest.approx(f(5000.0, 20.0, 4 * DEG, 0.0)[1:3])
