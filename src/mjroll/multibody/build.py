"""Generator of ``mjcf/suv.xml`` from the hardpoint table (``hardpoints.py``).

Run ``python -m mjroll.multibody.build`` after editing a hardpoint or a mass; the generated
file is committed and a test checks that it is up to date.

Layout of the model (why it is built this way):

* Every body's frame coincides with the chassis frame in the design position (static ride
  height), except the wheels, whose frame sits at the wheel centre with the spin axis as
  local +y. So every joint position, site and inertial position in the file is a chassis-
  frame coordinate straight from the hardpoint table: easy to read and to edit.
* The kinematic tree is opened at one ball joint per loop, closed by ``connect``
  equality constraints (MuJoCo's modelling guide: solref 0.004-0.005 for loop closures).
  Front McPherson: chassis -> strut (ball at the top mount SPRING_C) -> upright (slide
  along the strut axis) -> wheel (spin hinge); chassis -> lower arm (hinge LCA_F-LCA_B),
  closed to the upright at LCA_U; chassis -> rack_F (slide along y, held by a joint
  equality until a steering input moves it) -> tie rod (ball at TIEROD_C), closed at
  TIEROD_U. Rear double wishbone: chassis -> lower arm (hinge) -> upright (ball at LCA_U)
  -> wheel; chassis -> upper arm (hinge), closed at UCA_U; chassis -> toe link (ball at
  TIEROD_C), closed at TIEROD_U.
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

from pathlib import Path

import numpy as np

from mjroll.multibody import hardpoints as hp
from mjroll.multibody.linkage import STRUT_CM_FRACTION, CornerLinkage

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
# through and flip the upright.
ARM_RANGE_RAD = 0.45
BALL_RANGE_RAD = 0.8  # the front tie rod and strut also turn with steering later
SLIDE_RANGE_M = 0.13
RACK_RANGE_M = 0.08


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
        {"body": f"upright_{corner}", "mass": pm["upright"], "cm": p["UPRIGHT_CM"],
         "inertia": sphere_inertia(pm["upright"], 0.12)},
        {"body": f"lca_{corner}", "mass": pm["lca"], "cm": p["LCA_CM"],
         "inertia": rod_inertia(pm["lca"], 0.5 * (p["LCA_F"] + p["LCA_B"]), p["LCA_U"], 0.05)},
        {"body": f"tierod_{corner}", "mass": pm["tierod"],
         "cm": 0.5 * (p["TIEROD_C"] + p["TIEROD_U"]),
         "inertia": rod_inertia(pm["tierod"], p["TIEROD_C"], p["TIEROD_U"], 0.015)},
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
    return {"body": "rack_F", "mass": hp.RACK_MASS_KG, "cm": 0.5 * (a + b),
            "inertia": rod_inertia(hp.RACK_MASS_KG, a, b, 0.03)}


def chassis_inertial() -> dict:
    """Mass, CM and inertia of the chassis so that the whole vehicle has the target mass,
    CG (chassis-frame origin) and inertia about the CG."""
    others = [q for c in hp.CORNERS for q in parts(c)] + [rack()]
    m_o = sum(q["mass"] for q in others)
    first = sum(q["mass"] * q["cm"] for q in others)
    m_c = hp.MASS_KG - m_o
    cm_c = -first / m_c
    inertia = np.diag(hp.INERTIA_CG_KGM2).astype(float)
    for q in others + [{"mass": m_c, "cm": cm_c, "inertia": np.zeros((3, 3))}]:
        r = q["cm"]
        inertia -= q["inertia"] + q["mass"] * (r @ r * np.eye(3) - np.outer(r, r))
    return {"body": "chassis", "mass": m_c, "cm": cm_c, "inertia": inertia}


def size_suspension(corner: str) -> dict:
    """Spring stiffness and free length, damper coefficient of one corner.

    Virtual work on the corner (body fixed) with ``z`` the wheel-centre travel: the
    vertical tyre force ``F`` at the contact point balances gravity of the moving parts and
    the spring, ``F z_cp' = sum m_i g z_i' + k (L_0 - L) (-L')``. Demanding ``F(0)`` = the
    static wheel load (design pose = static equilibrium) and ``dF/dz(0)`` = the target wheel
    rate gives two linear equations in ``k`` and ``k L_0``. The damper coefficient is
    ``c = c_w (z_cp' / L_d')^2`` with ``L_d'`` the damper's motion ratio.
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
    kw = hp.WHEEL_RATE_NPM[axle]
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


def _arm(corner: str, arm: str, p: dict, q: dict, i1: str, i2: str) -> str:
    """The opening of a control-arm body (``lca``/``uca``): hinge through its two chassis
    pivots ``<ARM>_F``-``<ARM>_B``, its hardpoint sites, and two rods to the ball joint
    ``<ARM>_U``. The caller closes the body (the rear lower arm carries the upright)."""
    A = arm.upper()
    f, b, u = p[f"{A}_F"], p[f"{A}_B"], p[f"{A}_U"]
    s = f'{i1}<body name="{arm}_{corner}">\n'
    s += _inertial(q[arm], i2)
    s += (f'{i2}<joint name="{arm}_pivot_{corner}" type="hinge" pos="{_f(f)}" '
          f'axis="{_f(_unit(f - b))}" range="{-ARM_RANGE_RAD} {ARM_RANGE_RAD}"/>\n')
    s += _sites(corner, arm, i2)
    s += (f'{i2}<geom class="arm" fromto="{_f(f)} {_f(u)}"/>\n'
          f'{i2}<geom class="arm" fromto="{_f(b)} {_f(u)}"/>\n')
    return s


def _front_corner(corner: str) -> str:
    p = hp.corner_hardpoints(corner)
    q = {x["body"].split("_")[0]: x for x in parts(corner)}
    c = corner
    up = _unit(p["SPRING_C"] - p["SPRING_U"])
    ext = -up  # the strut slide axis: positive = extension (wheel drops)
    i1, i2, i3 = "      ", "        ", "          "
    s = f"{i1}<!-- {c}: McPherson strut -->\n"
    s += _arm(c, "lca", p, q, i1, i2)
    s += f"{i1}</body>\n"
    s += f'{i1}<body name="strut_{c}">\n'
    s += _inertial(q["strut"], i2)
    s += (f'{i2}<joint name="strut_top_{c}" type="ball" pos="{_f(p["SPRING_C"])}" '
          f'range="0 {BALL_RANGE_RAD}"/>\n')
    s += (f'{i2}<geom class="strut" fromto="{_f(p["SPRING_C"])} '
          f'{_f(p["SPRING_C"] + 0.6 * (p["SPRING_U"] - p["SPRING_C"]))}"/>\n')
    s += f'{i2}<body name="upright_{c}">\n'
    s += _inertial(q["upright"], i3)
    s += (f'{i3}<joint name="strut_slide_{c}" type="slide" axis="{_f(ext)}" '
          f'range="{-SLIDE_RANGE_M} {SLIDE_RANGE_M}"/>\n')
    s += _sites(c, "upright", i3)
    s += (f'{i3}<geom class="upright" fromto="{_f(p["LCA_U"])} {_f(p["SPRING_U"])}"/>\n'
          f'{i3}<geom class="damper" fromto="{_f(p["SPRING_U"])} '
          f'{_f(p["SPRING_U"] + 0.45 * (p["SPRING_C"] - p["SPRING_U"]))}"/>\n'
          f'{i3}<geom class="upright" fromto="{_f(p["SPRING_U"])} {_f(p["TIEROD_U"])}"/>\n'
          f'{i3}<geom class="upright" fromto="{_f(p["SPRING_U"])} {_f(p["SPINDLE"])}"/>\n')
    s += _wheel(c, p, q["wheel"], i3)
    s += f"{i2}</body>\n{i1}</body>\n"
    return s


def _rear_corner(corner: str) -> str:
    p = hp.corner_hardpoints(corner)
    q = {x["body"].split("_")[0]: x for x in parts(corner)}
    c = corner
    i1, i2, i3 = "      ", "        ", "          "
    s = f"{i1}<!-- {c}: double wishbone -->\n"
    s += _arm(c, "uca", p, q, i1, i2)
    s += f"{i1}</body>\n"
    s += f'{i1}<body name="tierod_{c}">\n'
    s += _inertial(q["tierod"], i2)
    s += (f'{i2}<joint name="tierod_ball_{c}" type="ball" pos="{_f(p["TIEROD_C"])}" '
          f'range="0 {BALL_RANGE_RAD}" damping="0.01"/>\n')
    s += f'{i2}<geom class="link" fromto="{_f(p["TIEROD_C"])} {_f(p["TIEROD_U"])}"/>\n'
    s += f"{i1}</body>\n"
    s += _arm(c, "lca", p, q, i1, i2)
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


def generate() -> str:
    """The text of ``mjcf/suv.xml``."""
    ch = chassis_inertial()
    rk = rack()
    tl, tr = hp.corner_hardpoints("FL")["TIEROD_C"], hp.corner_hardpoints("FR")["TIEROD_C"]
    sizing = {c: size_suspension(c) for c in hp.CORNERS}
    lines = []
    add = lines.append
    add('<!-- GENERATED by `python -m mjroll.multibody.build` from '
        'src/mjroll/multibody/hardpoints.py: edit those, not this file. -->')
    add("<!--")
    add("  mjroll midsize SUV (Davari et al. 2017, Table 2): McPherson front, double wishbone")
    add("  rear. Hardpoints: BMW E90 corners (SAE 2007-01-0818 via Project Chrono) moved to the")
    add("  SUV's wheel positions (wheelbase 2.774 m, track 1.60 m, static loaded radius), inner")
    add("  tie-rod / toe-link points re-tuned for bump steer: see hardpoints.py.")
    add("  Chassis frame = world frame at design: origin at the whole-vehicle CG, road at z = -h.")
    add("  Collision is off: tyre forces are applied by mjroll (contact.py), not MuJoCo contacts.")
    add("  Static toe/camber are applied at load time by mjroll.multibody.model (wheel shim).")
    for c in hp.CORNERS:
        z = sizing[c]
        add(f"  {c}: spring k = {z['stiffness_Npm']:.1f} N/m, free length {z['free_length_m']:.4f} m"
            f" (preload {z['preload_N']:.0f} N), motion ratio {z['motion_ratio']:.4f};"
            f" damper c = {z['damping_Nspm']:.1f} N s/m (MR {z['damper_motion_ratio']:.4f})")
    add("-->")
    add('<mujoco model="mjroll_suv">')
    add('  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>')
    add(f'  <option timestep="{TIMESTEP_S}" integrator="{INTEGRATOR}" solver="Newton" '
        'iterations="50" tolerance="1e-10"/>')
    add('  <visual><global offwidth="1280" offheight="720"/></visual>')
    add("  <default>")
    add('    <geom contype="0" conaffinity="0" group="1" rgba="0.6 0.6 0.65 1"/>')
    add('    <site size="0.012" group="4" rgba="1 0.2 0.2 1"/>')
    add(f'    <equality solref="{_f(EQ_SOLREF)}" solimp="{_f(EQ_SOLIMP)}"/>')
    add('    <joint damping="0" armature="0"/>')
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
        f'range="{-RACK_RANGE_M} {RACK_RANGE_M}"/>')
    add(f'        <geom class="link" size="0.02" fromto="{_f(tl)} {_f(tr)}"/>')
    for c in hp.FRONT_CORNERS:
        lines.append(_sites(c, "rack", "        ").rstrip("\n"))
    for c in hp.FRONT_CORNERS:
        p = hp.corner_hardpoints(c)
        q = {x["body"].split("_")[0]: x for x in parts(c)}
        add(f'        <body name="tierod_{c}">')
        lines.append(_inertial(q["tierod"], "          ").rstrip("\n"))
        add(f'          <joint name="tierod_ball_{c}" type="ball" pos="{_f(p["TIEROD_C"])}" '
            f'range="0 {BALL_RANGE_RAD}" damping="0.01"/>')
        add(f'          <geom class="link" fromto="{_f(p["TIEROD_C"])} {_f(p["TIEROD_U"])}"/>')
        add("        </body>")
    add("      </body>")
    for c in hp.FRONT_CORNERS:
        lines.append(_front_corner(c).rstrip("\n"))
    for c in hp.REAR_CORNERS:
        lines.append(_rear_corner(c).rstrip("\n"))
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
    add("  </tendon>")
    add("  <equality>")
    for c in hp.CORNERS:
        p = hp.corner_hardpoints(c)
        add(f'    <connect name="lca_U_{c}" body1="upright_{c}" body2="lca_{c}" '
            f'anchor="{_f(p["LCA_U"])}"/>' if hp.axle_of(c) == "front" else
            f'    <connect name="uca_U_{c}" body1="upright_{c}" body2="uca_{c}" '
            f'anchor="{_f(p["UCA_U"])}"/>')
        add(f'    <connect name="tierod_U_{c}" body1="upright_{c}" body2="tierod_{c}" '
            f'anchor="{_f(p["TIEROD_U"])}"/>')
    add('    <joint name="rack_hold" joint1="rack_F_slide" polycoef="0 0 0 0 0"/>')
    add("  </equality>")
    add("</mujoco>")
    return "\n".join(lines) + "\n"


def default_path() -> Path:
    return Path(__file__).resolve().parents[3] / "mjcf" / "suv.xml"


def main() -> None:
    path = default_path()
    text = generate()
    from mjroll.output import write_text

    write_text(path, text)
    path.chmod(0o644)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
