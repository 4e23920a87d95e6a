"""Suspension hardpoints, part masses and vehicle constants of the multibody SUV: one place.

Every number the MJCF model is built from lives here; ``mjroll.multibody.build`` turns
them into ``mjcf/suv.xml`` and the tests read them to check the model.

Source of the geometry
----------------------
The paper (Davari et al. 2017) gives no hardpoints. The starting point is a published
production car with the same layout (McPherson strut front, double wishbone rear): the
BMW E90 (330i, 2006), SAE paper 2007-01-0818 as tabulated in Project Chrono's vehicle
models (``shared/reference/hardpoints.md``). Each corner is kept *relative to its wheel
centre* and moved to the SUV's wheel positions:

* x: the front wheel centre sits at ``+l_f`` and the rear at ``-l_r`` from the CG
  (wheelbase 2.774 m instead of the E90's 2.76 m);
* y: every point of a corner is shifted outwards by the same amount so that the track is
  1.60 m (E90: 1.500 m front, 1.499 m rear), i.e. the inner pivots move out with the
  wheel (a wider body, same linkage);
* z: the wheel centre is put at the SUV's static loaded radius (0.367 m unloaded tyre
  minus the static tyre deflection), the CG at ``h = 0.506 m`` above the road; the rest
  of the corner keeps its height relative to the wheel centre.

The linkage geometry (arm lengths, pivot axes, strut and steering axes) is therefore the
E90's, so bump steer and camber gain are those of a production car of the class; what
changes is where the corners sit. Springs and dampers are not the E90's: they are sized
in ``build.py`` through the motion ratio so that the wheel rate and wheel damping equal
the paper's Table 2.

Frame: ISO 8855, x forward, y left, z up, metres. The *chassis frame* has its origin at
the whole-vehicle CG in the design (static ride height) position; the road is the plane
``z = -CG_HEIGHT_M``. Left side given, right side mirrored ``y -> -y``.
"""

from __future__ import annotations

import numpy as np

CORNERS = ("FL", "FR", "RL", "RR")
FRONT_CORNERS = ("FL", "FR")
REAR_CORNERS = ("RL", "RR")

# --- whole vehicle (paper Table 2) -----------------------------------------------------------
GRAVITY_MPS2 = 9.81
MASS_KG = 1936.0
LF_M = 1.301  # CG to front axle
LR_M = 1.473  # CG to rear axle
WHEELBASE_M = LF_M + LR_M
CG_HEIGHT_M = 0.506
INERTIA_CG_KGM2 = (1500.0, 3477.0, 4400.0)  # Ixx, Iyy, Izz about the CG, unsprung included
TRACK_FRONT_M = 1.60  # chosen (paper gives none): typical for the class
TRACK_REAR_M = 1.60

# Target wheel rate and wheel damping per wheel at ride height (paper Table 2).
WHEEL_RATE_NPM = {"front": 16500.0, "rear": 28000.0}
WHEEL_DAMPING_NSPM = {"front": 4500.0, "rear": 3500.0}

# --- tyre 235/75 R15 ---------------------------------------------------------------------------
TYRE_UNLOADED_RADIUS_M = 0.367  # 0.1905 m rim + 0.75 * 0.235 m sidewall
TYRE_WIDTH_M = 0.235
# Radial (vertical) stiffness of the whole tyre: chosen, typical of a 235/75 R15 light-truck
# tyre at nominal pressure (200-300 kN/m). The paper's 1117 kN/m is a brush-model parameter,
# not a whole-tyre radial stiffness (see reference/vehicle.md).
TYRE_VERTICAL_STIFFNESS_NPM = 250e3
TYRE_VERTICAL_DAMPING_NSPM = 300.0  # chosen, small (a tyre's own damping)


def axle_of(corner: str) -> str:
    """``"front"`` for FL/FR, ``"rear"`` for RL/RR."""
    return "front" if corner[0] == "F" else "rear"


def side_sign(corner: str) -> float:
    """+1 for a left corner, -1 for a right corner (mirror factor on y)."""
    return 1.0 if corner[1] == "L" else -1.0


def static_wheel_load_N(corner: str) -> float:
    """Static vertical tyre load of one wheel from the mass distribution [N].

    ``F = m g l_r / (2 L)`` front and ``m g l_f / (2 L)`` rear (paper Table 2 values:
    5 043 N and 4 453 N).
    """
    arm = LR_M if axle_of(corner) == "front" else LF_M
    return MASS_KG * GRAVITY_MPS2 * arm / (2.0 * WHEELBASE_M)


def ride_height_wheel_centre_m(corner: str) -> float:
    """Height of the wheel centre above the road at static ride height [m]:
    unloaded radius minus the static tyre deflection ``F / k_t``."""
    return TYRE_UNLOADED_RADIUS_M - static_wheel_load_N(corner) / TYRE_VERTICAL_STIFFNESS_NPM


# --- E90 tables (left side, each relative to its own wheel centre at x = z = 0) ----------------
E90_FRONT = {
    "SPINDLE": (0.0, 0.750062, 0.0),
    "UPRIGHT_CM": (0.0, 0.650062, 0.0),
    "LCA_F": (0.27051, 0.34544, -0.05969),
    "LCA_B": (-0.04318, 0.37338, -0.12573),
    "LCA_U": (0.02794, 0.66294, -0.10414),
    "LCA_CM": (0.0708025, 0.511175, -0.098425),
    "SPRING_C": (-0.08382, 0.54102, 0.46863),
    "SPRING_U": (-0.00508, 0.61976, -0.00127),
    "SHOCK_C": (-0.08382, 0.54102, 0.46863),
    "SHOCK_U": (-0.00508, 0.61976, -0.00127),
    "TIEROD_C": (-0.2, 0.2, -0.05),
    "TIEROD_U": (-0.2, 0.574803759, -0.00127),
}
E90_REAR = {
    "SPINDLE": (0.0, 0.7493, 0.0),
    "UPRIGHT_CM": (0.0, 0.6493, 0.0),
    "UCA_F": (0.14986, 0.4572, 0.0635),
    "UCA_B": (-0.0508, 0.40132, 0.11684),
    "UCA_U": (0.01397, 0.65024, 0.08636),
    "UCA_CM": (0.037676667, 0.50292, 0.0889),
    "LCA_F": (0.22352, 0.41148, -0.07874),
    "LCA_B": (-0.1778, 0.25908, -0.12446),
    "LCA_U": (-0.01778, 0.64389, -0.127),
    "LCA_CM": (0.009313333, 0.43815, -0.110066667),
    "SHOCK_C": (-0.09906, 0.508, 0.36576),
    "SHOCK_A": (-0.08382, 0.56388, -0.127),
    "SPRING_C": (-0.12446, 0.44704, 0.09906),
    "SPRING_A": (-0.11176, 0.46736, -0.17526),
    "TIEROD_C": (-0.2235, 0.25781, -0.04064),
    "TIEROD_U": (-0.1524, 0.65786, -0.04572),
}

# Changes to the E90 points, in the E90 table's own coordinates (left side) [m]. The Chrono
# table's inner tie-rod and toe-link points are round placeholder numbers: with them the
# wheels steer 2 deg over 80 mm of bump (0.02 deg/mm), ten times what a production car of
# the class shows. Moving the inner point is how a chassis engineer tunes bump steer; the
# moves below were chosen by a grid search (1 cm steps) over the linkage of ``linkage.py``
# for the smallest toe change over +-60 mm: front 30 mm up (bump steer about zero near ride
# height, slight toe-in in rebound), rear 60 mm inboard and 20 mm up (slight toe-in in
# bump, the usual roll-understeer setting of a rear axle).
SUV_POINT_MOVES = {
    "front": {"TIEROD_C": (0.0, 0.0, 0.030)},
    "rear": {"TIEROD_C": (0.0, -0.060, 0.020)},
}

# Which body each hardpoint belongs to (the site is placed on that body). A point shared
# by two bodies (a ball joint) sits on the first body named; the joint or equality
# constraint ties the second body to it.
FRONT_POINT_BODY = {
    "SPINDLE": "upright", "UPRIGHT_CM": "upright",
    "LCA_F": "chassis", "LCA_B": "chassis", "LCA_U": "upright", "LCA_CM": "lca",
    "SPRING_C": "chassis", "SPRING_U": "upright", "SHOCK_C": "chassis", "SHOCK_U": "upright",
    "TIEROD_C": "rack", "TIEROD_U": "upright",
}
REAR_POINT_BODY = {
    "SPINDLE": "upright", "UPRIGHT_CM": "upright",
    "UCA_F": "chassis", "UCA_B": "chassis", "UCA_U": "upright", "UCA_CM": "uca",
    "LCA_F": "chassis", "LCA_B": "chassis", "LCA_U": "upright", "LCA_CM": "lca",
    "SHOCK_C": "chassis", "SHOCK_A": "lca", "SPRING_C": "chassis", "SPRING_A": "lca",
    "TIEROD_C": "chassis", "TIEROD_U": "upright",
}

# --- part masses [kg] (chosen for a midsize SUV; E90 values in hardpoints.md for scale) --------
# Wheel = tyre (~14 kg) + steel rim (~8 kg) + brake disc and rotating hub: 24 kg, spin inertia
# 1.2 kg m^2 (as in src/mjroll/data/suv.toml), transverse 0.7 kg m^2. Unsprung mass per
# corner (wheel + upright + about half of the arms and links) comes to about 43-45 kg.
WHEEL_MASS_KG = 24.0
WHEEL_INERTIA_KGM2 = (0.7, 1.2, 0.7)  # about the wheel's own x, y (spin), z axes
PART_MASS_KG = {
    "front": {"upright": 15.0, "strut": 4.0, "lca": 4.5, "tierod": 1.2},
    "rear": {"upright": 15.0, "uca": 3.5, "lca": 8.0, "tierod": 1.2},
}
RACK_MASS_KG = 4.0


def corner_hardpoints(corner: str) -> dict[str, np.ndarray]:
    """Hardpoints of one corner in the chassis frame [m] (see the module docstring)."""
    if corner not in CORNERS:
        raise ValueError(f"unknown corner {corner!r}; expected one of {CORNERS}")
    front = axle_of(corner) == "front"
    table = E90_FRONT if front else E90_REAR
    x0 = LF_M if front else -LR_M
    half_track = 0.5 * (TRACK_FRONT_M if front else TRACK_REAR_M)
    dy = half_track - table["SPINDLE"][1]
    z0 = ride_height_wheel_centre_m(corner) - CG_HEIGHT_M
    s = side_sign(corner)
    moves = SUV_POINT_MOVES[axle_of(corner)]
    out = {}
    for name, p in table.items():
        m = moves.get(name, (0.0, 0.0, 0.0))
        out[name] = np.array([x0 + p[0] + m[0], s * (p[1] + m[1] + dy), z0 + p[2] + m[2]])
    return out


def point_body(corner: str, point: str) -> str:
    """The body (``chassis``, ``upright``, ``lca``, ...) that carries hardpoint ``point``."""
    table = FRONT_POINT_BODY if axle_of(corner) == "front" else REAR_POINT_BODY
    return table[point]
