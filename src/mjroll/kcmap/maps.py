"""The K&C maps of the multibody SUV: measured on its virtual K&C rig, cached by content.

What a K&C-table vehicle needs of a suspension, measured on the body-fixed multibody car of
the vehicle in effect (:class:`mjroll.multibody.kc.StaticRig`: every point the exact static
equilibrium of MuJoCo's own forces, bushings, coils, anti-roll bars and gravity included),
per corner and against the wheel travel ``z`` (the wheel centre's height in the body frame,
+ in bump) and, at the front, the rack ``r`` (the held steering wheel's rack position, + to
the left):

* the wheel centre's position ``C(z, r) = C0 + (dx, dy, z)`` (body frame, from its design
  position ``C0``);
* the wheel's orientation on the body, ``R(z, r) = exp([phi]x) R_shim``: ``phi`` the
  rotation vector of the wheel carrier (the upright, with the wheel locked to it) from its
  design orientation, ``R_shim`` the static toe and camber (applied when the vehicle is
  built, :func:`mjroll.multibody.linkage.shim_rotation`). ``phi`` holds toe and camber and
  the carrier's rotation about the spin axis (its side-view pitch), so that the contact
  point's path, and with it the anti-dive, anti-lift and jacking, follows from the maps;
* the suspension's generalised force on the travel ``Q_s(z, r)`` [N]: from the pad force of
  the rig's bounce test by virtual work, ``Q_s = m_u g - F_pad dP_z/dz`` (``m_u`` the mass
  that moves with the travel in the K&C vehicle, ``dP_z/dz`` the vertical speed of the
  contact point, a point of the locked wheel, per unit travel): the coil, the bushings in
  series, the arms' torsional rates and the linkage's weight, so that the K&C vehicle on
  the rig carries the rig's pad force at every travel;
* the wheel damping ``c(z, r)`` [N s/m]: the multibody car's dissipation along the bounce
  path (dampers, bushings, rack) over the travel speed squared, ``-a . f_damper(a)`` with
  ``a = dq/dz`` the linkage's velocity per unit travel.

Per axle (the rig's force tests at the design state and with all pads raised by each of
``COMPLIANCE_TRAVEL_M``, a central difference of +-``COMPLIANCE_STEPS``): the compliance
matrix ``dX = C(z) L``, ``compliance`` the design state's, ``compliance_by_travel`` the
table the kernels interpolate in each axle's mean travel. The carriers' wind-up under the
brake's reaction (a moment about the spin axis, ``WINDUP_MY_NM`` on every wheel) beyond the
linear compliance: ``windup_remainder``, interpolated in the axle's mean moment. ``L`` is the load each wheel's
carrier takes, in the body frame: the force at the wheel centre (x, y), the moments about
the centre's x and z axes (what the bearing passes on of the tyre's moments) and the moment
about the spin axis (y: the brake's reaction; a drive torque goes to the body); ``X`` holds
each wheel's ``phi`` and centre displacement. Both wheels of an axle are loaded and
measured: the rack couples them. The anti-roll bar per axle as the generalised force
``-k_b (z_L - z_R)`` on the left travel (and its negative on the right), ``k_b`` from the
rig's roll test less what the bounce maps give in roll. The masses: per corner the
multibody car's kinetic energy of the bounce motion, ``a^T M a`` (the unsprung mass the
travel moves: wheel, upright, parts of arms, strut and links); the body keeps the rest of
the mass, so the whole car has the multibody car's mass, centre of mass and inertia tensor.

Conventions: ISO 8855 (x forward, y left, z up), the body frame of the multibody model
(origin at the design CG), SI units. Toe-in positive, camber negative when the top leans
inboard (relative to the body), as ``mjroll kc``.

The maps are computed for the vehicle in effect (the default SUV or a vehicle file's
``[suspension]``: variant and overrides) and cached in ``<cache>/kcmap/<key>.npz``
(:func:`mjroll.resources.cache_root`); the key hashes the suspension's inputs and the
source of every file that derives them (this module, the multibody package, the MJCF), so
a changed bushing gives new maps and the same inputs never derive twice.
:func:`write_maps` writes them as JSON for inspection or another tool (format in
docs/kcmap.md).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import mujoco
import numpy as np

from mjroll.multibody import hardpoints as hp

#: the rig's pad displacements of the bounce maps [m]: +-90 mm in 15 mm steps
TRAVEL_M = tuple(np.round(np.linspace(-0.09, 0.09, 13), 6))
#: the rack lines of the front maps [m] (+ to the left; 10 mm of rack are about 2.9 deg of
#: road-wheel steer)
RACK_M = (-0.03, -0.015, 0.0, 0.015, 0.03)
#: the force tests of the compliance: force at the wheel centre [N], moments [N m]
COMPLIANCE_STEPS = {"fx": 1000.0, "fy": 1000.0, "mx": 200.0, "my": 300.0, "mz": 100.0}
#: the pad travels (both axles in bounce) at which the compliance is measured [m]: the
#: linkage's lever arms and the bushings' directions move with the travel (the front brake
#: steer falls 3 % over 8 mm of bump, its toe per unit moment about the spin axis 16 % from
#: -30 to +30 mm), so the kernels interpolate the matrices linearly in each axle's mean
#: travel (clamped at the ends; at +-15 mm the front's toe per unit moment within 0.3 % of
#: the rig's)
COMPLIANCE_TRAVEL_M = (-0.03, 0.0, 0.03)
#: the corrections of the pad's point of action in the compliance and wind-up tests (see
#: :func:`_solve_on_tyre_points`); one leaves a tenth of the correction (of the rear
#: wind-up's 10 %: 1 %)
PAD_POINT_ITERATIONS = 1
#: the wind-up tests: every wheel braked, a longitudinal force at its contact point, given
#: as the moment about the spin axis it puts on the carrier [N m] (the brake's reaction,
#: ``-h F_x``). The carrier's response is far from linear at the rear (its toe against the
#: moment is nearly a parabola: 0.024 rad of wind-up at 324 N m, braking at 2.8 m/s^2), so
#: the kernels add what the linear compliance leaves out, from this table (linear between
#: its points; beyond its ends the last point's remainder)
WINDUP_MY_NM = tuple(float(v) for v in np.linspace(-1600.0, 1600.0, 33))
LOADS = ("fx", "fy", "mx", "my", "mz")
#: the roll test of the anti-roll bars [rad]
ROLL_STEP_RAD = math.radians(0.5)
#: per corner and point of the maps: wheel-centre offset (x, y), carrier rotation (3), the
#: suspension's generalised force on the travel, the wheel damping
QUANTITIES = ("dx_m", "dy_m", "phi_x_rad", "phi_y_rad", "phi_z_rad", "spring_N",
              "damping_Nspm")
#: the outputs of the compliance, per wheel: carrier rotation, wheel-centre displacement
DEFLECTIONS = ("phi_x_rad", "phi_y_rad", "phi_z_rad", "dx_m", "dy_m", "dz_m")
FORMAT = "mjroll-kcmap 1"
#: the hub's own principal inertia (a small share of the unsprung parts' rotational inertia,
#: which rotates with the body; MuJoCo needs a moving body to have one), kg m^2
HUB_INERTIA_KGM2 = 0.01

GRAVITY_MPS2 = hp.GRAVITY_MPS2


@dataclass
class KcMaps:
    """The maps of one suspension (module docstring). Arrays, SI units, corners FL, FR, RL,
    RR; ``curves[c, k, j, q]``: corner ``c``, rack line ``k`` (the rear corners repeat their
    one line), travel ``travel_m[j]``, quantity ``QUANTITIES[q]``."""

    suspension: str
    overrides: dict | None
    key: str
    alignment_rad: dict             # the static alignment of the car they are for (the maps
    #                                 are measured at the design alignment: maps_for)
    travel_m: np.ndarray            # (nz,) uniform
    rack_m: np.ndarray              # (nr,) uniform
    curves: np.ndarray              # (4, nr, nz, NQ)
    compliance: np.ndarray          # (2, 12, 10) per axle: (L X, R X) x (L L, R L)
    compliance_travel_m: np.ndarray    # (ncz,) uniform: the pad travels of the matrices
    compliance_by_travel: np.ndarray   # (ncz, 2, 12, 10) the matrices at those travels
    windup_my_Nm: np.ndarray        # (nm,) uniform: the wind-up tests' moments
    windup_remainder: np.ndarray    # (nm, 2, 12) their deflections less the linear ones
    anti_roll_Npm: np.ndarray       # (2,) front, rear: k_b
    design_wc_m: np.ndarray         # (4, 3) the wheel centres at design, body frame
    contact_offset_m: np.ndarray    # (4, 3) the rig's contact point from the wheel centre
    hub_mass_kg: np.ndarray         # (4,) the travel's mass besides the wheel
    wheel_mass_kg: np.ndarray       # (4,)
    wheel_inertia_kgm2: np.ndarray  # (4, 3) principal, wheel frame (x, y = spin, z)
    chassis_mass_kg: float
    chassis_com_m: np.ndarray       # (3,) body frame
    chassis_inertia_kgm2: np.ndarray  # (3, 3) about its centre of mass, body frame
    total_mass_kg: float
    rig: dict = field(default_factory=dict)   # the rig's raw figures the maps came from

    # -- derived figures (what the maps say a K&C rig would measure) -----------------------
    def line(self, corner: str, rack_m: float = 0.0) -> np.ndarray:
        """The (nz, NQ) curves of ``corner`` at the rack line nearest ``rack_m``."""
        c = hp.CORNERS.index(corner)
        k = int(np.argmin(np.abs(self.rack_m - rack_m)))
        return self.curves[c, k]

    def to_json(self) -> dict:
        """The maps as the JSON document of :func:`write_maps` (docs/kcmap.md)."""
        from mjroll.multibody.linkage import shim_rotation

        deg = math.degrees(1.0)
        corners = {}
        al = self.alignment_rad
        for i, c in enumerate(hp.CORNERS):
            axle = hp.axle_of(c)
            shim = shim_rotation(c, al[f"toe_{axle}_rad"], al[f"camber_{axle}_rad"])
            lines = range(len(self.rack_m)) if hp.axle_of(c) == "front" else [
                int(np.argmin(np.abs(self.rack_m)))]
            rows = []
            for k in lines:
                for j, z in enumerate(self.travel_m):
                    q = dict(zip(QUANTITIES, self.curves[i, k, j].tolist()))
                    toe, camber = _toe_camber(q["phi_x_rad"], q["phi_y_rad"], q["phi_z_rad"],
                                              hp.side_sign(c), shim)
                    rows.append({
                        "rack_mm": 1e3 * float(self.rack_m[k]) if hp.axle_of(c) == "front"
                        else 0.0,
                        "travel_mm": 1e3 * float(z), "toe_deg": toe * deg,
                        "camber_deg": camber * deg,
                        "carrier_rotation_deg": [q["phi_x_rad"] * deg, q["phi_y_rad"] * deg,
                                                 q["phi_z_rad"] * deg],
                        "wheel_centre_mm": [1e3 * (self.design_wc_m[i, 0] + q["dx_m"]),
                                            1e3 * (self.design_wc_m[i, 1] + q["dy_m"]),
                                            1e3 * (self.design_wc_m[i, 2] + z)],
                        "spring_force_N": q["spring_N"],
                        "damping_Nspm": q["damping_Nspm"]})
            corners[c] = {"rows": rows, "hub_mass_kg": float(self.hub_mass_kg[i]),
                          "wheel_mass_kg": float(self.wheel_mass_kg[i]),
                          "wheel_inertia_kgm2": self.wheel_inertia_kgm2[i].tolist(),
                          "design_wheel_centre_mm": (1e3 * self.design_wc_m[i]).tolist()}
        comp = {}
        for a, axle in enumerate(("front", "rear")):
            left, right = (hp.FRONT_CORNERS if axle == "front" else hp.REAR_CORNERS)
            comp[axle] = {
                "rows": [f"{w}.{d}" for w in (left, right) for d in DEFLECTIONS],
                "columns": [f"{w}.{ld}" for w in (left, right) for ld in
                            ("fx_N", "fy_N", "mx_Nm", "my_Nm", "mz_Nm")],
                "matrix": self.compliance[a].tolist(),
                "travel_mm": (1e3 * self.compliance_travel_m).tolist(),
                "matrix_by_travel": self.compliance_by_travel[:, a].tolist(),
                "windup_my_Nm": self.windup_my_Nm.tolist(),
                "windup_remainder": self.windup_remainder[:, a].tolist()}
        return {
            "format": FORMAT, "suspension": self.suspension, "overrides": self.overrides,
            "key": self.key,
            "static_alignment_deg": {k.replace("_rad", "_deg"): math.degrees(v)
                                     for k, v in self.alignment_rad.items()},
            "conventions": "ISO 8855 body frame (x forward, y left, z up; origin at the "
                           "design CG); travel + in bump (wheel-centre height in the body "
                           "frame); rack + to the left; toe-in +, camber - when the top "
                           "leans inboard (relative to the body), the static alignment "
                           "included; carrier_rotation the rotation vector of the wheel "
                           "carrier from its design orientation (body frame, static "
                           "alignment excluded); spring_force the "
                           "suspension's generalised force on the travel (+ up on the wheel); "
                           "compliance in rad, m per N, N m (body frame, per wheel)",
            "units": {"travel": "mm", "rack": "mm", "angles": "deg", "positions": "mm",
                      "forces": "N", "damping": "N s/m", "compliance": "SI (rad or m per "
                      "N or N m)", "anti_roll": "N/m of left-right travel difference"},
            "corners": corners,
            "compliance": comp,
            "anti_roll_bar_Npm": {"front": float(self.anti_roll_Npm[0]),
                                  "rear": float(self.anti_roll_Npm[1])},
            "body": {"mass_kg": self.chassis_mass_kg,
                     "centre_of_mass_mm": (1e3 * self.chassis_com_m).tolist(),
                     "inertia_kgm2": self.chassis_inertia_kgm2.tolist()},
            "total_mass_kg": self.total_mass_kg,
            "rig": self.rig,
        }


def _toe_camber(px: float, py: float, pz: float, side: float,
                shim=None) -> tuple[float, float]:
    """Toe-in and camber [rad] of a wheel whose carrier is turned by the rotation vector
    ``(px, py, pz)`` from the design orientation (the wheel turned by ``shim`` on it, the
    static alignment; spin axis +y without)."""
    from mjroll.multibody.linkage import rotation_matrix, toe_camber_from_axis

    R = rotation_matrix(np.array([px, py, pz]))
    a = (R if shim is None else R @ shim)[:, 1]
    return toe_camber_from_axis(float(a[0]), float(a[1]), float(a[2]), side)


def _log_rotation(R: np.ndarray) -> np.ndarray:
    """The rotation vector of the rotation matrix ``R`` (|angle| < pi)."""
    c = max(-1.0, min(1.0, 0.5 * (float(np.trace(R)) - 1.0)))
    th = math.acos(c)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-8:
        return 0.5 * v
    return th / (2.0 * math.sin(th)) * v


def _rotation(phi) -> np.ndarray:
    from mjroll.multibody.linkage import rotation_matrix

    return rotation_matrix(np.asarray(phi, dtype=float))


def left_jacobian(phi: np.ndarray) -> np.ndarray:
    """``J_l(phi)``: the angular velocity of ``exp([phi]x)`` is ``J_l(phi) dphi/dt``."""
    th = float(np.linalg.norm(phi))
    K = np.array([[0.0, -phi[2], phi[1]], [phi[2], 0.0, -phi[0]], [-phi[1], phi[0], 0.0]])
    if th < 1e-8:
        return np.eye(3) + 0.5 * K
    return (np.eye(3) + (1.0 - math.cos(th)) / th ** 2 * K
            + (th - math.sin(th)) / th ** 3 * K @ K)


# ---------------------------------------------------------------------------- the rig
class _Probe:
    """What the maps read of the rig's state: per corner the wheel centre (body frame), the
    wheel's orientation, the contact point, the pad force; the linkage's velocity between
    two states; the corners' dofs."""

    def __init__(self, rig):
        self.rig = rig
        m = rig.model
        self.origin = rig.data.xpos[rig.info.chassis_body].copy()
        self.R0 = {c: rig.data.xmat[rig.info.wheel_body[c]].reshape(3, 3).copy()
                   for c in hp.CORNERS}
        # the dofs of each corner (joint names end with the corner); the rack's are shared
        self.dofs = {c: [] for c in hp.CORNERS}
        self.shared = {}
        for j in range(m.njnt):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or ""
            n = {mujoco.mjtJoint.mjJNT_BALL: 3, mujoco.mjtJoint.mjJNT_FREE: 6}.get(
                int(m.jnt_type[j]), 1)
            dofs = list(range(int(m.jnt_dofadr[j]), int(m.jnt_dofadr[j]) + n))
            corner = next((c for c in hp.CORNERS if name.endswith(c)), None)
            if corner is not None:
                self.dofs[corner] += dofs
            else:   # the rack: half to each front wheel
                for k in dofs:
                    self.shared[k] = hp.FRONT_CORNERS

    def state(self) -> dict:
        rig, d = self.rig, self.rig.data
        out = {}
        for i, c in enumerate(hp.CORNERS):
            wc = rig.wheel_centre(c) - self.origin
            R = d.xmat[rig.info.wheel_body[c]].reshape(3, 3) @ self.R0[c].T
            out[c] = {"wc": wc, "phi": _log_rotation(R),
                      "cp": rig.contact_point(c) - self.origin,
                      "pad": float(rig.f_pad[i])}
        return out

    def qpos(self) -> np.ndarray:
        return self.rig.data.qpos.copy()

    def velocity(self, q1: np.ndarray, q0: np.ndarray, dt: float) -> np.ndarray:
        v = np.zeros(self.rig.model.nv)
        mujoco.mj_differentiatePos(self.rig.model, v, dt, q0, q1)
        return v

    def per_corner(self, a: np.ndarray, f: np.ndarray) -> dict:
        """``sum a_k f_k`` over each corner's dofs (the shared ones split)."""
        out = {c: float(np.dot(a[self.dofs[c]], f[self.dofs[c]])) for c in hp.CORNERS}
        for k, corners in self.shared.items():
            for c in corners:
                out[c] += float(a[k] * f[k]) / len(corners)
        return out

    def damping_and_mass(self, q: np.ndarray, a: np.ndarray) -> tuple[dict, dict]:
        """At the pose ``q`` with the linkage moving at ``a``: per corner the dissipated
        power ``-a . f_damper(a)`` and twice the kinetic energy ``a . M a``."""
        m, d = self.rig.model, self.rig.data
        saved = d.qpos.copy()
        try:
            d.qpos[:] = q
            d.qvel[:] = a
            mujoco.mj_forward(m, d)
            power = self.per_corner(a, -np.asarray(d.qfrc_damper))
            M = np.zeros((m.nv, m.nv))
            mujoco.mj_fullM(m, d, M)
            energy = self.per_corner(a, M @ a)
        finally:
            d.qvel[:] = 0.0
            d.qpos[:] = saved
            mujoco.mj_forward(m, d)
        return power, energy


def _solve_line(rig, probe, rack: float) -> list:
    """The bounce sweep at one rack position, by continuation outwards from the design
    state: per pad step the state and the pose (qpos)."""
    zs = list(TRAVEL_M)
    i0 = zs.index(0.0)
    out = [None] * len(zs)
    for order in (range(i0, len(zs)), range(i0, -1, -1)):
        rig.reset()
        for j in order:
            rig.solve(pad_dz_m={c: zs[j] for c in hp.CORNERS}, rack_m=rack)
            out[j] = (probe.state(), probe.qpos())
    rig.reset()
    return out


def design_rig(suspension: str = "compliant", overrides: dict | None = None, alignment=None):
    """The K&C rig (:class:`mjroll.multibody.kc.StaticRig`) the maps are measured on: the
    pads at the tyres' contact points of the design state (a cambered wheel's lowest point,
    where the tyre element puts the load and where the model's preloads were balanced), so
    that the rig's design state is the car's."""
    from mjroll.multibody.contact import flat_road_contact
    from mjroll.multibody.kc import StaticRig

    rig = StaticRig(suspension, overrides, alignment=alignment)
    d0 = rig.data
    road_z = float(d0.xpos[rig.info.chassis_body][2]) - hp.CG_HEIGHT_M
    for c in hp.CORNERS:
        b = rig.info.wheel_body[c]
        rot = d0.xmat[b].reshape(3, 3)
        g = flat_road_contact(*rig.wheel_centre(c), rot[0, 1], rot[1, 1], rot[2, 1],
                              road_z_m=road_z)
        rig.cp_local[c] = rot.T @ (np.array([g.px, g.py, g.pz]) - d0.xpos[b])
        rig.z0[c] = float(rig.contact_point(c)[2])
    return rig


def _tyre_point(rig, corner: str) -> np.ndarray:
    """Where the tyre element puts the vertical force of ``corner`` at the rig's state: the
    point of the wheel plane below the centre at the pad's height (``C + h d``, ``d`` the
    wheel plane's downward direction across the spin axis,
    :func:`mjroll.multibody.tyre_element.wheel_geometry`), world frame."""
    R = rig.data.xmat[rig.info.wheel_body[corner]].reshape(3, 3)
    s = R[:, 1]
    x = np.cross(s, (0.0, 0.0, 1.0))
    x /= np.linalg.norm(x)
    d = np.cross(s, x)
    c = rig.wheel_centre(corner)
    return c + (c[2] - rig.contact_point(corner)[2]) / -d[2] * d


def _solve_on_tyre_points(rig, loads: dict, pad_dz_m: dict | None = None) -> None:
    """The rig's equilibrium under ``loads`` with the pads' forces acting where a tyre's
    would. The rig's pad holds a point of the (locked) wheel, which turns with the
    carrier's wind-up under a moment about the spin axis (0.025 rad at the rear for the
    brake's reaction at 2.8 m/s^2); the car's tyre keeps its contact below the wheel
    centre. The pad's force at the turned point adds ``h phi_y F_z`` to the wind-up (a
    tenth of the rear's, a fiftieth of the front's), which the car has not: each corner
    takes the moment ``(P_tyre - P_pad) x F_pad`` too, the pads' forces of the last solve
    (:data:`PAD_POINT_ITERATIONS` corrections)."""
    rig.solve(loads=loads, pad_dz_m=pad_dz_m)
    for _ in range(PAD_POINT_ITERATIONS):
        corrected = {}
        for i, c in enumerate(hp.CORNERS):
            ld = dict(loads.get(c, {}))
            dm = np.cross(_tyre_point(rig, c) - rig.contact_point(c),
                          (0.0, 0.0, float(rig.f_pad[i])))
            ld["moment"] = tuple(np.asarray(ld.get("moment", (0.0, 0.0, 0.0)), float) + dm)
            corrected[c] = ld
        rig.solve(loads=corrected, pad_dz_m=pad_dz_m)


def derive_maps(suspension: str = "compliant", overrides: dict | None = None,
                progress=None, alignment=None) -> KcMaps:
    """Measure the maps on the rig (module docstring); a few hundred static solves, 15-25 s.
    ``progress(fraction)`` is called as the solves go. ``alignment``: the rig's static
    alignment (default the design's, where :func:`maps_for` measures; another one only to
    compare, docs/kcmap.md: the maps' key does not hold it)."""
    from scipy.interpolate import CubicSpline

    from mjroll.vehicle import Alignment

    al = alignment or Alignment()
    rig = design_rig(suspension, overrides, al)
    probe = _Probe(rig)
    m = rig.model
    n_solves = (len(RACK_M) * len(TRAVEL_M) + (2 * 2 * len(LOADS) * len(COMPLIANCE_TRAVEL_M)
                + len(WINDUP_MY_NM)) * (1 + PAD_POINT_ITERATIONS) + len(COMPLIANCE_TRAVEL_M)
                + 1)
    done = [0]

    def tick(k=1):
        done[0] += k
        if progress is not None:
            progress(min(1.0, done[0] / n_solves))

    # -- the bounce maps, one rack line after another --------------------------------------
    lines = []
    for r in RACK_M:
        lines.append(_solve_line(rig, probe, r))
        tick(len(TRAVEL_M))
    k0 = RACK_M.index(0.0)
    design = lines[k0][TRAVEL_M.index(0.0)][0]
    wc0 = np.array([design[c]["wc"] for c in hp.CORNERS])
    # -- the travel's mass: the kinetic energy of the bounce motion at the design state ---
    base = lines[k0]
    j0 = TRAVEL_M.index(0.0)
    h = TRAVEL_M[j0 + 1] - TRAVEL_M[j0]
    a0 = probe.velocity(base[j0 + 1][1], base[j0 - 1][1], 2.0 * h)
    dz0 = {c: (base[j0 + 1][0][c]["wc"][2] - base[j0 - 1][0][c]["wc"][2]) / (2.0 * h)
           for c in hp.CORNERS}
    _, energy = probe.damping_and_mass(base[j0][1], a0)
    m_travel = {c: energy[c] / dz0[c] ** 2 for c in hp.CORNERS}
    wheel_mass = {c: float(m.body_mass[rig.info.wheel_body[c]]) for c in hp.CORNERS}
    wheel_inertia = {c: np.array(m.body_inertia[rig.info.wheel_body[c]], dtype=float)
                     for c in hp.CORNERS}
    hub_mass = {c: m_travel[c] - wheel_mass[c] for c in hp.CORNERS}
    # -- the curves on the uniform travel grid -----------------------------------------------
    z_grid = np.array(TRAVEL_M)
    nz, nr = len(TRAVEL_M), len(RACK_M)
    curves = np.zeros((4, nr, nz, len(QUANTITIES)))
    velocities = [_line_velocities(probe, line, h) for line in lines]
    for k in range(nr):
        for i, c in enumerate(hp.CORNERS):
            # the rear corners do not see the rack: their one line (the design rack's)
            kk = k if hp.axle_of(c) == "front" else k0
            src, vel = lines[kk], velocities[kk]
            z = np.array([p[0][c]["wc"][2] - wc0[i, 2] for p in src])
            order = np.argsort(z)
            z = z[order]
            dx = np.array([p[0][c]["wc"][0] - wc0[i, 0] for p in src])[order]
            dy = np.array([p[0][c]["wc"][1] - wc0[i, 1] for p in src])[order]
            phi = np.array([p[0][c]["phi"] for p in src])[order]
            pad = np.array([p[0][c]["pad"] for p in src])[order]
            rel = np.array([p[0][c]["cp"] - p[0][c]["wc"] for p in src])[order]
            # the dissipation along the bounce path per unit travel speed squared (the
            # velocities are per unit pad travel: divided by dz/dp squared)
            dzdp = CubicSpline(np.array(TRAVEL_M), np.array(
                [p[0][c]["wc"][2] for p in src])).derivative()(np.array(TRAVEL_M))
            damp = np.array([probe.damping_and_mass(src[j][1], vel[j])[0][c] / dzdp[j] ** 2
                             for j in range(nz)])[order]
            sx = CubicSpline(z, dx)
            sy = CubicSpline(z, dy)
            sphi = CubicSpline(z, phi, axis=0)
            dphi = sphi.derivative()
            srel = CubicSpline(z, rel, axis=0)
            # the suspension's generalised force on the travel: Q_s = m_u g - F_pad dP_z/dz
            jpz = []
            for zz in z:
                om = left_jacobian(sphi(zz)) @ dphi(zz)
                dc = np.array([float(sx.derivative()(zz)), float(sy.derivative()(zz)), 1.0])
                jpz.append((dc + np.cross(om, srel(zz)))[2])
            spring = m_travel[c] * GRAVITY_MPS2 - pad * np.array(jpz)
            curves[i, k, :, 0] = sx(z_grid)
            curves[i, k, :, 1] = sy(z_grid)
            curves[i, k, :, 2:5] = sphi(z_grid)
            curves[i, k, :, 5] = CubicSpline(z, spring)(z_grid)
            curves[i, k, :, 6] = CubicSpline(z, damp)(z_grid)
    contact_offset = np.array([design[c]["cp"] - design[c]["wc"] for c in hp.CORNERS])
    # -- compliance: each load on each wheel (front and rear wheel of a side together), at
    # each travel of COMPLIANCE_TRAVEL_M (all pads raised by it)
    comp_z = np.zeros((len(COMPLIANCE_TRAVEL_M), 2, 12, 10))
    for zi, zc in enumerate(COMPLIANCE_TRAVEL_M):
        pads = {c: zc for c in hp.CORNERS}
        rig.reset()
        rig.solve(pad_dz_m=pads)
        tick()
        # each test from the unloaded state at this travel
        start = (rig.data.qpos.copy(), rig.lam.copy(), rig.f_pad.copy())
        for side_i, (fc, rc) in enumerate((("FL", "RL"), ("FR", "RR"))):
            for li, load in enumerate(LOADS):
                step = COMPLIANCE_STEPS[load]
                res = []
                for sgn in (1.0, -1.0):
                    v = np.zeros(3)
                    v["xyz".index(load[1])] = sgn * step
                    ld = ({"force": tuple(v), "at": "centre"} if load[0] == "f"
                          else {"moment": tuple(v)})
                    rig.data.qpos[:] = start[0]
                    rig.lam, rig.f_pad = start[1].copy(), start[2].copy()
                    _solve_on_tyre_points(rig, {fc: ld, rc: ld}, pads)
                    res.append(probe.state())
                    tick(1 + PAD_POINT_ITERATIONS)
                for a, axle in enumerate((hp.FRONT_CORNERS, hp.REAR_CORNERS)):
                    for wi, w in enumerate(axle):
                        dphi_ = (res[0][w]["phi"] - res[1][w]["phi"]) / (2.0 * step)
                        dwc = (res[0][w]["wc"] - res[1][w]["wc"]) / (2.0 * step)
                        comp_z[zi, a, 6 * wi:6 * wi + 3, 5 * side_i + li] = dphi_
                        comp_z[zi, a, 6 * wi + 3:6 * wi + 6, 5 * side_i + li] = dwc
    comp = comp_z[COMPLIANCE_TRAVEL_M.index(0.0)].copy()
    # -- the wind-up: every wheel braked, the force at its contact point that puts the moment
    # my about the spin axis on the carrier, outwards from the design state; less what the
    # linear compliance gives of that load (force at the centre and its moment)
    windup = np.zeros((len(WINDUP_MY_NM), 2, 12))
    jm = WINDUP_MY_NM.index(0.0)
    rel = {c: design[c]["cp"] - design[c]["wc"] for c in hp.CORNERS}
    for order in (range(jm + 1, len(WINDUP_MY_NM)), range(jm - 1, -1, -1)):
        rig.reset()
        for j in order:
            my = WINDUP_MY_NM[j]
            brake = {}
            for c in hp.CORNERS:
                f = np.array([my / rel[c][2], 0.0, 0.0])
                brake[c] = {"force": tuple(f), "at": "centre",
                            "moment": tuple(np.cross(rel[c], f))}
            _solve_on_tyre_points(rig, brake)
            st = probe.state()
            tick(1 + PAD_POINT_ITERATIONS)
            for a, axle in enumerate((hp.FRONT_CORNERS, hp.REAR_CORNERS)):
                lin = comp[a] @ np.concatenate([
                    np.r_[brake[w]["force"][:2], brake[w]["moment"]] for w in axle])
                for wi, w in enumerate(axle):
                    windup[j, a, 6 * wi:6 * wi + 3] = (st[w]["phi"] - design[w]["phi"]
                                                       - lin[6 * wi:6 * wi + 3])
                    windup[j, a, 6 * wi + 3:6 * wi + 6] = (st[w]["wc"] - design[w]["wc"]
                                                           - lin[6 * wi + 3:6 * wi + 6])
    rig.reset()
    # -- anti-roll bars: the rig's roll test against the bounce maps in roll ----------------
    k_bar = np.zeros(2)
    half = {c: abs(float(contact_offset[i, 1] + wc0[i, 1])) for i, c in enumerate(hp.CORNERS)}
    roll = []
    for phi_r in (ROLL_STEP_RAD, -ROLL_STEP_RAD):
        rig.reset()
        rig.solve(pad_dz_m={c: -hp.side_sign(c) * phi_r * half[c] for c in hp.CORNERS})
        roll.append(probe.state())
        tick()
    rig.reset()
    for a, (left, right) in enumerate((hp.FRONT_CORNERS, hp.REAR_CORNERS)):
        # per roll state: the pads' roll moment on the rig, and what the K&C vehicle's
        # bounce maps carry there without a bar; the bar's generalised force -k_b (zL - zR)
        # on the left travel (+ on the right) adds k_b (zL - zR) / dPz/dz to the pads
        il, ir = hp.CORNERS.index(left), hp.CORNERS.index(right)
        rows = []
        for st in roll:
            zl = st[left]["wc"][2] - wc0[il, 2]
            zr = st[right]["wc"][2] - wc0[ir, 2]
            f_maps = {}
            for w, zz, i in ((left, zl, il), (right, zr, ir)):
                q = _interp_line(curves[i, k0], z_grid, zz)
                f_maps[w] = (m_travel[w] * GRAVITY_MPS2 - q[5])   # / dPz/dz ~ 1
            moment_rig = (st[right]["pad"] - st[left]["pad"]) * half[left]
            moment_maps = (f_maps[right] - f_maps[left]) * half[left]
            # with the bar: pads + k_b (zL - zR) on the left, - on the right
            rows.append((moment_rig - moment_maps, -2.0 * (zl - zr) * half[left]))
        num = sum(r[0] * r[1] for r in rows)
        den = sum(r[1] * r[1] for r in rows)
        k_bar[a] = num / den
    # -- the body: the multibody car less the travel's masses -----------------------------
    chassis_mass, com, inertia, total, origin = _body_remainder(
        suspension, overrides, wc0, hub_mass, wheel_mass, wheel_inertia, al)
    return KcMaps(
        suspension=suspension, overrides=overrides, key=cache_key(suspension, overrides),
        alignment_rad=_alignment_dict(al),
        travel_m=z_grid, rack_m=np.array(RACK_M), curves=curves, compliance=comp,
        compliance_travel_m=np.array(COMPLIANCE_TRAVEL_M), compliance_by_travel=comp_z,
        windup_my_Nm=np.array(WINDUP_MY_NM), windup_remainder=windup,
        anti_roll_Npm=k_bar, design_wc_m=wc0, contact_offset_m=contact_offset,
        hub_mass_kg=np.array([hub_mass[c] for c in hp.CORNERS]),
        wheel_mass_kg=np.array([wheel_mass[c] for c in hp.CORNERS]),
        wheel_inertia_kgm2=np.array([wheel_inertia[c] for c in hp.CORNERS]),
        chassis_mass_kg=chassis_mass, chassis_com_m=com, chassis_inertia_kgm2=inertia,
        total_mass_kg=total,
        rig={"travel_mass_kg": {c: m_travel[c] for c in hp.CORNERS},
             "design_pad_force_N": {c: design[c]["pad"] for c in hp.CORNERS},
             "chassis_origin_z_m": origin})


def map_figures(maps: KcMaps) -> dict:
    """What the rig of :mod:`mjroll.multibody.kc` measures, as the maps predict it (the
    figures of :func:`mjroll.multibody.kc.run_tests`, SI, per axle): the bounce test's wheel
    rate, bump steer and camber gain at the design state; the roll stiffness with the bar;
    the compliance tests from the matrix (a force at the contact patch is a force at the
    wheel centre and its moment ``(P - C) x F``; braked, the carrier takes the moment about
    the spin axis too)."""
    from scipy.interpolate import CubicSpline

    z = maps.travel_m
    k0 = int(np.argmin(np.abs(maps.rack_m)))
    out = {}
    for a, (axle, (left, right)) in enumerate((("front", hp.FRONT_CORNERS),
                                               ("rear", hp.REAR_CORNERS))):
        i = hp.CORNERS.index(left)
        line = maps.curves[i, k0]
        s = CubicSpline(z, line, axis=0)
        d = s.derivative()
        m_u = maps.hub_mass_kg[i] + maps.wheel_mass_kg[i]
        rel0 = maps.contact_offset_m[i]

        def jpz(zz, s=s, d=d, rel0=rel0):
            # the contact point (a point of the locked wheel) per unit travel, vertically
            q0, q1 = s(zz), d(zz)
            rot = _rotation(q0[2:5])
            om = left_jacobian(q0[2:5]) @ q1[2:5]
            return float((np.array([q1[0], q1[1], 1.0]) + np.cross(om, rot @ rel0))[2])

        def pad(zz, s=s, m_u=m_u, jpz=jpz):
            return (m_u * GRAVITY_MPS2 - float(s(zz)[5])) / jpz(zz)

        rel = rel0
        jpz0 = jpz(0.0)
        g = out.setdefault(axle, {})
        g["wheel_rate_Npm"] = (pad(1e-4) - pad(-1e-4)) / 2e-4 / jpz0
        # left wheel: toe = -phi_z, camber = -phi_x to first order; exactly via the axis
        toe = lambda zz, s=s: _toe_camber(*s(zz)[2:5], 1.0)  # noqa: E731
        g["bump_steer_rad_per_m"] = (toe(1e-4)[0] - toe(-1e-4)[0]) / 2e-4 / jpz0
        g["camber_gain_rad_per_m"] = (toe(1e-4)[1] - toe(-1e-4)[1]) / 2e-4 / jpz0
        C = maps.compliance[a]
        h = -float(rel[2])
        # the left wheel's deflection rows, the loads (fx, fy, mx, my, mz) of the left wheel
        # and of the right (opposed tests: the right wheel mirrored)
        toe_row, cam_row, x_row = -C[2], -C[0], C[3]
        brake = np.array([1.0, 0.0, 0.0, -h, 0.0])     # + forward force at the contact
        g["brake_steer_toe_in_rad_per_N"] = -float(toe_row[:5] @ brake)
        g["brake_camber_rad_per_N"] = -float(cam_row[:5] @ brake)
        g["brake_wc_longitudinal_m_per_N"] = float(x_row[:5] @ brake)
        # lateral opposed: + inboard on each: left -y, right +y, at the contact
        lat_l = np.array([0.0, -1.0, -h, 0.0, 0.0])   # (P - C) x F = (0,0,-h) x (0,-1,0)
        lat_r = np.array([0.0, 1.0, h, 0.0, 0.0])
        g["lateral_toe_in_rad_per_N"] = float(toe_row[:5] @ lat_l + toe_row[5:] @ lat_r)
        g["lateral_camber_rad_per_N"] = float(cam_row[:5] @ lat_l + cam_row[5:] @ lat_r)
        # aligning opposed: + toe-out on each: +z on the left, -z on the right
        mz_l = np.array([0.0, 0.0, 0.0, 0.0, 1.0])
        g["aligning_steer_opposed_rad_per_Nm"] = -float(toe_row[:5] @ mz_l - toe_row[5:]
                                                        @ mz_l)
        # roll stiffness: the springs in roll plus the bar, at the contact points' track
        half = abs(float(maps.design_wc_m[i, 1] + rel[1]))
        g["roll_stiffness_Nm_per_rad"] = (g["wheel_rate_Npm"]
                                          + 2.0 * maps.anti_roll_Npm[a] / jpz0 ** 2) \
            * 2.0 * half ** 2
    return out


def _line_velocities(probe, line, h: float) -> list:
    """The linkage's velocity per unit pad travel at every point of a bounce line: central
    differences of the continuation's poses, one-sided of second order at the ends."""
    qs = [p[1] for p in line]
    n = len(qs)
    out = []
    for j in range(n):
        if 0 < j < n - 1:
            out.append(probe.velocity(qs[j + 1], qs[j - 1], 2.0 * h))
        else:
            s = 1 if j == 0 else -1
            v1 = probe.velocity(qs[j + s], qs[j], s * h)
            v2 = probe.velocity(qs[j + 2 * s], qs[j], 2 * s * h)
            out.append(2.0 * v1 - v2)
    return out


def _interp_line(line: np.ndarray, z_grid: np.ndarray, z: float) -> np.ndarray:
    """A line's quantities at travel ``z`` (not-a-knot cubic through the grid)."""
    from scipy.interpolate import CubicSpline

    return CubicSpline(z_grid, line, axis=0)(z)


def _body_remainder(suspension, overrides, wc0, hub_mass, wheel_mass, wheel_inertia,
                    alignment):
    """The body of the K&C vehicle: the free multibody car's mass, centre of mass and
    inertia tensor at the design pose less those of the four travel bodies (hub and wheel
    at the wheel centre)."""
    from mjroll.multibody.model import load_model

    model, info = load_model(alignment, suspension=suspension, overrides=overrides)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    origin = data.xpos[info.chassis_body].copy()
    masses = np.asarray(model.body_mass[1:], dtype=float)
    pos = np.asarray(data.xipos[1:], dtype=float) - origin
    total = float(masses.sum())
    cg = (masses[:, None] * pos).sum(axis=0) / total
    I_cg = np.zeros((3, 3))
    for b in range(1, model.nbody):
        R = np.asarray(data.ximat[b]).reshape(3, 3)
        r = pos[b - 1] - cg
        I_cg += (R @ np.diag(model.body_inertia[b]) @ R.T
                 + model.body_mass[b] * (float(r @ r) * np.eye(3) - np.outer(r, r)))
    m_travel, mom = 0.0, np.zeros(3)
    parts = []
    for i, c in enumerate(hp.CORNERS):
        mc = hub_mass[c] + wheel_mass[c]
        m_travel += mc
        mom += mc * wc0[i]
        parts.append((mc, wc0[i], np.diag(wheel_inertia[c]) + HUB_INERTIA_KGM2 * np.eye(3)))
    m_ch = total - m_travel
    com = (total * cg - mom) / m_ch
    I_ch = I_cg.copy()
    for mc, p, Ic in parts:
        r = p - cg
        I_ch -= Ic + mc * (float(r @ r) * np.eye(3) - np.outer(r, r))
    r = com - cg
    I_ch -= m_ch * (float(r @ r) * np.eye(3) - np.outer(r, r))
    return m_ch, com, 0.5 * (I_ch + I_ch.T), total, float(origin[2])


# ------------------------------------------------------------------------------- cache
def _code_digest() -> str:
    """The source of everything that derives the maps: this module, the multibody package
    (rig, model, hardpoints, bushings), the tyre's radial properties, the MJCF."""
    from mjroll.resources import data_file

    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    files = [Path(__file__)] + sorted((root / "multibody").glob("*.py")) + [
        root / "tyre" / "base.py", root / "vehicle.py", data_file("mjcf", "suv.xml")]
    for p in files:
        h.update(p.name.encode())
        h.update(p.read_bytes())
    h.update(f"mujoco {mujoco.__version__} numpy {np.__version__}".encode())
    return h.hexdigest()


def _alignment_dict(alignment) -> dict:
    return {k: float(getattr(alignment, k)) for k in ("toe_front_rad", "camber_front_rad",
                                                     "toe_rear_rad", "camber_rear_rad")}


def cache_key(suspension: str, overrides: dict | None) -> str:
    """The maps' cache key: the suspension's inputs and the deriving code's source (the
    maps are measured at the design alignment, :func:`maps_for`)."""
    doc = {"suspension": suspension, "overrides": overrides or {}, "code": _code_digest(),
           "grid": [TRAVEL_M, RACK_M, COMPLIANCE_STEPS, COMPLIANCE_TRAVEL_M, WINDUP_MY_NM,
                    PAD_POINT_ITERATIONS, ROLL_STEP_RAD],
           "format": FORMAT}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=float).encode()
                          ).hexdigest()[:24]


_ARRAYS = ("travel_m", "rack_m", "curves", "compliance", "compliance_travel_m",
           "compliance_by_travel", "windup_my_Nm", "windup_remainder", "anti_roll_Npm",
           "design_wc_m",
           "contact_offset_m", "hub_mass_kg", "wheel_mass_kg", "wheel_inertia_kgm2",
           "chassis_com_m", "chassis_inertia_kgm2")


def save_maps(maps: KcMaps, path: Path) -> None:
    """The maps as ``.npz`` (arrays) with their scalars in a JSON entry, atomically."""
    from mjroll.output import atomic_path

    meta = {"suspension": maps.suspension, "overrides": maps.overrides, "key": maps.key,
            "alignment_rad": maps.alignment_rad,
            "chassis_mass_kg": maps.chassis_mass_kg, "total_mass_kg": maps.total_mass_kg,
            "rig": maps.rig, "format": FORMAT}
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, meta=np.array(json.dumps(meta, default=float)),
                     **{k: getattr(maps, k) for k in _ARRAYS})


def load_maps(path: Path) -> KcMaps:
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        arrays = {k: np.array(z[k]) for k in _ARRAYS}
    if meta.get("format") != FORMAT:
        raise ValueError("another format")
    return KcMaps(suspension=meta["suspension"], overrides=meta["overrides"], key=meta["key"],
                  alignment_rad=meta["alignment_rad"],
                  chassis_mass_kg=float(meta["chassis_mass_kg"]),
                  total_mass_kg=float(meta["total_mass_kg"]), rig=meta["rig"], **arrays)


_MEMORY: dict = {}
#: derivations in this process (tests and benchmarks read it: the same inputs never derive
#: twice)
DERIVED: list = []


def maps_for(suspension: str = "compliant", overrides: dict | None = None, alignment=None,
             progress=None) -> KcMaps:
    """The maps of a suspension, for a car with the static ``alignment``
    (:class:`mjroll.vehicle.Alignment`, default none): from this process's memory, else from
    the disk cache (``<cache>/kcmap/<key>.npz``), else derived (:func:`derive_maps`) and
    stored there. Without a disk cache (``MJROLL_CACHE_DIR=""``) each process derives them
    once.

    The maps are measured at the design alignment, once per suspension: the static toe and
    camber are a rotation of the wheel on its carrier (the multibody car's shim,
    :func:`mjroll.multibody.linkage.shim_rotation`), which the K&C-map vehicle applies as
    the multibody car does; the returned maps carry ``alignment`` for that (and for the
    toe and camber of their file). Measured at the run's alignment instead (toe 0.2 deg,
    camber -1 deg: the rig's pads at the cambered wheels' contact points), FTP-75's rolling
    loss differs by 1e-7 and the toe by 2e-4 deg RMS (docs/kcmap.md)."""
    key = cache_key(suspension, overrides)
    got = _MEMORY.get(key)
    if got is None:
        path = _cache_path(key)
        if path is not None and path.is_file():
            try:
                got = load_maps(path)
            except (OSError, ValueError, KeyError):   # a damaged or foreign file: derive anew
                got = None
        if got is None:
            got = derive_maps(suspension, overrides, progress=progress)
            DERIVED.append(key)
            if path is not None:
                try:
                    path.parent.mkdir(parents=True, exist_ok=True)
                    save_maps(got, path)
                except OSError:   # a read-only cache: keep them in memory only
                    pass
        _MEMORY[key] = got
    from mjroll.vehicle import Alignment

    return replace(got, alignment_rad=_alignment_dict(alignment or Alignment()))


def _cache_path(key: str) -> Path | None:
    """Where the maps of ``key`` are kept on disk (None: no disk cache)."""
    from mjroll.resources import cache_root

    root = cache_root()
    return None if root is None else root / "kcmap" / f"{key}.npz"


def suspension_of(vehicle, suspension: str | None = None) -> tuple[str, dict | None]:
    """The suspension variant (``suspension``, else the vehicle's ``[suspension]`` model,
    else compliant) and the overrides of ``vehicle`` that its maps are derived for."""
    spec = getattr(vehicle, "suspension", None)
    variant = suspension or (spec.model if spec is not None else "compliant")
    return variant, (spec.overrides() if spec is not None else None)


def maps_key(vehicle, suspension: str | None = None) -> str:
    """The cache key of :func:`vehicle_maps` of these inputs (one per suspension)."""
    return cache_key(*suspension_of(vehicle, suspension))


def maps_cached(vehicle, suspension: str | None = None) -> bool:
    """True when :func:`vehicle_maps` of these inputs loads its maps (from this process's
    memory or the disk cache) rather than deriving them."""
    key = maps_key(vehicle, suspension)
    path = _cache_path(key)
    return key in _MEMORY or (path is not None and path.is_file())


def vehicle_maps(vehicle, suspension: str | None = None, alignment=None,
                 progress=None) -> KcMaps:
    """The maps of ``vehicle`` (:class:`mjroll.vehicle.Vehicle`): its ``[suspension]``
    variant (or ``suspension``) and overrides, for the static ``alignment``."""
    variant, overrides = suspension_of(vehicle, suspension)
    return maps_for(variant, overrides, alignment, progress=progress)


def write_maps(maps: KcMaps, path) -> Path:
    """The maps as the JSON document of docs/kcmap.md, atomically."""
    from mjroll.output import write_json

    path = Path(path)
    write_json(path, maps.to_json())
    return path
