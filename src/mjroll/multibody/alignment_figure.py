"""The paper's Fig. 3: dynamic toe and camber per wheel over an exemplary cycle.

Davari et al. (2017) show, from an ADAMS model of the same layout, how toe and camber move
during "an exemplary driving cycle that is extracted from the NEDC by considering the Extra
Urban driving cycle and the first part of the Urban driving cycle": (a) the speed, (b) the
camber, (c) the toe of each wheel. :func:`exemplary_cycle` builds that cycle (EUDC, then
the first ECE-15); :func:`mjroll.figures.fig03_dynamic_alignment` draws the three panels
from any multibody run (``mjroll run --model multibody --plot`` writes it).
"""

from __future__ import annotations

import numpy as np


def exemplary_cycle():
    """EUDC (NEDC 780-1180 s) followed by the first ECE-15 (NEDC 0-195 s), 1 Hz, as a
    :class:`mjroll.cycles.Cycle` named ``eudc+ece15``."""
    from mjroll.cycles import Cycle, load_cycle

    nedc = load_cycle("nedc")
    eudc = nedc.phase("EUDC")
    ece = nedc.phase("ECE-15 #1")
    t, v = nedc.time_s, nedc.speed_mps
    a = (t >= eudc.start_s) & (t <= eudc.end_s)
    b = (t >= ece.start_s) & (t <= ece.end_s)
    t_a = t[a] - eudc.start_s
    t_b = t[b] - ece.start_s + t_a[-1] + 1.0
    return Cycle("eudc+ece15", np.concatenate([t_a, t_b]), np.concatenate([v[a], v[b]]),
                 source="NEDC EUDC followed by the first ECE-15 (Davari et al. 2017, Fig. 3)")

