"""A small test vehicle for the multibody loop: a box chassis on a free joint, four corners
on vertical slide joints (the suspension spring and damper), wheels on spin hinges.

Masses, wheel base, CG height, rates and damping are the paper's SUV (Table 2); static toe
and camber are fixed rotations of the corner bodies. Used until (and besides) mjcf/suv.xml.
"""

from __future__ import annotations

import math

import mujoco

G = 9.81
MASS = 1936.0
LF, LR, H = 1.301, 1.473, 0.506
TRACK = 1.60
UNSPRUNG = 45.0
WHEEL_MASS = 24.0
WHEEL_IYY = 1.2
R0 = 0.367
KT = 250e3
K = {"F": 16500.0, "R": 28000.0}
C = {"F": 4500.0, "R": 3500.0}


def static_load(corner):
    arm = LR if corner[0] == "F" else LF
    return MASS * G * arm / (2 * (LF + LR))


def build_xml(toe_deg=0.0, camber_deg=0.0, timestep=0.002, integrator="implicitfast"):
    sprung = MASS - 4 * UNSPRUNG
    # chassis box inertia so that the whole car has roughly the paper's inertia
    parts = []
    for corner, x, y in (("FL", LF, TRACK / 2), ("FR", LF, -TRACK / 2),
                         ("RL", -LR, TRACK / 2), ("RR", -LR, -TRACK / 2)):
        ax = corner[0]
        fz = static_load(corner)
        zc = R0 - fz / KT - H  # wheel centre relative to the CG, at static load
        sprung_corner = fz - UNSPRUNG * G
        springref = -sprung_corner / K[ax]  # spring pushes the wheel down (q < 0)
        side = 1.0 if corner[1] == "L" else -1.0
        toe = math.radians(toe_deg) * (-side)      # toe-in: left wheel yaws right (-z)
        camb = -math.radians(camber_deg) * side    # negative camber: left top leans inboard
        parts.append(f"""
      <body name="upright_{corner}" pos="{x} {y} {zc}" euler="{math.degrees(camb)} 0 {math.degrees(toe)}">
        <joint name="susp_{corner}" type="slide" axis="0 0 1" stiffness="{K[ax]}"
               springref="{springref}" damping="{C[ax]}" range="-0.15 0.15" limited="true"/>
        <inertial pos="0 0 0" mass="{UNSPRUNG - WHEEL_MASS}" diaginertia="0.5 0.5 0.5"/>
        <body name="wheel_{corner}">
          <joint name="spin_{corner}" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 0" mass="{WHEEL_MASS}" diaginertia="0.7 {WHEEL_IYY} 0.7"/>
          <geom type="cylinder" size="{R0} 0.1" euler="90 0 0" contype="0" conaffinity="0"/>
        </body>
      </body>""")
    return f"""<mujoco model="testcar">
  <option timestep="{timestep}" integrator="{integrator}" gravity="0 0 {-G}"/>
  <worldbody>
    <geom name="road" type="plane" size="50 50 0.1" contype="0" conaffinity="0"/>
    <body name="chassis" pos="0 0 {H}">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="{sprung}" diaginertia="1200 3000 3900"/>
      <geom type="box" size="1.5 0.7 0.3" contype="0" conaffinity="0"/>
      {''.join(parts)}
    </body>
  </worldbody>
</mujoco>"""


def build(toe_deg=0.0, camber_deg=0.0, timestep=0.002, integrator="implicitfast"):
    m = mujoco.MjModel.from_xml_string(build_xml(toe_deg, camber_deg, timestep, integrator))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d
