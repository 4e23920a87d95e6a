"""Kinematic analysis of the MuJoCo SUV: parallel wheel travel with the body fixed.

Each pose is the exact solution of the model's own constraint equations (MuJoCo's
equality-constraint residuals and Jacobians, ``efc_pos`` and ``efc_J``, plus one row per
wheel demanding the wheel-centre height), found by Gauss-Newton with minimum-norm steps
(``mj_integratePos``), not by simulating: no constraint softness, no dynamics.

At each pose the vertical tyre force that holds the wheel there follows from the static
balance of generalised forces, with the springs' ``qfrc_passive`` and gravity's
``qfrc_bias`` (velocities zero) computed by MuJoCo:
``J_eq^T lambda + sum_c J_cp,c^T F_c e_z = qfrc_bias - qfrc_passive``, solved for the
constraint forces ``lambda`` and the four wheel forces ``F_c``; its slope over the travel
is the wheel rate (force over deflection at the contact point).

Quantities per corner (vehicle conventions, chassis frame): toe-in and camber [rad], wheel
centre x/y/z [m], contact point [m], half-track change (contact point, + outwards) [m],
spring and damper lengths [m], motion ratios ``-dL/dz``, wheel force and wheel rate.
At ride height, from the hardpoints: caster (+ when the steering axis' top is rearward),
kingpin inclination (+ when its top is inboard), mechanical trail and scrub radius.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from mjroll.errors import InputError
from mjroll.multibody import hardpoints as hp
from mjroll.multibody.contact import flat_road_contact
from mjroll.multibody.model import (
    Alignment,
    load_model,
    measure_toe_camber,
)
from mjroll.multibody.statics import equality_rows

MAX_TRAVEL_M = 0.12  # the joint ranges (bump stops) allow a little more


class TravelSolver:
    """Poses of the fixed-body model at prescribed wheel-centre heights.

    Parameters: ``alignment`` (static toe/camber, :class:`Alignment`), or an already
    loaded fixed-body ``(model, info)``. Kinematics are those of the ideal joints: the
    model is loaded as its rigid variant (the compliant one's wheel travel under load is
    the K&C rig's bounce test, :mod:`mjroll.multibody.kc`).
    """

    def __init__(self, alignment: Alignment | None = None, model=None, info=None):
        if model is None:
            model, info = load_model(alignment, fixed_body=True, suspension="rigid")
        if not info.fixed_body:
            raise ValueError("TravelSolver needs the fixed-body model (fixed_body=True)")
        self.model, self.info = model, info
        self.data = mujoco.MjData(model)
        mujoco.mj_forward(model, self.data)
        self.z0 = {c: float(self.data.site_xpos[info.spindle_site[c]][2]) for c in hp.CORNERS}
        self.origin_z = float(self.data.xpos[info.chassis_body][2])
        self._jac = np.zeros((3, model.nv))
        # the design contact point (under the wheel centre, on the road) in each upright's
        # frame: its path over the travel, with the wheel locked to the upright (a braked
        # wheel), gives the side-view force angle of outboard brakes
        self._cp_local = {}
        for c in hp.CORNERS:
            b = info.upright_body[c]
            cp = self.data.site_xpos[info.spindle_site[c]].copy()
            cp[2] = self.origin_z - hp.CG_HEIGHT_M
            rot = self.data.xmat[b].reshape(3, 3)
            self._cp_local[c] = rot.T @ (cp - self.data.xpos[b])

    def solve(self, dz_m: dict[str, float], tol: float = 1e-12, max_iter: int = 40) -> None:
        """Move ``data`` to the pose with each wheel centre ``dz_m[corner]`` above its ride
        height (continuation from the current pose)."""
        m, d, info = self.model, self.data, self.info
        for _ in range(max_iter):
            mujoco.mj_forward(m, d)
            jeq, req = equality_rows(m, d)
            jz, rz = [], []
            for c, dz in dz_m.items():
                sid = info.spindle_site[c]
                mujoco.mj_jacSite(m, d, self._jac, None, sid)
                jz.append(self._jac[2].copy())
                rz.append(d.site_xpos[sid][2] - (self.z0[c] + dz))
            jac = np.vstack([jeq, np.array(jz)])
            res = np.concatenate([req, rz])
            if np.max(np.abs(res)) < tol:
                return
            dq = -np.linalg.lstsq(jac, res, rcond=None)[0]
            mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
        raise RuntimeError(f"wheel-travel pose did not converge (residual {np.max(np.abs(res)):.2e})")

    def contact(self, corner: str):
        """Flat-road contact geometry of a wheel in the current pose (world frame)."""
        d, info = self.data, self.info
        c = d.site_xpos[info.wheel_centre_site[corner]]
        a = d.xmat[info.wheel_body[corner]]
        return flat_road_contact(c[0], c[1], c[2], a[1], a[4], a[7],
                                 road_z_m=self.origin_z - hp.CG_HEIGHT_M)

    def wheel_forces(self) -> dict[str, float]:
        """Vertical tyre force [N] per corner holding the current pose in static balance."""
        self.data.qvel[:] = 0.0
        return self._balance_contact_forces(check=True)

    def _balance_contact_forces(self, check: bool = False) -> dict[str, float]:
        """Vertical contact force per corner that, with the loop-closure forces, balances
        the bias and passive forces of the current state (``data.qvel`` as set)."""
        m, d, info = self.model, self.data, self.info
        mujoco.mj_forward(m, d)
        jeq, _ = equality_rows(m, d)
        cols = [jeq.T]
        for c in hp.CORNERS:
            g = self.contact(c)
            mujoco.mj_jac(m, d, self._jac, None, np.array([g.px, g.py, g.pz]),
                          info.wheel_body[c])
            cols.append(self._jac[2][:, None].copy())
        a = np.hstack(cols)
        b = d.qfrc_bias - d.qfrc_passive
        x, *_ = np.linalg.lstsq(a, b, rcond=None)
        if check:
            resid = float(np.max(np.abs(a @ x - b)))
            if resid > 1e-6 * max(1.0, float(np.max(np.abs(b)))):
                raise RuntimeError(f"static balance not solvable (residual {resid:.3g} N)")
        return {c: float(x[jeq.shape[0] + i]) for i, c in enumerate(hp.CORNERS)}

    def wheel_damping(self, speed_mps: float = 0.01) -> dict[str, float]:
        """Wheel damping [N s/m] per corner at the current pose: the extra static-balance
        contact force when every wheel centre moves up at ``speed_mps`` (a velocity that
        satisfies the loop closures), over that speed."""
        m, d, info = self.model, self.data, self.info
        f0 = self.wheel_forces()
        mujoco.mj_forward(m, d)
        jeq, _ = equality_rows(m, d)
        jz = []
        for c in hp.CORNERS:
            mujoco.mj_jacSite(m, d, self._jac, None, info.spindle_site[c])
            jz.append(self._jac[2].copy())
        jac = np.vstack([jeq, np.array(jz)])
        rhs = np.concatenate([np.zeros(jeq.shape[0]), np.full(len(jz), speed_mps)])
        qvel = np.linalg.lstsq(jac, rhs, rcond=None)[0]
        try:
            d.qvel[:] = qvel
            f1 = self._balance_contact_forces()
        finally:
            d.qvel[:] = 0.0
        return {c: (f1[c] - f0[c]) / speed_mps for c in hp.CORNERS}

    def corner_state(self, corner: str) -> dict[str, float]:
        d, info = self.data, self.info
        toe, camber = measure_toe_camber(d, info, corner)
        c = d.site_xpos[info.wheel_centre_site[corner]]
        g = self.contact(corner)
        b = info.upright_body[corner]
        rot = d.xmat[b].reshape(3, 3)
        cpu = d.xpos[b] + rot @ self._cp_local[corner]
        return {
            "toe_rad": toe, "camber_rad": camber,
            "wc_x_m": float(c[0]), "wc_y_m": float(c[1]), "wc_z_m": float(c[2] - self.origin_z),
            "cp_x_m": g.px, "cp_y_m": g.py,
            "cp_upright_x_m": float(cpu[0]),
            "upright_pitch_rad": float(math.atan2(rot[0, 2], rot[2, 2])),
            "spring_length_m": float(d.ten_length[info.spring_tendon[corner]]),
            "damper_length_m": float(d.ten_length[info.damper_tendon[corner]]),
        }


def steering_axis(corner: str) -> tuple[np.ndarray, np.ndarray]:
    """(bottom, top) points of the steering (kingpin) axis at ride height: lower ball
    joint to strut top mount (McPherson) or to the upper ball joint (double wishbone)."""
    p = hp.corner_hardpoints(corner)
    top = p["SPRING_C"] if hp.axle_of(corner) == "front" else p["UCA_U"]
    return p["LCA_U"], top


def ride_height_geometry(corner: str, contact_x_m: float, contact_y_m: float) -> dict:
    """Caster, kingpin inclination [rad], mechanical trail and scrub radius [m] at ride
    height (the contact point given in the chassis frame)."""
    s = hp.side_sign(corner)
    bot, top = steering_axis(corner)
    d = top - bot
    caster = math.atan2(-d[0], d[2])
    kpi = math.atan2(-s * d[1], d[2])
    road_z = -hp.CG_HEIGHT_M
    t = (road_z - bot[2]) / d[2]
    ground = bot + t * d
    return {"caster_rad": caster, "kingpin_rad": kpi,
            "trail_m": float(ground[0] - contact_x_m),
            "scrub_radius_m": float(s * (contact_y_m - ground[1]))}


def anti_features(corner: str, dx_cp_dz: float, dx_wc_dz: float, pitch_rate_rad_per_m: float,
                  brake_front_share: float = 0.65, driven: str = "front") -> dict:
    """Side-view anti-features of one corner at ride height (Milliken & Milliken, *Race Car
    Vehicle Dynamics*, 1995, ch. 17; Gillespie, *Fundamentals of Vehicle Dynamics*, 1992,
    ch. 9).

    The force of a tyre acts on the suspension along the side-view line from where it is
    reacted: at the contact patch for outboard brakes (the wheel locked to the upright), at
    the wheel centre for an inboard drive (the drive shaft's torque goes to the body). By
    virtual work, a longitudinal force ``F_x`` at a point whose path over the wheel travel
    has slope ``dx/dz`` pushes the wheel up by ``F_x dx/dz``: the tangent of the side-view
    force angle is ``tan(theta) = dx/dz``. Against the load transfer ``m a h / L``, the
    *geometric* anti ratio of an axle is ``tan(theta) / (h / L)`` (1 = the springs carry
    none of the transfer), signed so that positive opposes the pitch: front anti-dive
    ``+dx_cp/dz``, front anti-lift under traction ``+dx_wc/dz``, rear anti-lift under braking
    ``-dx_cp/dz``, rear anti-squat ``-dx_wc/dz``. The usual percentages multiply it by the
    axle's share of the braking (``brake_front_share``) or drive force.

    The side-view instant centre follows from the wheel centre's path and the upright's
    pitch rate ``w = d(pitch)/dz``: ``x_IC - x_wc = 1/w``, ``z_IC - z_wc = -(dx_wc/dz)/w``.
    Returns the ratios (fractions) and the swing-arm length from the contact patch [m] and
    the instant centre's height above the road [m].
    """
    h_l = hp.CG_HEIGHT_M / hp.WHEELBASE_M
    front = hp.axle_of(corner) == "front"
    brake = brake_front_share if front else 1.0 - brake_front_share
    drive = {"front": (1.0, 0.0), "rear": (0.0, 1.0), "all": (0.5, 0.5)}[driven][0 if front else 1]
    sign = 1.0 if front else -1.0
    out = {
        "anti_brake_geometric": sign * dx_cp_dz / h_l,
        "anti_drive_geometric": sign * dx_wc_dz / h_l,
    }
    out["anti_brake"] = brake * out["anti_brake_geometric"]
    out["anti_drive"] = drive * out["anti_drive_geometric"]
    if abs(pitch_rate_rad_per_m) > 1e-9:
        ahead = 1.0 / pitch_rate_rad_per_m
        up = -dx_wc_dz / pitch_rate_rad_per_m
        out["side_view_swing_arm_m"] = abs(ahead)
        out["side_view_ic_height_m"] = up + hp.ride_height_wheel_centre_m(corner)
    else:
        out["side_view_swing_arm_m"] = math.inf
        out["side_view_ic_height_m"] = math.nan
    return out


def parallel_travel(alignment: Alignment | None = None, travel_m: float = 0.08,
                    step_m: float = 0.002, *, brake_front_share: float = 0.65,
                    driven: str = "front") -> dict:
    """Parallel wheel travel of both axles over ``-travel_m .. +travel_m`` (body fixed).

    Returns ``{"travel_m": array, "corners": {corner: {quantity: array}}, "ride": {corner:
    {name: float}}}`` with the quantities of the module docstring, ``*_rad`` angles,
    ``half_track_change_m``, ``wc_x_shift_m``, ``motion_ratio``, ``damper_motion_ratio``,
    ``wheel_force_N``, ``wheel_rate_Npm``; ``ride`` holds the ride-height values (with
    ``wheel_damping_Nspm``), the bump steer and camber gain (slopes at ride height, rad/m),
    caster, kingpin, trail, scrub, the anti-features of :func:`anti_features` (for the
    brake share and driven axle given) and the kinematic roll-centre height.
    """
    if not (0.0 < travel_m <= MAX_TRAVEL_M):
        raise InputError(f"{travel_m * 1e3:g} mm is outside 0..{MAX_TRAVEL_M * 1e3:g} mm",
                         source="travel")
    n = max(2, int(round(travel_m / step_m)))
    zs = np.linspace(-travel_m, travel_m, 2 * n + 1)
    solver = TravelSolver(alignment)
    rows: dict[int, dict] = {}
    start = solver.data.qpos.copy()
    for order in (range(n, 2 * n + 1), range(n, -1, -1)):  # ride height up, then down
        solver.data.qpos[:] = start
        for i in order:
            solver.solve({c: zs[i] for c in hp.CORNERS})
            st = {c: solver.corner_state(c) for c in hp.CORNERS}
            f = solver.wheel_forces()
            for c in hp.CORNERS:
                st[c]["wheel_force_N"] = f[c]
            rows[i] = st
    solver.data.qpos[:] = start
    solver.solve({c: 0.0 for c in hp.CORNERS})
    damping = solver.wheel_damping()
    corners = {}
    for c in hp.CORNERS:
        s = hp.side_sign(c)
        q = {k: np.array([rows[i][c][k] for i in range(2 * n + 1)]) for k in rows[n][c]}
        q["half_track_change_m"] = s * (q["cp_y_m"] - q["cp_y_m"][n])
        q["wc_x_shift_m"] = q["wc_x_m"] - q["wc_x_m"][n]
        q["motion_ratio"] = -np.gradient(q["spring_length_m"], zs)
        q["damper_motion_ratio"] = -np.gradient(q["damper_length_m"], zs)
        q["wheel_rate_Npm"] = np.gradient(q["wheel_force_N"], zs)
        corners[c] = q
    ride = {}
    for c in hp.CORNERS:
        q = corners[c]
        h = zs[n + 1] - zs[n]
        r = {
            "toe_rad": float(q["toe_rad"][n]), "camber_rad": float(q["camber_rad"][n]),
            "bump_steer_rad_per_m": float((q["toe_rad"][n + 1] - q["toe_rad"][n - 1]) / (2 * h)),
            "camber_gain_rad_per_m": float(
                (q["camber_rad"][n + 1] - q["camber_rad"][n - 1]) / (2 * h)),
            "motion_ratio": float(q["motion_ratio"][n]),
            "damper_motion_ratio": float(q["damper_motion_ratio"][n]),
            "wheel_rate_Npm": float(q["wheel_rate_Npm"][n]),
            "wheel_force_N": float(q["wheel_force_N"][n]),
            "wheel_damping_Nspm": damping[c],
        }
        r.update(ride_height_geometry(c, q["cp_x_m"][n], q["cp_y_m"][n]))
        slope = {k: float((q[k][n + 1] - q[k][n - 1]) / (2 * h))
                 for k in ("cp_upright_x_m", "wc_x_m", "upright_pitch_rad", "half_track_change_m")}
        r.update(anti_features(c, slope["cp_upright_x_m"], slope["wc_x_m"],
                               slope["upright_pitch_rad"], brake_front_share, driven))
        # kinematic roll centre: the contact point moves outwards by dy/dz per bump, so the
        # line from it to the front-view instant centre crosses the centre line at
        # (t/2) dy/dz above the road (Milliken & Milliken 1995, ch. 17)
        r["roll_centre_height_m"] = abs(float(q["cp_y_m"][n])) * slope["half_track_change_m"]
        ride[c] = r
    return {"travel_m": zs, "corners": corners, "ride": ride}


# --- report, CSV and figure (human units: degrees, millimetres) -------------------------------

_CSV_QUANTITIES = (
    ("toe_deg", "toe_rad", math.degrees(1.0)),
    ("camber_deg", "camber_rad", math.degrees(1.0)),
    ("half_track_change_mm", "half_track_change_m", 1e3),
    ("wc_x_shift_mm", "wc_x_shift_m", 1e3),
    ("spring_length_mm", "spring_length_m", 1e3),
    ("damper_length_mm", "damper_length_m", 1e3),
    ("motion_ratio", "motion_ratio", 1.0),
    ("wheel_force_N", "wheel_force_N", 1.0),
    ("wheel_rate_N_per_m", "wheel_rate_Npm", 1.0),
)


def kinematics_report(alignment: Alignment | None = None, travel_m: float = 0.08,
                      step_m: float = 0.002, *, brake_front_share: float = 0.65,
                      driven: str = "front") -> dict:
    """:func:`parallel_travel` plus a JSON-ready summary in degrees and millimetres."""
    res = parallel_travel(alignment, travel_m, step_m, brake_front_share=brake_front_share,
                          driven=driven)
    deg = math.degrees(1.0)
    corners = {}
    for c, r in res["ride"].items():
        corners[c] = {
            "toe_deg": r["toe_rad"] * deg, "camber_deg": r["camber_rad"] * deg,
            "bump_steer_deg_per_m": r["bump_steer_rad_per_m"] * deg,
            "camber_gain_deg_per_m": r["camber_gain_rad_per_m"] * deg,
            "caster_deg": r["caster_rad"] * deg, "kingpin_deg": r["kingpin_rad"] * deg,
            "trail_mm": r["trail_m"] * 1e3, "scrub_radius_mm": r["scrub_radius_m"] * 1e3,
            "motion_ratio": r["motion_ratio"], "damper_motion_ratio": r["damper_motion_ratio"],
            "wheel_rate_N_per_m": r["wheel_rate_Npm"], "wheel_force_N": r["wheel_force_N"],
            "wheel_damping_N_s_per_m": r["wheel_damping_Nspm"],
            "roll_centre_height_mm": r["roll_centre_height_m"] * 1e3,
            "side_view_swing_arm_mm": r["side_view_swing_arm_m"] * 1e3,
            "side_view_ic_height_mm": r["side_view_ic_height_m"] * 1e3,
        }
        front = c[0] == "F"
        corners[c].update({
            ("anti_dive_pct" if front else "anti_lift_brake_pct"): 100 * r["anti_brake"],
            ("anti_dive_geometric_pct" if front else "anti_lift_brake_geometric_pct"):
                100 * r["anti_brake_geometric"],
            ("anti_lift_traction_pct" if front else "anti_squat_pct"): 100 * r["anti_drive"],
            ("anti_lift_traction_geometric_pct" if front else "anti_squat_geometric_pct"):
                100 * r["anti_drive_geometric"],
        })
    al = alignment or Alignment()
    res["summary"] = {
        "travel_mm": travel_m * 1e3,
        "static_alignment_deg": {
            "toe_front": al.toe_front_rad * deg, "camber_front": al.camber_front_rad * deg,
            "toe_rear": al.toe_rear_rad * deg, "camber_rear": al.camber_rear_rad * deg},
        "conventions": "ISO 8855; toe-in positive; camber negative top inboard; caster "
                       "positive top rearward; kingpin positive top inboard; travel positive "
                       "in bump; half-track change positive outwards; slopes at ride height; "
                       "anti-features positive when they oppose the pitch, in % of the load "
                       "transfer m a h / L, *_pct at the brake share and driven axle given, "
                       "*_geometric_pct for the axle alone (tan(theta) / (h/L)); the rear "
                       "caster/kingpin/trail/scrub are of its virtual axis LCA_U-UCA_U",
        "brake_front_share": brake_front_share, "driven_axle": driven,
        "corners": corners,
    }
    return res


def kinematics_frame(report: dict):
    """The curves as a pandas DataFrame: ``travel_mm`` and ``<quantity>_<corner>`` columns."""
    import pandas as pd

    cols = {"travel_mm": report["travel_m"] * 1e3}
    for c in hp.CORNERS:
        q = report["corners"][c]
        for name, key, scale in _CSV_QUANTITIES:
            cols[f"{name}_{c}"] = q[key] * scale
    return pd.DataFrame(cols)


def kinematics_figure(report: dict):
    """Toe, camber, half-track change, wheel-centre x shift, motion ratio and wheel rate
    against wheel travel (front and rear; left side, the right mirrors it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5), constrained_layout=True)
    z = report["travel_m"] * 1e3
    panels = (("toe_rad", math.degrees(1.0), "toe-in [deg]"),
              ("camber_rad", math.degrees(1.0), "camber [deg]"),
              ("half_track_change_m", 1e3, "half-track change (out +) [mm]"),
              ("wc_x_shift_m", 1e3, "wheel-centre x shift (fwd +) [mm]"),
              ("motion_ratio", 1.0, "spring motion ratio [-]"),
              ("wheel_rate_Npm", 1e-3, "wheel rate [kN/m]"))
    styles = {"FL": ("C0", "-"), "RL": ("C3", "-")}
    for ax, (key, scale, label) in zip(axes.ravel(), panels):
        for c, (col, ls) in styles.items():
            name = "front (McPherson)" if c == "FL" else "rear (double wishbone)"
            ax.plot(report["corners"][c][key] * scale, z, color=col, ls=ls, label=name)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_xlabel(label)
        ax.set_ylabel("wheel travel (bump +) [mm]")
        ax.grid(alpha=0.3)
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside lower center", ncol=2,
               fontsize=9)   # inside a panel it covered a curve or the design-height line
    s = report["summary"]["static_alignment_deg"]
    fig.suptitle(f"mjroll SUV: parallel wheel travel, body fixed (static toe "
                 f"{s['toe_front']:+.2f}/{s['toe_rear']:+.2f} deg, camber "
                 f"{s['camber_front']:+.2f}/{s['camber_rear']:+.2f} deg front/rear)")
    return fig


def write_kinematics(report: dict, out_dir) -> list:
    """Write ``kinematics.csv``, ``kinematics.png`` and ``summary.json`` into ``out_dir``."""
    from mjroll.output import write_table_figure_summary

    return write_table_figure_summary(out_dir, "kinematics", kinematics_frame(report), kinematics_figure(report),
                                      report["summary"])
