"""The MJCF text of the SUV (``mjcf/suv.xml``) from the hardpoint table (``hardpoints.py``).

:func:`mjcf_text` writes the file for given bushings, anti-roll bars, rack, preloads and coil
scales; :func:`mjroll.multibody.model.generate` finds the preloads and the scales by compiling
the text and measuring it (the static balance, the wheel rates), so this module needs no
model. Run ``python -m mjroll.multibody.model`` after editing a hardpoint or a mass; the
generated file is committed and a test checks that it is up to date.

Layout of the model (why it is built this way):

* Every body's frame coincides with the chassis frame in the design position (static ride
  height), except the wheels, whose frame sits at the wheel centre with the spin axis as
  local +y. So every joint position, site and inertial position in the file is a chassis-
  frame coordinate straight from the hardpoint table: easy to read and to edit.
* The kinematic tree is opened at one ball joint per loop, closed by ``connect``
  equality constraints (MuJoCo's modelling guide: solref 0.004-0.005 for loop closures).
  Front McPherson: chassis -> strut (two top-mount slides, ball at the top mount
  SPRING_C) -> upright (slide along the strut axis) -> wheel (spin hinge); chassis -> lower
  arm (hinge LCA_F-LCA_B, then two bushing slides), closed to the upright at LCA_U;
  chassis -> rack_F (slide along y: a spring against the held steering wheel, whose
  reference the steering moves). Rear double wishbone: chassis -> lower arm (hinge, two
  bushing slides) -> upright (ball at LCA_U) -> wheel; chassis -> upper arm (hinge, two
  bushing slides), closed at UCA_U. The tie rods (rack to upright) and the rear toe links
  (body to upright) are two-force members: tendons held at their length by equality
  constraints, from a small mount body (``tiemount_*``, on the rack or the body) whose slide
  along the link carries the link's axial stiffness.
* Compliance (``compliance.py`` explains the representation and docs/kc.md its
  choice by measurement): every stiffness is a joint or tendon spring in N/m or N m/rad,
  damped as rubber; the anti-roll bars are fixed tendons on the two lower arms' hinges.
  The file is the compliant suspension; ``model.load_model(suspension="rigid")`` removes the
  bushing slides and holds the tie rods, toe links and rack by equality constraints (the
  ``*_hold`` equalities, inactive here), which gives the ideal-joint linkage.
* Bushing preloads: the hardpoints are the loaded design position, so at the static ride
  height every bushing and link already carries the linkage's static forces. A first pass
  builds the model without preloads and solves the static balance at the design pose for
  those forces (``model.balance_preloads``, in ``model.generate``); the file's joint
  ``springref`` and tendon ``springlength`` values put each elastic element's free position
  so that the design pose is the static equilibrium.
* Springs and dampers are spatial tendons between their hardpoints (coil spring
  SPRING_C-SPRING_U/A, damper SHOCK_C-SHOCK_U/A), with stiffness, free length and damping
  sized here through the motion ratio of ``linkage.py`` so that the wheel rate and wheel
  damping at ride height are the paper's Table 2 values and the design pose is the static
  equilibrium on tyres of stiffness ``TYRE_VERTICAL_STIFFNESS_NPM``.
* Masses are given explicitly (``inertiafromgeom="false"``); the chassis takes what the
  parts leave of the whole vehicle's mass, CG and inertia (paper Table 2).
* Geoms are for looks only: collision is off (``contype = conaffinity = 0``); the tyre
  forces are computed outside MuJoCo (``contact.py`` and the simulation).
"""

from __future__ import annotations

import numpy as np

from mjroll.multibody import compliance as cp
from mjroll.multibody import hardpoints as hp
from mjroll.multibody.linkage import STRUT_CM_FRACTION, CornerLinkage, steering_gain_rad_per_m

# Solver settings (measured in docs/multibody.md): 1 ms steps for a 1 kHz cycle simulation.
# "discrete" (MuJoCo 4's implicit-in-position integrator, which folds the spring stiffness in
# with the constraints) keeps the loop-closure gap 20-50x smaller than "implicitfast" at the
# same cost per step (3 um vs 81 um under a 4 m/s^2 braking step at 1 ms; 16 um vs 0.8 mm
# at 4 ms). Loop closures at solref 0.004 s (MuJoCo's guide: 0.004-0.005 for loop
# closures; it is raised to 2 timesteps when the step is longer) with an impedance of
# 0.9999: the constraint's static compliance scales with (1 - d) / d, and the default 0.9-0.95
# let a 550 N tie-rod force open the joint by 0.2 mm (0.04 deg of toe).
TIMESTEP_S = 0.001
INTEGRATOR = "discrete"
EQ_SOLREF = (0.004, 1.0)
EQ_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)

# Joint ranges: bump stops of the linkage [rad or m]. Wider than any travel the tyre loads
# of a driving cycle can produce (+-80 mm is analysed), narrow enough that no arm can swing
# through and flip the upright. The lower arms carry the stops: each hinge's range is the
# arm's rotation at BUMP_STOP_TRAVEL_M of wheel travel (its rate dtheta/dz at ride height,
# so a long arm gets a narrower range); the upper arms' ARM_RANGE_RAD lies beyond that.
ARM_RANGE_RAD = 0.45
BUMP_STOP_TRAVEL_M = 0.14
BALL_RANGE_RAD = 0.8  # the front tie rod and strut also turn with steering later
SLIDE_RANGE_M = 0.13
RACK_RANGE_M = 0.08
BUSHING_RANGE_M = 0.01  # a bushing's slide: rubber runs out of travel well before 10 mm

# The integrator the compliant model needs: only "discrete" treats joint and tendon stiffness
# implicitly (docs/kc.md: at 4 ms the bushings' modes, up to ~1 600 rad/s on a 4.5 kg arm,
# are far beyond the explicit limit 2/dt = 500 rad/s).
COMPLIANT_INTEGRATOR = "discrete"

# The constraint solver. Issue 12 measured CG against Newton on the settled car at 4 ms, the
# two models interleaved in one process: compliant (51 dof) 33.9 against 45.4 us a step,
# rigid (31 dof) 21.7 against 27.4 us (Newton factorises the dense nv x nv Hessian); FTP-75's
# first 505 s with toe 0.2 deg / camber -1 deg gave the same rolling loss to 0.1 J, the same
# loop closure and a residual of 0.0036 against 0.0041 %. Tolerance 1e-10 either way.
SOLVER = "CG"

# Masses lumped from the links that are now tendons: half of each tie rod on the rack, half
# on the upright; half of each toe link on the upright (the other half on the body).
LINK_MASS_TO_UPRIGHT_KG = {"front": 0.5 * hp.PART_MASS_KG["front"]["tierod"],
                           "rear": 0.5 * hp.PART_MASS_KG["rear"]["tierod"]}


def _f(v) -> str:
    return " ".join(f"{float(x):.9g}" if abs(float(x)) >= 1e-12 else "0" for x in np.ravel(v))


def rod_inertia(m: float, a, b, radius: float = 0.02) -> np.ndarray:
    """Inertia tensor [kg m^2] of a uniform rod (mass ``m``, radius ``radius``) from ``a``
    to ``b``, about its centre, in the frame of ``a`` and ``b``:
    ``m L^2 / 12 (E - d d^T) + m r^2 / 2 d d^T``."""
    d = np.asarray(b, float) - np.asarray(a, float)
    length = float(np.linalg.norm(d))
    d = d / length
    dd = np.outer(d, d)
    return m * length**2 / 12.0 * (np.eye(3) - dd) + 0.5 * m * radius**2 * dd


def sphere_inertia(m: float, r: float) -> np.ndarray:
    return 0.4 * m * r * r * np.eye(3)


def parts(corner: str) -> list[dict]:
    """The moving parts of one corner: name, body, mass [kg], CM and inertia tensor about
    the CM (chassis frame, design position)."""
    p = hp.corner_hardpoints(corner)
    axle = hp.axle_of(corner)
    pm = hp.PART_MASS_KG[axle]
    out = [
        {"body": f"wheel_{corner}", "mass": hp.WHEEL_MASS_KG, "cm": p["SPINDLE"],
         "inertia": np.diag(hp.WHEEL_INERTIA_KGM2)},
        {"body": f"upright_{corner}", "mass": pm["upright"] + LINK_MASS_TO_UPRIGHT_KG[axle],
         "cm": p["UPRIGHT_CM"],
         "inertia": sphere_inertia(pm["upright"] + LINK_MASS_TO_UPRIGHT_KG[axle], 0.12)},
        {"body": f"lca_{corner}", "mass": pm["lca"], "cm": p["LCA_CM"],
         "inertia": rod_inertia(pm["lca"], 0.5 * (p["LCA_F"] + p["LCA_B"]), p["LCA_U"], 0.05)},
    ]
    if axle == "front":
        top, low = p["SPRING_C"], p["SPRING_U"]
        out.append({"body": f"strut_{corner}", "mass": pm["strut"],
                    "cm": top + STRUT_CM_FRACTION * (low - top),
                    "inertia": rod_inertia(pm["strut"], top, top + 2 * STRUT_CM_FRACTION
                                           * (low - top), 0.03)})
    else:
        out.append({"body": f"uca_{corner}", "mass": pm["uca"], "cm": p["UCA_CM"],
                    "inertia": rod_inertia(pm["uca"], 0.5 * (p["UCA_F"] + p["UCA_B"]),
                                           p["UCA_U"], 0.04)})
    return out


def rack() -> dict:
    a = hp.corner_hardpoints("FL")["TIEROD_C"]
    b = hp.corner_hardpoints("FR")["TIEROD_C"]
    # + the tie rods' inner halves, less the two tie-rod mounts (their own bodies)
    m = hp.RACK_MASS_KG + hp.PART_MASS_KG["front"]["tierod"] - 2 * hp.TIE_MOUNT_MASS_KG
    return {"body": "rack_F", "mass": m, "cm": 0.5 * (a + b),
            "inertia": rod_inertia(m, a, b, 0.03)}


def top_mount_part(corner: str) -> dict:
    """The strut top mount's inner metal (the part on the rubber): a small body that the
    strut's top is closed to."""
    p = hp.corner_hardpoints(corner)
    return {"body": f"topmount_{corner}", "mass": hp.TOP_MOUNT_MASS_KG, "cm": p["SPRING_C"],
            "inertia": sphere_inertia(hp.TOP_MOUNT_MASS_KG, 0.04)}


def tie_mount(corner: str) -> dict:
    """The inner end of a tie rod (on the rack) or toe link (on the body): a small body on a
    slide along the link that carries the link's axial compliance."""
    p = hp.corner_hardpoints(corner)
    return {"body": f"tiemount_{corner}", "mass": hp.TIE_MOUNT_MASS_KG, "cm": p["TIEROD_C"],
            "inertia": sphere_inertia(hp.TIE_MOUNT_MASS_KG, 0.03)}


def chassis_inertial() -> dict:
    """Mass, CM and inertia of the chassis so that the whole vehicle has the target mass,
    CG (chassis-frame origin) and inertia about the CG."""
    others = ([q for c in hp.CORNERS for q in parts(c)] + [rack()]
              + [tie_mount(c) for c in hp.CORNERS]
              + [top_mount_part(c) for c in hp.FRONT_CORNERS])
    m_o = sum(q["mass"] for q in others)
    first = sum(q["mass"] * q["cm"] for q in others)
    m_c = hp.MASS_KG - m_o
    cm_c = -first / m_c
    inertia = np.diag(hp.INERTIA_CG_KGM2).astype(float)
    for q in others + [{"mass": m_c, "cm": cm_c, "inertia": np.zeros((3, 3))}]:
        r = q["cm"]
        inertia -= q["inertia"] + q["mass"] * (r @ r * np.eye(3) - np.outer(r, r))
    return {"body": "chassis", "mass": m_c, "cm": cm_c, "inertia": inertia}


def size_suspension(corner: str, table: dict | None = None, rate_scale: float = 1.0) -> dict:
    """Spring stiffness and free length, damper coefficient of one corner.

    Virtual work on the corner (body fixed) with ``z`` the wheel-centre travel: the
    vertical tyre force ``F`` at the contact point balances gravity of the moving parts and
    the spring, ``F z_cp' = sum m_i g z_i' + k (L_0 - L) (-L')``. Demanding ``F(0)`` = the
    static wheel load (design pose = static equilibrium) and ``dF/dz(0)`` = the target wheel
    rate gives two linear equations in ``k`` and ``k L_0``. The arms' bushings twist with
    the wheel travel (vulcanised at the design position, so without preload there): their
    torsional rates ``k_t`` add ``sum k_t (dtheta/dz)^2`` to the wheel rate, which the coil's
    share is reduced by. ``rate_scale`` scales the wheel-rate target (``generate`` sets it so
    that the *compliant* car, whose bushings deflect in series, has the target rate). The
    damper coefficient is ``c = c_w (z_cp' / L_d')^2`` with ``L_d'`` the damper's motion
    ratio (the bushings' own damping comes on top, a few per cent).
    """
    lk = CornerLinkage(corner)
    axle = hp.axle_of(corner)
    h = 0.002
    zs = np.arange(-4, 5) * h
    st = [lk.state(z) for z in zs]
    masses = {q["body"].split("_")[0]: q["mass"] for q in parts(corner)}
    length = np.array([s["spring_length_m"] for s in st])
    dlen = np.array([s["damper_length_m"] for s in st])
    cpz = np.array([s["cp_z"] for s in st])
    pot = sum(masses[k] * hp.GRAVITY_MPS2 * np.array([s[f"cm_z_{k}"] for s in st]) for k in masses)
    g1, c1, l1 = (np.gradient(v, h) for v in (pot, cpz, length))
    g2, c2, l2 = (np.gradient(v, h) for v in (g1, c1, l1))
    i = 4
    m0, dm0 = -l1[i], -l2[i]
    f0 = hp.static_wheel_load_N(corner)
    kw = hp.WHEEL_RATE_NPM[axle] * rate_scale
    arms = ("lca",) if axle == "front" else ("lca", "uca")
    torsion = 0.0
    for arm in arms:
        theta = np.array([s[f"{arm}_angle_rad"] for s in st])
        rate = np.gradient(theta, h)[4]
        torsion += cp.arm_mount(corner, arm, table)["torsion_Nmprad"] * rate**2
    kw = kw - torsion
    # F c - G = b m - a L m ; derivative: K c + F c' - G' = b m' - a (L' m + L m')
    mat = np.array([[-length[i] * m0, m0], [-(l1[i] * m0 + length[i] * dm0), dm0]])
    rhs = np.array([f0 * c1[i] - g1[i], kw * c1[i] + f0 * c2[i] - g2[i]])
    a, b = np.linalg.solve(mat, rhs)
    md = -np.gradient(dlen, h)[i]
    return {
        "stiffness_Npm": float(a),
        "free_length_m": float(b / a),
        "design_length_m": float(length[i]),
        "preload_N": float(a * (b / a - length[i])),
        "motion_ratio": float(m0),
        "damper_motion_ratio": float(md),
        "damping_Nspm": float(hp.WHEEL_DAMPING_NSPM[axle] * (c1[i] / md) ** 2),
        "bushing_torsion_wheel_rate_Npm": float(torsion),
    }


def _inertial(q: dict, indent: str) -> str:
    i = q["inertia"]
    full = (i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
    return (f'{indent}<inertial pos="{_f(q["cm"])}" mass="{q["mass"]:.6g}" '
            f'fullinertia="{_f(full)}"/>\n')


def _sites(corner: str, body: str, indent: str) -> str:
    p = hp.corner_hardpoints(corner)
    out = ""
    for name, pos in p.items():
        if name.endswith("_CM"):
            continue
        if hp.point_body(corner, name) == body:
            out += f'{indent}<site name="{name}_{corner}" pos="{_f(pos)}"/>\n'
    return out


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _wheel(corner: str, p: dict, q: dict, ind: str) -> str:
    half_w = 0.5 * hp.TYRE_WIDTH_M
    r = hp.TYRE_UNLOADED_RADIUS_M
    return (
        f'{ind}<body name="wheel_{corner}" pos="{_f(p["SPINDLE"])}">\n'
        f'{ind}  <inertial pos="0 0 0" mass="{q["mass"]:.6g}" '
        f'diaginertia="{_f(hp.WHEEL_INERTIA_KGM2)}"/>\n'
        f'{ind}  <joint name="spin_{corner}" type="hinge" axis="0 1 0" damping="0"/>\n'
        f'{ind}  <site name="wheel_centre_{corner}" pos="0 0 0"/>\n'
        f'{ind}  <geom class="tyre" fromto="0 {-half_w:.4g} 0 0 {half_w:.4g} 0" size="{r}"/>\n'
        f'{ind}  <geom class="rim" fromto="0 {-half_w * 0.9:.4g} 0 0 {half_w * 0.9:.4g} 0" '
        f'size="{0.1905 + 0.005}"/>\n'
        f'{ind}  <geom class="spoke" type="box" size="0.02 0.121 0.18"/>\n'
        f'{ind}</body>\n'
    )


def _g(v: float) -> str:
    """A preload value for the file: micrometre noise of the balance solve rounded off."""
    v = round(float(v), 12)
    return "0" if v == 0.0 else f"{v:.6g}"


def _slide(name: str, axis, sl: dict, ref: float, ind: str) -> str:
    return (f'{ind}<joint name="{name}" class="bushing" axis="{_f(axis)}" '
            f'stiffness="{sl["stiffness_Npm"]:.6g}" damping="{sl["damping_Nspm"]:.6g}" '
            f'springref="{_g(ref)}"/>\n')


def _arm(corner: str, arm: str, p: dict, q: dict, i1: str, i2: str, ctx: dict) -> str:
    """The opening of a control-arm body (``lca``/``uca``): the two bushing slides of
    ``compliance.arm_mount``, then the hinge through its two chassis pivots
    ``<ARM>_F``-``<ARM>_B`` (with the bushings' torsional rate), its hardpoint sites, and two
    rods to the ball joint ``<ARM>_U``. The caller closes the body (the rear lower arm carries the upright)."""
    A = arm.upper()
    f, b, u = p[f"{A}_F"], p[f"{A}_B"], p[f"{A}_U"]
    mount = cp.arm_mount(corner, arm, ctx["table"])
    s = f'{i1}<body name="{arm}_{corner}">\n'
    s += _inertial(q[arm], i2)
    # the bushing joints first (nearest the body), the pivot hinge after them: a bushing's
    # force stays fixed in the body frame as the arm swings (the rubber deflects with the
    # eye, which turns about its own centre), as it does in the rig's linear check
    for k, sl in enumerate(mount["slides"], 1):
        name = f"bush_{arm}_{corner}_{k}"
        s += _slide(name, sl["axis"], sl, ctx["preload"].get(name, 0.0), i2)
    rng = (ARM_RANGE_RAD if arm != "lca"
           else round(BUMP_STOP_TRAVEL_M * abs(_arm_rate_rad_per_m(corner)), 3))
    s += (f'{i2}<joint name="{arm}_pivot_{corner}" type="hinge" pos="{_f(f)}" '
          f'axis="{_f(_unit(f - b))}" range="{-rng} {rng}" '
          f'stiffness="{mount["torsion_Nmprad"]:.6g}" '
          f'damping="{mount["torsion_damping_Nmsprad"]:.6g}"/>\n')
    s += _sites(corner, arm, i2)
    s += (f'{i2}<geom class="arm" fromto="{_f(f)} {_f(u)}"/>\n'
          f'{i2}<geom class="arm" fromto="{_f(b)} {_f(u)}"/>\n')
    return s


def _tie_mount(corner: str, ctx: dict, ind: str) -> str:
    """The tie-rod / toe-link mount body (child of the rack or of the chassis): a slide along
    the link (its axial stiffness) that carries the TIEROD_C site; the link itself is a
    tendon of fixed length (``tierod_<corner>`` with its equality ``tierod_hold_<corner>``)."""
    p = hp.corner_hardpoints(corner)
    lk = cp.link(corner, ctx["table"])
    name = f"bush_tierod_{corner}"
    axis = _unit(p["TIEROD_U"] - p["TIEROD_C"])
    s = f'{ind}<body name="tiemount_{corner}">\n'
    s += _inertial(tie_mount(corner), ind + "  ")
    s += _slide(name, axis, {"stiffness_Npm": lk["stiffness_Npm"],
                             "damping_Nspm": lk["damping_Nspm"]},
                ctx["preload"].get(name, 0.0), ind + "  ")
    s += _sites(corner, "tiemount", ind + "  ")
    s += f"{ind}</body>\n"
    return s


def _front_corner(corner: str, ctx: dict) -> str:
    """Front McPherson corner: chassis -> lower arm (hinge, bushing slides) -> upright (ball at
    LCA_U) -> wheel, and upright -> strut (slide along its axis, the damper rod and spring
    seat), closed at the top mount SPRING_C to the ``topmount`` body (two slides across the
    strut axis, the mount's radial rubber), which is a leaf of the chassis: the top mount's
    compliance costs two cheap degrees of freedom (docs/kc.md, "Formulation")."""
    p = hp.corner_hardpoints(corner)
    q = {x["body"].split("_")[0]: x for x in parts(corner)}
    c = corner
    up = _unit(p["SPRING_C"] - p["SPRING_U"])  # the strut slide axis: + = extension
    i1, i2, i3, i4 = "      ", "        ", "          ", "            "
    s = f"{i1}<!-- {c}: McPherson strut -->\n"
    s += _arm(c, "lca", p, q, i1, i2, ctx)
    s += f'{i2}<body name="upright_{c}">\n'
    s += _inertial(q["upright"], i3)
    s += (f'{i3}<joint name="lca_ball_{c}" type="ball" pos="{_f(p["LCA_U"])}" '
          f'range="0 {BALL_RANGE_RAD}"/>\n')
    s += _sites(c, "upright", i3)
    s += (f'{i3}<geom class="upright" fromto="{_f(p["LCA_U"])} {_f(p["SPRING_U"])}"/>\n'
          f'{i3}<geom class="damper" fromto="{_f(p["SPRING_U"])} '
          f'{_f(p["SPRING_U"] + 0.45 * (p["SPRING_C"] - p["SPRING_U"]))}"/>\n'
          f'{i3}<geom class="upright" fromto="{_f(p["SPRING_U"])} {_f(p["TIEROD_U"])}"/>\n'
          f'{i3}<geom class="upright" fromto="{_f(p["SPRING_U"])} {_f(p["SPINDLE"])}"/>\n')
    s += f'{i3}<body name="strut_{c}">\n'
    s += _inertial(q["strut"], i4)
    s += (f'{i4}<joint name="strut_slide_{c}" type="slide" axis="{_f(up)}" '
          f'range="{-SLIDE_RANGE_M} {SLIDE_RANGE_M}"/>\n')
    s += (f'{i4}<geom class="strut" fromto="{_f(p["SPRING_C"])} '
          f'{_f(p["SPRING_C"] + 0.6 * (p["SPRING_U"] - p["SPRING_C"]))}"/>\n')
    s += f"{i3}</body>\n"
    s += _wheel(c, p, q["wheel"], i3)
    s += f"{i2}</body>\n{i1}</body>\n"
    s += f'{i1}<body name="topmount_{c}">\n'
    s += _inertial(top_mount_part(c), i2)
    for k, sl in enumerate(cp.top_mount(c, ctx["table"])["slides"], 1):
        name = f"bush_top_{c}_{k}"
        s += _slide(name, sl["axis"], sl, ctx["preload"].get(name, 0.0), i2)
    s += f"{i1}</body>\n"
    return s


def _rear_corner(corner: str, ctx: dict) -> str:
    p = hp.corner_hardpoints(corner)
    q = {x["body"].split("_")[0]: x for x in parts(corner)}
    c = corner
    i1, i2, i3 = "      ", "        ", "          "
    s = f"{i1}<!-- {c}: double wishbone -->\n"
    s += _arm(c, "uca", p, q, i1, i2, ctx)
    s += f"{i1}</body>\n"
    s += _arm(c, "lca", p, q, i1, i2, ctx)
    s += f'{i2}<body name="upright_{c}">\n'
    s += _inertial(q["upright"], i3)
    s += (f'{i3}<joint name="lca_ball_{c}" type="ball" pos="{_f(p["LCA_U"])}" '
          f'range="0 {BALL_RANGE_RAD}"/>\n')
    s += _sites(c, "upright", i3)
    s += (f'{i3}<geom class="upright" fromto="{_f(p["LCA_U"])} {_f(p["UCA_U"])}"/>\n'
          f'{i3}<geom class="upright" fromto="{_f(p["LCA_U"])} {_f(p["TIEROD_U"])}"/>\n'
          f'{i3}<geom class="upright" fromto="{_f(0.5 * (p["LCA_U"] + p["UCA_U"]))} '
          f'{_f(p["SPINDLE"])}"/>\n')
    s += _wheel(c, p, q["wheel"], i3)
    s += f"{i2}</body>\n{i1}</body>\n"
    return s


def _arm_rate_rad_per_m(corner: str) -> float:
    """d(theta_lca)/dz of a corner's lower arm at ride height (hinge axis F - B)."""
    lk = CornerLinkage(corner)
    h = 1e-4
    return (lk.state(h)["lca_angle_rad"] - lk.state(-h)["lca_angle_rad"]) / (2 * h)


def mjcf_text(table: dict, preload: dict, arb: dict, rack_Npm: float, scale: dict) -> str:
    ctx = {"table": table, "preload": preload}
    ch = chassis_inertial()
    rk = rack()
    tl, tr = hp.corner_hardpoints("FL")["TIEROD_C"], hp.corner_hardpoints("FR")["TIEROD_C"]
    sizing = {c: size_suspension(c, table, scale[hp.axle_of(c)]) for c in hp.CORNERS}
    lines = []
    add = lines.append
    add('<!-- GENERATED by `python -m mjroll.multibody.model` from '
        'src/mjroll/multibody/hardpoints.py: edit those, not this file. -->')
    add("<!--")
    add("  mjroll midsize SUV (Davari et al. 2017, Table 2): McPherson front, double wishbone")
    add("  rear. Hardpoints: BMW E90 corners (SAE 2007-01-0818 via Project Chrono) moved to the")
    add("  SUV's wheel positions (wheelbase 2.774 m, track 1.60 m, static loaded radius) and")
    add("  revised for production-SUV kinematics: see hardpoints.py, docs/kc.md.")
    add("  Compliant suspension: bushings as joint springs (class 'bushing'), tie rods and toe")
    add("  links as spring tendons, anti-roll bars as fixed tendons, the rack as a spring against")
    add("  the held steering wheel; mjroll.multibody.model builds the rigid variant from it.")
    add("  Chassis frame = world frame at design: origin at the whole-vehicle CG, road at z = -h.")
    add("  Collision is off: tyre forces are applied by mjroll (contact.py), not MuJoCo contacts.")
    add("  Static toe/camber are applied at load time by mjroll.multibody.model (wheel shim).")
    for c in hp.CORNERS:
        z = sizing[c]
        add(f"  {c}: spring k = {z['stiffness_Npm']:.1f} N/m, free length {z['free_length_m']:.4f} m"
            f" (preload {z['preload_N']:.0f} N), motion ratio {z['motion_ratio']:.4f};"
            f" damper c = {z['damping_Nspm']:.1f} N s/m (MR {z['damper_motion_ratio']:.4f});"
            f" bushing torsion {z['bushing_torsion_wheel_rate_Npm']:.0f} N/m at the wheel")
    for axle in ("front", "rear"):
        add(f"  anti-roll bar {axle}: {arb[axle]['roll_Nm_per_deg']:.0f} N m/deg of roll "
            f"= {arb[axle]['wheel_rate_Npm']:.0f} N/m per metre of left-right travel difference")
    gain = steering_gain_rad_per_m()
    add(f"  steering: rack stiffness {rack_Npm:.4g} N/m against the held steering wheel;"
        f" {gain:.4f} rad of road-wheel steer per m of rack, overall ratio"
        f" {hp.STEERING_RATIO:g}:1 (c-factor {2e3 * np.pi / (hp.STEERING_RATIO * abs(gain)):.1f}"
        " mm of rack per steering-wheel turn)")
    add("-->")
    add('<mujoco model="mjroll_suv">')
    add('  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>')
    add(f'  <option timestep="{TIMESTEP_S}" integrator="{INTEGRATOR}" solver="{SOLVER}" '
        'iterations="50" tolerance="1e-10"/>')
    add('  <visual><global offwidth="1280" offheight="720"/></visual>')
    add("  <default>")
    add('    <geom contype="0" conaffinity="0" group="1" rgba="0.6 0.6 0.65 1"/>')
    add('    <site size="0.012" group="4" rgba="1 0.2 0.2 1"/>')
    add(f'    <equality solref="{_f(EQ_SOLREF)}" solimp="{_f(EQ_SOLIMP)}"/>')
    add('    <joint damping="0" armature="0"/>')
    add(f'    <default class="bushing"><joint type="slide" range="{-BUSHING_RANGE_M} '
        f'{BUSHING_RANGE_M}"/></default>')
    add('    <default class="arm"><geom type="capsule" size="0.015" rgba="0.3 0.3 0.35 1"/></default>')
    add('    <default class="link"><geom type="capsule" size="0.010" rgba="0.8 0.6 0.2 1"/></default>')
    add('    <default class="strut"><geom type="capsule" size="0.018" rgba="0.2 0.4 0.8 1"/></default>')
    add('    <default class="damper"><geom type="capsule" size="0.028" rgba="0.15 0.15 0.5 1"/></default>')
    add('    <default class="upright"><geom type="capsule" size="0.022" rgba="0.5 0.5 0.55 1"/></default>')
    add('    <default class="tyre"><geom type="cylinder" rgba="0.12 0.12 0.12 0.9"/></default>')
    add('    <default class="rim"><geom type="cylinder" rgba="0.75 0.75 0.78 1"/></default>')
    add('    <default class="spoke"><geom rgba="0.9 0.8 0.1 1"/></default>')
    add('    <default class="body"><geom type="box" group="2" rgba="0.55 0.1 0.1 0.25"/></default>')
    add('    <tendon width="0.02"/>')
    add("  </default>")
    add("  <worldbody>")
    add(f'    <body name="chassis" pos="0 0 {hp.CG_HEIGHT_M}">')
    add('      <freejoint name="chassis_free"/>')
    lines.append(_inertial(ch, "      ").rstrip("\n"))
    add('      <geom class="body" pos="0 0 0.15" size="2.2 0.62 0.32"/>')
    add('      <site name="CG" pos="0 0 0" size="0.03" rgba="1 1 0 1"/>')
    for c in hp.CORNERS:
        lines.append(_sites(c, "chassis", "      ").rstrip("\n"))
    add('      <body name="rack_F">')
    lines.append(_inertial(rk, "        ").rstrip("\n"))
    add(f'        <joint name="rack_F_slide" type="slide" axis="0 1 0" '
        f'range="{-RACK_RANGE_M} {RACK_RANGE_M}" stiffness="{rack_Npm:.6g}" '
        f'damping="{hp.RACK_DAMPING_NSPM:.6g}" springref="{_g(preload.get("rack_F_slide", 0.0))}"/>')
    add(f'        <geom class="link" size="0.02" fromto="{_f(tl)} {_f(tr)}"/>')
    for c in hp.FRONT_CORNERS:
        lines.append(_tie_mount(c, ctx, "        ").rstrip("\n"))
    add("      </body>")
    for c in hp.REAR_CORNERS:
        lines.append(_tie_mount(c, ctx, "      ").rstrip("\n"))
    for c in hp.FRONT_CORNERS:
        lines.append(_front_corner(c, ctx).rstrip("\n"))
    for c in hp.REAR_CORNERS:
        lines.append(_rear_corner(c, ctx).rstrip("\n"))
    add("    </body>")
    add("  </worldbody>")
    add("  <tendon>")
    for c in hp.CORNERS:
        z = sizing[c]
        low = "SPRING_U" if hp.axle_of(c) == "front" else "SPRING_A"
        dlow = "SHOCK_U" if hp.axle_of(c) == "front" else "SHOCK_A"
        add(f'    <spatial name="spring_{c}" stiffness="{z["stiffness_Npm"]:.6g}" '
            f'springlength="{z["free_length_m"]:.7g}" rgba="0.9 0.5 0.1 1">')
        add(f'      <site site="SPRING_C_{c}"/><site site="{low}_{c}"/>')
        add("    </spatial>")
        add(f'    <spatial name="damper_{c}" damping="{z["damping_Nspm"]:.6g}" width="0.012" '
            'rgba="0.2 0.2 0.9 1">')
        add(f'      <site site="SHOCK_C_{c}"/><site site="{dlow}_{c}"/>')
        add("    </spatial>")
    for c in hp.CORNERS:
        add(f'    <spatial name="tierod_{c}" width="0.01" rgba="0.8 0.6 0.2 1">')
        add(f'      <site site="TIEROD_C_{c}"/><site site="TIEROD_U_{c}"/>')
        add("    </spatial>")
    for axle, (left, right) in (("front", ("FL", "FR")), ("rear", ("RL", "RR"))):
        a = arb[axle]
        # length = z_left - z_right: each hinge angle over its arm's rate d(theta)/dz
        add(f'    <fixed name="arb_{axle}" stiffness="{a["wheel_rate_Npm"]:.6g}" '
            f'damping="{a["damping_Nspm"]:.6g}">')
        add(f'      <joint joint="lca_pivot_{left}" coef="{1.0 / a["rate"][left]:.9g}"/>')
        add(f'      <joint joint="lca_pivot_{right}" coef="{-1.0 / a["rate"][right]:.9g}"/>')
        add("    </fixed>")
    add("  </tendon>")
    add("  <equality>")
    for c in hp.CORNERS:
        p = hp.corner_hardpoints(c)
        add(f'    <connect name="strut_top_{c}" body1="strut_{c}" body2="topmount_{c}" '
            f'anchor="{_f(p["SPRING_C"])}"/>' if hp.axle_of(c) == "front" else
            f'    <connect name="uca_U_{c}" body1="upright_{c}" body2="uca_{c}" '
            f'anchor="{_f(p["UCA_U"])}"/>')
    # the links themselves are rigid: their compliance is the mounts' slide
    for c in hp.CORNERS:
        add(f'    <tendon name="tierod_hold_{c}" tendon1="tierod_{c}" polycoef="0 0 0 0 0"/>')
    add("    <!-- the rigid variant (model.load_model(suspension='rigid')) activates it -->")
    add('    <joint name="rack_hold" joint1="rack_F_slide" polycoef="0 0 0 0 0" active="false"/>')
    add("  </equality>")
    add("</mujoco>")
    return "\n".join(lines) + "\n"


def anti_roll_bars(roll_Nm_per_deg: dict | None = None) -> dict:
    """Each axle's bar: roll stiffness, wheel rate, damping and the lower arms' rates."""
    out = {}
    for axle, corners in (("front", hp.FRONT_CORNERS), ("rear", hp.REAR_CORNERS)):
        roll = (roll_Nm_per_deg or {}).get(axle, hp.ANTI_ROLL_BAR_NM_PER_DEG[axle])
        k = cp.anti_roll_bar_wheel_rate_Npm(axle, roll)
        out[axle] = {"roll_Nm_per_deg": roll, "wheel_rate_Npm": k,
                     "damping_Nspm": cp.damping(k, hp.ANTI_ROLL_BAR_LOSS_FACTOR),
                     "rate": {c: _arm_rate_rad_per_m(c) for c in corners}}
    return out
