"""Elastic elements of the suspension: bushings, links, steering and anti-roll bars, from their
physical parameters (``hardpoints.BUSHINGS`` and friends) to the joints and tendons of the MJCF.

Why this representation (measured in docs/kc.md, "Formulation"): a bushing modelled as the
six joints of a free body on a light arm (4-8 kg, 1-8 MN/m) is stable only because MuJoCo's
``discrete`` integrator folds joint stiffness into its implicit step, and it doubles the
model's degrees of freedom and the cost of a step. But an arm meets the rest of the
suspension only at its ball joint ``U`` (and at its pivot, through the anti-roll bar and its
own torsional rate), so what its two bushings do to the wheel is fully described by the
compliance of ``U``. Exactly, for small deflections:

* the two bushings of an arm (each a diagonal stiffness in its own frame: radial ``k_r``
  twice, axial ``k_a``, conical ``k_c`` twice, torsional ``k_t``), coaxial on the pivot axis
  ``c``, add up at their *elastic centre* ``p0 = (k_rF F + k_rB B)/(k_rF + k_rB)`` to a
  diagonal 6x6 stiffness (no translation-rotation coupling there): translation across the
  axis ``k_rF + k_rB``, along it ``k_aF + k_aB``, tilting ``k_rF dF^2 + k_rB dB^2 + k_cF + k_cB``
  (``d`` the bushings' distances from ``p0``), twisting ``k_tF + k_tB``;
* twisting about ``c`` is the arm's kinematic motion: it stays a hinge (with the bushings'
  torsional rate as a joint spring); the other five are condensed onto ``U``:
  ``C_U = J K5^-1 J^T`` (3x3; ``J`` maps the five small motions to the displacement of ``U``);
* ``U`` moves freely along its kinematic direction ``e_v = c x (U - p0)`` (the hinge), so only
  the 2x2 block of ``C_U`` in the plane across ``e_v`` (spanned by ``c`` and the radial
  direction ``r`` from the axis to ``U``) constrains the wheel; its eigenvectors are two
  orthogonal slide joints of the arm (before its hinge), with stiffness ``1/lambda``.

So each arm gets two slide joints instead of five, the tie rods and the toe links (two-force
members) become spatial tendons with an axial stiffness, the strut top mount two slides
across the strut axis (its axial rate carries only the damper force; its conical rate, a few
N m/deg, is neglected), the steering a spring on the rack against the held steering wheel,
and each anti-roll bar a fixed tendon on the two lower arms' hinges whose length is the
difference of the two wheels' travel. All stiffness is joint or tendon stiffness in N/m and
N m/rad, which MuJoCo's ``discrete`` integrator treats implicitly (stable at the 4 ms step,
docs/kc.md). The slides come before the hinge in the MJCF (nearest the body), so a
bushing's force keeps its direction in the body frame as the arm swings, as the rubber's
does (the eye turns about its own centre); after the hinge, the bushings' static preloads
turned with the arm and put the rear bump and roll steer 7-9 % off the independent
solution. The condensation is exact for an arm loaded only at its ball joint; the rear
lower arm also carries the coil spring and damper at SPRING_A / SHOCK_A, whose changing
force the condensed arm takes as if it acted at the ball joint. Measured against
:mod:`mjroll.multibody.kc_linear` (every bushing with its full 6x6 stiffness): the rear
bump and roll steer within 4 %; the rear lower arm with all five small motions as joints
at its elastic centre brought them within 3 % at 20 % more cost a step, so it stays
condensed.

Damping: a rubber's hysteresis as a viscous damper at ``omega_ref`` = 2 pi 10 Hz,
``c = eta k / omega_ref`` for every stiffness, with the loss factor ``eta`` of the part
(Gent, *Engineering with Rubber*, 3rd ed. 2012, ch. 3: tan(delta) 0.05-0.2 for filled
natural rubber; hydraulic bushings several times more near their tuned frequency).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from mjroll.multibody import hardpoints as hp

OMEGA_REF_RADPS = 2.0 * math.pi * hp.BUSHING_REFERENCE_HZ

ARM_BUSHINGS = {"lca": ("LCA_F", "LCA_B"), "uca": ("UCA_F", "UCA_B")}


def damping(stiffness: float, loss_factor: float) -> float:
    """Viscous equivalent of a rubber's hysteresis at ``OMEGA_REF_RADPS``:
    ``c = eta k / omega_ref`` (units of ``stiffness`` times s)."""
    return loss_factor * stiffness / OMEGA_REF_RADPS


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _perp_basis(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors across ``c`` (the first in the horizontal plane when possible)."""
    ref = np.array([0.0, 0.0, 1.0]) if abs(c[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = _unit(np.cross(ref, c))
    return e1, np.cross(c, e1)


def bushing_table(overrides: dict | None = None) -> dict:
    """The bushing and link parameters by axle, with ``overrides``
    (``{axle: {name: {field: value}}}``, fields of :class:`hardpoints.Bushing` or
    :class:`hardpoints.LinkStiffness`) applied."""
    table = {axle: dict(parts) for axle, parts in hp.BUSHINGS.items()}
    for axle, parts in (overrides or {}).items():
        for name, fields in parts.items():
            table[axle][name] = replace(table[axle][name], **fields)
    return table


def bushing_stiffness_matrix(b: hp.Bushing, axis) -> np.ndarray:
    """6x6 stiffness of one bushing in the chassis frame, ordered (translation, rotation),
    at the bushing's centre: ``R diag(k_r, k_r, k_a) R^T`` and ``R diag(k_c, k_c, k_t) R^T``
    with ``R = [e1 e2 c]``."""
    c = _unit(axis)
    e1, e2 = _perp_basis(c)
    rot = np.column_stack([e1, e2, c])
    k = np.zeros((6, 6))
    k[:3, :3] = rot @ np.diag([b.radial_Npm, b.radial_Npm, b.axial_Npm]) @ rot.T
    k[3:, 3:] = rot @ np.diag([b.conical_Nmprad, b.conical_Nmprad, b.torsional_Nmprad]) @ rot.T
    return k


def arm_mount(corner: str, arm: str, table: dict | None = None) -> dict:
    """The elastic mount of one control arm (``"lca"``/``"uca"``), see the module docstring.

    Returns ``axis`` (unit, F - B), ``centre`` (elastic centre, m), ``torsion_Nmprad`` and
    ``torsion_damping_Nmsprad`` (the hinge), ``slides`` (two dicts with ``axis``,
    ``stiffness_Npm``, ``damping_Nspm``), the ball joint's 3x3 compliance ``C_U`` [m/N] and
    the 2x2 in-plane block with its basis.
    """
    table = table or bushing_table()
    p = hp.corner_hardpoints(corner)
    axle = hp.axle_of(corner)
    nf, nb = ARM_BUSHINGS[arm]
    bf, bb = table[axle][nf], table[axle][nb]
    f, b, u = p[nf], p[nb], p[f"{arm.upper()}_U"]
    c = _unit(f - b)
    p0 = (bf.radial_Npm * f + bb.radial_Npm * b) / (bf.radial_Npm + bb.radial_Npm)
    df, db = float((f - p0) @ c), float((b - p0) @ c)
    e1, e2 = _perp_basis(c)
    k_across = bf.radial_Npm + bb.radial_Npm
    k_tilt = (bf.radial_Npm * df**2 + bb.radial_Npm * db**2 + bf.conical_Nmprad
              + bb.conical_Nmprad)
    k5 = np.array([k_across, k_across, bf.axial_Npm + bb.axial_Npm, k_tilt, k_tilt])
    d = u - p0
    jac = np.column_stack([e1, e2, c, np.cross(e1, d), np.cross(e2, d)])
    c_u = jac @ np.diag(1.0 / k5) @ jac.T
    r_hat = _unit(d - (d @ c) * c)
    basis = np.vstack([c, r_hat])
    c2 = basis @ c_u @ basis.T
    lam, vec = np.linalg.eigh(c2)
    # loss factor: the stiffness-weighted mean of the two bushings'
    eta = ((bf.loss_factor * bf.radial_Npm + bb.loss_factor * bb.radial_Npm)
           / (bf.radial_Npm + bb.radial_Npm))
    slides = []
    for i in range(2):
        ax = vec[0, i] * c + vec[1, i] * r_hat
        if ax @ np.array([1.0, 1.0, 1.0]) < 0:
            ax = -ax  # a deterministic sign
        k = 1.0 / float(lam[i])
        slides.append({"axis": ax, "stiffness_Npm": k, "damping_Nspm": damping(k, eta)})
    kt = bf.torsional_Nmprad + bb.torsional_Nmprad
    eta_t = (bf.loss_factor * bf.torsional_Nmprad + bb.loss_factor * bb.torsional_Nmprad) / kt
    return {"axis": c, "centre": p0, "torsion_Nmprad": kt,
            "torsion_damping_Nmsprad": damping(kt, eta_t), "slides": slides,
            "compliance_U_mpN": c_u, "compliance_plane_mpN": c2, "plane_basis": basis}


def top_mount(corner: str, table: dict | None = None) -> dict:
    """The strut top mount: two slides across the strut axis (SPRING_C - SPRING_U)."""
    table = table or bushing_table()
    p = hp.corner_hardpoints(corner)
    m = table["front"]["TOP_MOUNT"]
    u = _unit(p["SPRING_C"] - p["SPRING_U"])
    e1, e2 = _perp_basis(u)
    k = m.axial_Npm
    return {"slides": [{"axis": e, "stiffness_Npm": k, "damping_Nspm": damping(k, m.loss_factor)}
                       for e in (e1, e2)]}


def link(corner: str, table: dict | None = None) -> dict:
    """The tie rod (front) or toe link (rear): axial stiffness and damping, design length."""
    table = table or bushing_table()
    p = hp.corner_hardpoints(corner)
    m = table[hp.axle_of(corner)]["TIEROD"]
    length = float(np.linalg.norm(p["TIEROD_U"] - p["TIEROD_C"]))
    return {"stiffness_Npm": m.axial_Npm, "damping_Nspm": damping(m.axial_Npm, m.loss_factor),
            "length_m": length}


def anti_roll_bar_wheel_rate_Npm(axle: str, roll_Nm_per_deg: float | None = None) -> float:
    """Rate at the wheels of an axle's bar, ``k = K_phi / t^2`` [N/m]: the force on each
    wheel per metre of *difference* of the two wheels' travel (a roll ``phi`` of the body
    on a rigid ground makes the difference ``t phi`` and the moment ``k t^2 phi``)."""
    k_phi = (hp.ANTI_ROLL_BAR_NM_PER_DEG[axle] if roll_Nm_per_deg is None
             else roll_Nm_per_deg) * math.degrees(1.0)
    t = hp.TRACK_FRONT_M if axle == "front" else hp.TRACK_REAR_M
    return k_phi / t**2


def rack_stiffness_Npm(override: float | None = None) -> float:
    return hp.RACK_STIFFNESS_NPM if override is None else float(override)
