"""Suspension hardpoints, part masses and vehicle constants of the multibody SUV: one place.

Every number the MJCF model is built from lives here; ``mjroll.multibody.build`` turns
them into ``mjcf/suv.xml`` and the tests read them to check the model.

Source of the geometry
----------------------
The paper (Davari et al. 2017) gives no hardpoints. The starting point is a published
production car with the same layout (McPherson strut front, double wishbone rear): the
BMW E90 (330i, 2006), SAE paper 2007-01-0818 as tabulated in Project Chrono's vehicle
models (the tables are copied with their source in ``docs/references.md``). Each corner is kept *relative to its wheel
centre* and moved to the SUV's wheel positions:

* x: the front wheel centre sits at ``+l_f`` and the rear at ``-l_r`` from the CG
  (wheelbase 2.774 m instead of the E90's 2.76 m);
* y: every point of a corner is shifted outwards by the same amount so that the track is
  1.60 m (E90: 1.500 m front, 1.499 m rear), i.e. the inner pivots move out with the
  wheel (a wider body, same linkage);
* z: the wheel centre is put at the SUV's static loaded radius (0.367 m unloaded tyre
  minus the static tyre deflection), the CG at ``h = 0.506 m`` above the road; the rest
  of the corner keeps its height relative to the wheel centre.

Then the points are revised for a production SUV's kinematics and compliance
(``SUV_POINT_MOVES``, below, and docs/kc.md): longer front lower arms and taller struts
than the E90 sedan's, a shorter rear upper arm, the rear toe link raised. Springs and
dampers are not the E90's: they are sized in ``build.py`` through the motion ratio so that
the wheel rate and wheel damping equal the paper's Table 2.

Frame: ISO 8855, x forward, y left, z up, metres. The *chassis frame* has its origin at
the whole-vehicle CG in the design (static ride height) position; the road is the plane
``z = -CG_HEIGHT_M``. Left side given, right side mirrored ``y -> -y``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjroll.tyre.base import (
    SECTION_WIDTH_M,
    UNLOADED_RADIUS_M,
    VERTICAL_DAMPING_NSPM,
    VERTICAL_STIFFNESS_NPM,
)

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

# --- tyre 235/75 R15: the tyre's own properties, with their sources in mjroll.tyre.base -------
TYRE_UNLOADED_RADIUS_M = UNLOADED_RADIUS_M
TYRE_WIDTH_M = SECTION_WIDTH_M
TYRE_VERTICAL_STIFFNESS_NPM = VERTICAL_STIFFNESS_NPM
TYRE_VERTICAL_DAMPING_NSPM = VERTICAL_DAMPING_NSPM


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
# table gives the E90's corners, but as a *production SUV* the geometry measured badly
# (docs/kc.md, "Geometry"): front caster 11 deg and 75 mm of trail, 35 mm of scrub radius,
# pro-dive and pro-lift, a rear side-view swing arm of 0.56 m, a rear camber curve negative
# in both bump and rebound, round placeholder numbers for the inner tie-rod and toe-link
# points; widened to the SUV's 1.60 m track by moving each corner outboard whole, it also
# kept the sedan's short front arm and low strut, whose camber curve turns back at +54 mm
# of bump, and its rear toe link below the wheel centre gave 0.114 deg/kN of lateral
# compliance steer. The moves below come from a bounded least-squares fit, per axle, of the
# points and the bushing rates (``BUSHINGS``) to every range of mjroll.multibody.published
# (a penalty outside each, a weak pull to its middle), the kinematics from ``linkage.py``,
# the compliance from ``kc_linear.py``, the moves penalised (scales of 2-12 cm; 2 cm for the
# ball joints inside the rim), the bump steer kept straight to +-140 mm, then checked on the
# rig (``mjroll kc``). What each move does, docs/kc.md "What moved which figure":
#
# * front McPherson: the lower arm's inner pivots 115 mm inboard (arm 0.48 m, as an SUV's
#   1.60 m track has room for) and the strut top 174 mm higher (0.99 m above the road): a
#   monotonic camber curve over +-80 mm with -12.3 deg/m (80.6 % roll camber on the rig);
#   the front pivot 69 mm down and the rear one 15 mm up (anti-dive 32 %, anti-lift 20 %);
#   the ball joint 57 mm out and 36 mm down, the strut top 38 mm forward (kingpin 12.2 deg,
#   scrub radius -14 mm, caster 4.7 deg, trail 35 mm); the tie rod's inner joint 59 mm
#   inboard and 33 mm up, its outer one 23 mm down (a tie rod matched to the longer arm:
#   -3.5 deg/m of bump steer, straight over the travel);
# * rear double wishbone: the upper arm shorter (inner pivots 45-92 mm inboard and 26-64 mm
#   down, ball joint 44 mm in and 36 mm down), the lower arm's pivots 26 mm out and its ball
#   joint 45 mm out and 36 mm down: -26 deg/m of camber gain (60 % roll camber), roll centre
#   140 mm, anti-lift 32 %; the toe link raised 60-65 mm, above the wheel centre, 11.5 mm
#   rearward, its inner joint 32 mm outboard: at the height where the knuckle barely moves
#   laterally under a contact-patch force (0.032 deg/kN of lateral compliance steer) and
#   +3.3 deg/m of bump steer.
#
# Each arm's centre of mass moves with the mean of its three hardpoints (``_ARM_CM``).
SUV_POINT_MOVES = {
    "front": {
        "LCA_F": (0.0, -0.115, -0.0685),
        "LCA_B": (0.0, -0.115, 0.0147),
        "LCA_U": (-0.0098, 0.0568, -0.0358),
        "SPRING_C": (0.0381, 0.01, 0.1735),
        "SHOCK_C": (0.0381, 0.01, 0.1735),
        "SPRING_U": (-0.008, 0.0109, 0.0),
        "SHOCK_U": (-0.008, 0.0109, 0.0),
        "TIEROD_C": (0.0, -0.0594, 0.033),
        "TIEROD_U": (0.0, 0.0, -0.0234),
    },
    "rear": {
        "UCA_F": (0.0, -0.0447, -0.0259),
        "UCA_B": (0.0, -0.0917, -0.0639),
        "UCA_U": (0.0, -0.0438, -0.0363),
        "LCA_F": (0.0, 0.0263, -0.0477),
        "LCA_B": (0.0, 0.0263, -0.0097),
        "LCA_U": (0.0, 0.0451, -0.036),
        "TIEROD_C": (-0.0115, 0.0317, 0.065),
        "TIEROD_U": (-0.0115, 0.0, 0.0596),
    },
}
_ARM_CM = {"LCA_CM": ("LCA_F", "LCA_B", "LCA_U"), "UCA_CM": ("UCA_F", "UCA_B", "UCA_U")}


def point_move(axle: str, point: str) -> tuple[float, float, float]:
    """The move of one E90 point for the SUV (left side, E90 coordinates) [m]."""
    moves = SUV_POINT_MOVES[axle]
    if point in _ARM_CM:
        ms = [moves.get(q, (0.0, 0.0, 0.0)) for q in _ARM_CM[point]]
        return tuple(sum(m[i] for m in ms) / 3.0 for i in range(3))
    return moves.get(point, (0.0, 0.0, 0.0))


# Which body each hardpoint belongs to (the site is placed on that body). A point shared
# by two bodies (a ball joint) sits on the first body named; the joint or equality
# constraint ties the second body to it.
FRONT_POINT_BODY = {
    "SPINDLE": "upright", "UPRIGHT_CM": "upright",
    "LCA_F": "chassis", "LCA_B": "chassis", "LCA_U": "upright", "LCA_CM": "lca",
    "SPRING_C": "chassis", "SPRING_U": "upright", "SHOCK_C": "chassis", "SHOCK_U": "upright",
    "TIEROD_C": "tiemount", "TIEROD_U": "upright",
}
REAR_POINT_BODY = {
    "SPINDLE": "upright", "UPRIGHT_CM": "upright",
    "UCA_F": "chassis", "UCA_B": "chassis", "UCA_U": "upright", "UCA_CM": "uca",
    "LCA_F": "chassis", "LCA_B": "chassis", "LCA_U": "upright", "LCA_CM": "lca",
    "SHOCK_C": "chassis", "SHOCK_A": "lca", "SPRING_C": "chassis", "SPRING_A": "lca",
    "TIEROD_C": "tiemount", "TIEROD_U": "upright",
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
# The inner joint of a tie rod or toe link (ball-joint housing or bushing eye) carries the
# link's axial compliance in the MJCF (``tiemount_<corner>`` body, see compliance.py).
TIE_MOUNT_MASS_KG = 0.3
TOP_MOUNT_MASS_KG = 0.5  # the strut top mount's inner sleeve and bearing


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
    out = {}
    for name, p in table.items():
        m = point_move(axle_of(corner), name)
        out[name] = np.array([x0 + p[0] + m[0], s * (p[1] + m[1] + dy), z0 + p[2] + m[2]])
    return out


def point_body(corner: str, point: str) -> str:
    """The body (``chassis``, ``upright``, ``lca``, ...) that carries hardpoint ``point``."""
    table = FRONT_POINT_BODY if axle_of(corner) == "front" else REAR_POINT_BODY
    return table[point]


# --- compliance: bushings, links, steering, anti-roll bars --------------------------------------
# Physical parameters in N/m, N m/rad and a rubber loss factor; docs/kc.md gives their sources,
# how the MJCF represents them (``mjroll.multibody.compliance``) and the K&C figures they give.
# Each value can be overridden from a vehicle file ([suspension.bushings.<NAME>]).


@dataclass(frozen=True)
class Bushing:
    """A cylindrical rubber bushing (the axial direction is its axis).

    radial_Npm, axial_Npm : translational stiffness across and along the axis [N/m].
    conical_Nmprad : tilting stiffness about an axis across the bushing [N m/rad].
    torsional_Nmprad : twisting stiffness about the bushing's axis [N m/rad].
    loss_factor : rubber's tan(delta) [-]; the viscous damping is ``c = eta k / omega_ref``
        with ``omega_ref`` = 2 pi 10 Hz (the hysteresis of a filled rubber, lumped as a damper
        at the frequency of wheel hop and body-structure modes).
    """

    radial_Npm: float
    axial_Npm: float
    conical_Nmprad: float
    torsional_Nmprad: float
    loss_factor: float = 0.15


@dataclass(frozen=True)
class LinkStiffness:
    """A two-force link (tie rod, toe link) or a mount acting along lines only.

    axial_Npm : stiffness along the link, its rod and both end joints in series [N/m]
        (for the strut top mount: its radial stiffness across the strut axis).
    loss_factor : as :class:`Bushing`.
    """

    axial_Npm: float
    loss_factor: float = 0.15


BUSHING_REFERENCE_HZ = 10.0

# Bushings and links, by axle; both arms' bushings sit coaxial with the arm's pivot axis
# (LCA_F-LCA_B, UCA_F-UCA_B). Chosen of the magnitude of passenger-car parts (docs/kc.md) and
# set by the fit above to the production ranges: the front lower arm's rear bushing, in line
# with the ball joint, is the soft (hydraulic-type) one that gives the wheel its longitudinal
# compliance for comfort; the strut top's radial rate lumps the mount's rubber, the damper
# rod's bending and the tower (the front camber compliance); the rear lower arm's axial
# rates lump the subframe's mounts along the arm's axis (the rear camber compliance, and
# the lateral compliance steer that mjroll.compliance_study varies).
BUSHINGS = {
    "front": {
        "LCA_F": Bushing(radial_Npm=10.0e6, axial_Npm=2.0e6, conical_Nmprad=1200.0,
                         torsional_Nmprad=200.0),
        "LCA_B": Bushing(radial_Npm=3.25e6, axial_Npm=0.8e6, conical_Nmprad=600.0,
                         torsional_Nmprad=150.0, loss_factor=0.35),
        "TOP_MOUNT": LinkStiffness(axial_Npm=0.23e6),
        "TIEROD": LinkStiffness(axial_Npm=6.0e6, loss_factor=0.1),
    },
    "rear": {
        "LCA_F": Bushing(radial_Npm=2.0e6, axial_Npm=0.28e6, conical_Nmprad=600.0,
                         torsional_Nmprad=200.0, loss_factor=0.25),
        "LCA_B": Bushing(radial_Npm=10.7e6, axial_Npm=0.25e6, conical_Nmprad=1000.0,
                         torsional_Nmprad=150.0),
        "UCA_F": Bushing(radial_Npm=9.2e6, axial_Npm=0.94e6, conical_Nmprad=800.0,
                         torsional_Nmprad=100.0),
        "UCA_B": Bushing(radial_Npm=7.1e6, axial_Npm=0.94e6, conical_Nmprad=800.0,
                         torsional_Nmprad=100.0),
        "TIEROD": LinkStiffness(axial_Npm=8.5e6),
    },
}

# Steering: rack-and-pinion, overall ratio steering-wheel angle / mean road-wheel angle of
# 16:1 ("passenger cars wind up around 16:1", Milliken Research Associates; 12-20:1 is the
# class range). The rack's stiffness against the held steering wheel lumps the column's
# torsion bar (about 2 N m/deg at the column, an EPS torsion bar) and the rack housing's
# mounts in series, referred to the rack through the pinion's c-factor; see docs/kc.md.
STEERING_RATIO = 16.0
RACK_STIFFNESS_NPM = 4.0e6
RACK_DAMPING_NSPM = 2000.0  # the column and pinion friction and the EPS motor, lumped

# Anti-roll bars: roll stiffness of each axle's bar [N m/deg of body roll, wheels on a
# rigid ground], front and rear, chosen so that the front axle carries about 60 % of the
# suspension roll stiffness (the understeering share of a front-heavy production SUV,
# above its 53 % front weight share) and the roll gradient is about 4.5 deg/g (docs/kc.md).
# The bar links the two lower arms (drop links to the arms; its rate at the wheel is the
# roll stiffness over t^2).
ANTI_ROLL_BAR_NM_PER_DEG = {"front": 800.0, "rear": 130.0}
ANTI_ROLL_BAR_LOSS_FACTOR = 0.05
