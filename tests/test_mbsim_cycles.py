"""The multibody SUV on the opening segment of every regulated cycle: tracking, energy and
loop-closure bounds (whole cycles are run by benchmarks/bench_multibody.py)."""

import pytest

from mjroll.cycles import Cycle, load_cycle
from mjroll.run import run_cycle


@pytest.mark.parametrize("name,t_end", [("nedc", 60.0), ("hwfet", 45.0), ("wltc", 60.0),
                                        ("us06", 40.0)])
def test_segment_bounds(name, t_end):
    full = load_cycle(name)
    keep = full.time_s <= t_end
    cyc = Cycle(f"{name}-{t_end:g}s", full.time_s[keep], full.speed_mps[keep])
    s = run_cycle(cyc, "multibody", options={"settle_s": 0.5}).summary
    assert s["speed_error_max_kmh"] <= 0.5
    assert s["speed_error_rms_kmh"] <= 0.1
    assert s["energy_balance_residual_rel"] <= 0.005
    assert s["loop_closure_max_m"] <= 1e-3
    assert s["rolling_loss_J"] > 0.0
