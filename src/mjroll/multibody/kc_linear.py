"""An independent linear static solution of the K&C compliance tests (no MuJoCo).

The reference the virtual K&C rig (:mod:`mjroll.multibody.kc`) is checked against. It builds
the suspension of one axle from the hardpoint table and the *physical* elastic elements, not
from the MJCF: every body (lower and upper arms, upright with its braked wheel, rack) is a
rigid body with a small displacement ``(t, theta)`` (a point ``p`` moves by
``t + theta x p``, chassis frame, body fixed to the ground), and

* each arm bushing is its full 6x6 stiffness (radial twice, axial, conical twice,
  torsional; :func:`mjroll.multibody.compliance.bushing_stiffness_matrix`) between the arm
  and the body at the bushing's centre, axis along the arm's pivot axis (MuJoCo's model
  condenses the two bushings of an arm onto its ball joint instead: that reduction is what
  this solution checks);
* ball joints (LCA_U, UCA_U) are equality constraints between the arm and the upright;
* the strut: the upright's strut axis must pass through the top mount, whose rubber holds
  the point SPRING_C across the axis with the mount's radial stiffness;
* the tie rods and toe links are axial springs between their end points; the rack moves
  along y only, held by the steering's stiffness; the coil springs are axial springs;
* the anti-roll bar is the energy ``1/2 k (z_L - z_R)^2`` of the two lower arms' rotations
  about their pivot axes converted to wheel travel (``z = theta / (dtheta/dz)``, the arm
  rates from :mod:`mjroll.multibody.linkage`);
* the rig's pads hold the contact points' heights (a constraint per wheel); the loads are
  the rig's: a force at the contact patch (braking, lateral), at the wheel centre
  (traction), a moment about the vertical (aligning).

The equations are the stationarity of the quadratic energy under the linear constraints,
``[K A^T; A 0] [u; lambda] = [f; 0]``. Left out on purpose, as a linear solution does: the
static preloads' geometric stiffness (which the wheel rate and hence the bounce and roll
tests depend on, so those are checked elsewhere: ``tests/test_kinematics.py``), and
gravity. Sign conventions as :mod:`mjroll.multibody.kc`.
"""

from __future__ import annotations

import numpy as np

from mjroll.multibody import compliance as cp
from mjroll.multibody.build import size_suspension
from mjroll.multibody import hardpoints as hp
from mjroll.multibody.linkage import CornerLinkage


def _skew(p) -> np.ndarray:
    x, y, z = p
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


class LinearAxle:
    """The linear static model of one axle (``"front"`` or ``"rear"``)."""

    def __init__(self, axle: str, overrides: dict | None = None, geometric: bool = True):
        self.axle = axle
        ov = overrides or {}
        self.table = cp.bushing_table(ov.get("bushings"))
        self.rack_k = cp.rack_stiffness_Npm(ov.get("rack_stiffness_Npm"))
        arb_roll = (ov.get("anti_roll_bar_Nm_per_deg") or {}).get(axle)
        self.arb_k = cp.anti_roll_bar_wheel_rate_Npm(axle, arb_roll)
        self.corners = hp.FRONT_CORNERS if axle == "front" else hp.REAR_CORNERS
        self.points = {c: hp.corner_hardpoints(c) for c in self.corners}
        names = []
        for c in self.corners:
            names += [f"lca_{c}", f"upright_{c}"] + ([] if axle == "front" else [f"uca_{c}"])
        if axle == "front":
            names.append("rack")
        self.bodies = {n: i for i, n in enumerate(names)}
        self.n = 6 * len(names)
        self.K = np.zeros((self.n, self.n))
        self.A: list[np.ndarray] = []
        self.bushings: list = []   # (body, point, J 6xn, K 6x6)
        self.links: list = []      # (rows 3xn of end B minus end A, n A->B, k, preload T0, L)
        self.springs: list = []    # (body, point, direction e, row, k): point springs
        self.balls: list = []      # (arm, upright, point, first constraint row)
        self.static_loads = np.zeros(self.n)
        self._build()
        self.K_material = self.K.copy()
        if geometric:
            self.K = self.K + self.geometric_stiffness()

    # -- assembly -------------------------------------------------------------------------
    def point_map(self, body: str, p) -> np.ndarray:
        """3 x n map from the displacements to the displacement of point ``p`` of ``body``."""
        m = np.zeros((3, self.n))
        i = 6 * self.bodies[body]
        m[:, i:i + 3] = np.eye(3)
        m[:, i + 3:i + 6] = -_skew(p)
        return m

    def rotation_map(self, body: str) -> np.ndarray:
        m = np.zeros((3, self.n))
        i = 6 * self.bodies[body]
        m[:, i + 3:i + 6] = np.eye(3)
        return m

    def _add_bushing(self, body: str, p, axis, b: hp.Bushing) -> None:
        j = np.vstack([self.point_map(body, p), self.rotation_map(body)])
        kb = cp.bushing_stiffness_matrix(b, axis)
        self.K += j.T @ kb @ j
        self.bushings.append((body, np.asarray(p, float), j, kb))

    def _add_spring(self, j_row: np.ndarray, k: float) -> None:
        self.K += k * np.outer(j_row, j_row)

    def _add_link(self, body_a, pa, body_b, pb, k: float, preload_N: float = 0.0) -> None:
        """An axial spring from ``pa`` (on ``body_a``, None = the chassis) to ``pb``;
        ``preload_N`` its static tension (negative: compressed)."""
        d = np.asarray(pb, float) - np.asarray(pa, float)
        length = float(np.linalg.norm(d))
        n = d / length
        rel = self.point_map(body_b, pb) - (self.point_map(body_a, pa) if body_a
                                            else np.zeros((3, self.n)))
        self._add_spring(n @ rel, k)
        self.links.append((rel, n, k, preload_N, length, body_a, np.asarray(pa, float),
                           body_b, np.asarray(pb, float)))
        if preload_N:
            # the static force of the preload on its ends (tension pulls B towards A)
            self.static_loads += -preload_N * (self.point_map(body_b, pb).T @ n)
            if body_a:
                self.static_loads += preload_N * (self.point_map(body_a, pa).T @ n)

    def _build(self) -> None:
        from mjroll.multibody import build

        axle = self.axle
        masses = {}
        for c in self.corners:
            p = self.points[c]
            arms = ("lca",) if axle == "front" else ("lca", "uca")
            for arm in arms:
                A = arm.upper()
                axis = p[f"{A}_F"] - p[f"{A}_B"]
                for end in ("F", "B"):
                    self._add_bushing(f"{arm}_{c}", p[f"{A}_{end}"], axis,
                                      self.table[axle][f"{A}_{end}"])
                # ball joint: arm and upright share the point
                u = p[f"{A}_U"]
                self.balls.append((f"{arm}_{c}", f"upright_{c}", u,
                                   3 * len(self.A) if all(a.shape[0] == 3 for a in self.A)
                                   else None))
                self.A.append(self.point_map(f"{arm}_{c}", u) - self.point_map(f"upright_{c}", u))
            # tie rod / toe link: an axial spring between its ends
            self._add_link("rack" if axle == "front" else None, p["TIEROD_C"],
                           f"upright_{c}", p["TIEROD_U"], self.table[axle]["TIEROD"].axial_Npm)
            # coil spring: from the body to the upright (front) or lower arm (rear), with
            # its static preload (compression)
            low, body = (("SPRING_U", f"upright_{c}") if axle == "front"
                         else ("SPRING_A", f"lca_{c}"))
            z = size_suspension(c, self.table)
            self._add_link(None, p["SPRING_C"], body, p[low], z["stiffness_Npm"],
                           -z["preload_N"])
            if axle == "front":
                # strut top: the upright's strut axis through the mount, held across it by
                # the mount's radial rubber
                u = p["SPRING_C"] - p["SPRING_U"]
                u = u / np.linalg.norm(u)
                k_top = self.table["front"]["TOP_MOUNT"].axial_Npm
                top = self.point_map(f"upright_{c}", p["SPRING_C"])
                for e in _perp(u):
                    self._add_spring(e @ top, k_top)
                    self.springs.append((f"upright_{c}", p["SPRING_C"], e, e @ top, k_top))
            # gravity on the moving parts (the wheel and strut ride with the upright)
            for q in build.parts(c):
                kind = q["body"].split("_")[0]
                target = {"wheel": "upright", "strut": "upright"}.get(kind, kind)
                masses.setdefault(f"{target}_{c}", []).append((q["mass"], q["cm"]))
        for body, items in masses.items():
            for m, cm in items:
                self.static_loads += self.point_map(body, cm).T @ np.array(
                    [0.0, 0.0, -m * hp.GRAVITY_MPS2])
        # anti-roll bar: the two lower ball joints' motion along their arcs, as wheel
        # travel (the bar's drop links act at the ball joints; MuJoCo's bar acts on the
        # arms' hinge angles, the same motion)
        left, right = self.corners
        row = np.zeros(self.n)
        for c, sgn in ((left, 1.0), (right, -1.0)):
            p = self.points[c]
            axis = p["LCA_F"] - p["LCA_B"]
            axis = axis / np.linalg.norm(axis)
            d = p["LCA_U"] - p["LCA_F"]
            d_perp = d - (d @ axis) * axis
            e_v = np.cross(axis, d_perp)
            lk = CornerLinkage(c)
            h = 1e-4
            rate = (lk.state(h)["lca_angle_rad"] - lk.state(-h)["lca_angle_rad"]) / (2 * h)
            # d(theta) = e_v . dU / |d_perp|^2 for a rotation about the axis
            row += sgn * (e_v @ self.point_map(f"lca_{c}", p["LCA_U"])) / (
                np.linalg.norm(d_perp) ** 2 * rate)
        self._add_spring(row, self.arb_k)
        if axle == "front":
            # the rack translates along y only, held by the steering's stiffness
            i = 6 * self.bodies["rack"]
            for k in (0, 2, 3, 4, 5):
                r = np.zeros(self.n)
                r[i + k] = 1.0
                self.A.append(r[None, :])
            r = np.zeros(self.n)
            r[i + 1] = 1.0
            self._add_spring(r, self.rack_k)

    # -- the preloaded design state -------------------------------------------------------
    def static_state(self):
        """The design state's internal forces: the material model under its static loads
        (the coil springs' preloads, gravity), the pads holding the wheels at ride height.
        Returns the displacement, the constraint multipliers and the pad rows."""
        return self._kkt(self.K_material, self.static_loads)

    def geometric_stiffness(self) -> np.ndarray:
        """The first-order stiffness of the static forces (the "stress stiffness" of a
        linearisation about a loaded state): for every force ``F`` that acts at a point
        ``p`` of a body in the design state, the second-order displacement
        ``1/2 theta x (theta x p)`` of the point gives ``-[sym(F p^T) - (F.p) I]`` on the
        body's rotations; every preloaded two-force member with tension ``T`` and length
        ``L`` adds ``(T / L)(I - n n^T)`` on the relative displacement of its ends."""
        u, lam, pads = self.static_state()
        forces: dict = {}   # body -> list of (point, force on the body)

        def add(body, p, f):
            if body is not None:
                forces.setdefault(body, []).append((np.asarray(p, float), np.asarray(f, float)))

        for body, p, j, kb in self.bushings:
            add(body, p, -(kb @ (j @ u))[:3])
        kg = np.zeros((self.n, self.n))
        for rel, n, k, t0, length, ba, pa, bb, pb in self.links:
            t = t0 + k * float(n @ (rel @ u))
            add(bb, pb, -t * n)
            add(ba, pa, t * n)
            pm = np.eye(3) - np.outer(n, n)
            kg += (t / length) * rel.T @ pm @ rel
        for body, p, e, row, k in self.springs:
            add(body, p, -k * float(row @ u) * e)
        for (arm, upr, p, _), i in zip(self.balls, range(len(self.balls))):
            lam_i = lam[3 * i:3 * i + 3]
            add(arm, p, -lam_i)
            add(upr, p, lam_i)
        for c, row in zip(self.corners, pads):
            add(f"upright_{c}", self.contact_point(c), [0.0, 0.0, -lam[row]])
        # gravity
        from mjroll.multibody import build

        for c in self.corners:
            for q in build.parts(c):
                kind = q["body"].split("_")[0]
                target = {"wheel": "upright", "strut": "upright"}.get(kind, kind)
                add(f"{target}_{c}", q["cm"], [0.0, 0.0, -q["mass"] * hp.GRAVITY_MPS2])
        for body, items in forces.items():
            i = 6 * self.bodies[body] + 3
            for p, f in items:
                kg[i:i + 3, i:i + 3] -= 0.5 * (np.outer(f, p) + np.outer(p, f)) - (f @ p) * np.eye(3)
        return kg

    # -- solution -------------------------------------------------------------------------
    def contact_point(self, corner: str) -> np.ndarray:
        return self.points[corner]["SPINDLE"] - [0.0, 0.0, hp.ride_height_wheel_centre_m(corner)]

    def _kkt(self, k: np.ndarray, f: np.ndarray, pad_dz: dict | None = None):
        rows = list(self.A)
        pads = []
        for c in self.corners:
            pads.append(sum(r.shape[0] for r in rows))
            rows.append(self.point_map(f"upright_{c}", self.contact_point(c))[2][None, :])
        a = np.vstack(rows)
        m = a.shape[0]
        big = np.zeros((self.n + m, self.n + m))
        big[:self.n, :self.n] = k
        big[:self.n, self.n:] = a.T
        big[self.n:, :self.n] = a
        # a direct solve: the system is regular but badly scaled (N/m against unit
        # constraint rows), which a least-squares solve's cut-off would truncate
        rhs = np.concatenate([f, np.zeros(m)])
        for c, row in zip(self.corners, pads):
            rhs[self.n + row] = (pad_dz or {}).get(c, 0.0)
        sol = np.linalg.solve(big, rhs)
        return sol[:self.n], sol[self.n:], pads

    def solve(self, loads: dict, pad_dz_m: dict | None = None) -> dict:
        """Displacements under ``loads`` (as :meth:`mjroll.multibody.kc.StaticRig.solve`,
        for this axle's corners), the pads holding the contact points' heights. Returns
        per corner toe and camber changes [rad], the wheel centre's displacement [m] and
        the pad's force change [N]."""
        f = np.zeros(self.n)
        for c, ld in loads.items():
            if c not in self.corners:
                continue
            point = (self.contact_point(c) if ld.get("at", "contact") == "contact"
                     else self.points[c]["SPINDLE"])
            f += self.point_map(f"upright_{c}", point).T @ np.asarray(
                ld.get("force", (0.0, 0.0, 0.0)), float)
            f += self.rotation_map(f"upright_{c}").T @ np.asarray(
                ld.get("moment", (0.0, 0.0, 0.0)), float)
        u, lam, pads = self._kkt(self.K, f, pad_dz_m)
        out = {}
        for c, row in zip(self.corners, pads):
            s = hp.side_sign(c)
            th = self.rotation_map(f"upright_{c}") @ u
            wc = self.point_map(f"upright_{c}", self.points[c]["SPINDLE"]) @ u
            # toe-in = -s theta_z, camber = -s theta_x (the wheel's spin axis turned by theta)
            out[c] = {"toe_rad": -s * th[2], "camber_rad": -s * th[0], "wc_m": wc,
                      # the constraint force on the upright is -lambda (K u + A^T lam = f)
                      "pad_force_N": -float(lam[row])}
        return out


def _perp(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ref = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(ref, u)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(u, e1)


def _steer(corner: str, toe: float) -> float:
    return -toe if hp.side_sign(corner) > 0 else toe


def compliance_figures(overrides: dict | None = None, driven: str = "front") -> dict:
    """The force tests' compliance figures of both axles (the same names, units and signs
    as :func:`mjroll.multibody.kc.run_tests`'s ``figures``), from the linear model: a unit
    load's response is the slope."""
    out = {}
    for axle in ("front", "rear"):
        m = LinearAxle(axle, overrides)
        left, right = m.corners
        g = {}
        sign = -1.0 if axle == "front" else 1.0
        r = m.solve({}, {c: 1e-3 for c in m.corners})  # both pads 1 mm up
        g["wheel_rate_Npm"] = 0.5 * (r[left]["pad_force_N"] + r[right]["pad_force_N"]) / 1e-3
        g["bump_steer_rad_per_m"] = r[left]["toe_rad"] / 1e-3
        g["camber_gain_rad_per_m"] = r[left]["camber_rad"] / 1e-3
        half = abs(m.contact_point(left)[1])
        phi = 1e-3  # rad of body roll, left side up: pads -/+ phi t/2
        r = m.solve({}, {c: -hp.side_sign(c) * phi * half for c in m.corners})
        g["roll_stiffness_Nm_per_rad"] = (r[right]["pad_force_N"] - r[left]["pad_force_N"]) * half / phi
        steer = 0.5 * (_steer(left, r[left]["toe_rad"]) + _steer(right, r[right]["toe_rad"]))
        g["roll_steer_understeer_rad_per_rad"] = sign * steer / phi
        g["roll_camber_body_rad_per_rad"] = r[right]["camber_rad"] / phi
        r = m.solve({c: {"force": (-1.0, 0.0, 0.0)} for c in m.corners})  # 1 N braking
        g["brake_steer_toe_in_rad_per_N"] = r[left]["toe_rad"]
        g["brake_camber_rad_per_N"] = r[left]["camber_rad"]
        g["brake_wc_longitudinal_m_per_N"] = -r[left]["wc_m"][0]
        g["brake_jacking_N_per_N"] = r[left]["pad_force_N"]
        if left in {"front": hp.FRONT_CORNERS, "rear": hp.REAR_CORNERS,
                    "all": hp.CORNERS}[driven]:
            r = m.solve({c: {"force": (1.0, 0.0, 0.0), "at": "centre"} for c in m.corners})
            g["traction_steer_toe_in_rad_per_N"] = r[left]["toe_rad"]
            g["traction_wc_longitudinal_m_per_N"] = r[left]["wc_m"][0]
        r = m.solve({c: {"force": (0.0, 1.0, 0.0)} for c in m.corners})
        steer = 0.5 * (_steer(left, r[left]["toe_rad"]) + _steer(right, r[right]["toe_rad"]))
        g["lateral_steer_understeer_rad_per_N"] = sign * steer
        g["lateral_wc_m_per_N"] = r[left]["wc_m"][1]
        r = m.solve({c: {"force": (0.0, -hp.side_sign(c), 0.0)} for c in m.corners})
        g["lateral_toe_in_rad_per_N"] = r[left]["toe_rad"]
        g["lateral_camber_rad_per_N"] = r[left]["camber_rad"]
        g["force_roll_centre_m"] = r[left]["pad_force_N"] * abs(m.contact_point(left)[1])
        r = m.solve({c: {"moment": (0.0, 0.0, hp.side_sign(c))} for c in m.corners})
        g["aligning_steer_opposed_rad_per_Nm"] = -r[left]["toe_rad"]
        r = m.solve({c: {"moment": (0.0, 0.0, 1.0)} for c in m.corners})
        g["aligning_steer_parallel_rad_per_Nm"] = 0.5 * (
            _steer(left, r[left]["toe_rad"]) + _steer(right, r[right]["toe_rad"]))
        out[axle] = g
    return out


CROSS_CHECKED = ("wheel_rate_Npm", "bump_steer_rad_per_m", "camber_gain_rad_per_m",
                 "roll_stiffness_Nm_per_rad", "roll_steer_understeer_rad_per_rad",
                 "roll_camber_body_rad_per_rad", "brake_steer_toe_in_rad_per_N", "brake_camber_rad_per_N",
                 "brake_wc_longitudinal_m_per_N", "traction_steer_toe_in_rad_per_N",
                 "lateral_steer_understeer_rad_per_N", "lateral_toe_in_rad_per_N",
                 "lateral_camber_rad_per_N", "lateral_wc_m_per_N",
                 "aligning_steer_opposed_rad_per_Nm", "aligning_steer_parallel_rad_per_Nm",
                 "force_roll_centre_m", "brake_jacking_N_per_N")

