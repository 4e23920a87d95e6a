"""Virtual kinematics-and-compliance (K&C) rig for the multibody SUV.

A K&C rig clamps the body to a table and loads each tyre through a pad under its contact
patch; it measures the wheels' motion relative to the body. Here the chassis is fixed (the
model's free joint removed) and every load case is the exact *static* equilibrium of the
MuJoCo model's own forces, found by Newton's method on

    qfrc_passive(q) - qfrc_bias(q) + J_eq(q)^T lambda + J_pad(q)^T f_pad + Q_load(q) = 0
    eq(q) = 0  (the loop closures and link lengths, MuJoCo's equality residuals)
    z_pad,c(q) = z_c  (each pad holds its wheel's contact point at a height)

for the positions ``q`` (the wheels locked to their uprights: the spin dofs are held), the
constraint forces ``lambda`` and the pads' vertical forces ``f_pad``. The tangent matrix is
MuJoCo's residual differentiated by central differences. The springs, bushings, anti-roll
bars and gravity are MuJoCo's (``qfrc_passive``, ``qfrc_bias``); nothing is simulated, so
no damping or constraint softness enters.

Load cases (K&C test definitions of the commercial rigs, e.g. Morse Measurements' test
descriptions; docs/kc.md):

* ``bounce``: both axles' pads move together (parallel wheel travel): wheel rate, bump
  steer, camber gain of the loaded suspension;
* ``roll``: each axle's pads move opposite, ``-/+ phi t/2`` (left/right) for a body roll
  ``phi`` (ISO 8855, left side up): roll stiffness per axle, roll steer, roll camber;
* ``braking``: a longitudinal force at every contact patch, the wheels braked (the force's
  moment goes to the upright): brake steer, camber and caster compliance, wheel-centre
  longitudinal compliance, the force anti-dive/anti-lift angles ``dF_z/dF_x``;
* ``traction``: the driven axle's wheels with the drive locked to the body (the force acts
  at the wheel centre);
* ``lateral_parallel`` / ``lateral_opposed``: a lateral force at every contact patch, all
  in one direction or each towards the car's centre line: lateral compliance steer and
  camber, lateral wheel-centre compliance, the force-based roll centre;
* ``aligning_parallel`` / ``aligning_opposed``: a moment about the vertical at each
  contact patch: steer compliance;
* ``steering``: the rack moved (body fixed): the steering gain and overall ratio.

During the force tests the pads hold their design heights (position control), as the rigs
do to measure jacking forces. Signs: toe-in positive, camber negative top inboard (ISO
8855, relative to the body); axle steer positive to the left; compliance steer reported in
the understeer sense (positive = understeer) where the test has one.
"""

from __future__ import annotations

import math

import numpy as np

from mjroll.multibody import hardpoints as hp
from mjroll.multibody.model import load_model, measure_toe_camber
from mjroll.multibody.statics import PadRig, bounce_wheel_rates_Npm

DEG = math.degrees(1.0)
FORCE_STEPS_N = tuple(np.linspace(-3000.0, 3000.0, 7))
MOMENT_STEPS_NM = tuple(np.linspace(-300.0, 300.0, 7))
BOUNCE_STEPS_M = tuple(np.linspace(-0.05, 0.05, 11))
ROLL_STEPS_RAD = tuple(np.radians(np.linspace(-2.0, 2.0, 9)))
RACK_STEPS_M = tuple(np.linspace(-0.01, 0.01, 5))


class StaticRig(PadRig):
    """The body-fixed SUV on four pads (:class:`mjroll.multibody.statics.PadRig`, whose
    :meth:`solve` finds a load case's equilibrium) and what a K&C rig measures of it.

    Parameters: ``suspension`` ("compliant"/"rigid"), ``overrides`` (see
    :func:`mjroll.multibody.model.model_text`), ``alignment``.
    """

    def __init__(self, suspension: str = "compliant", overrides: dict | None = None,
                 alignment=None, model=None, info=None):
        if model is None:
            model, info = load_model(alignment, fixed_body=True, suspension=suspension,
                                     overrides=overrides)
        super().__init__(model, info, suspension)

    # -- what a K&C rig measures ------------------------------------------------------------
    def measure(self) -> dict:
        out = {}
        for i, c in enumerate(hp.CORNERS):
            toe, camber = measure_toe_camber(self.data, self.info, c)
            wc = self.wheel_centre(c)
            cp = self.contact_point(c)
            out[c] = {"toe_rad": toe, "camber_rad": camber, "wc_m": wc, "cp_m": cp,
                      "pad_force_N": float(self.f_pad[i])}
        return out


# --------------------------------------------------------------------------------------------
def _steer(corner: str, toe_rad: float) -> float:
    """Steer angle of a wheel [rad], + to the left, from its toe-in."""
    return -toe_rad if hp.side_sign(corner) > 0 else toe_rad


#: The unit of each test's load steps, for a person (the name of the load case that fails).
_STEP_WORDS = {"bounce": ("pad travel", 1e3, "mm"), "roll": ("body roll", 180 / math.pi, "deg"),
               "braking": ("braking force", 1e-3, "kN per wheel"),
               "traction": ("traction force", 1e-3, "kN per wheel"),
               "lateral_parallel": ("lateral force", 1e-3, "kN per wheel"),
               "lateral_opposed": ("opposed lateral force", 1e-3, "kN per wheel"),
               "aligning_parallel": ("aligning moment", 1.0, "N m per wheel"),
               "aligning_opposed": ("opposed aligning moment", 1.0, "N m per wheel"),
               "steering": ("rack travel", 1e3, "mm")}


def _sweep(rig: StaticRig, cases, test: str = "") -> list[dict]:
    from mjroll.errors import SimulationError

    rig.reset()
    rows = []
    for value, kwargs in cases:
        try:
            rig.solve(**kwargs)
        except SimulationError as exc:
            what, scale, unit = _STEP_WORDS.get(test, (test, 1.0, ""))
            raise SimulationError(f"K&C rig, load case {test} ({what} {value * scale:+g} "
                                  f"{unit}): {exc}; the suspension's [suspension] values "
                                  "leave it without a static equilibrium there") from None
        rows.append({"value": value, **rig.measure()})
    rig.reset()
    return rows


def _slope(xs, ys) -> float:
    """The gradient at the design state (the test's zero): a straight line through the
    three central points of the sweep (the curves themselves go to the CSV)."""
    x = np.asarray(xs, float)
    y = np.asarray(ys, float)
    i = int(np.argmin(np.abs(x)))
    sel = slice(max(0, i - 1), i + 2)
    return float(np.polyfit(x[sel], y[sel], 1)[0])


def run_tests(suspension: str = "compliant", overrides: dict | None = None,
              driven: str = "front", steering_ratio: float | None = None) -> dict:
    """Every K&C test of the module docstring; returns ``{"curves": {test: rows},
    "figures": {name: value}}`` (SI units; :func:`kc_report` converts). ``steering_ratio``
    (steering-wheel over road-wheel angle; None: ``hardpoints.STEERING_RATIO``) gives the
    pinion's c-factor from the measured linkage gain."""
    rig = StaticRig(suspension, overrides)
    half_track = {c: abs(float(rig.contact_point(c)[1])) for c in hp.CORNERS}
    curves = {}
    curves["bounce"] = _sweep(rig, [(z, {"pad_dz_m": {c: z for c in hp.CORNERS}})
                                    for z in BOUNCE_STEPS_M], "bounce")
    curves["roll"] = _sweep(rig, [(phi, {"pad_dz_m": {
        c: -hp.side_sign(c) * phi * half_track[c] for c in hp.CORNERS}})
        for phi in ROLL_STEPS_RAD], "roll")
    curves["braking"] = _sweep(rig, [(f, {"loads": {c: {"force": (f, 0.0, 0.0)}
                                                    for c in hp.CORNERS}})
                                     for f in FORCE_STEPS_N], "braking")
    drive_axles = {"front": hp.FRONT_CORNERS, "rear": hp.REAR_CORNERS,
                   "all": hp.CORNERS}[driven]
    curves["traction"] = _sweep(rig, [(f, {"loads": {c: {"force": (f, 0.0, 0.0), "at": "centre"}
                                                     for c in drive_axles}})
                                      for f in FORCE_STEPS_N], "traction")
    curves["lateral_parallel"] = _sweep(rig, [(f, {"loads": {c: {"force": (0.0, f, 0.0)}
                                                             for c in hp.CORNERS}})
                                              for f in FORCE_STEPS_N], "lateral_parallel")
    # opposed: + = each force towards the car's centre line (inboard)
    curves["lateral_opposed"] = _sweep(rig, [(f, {"loads": {
        c: {"force": (0.0, -hp.side_sign(c) * f, 0.0)} for c in hp.CORNERS}})
        for f in FORCE_STEPS_N], "lateral_opposed")
    curves["aligning_parallel"] = _sweep(rig, [(mz, {"loads": {c: {"moment": (0.0, 0.0, mz)}
                                                               for c in hp.CORNERS}})
                                               for mz in MOMENT_STEPS_NM], "aligning_parallel")
    # opposed: + = a moment that toes each wheel out (+z on the left, -z on the right)
    curves["aligning_opposed"] = _sweep(rig, [(mz, {"loads": {
        c: {"moment": (0.0, 0.0, hp.side_sign(c) * mz)} for c in hp.CORNERS}})
        for mz in MOMENT_STEPS_NM], "aligning_opposed")
    curves["steering"] = _sweep(rig, [(r, {"rack_m": r}) for r in RACK_STEPS_M], "steering")
    figures = _figures(curves, half_track, driven,
                       hp.STEERING_RATIO if steering_ratio is None else float(steering_ratio))
    return {"curves": curves, "figures": figures, "suspension": suspension,
            "half_track_m": half_track}


def wheel_rates_Npm(suspension: str = "compliant", overrides: dict | None = None,
                    step_m: float = 0.005, rig: StaticRig | None = None) -> dict:
    """Suspension wheel rate per axle [N/m] at ride height: the pads' force change over a
    parallel travel of +-``step_m`` (the rig's bounce test; with the compliant suspension
    the bushings and links deflect under the changing loads)."""
    return bounce_wheel_rates_Npm(rig or StaticRig(suspension, overrides), step_m)


def lateral_steer_understeer_rad_per_N(suspension: str = "compliant",
                                       overrides: dict | None = None, rig=None) -> dict:
    """Each axle's lateral force compliance steer (parallel test, understeer +) [rad/N]: the
    ``lateral_parallel`` test of :func:`run_tests` on its three central load steps only
    (-1, 0, +1 kN), which give the same gradient (:func:`_slope`)."""
    rig = rig or StaticRig(suspension, overrides)
    steps = [f for f in FORCE_STEPS_N if abs(f) <= 1000.0 + 1e-9]
    rows = _sweep(rig, [(f, {"loads": {c: {"force": (0.0, f, 0.0)} for c in hp.CORNERS}})
                        for f in steps], "lateral_parallel")
    out = {}
    for axle in ("front", "rear"):
        left, right = _axle(axle)
        steer = [0.5 * (_steer(left, r[left]["toe_rad"]) + _steer(right, r[right]["toe_rad"]))
                 for r in rows]
        out[axle] = (-1.0 if axle == "front" else 1.0) * _slope(steps, steer)
    return out


def _axle(axle: str):
    return hp.FRONT_CORNERS if axle == "front" else hp.REAR_CORNERS


def _figures(curves: dict, half_track: dict, driven: str,
             steering_ratio: float = hp.STEERING_RATIO) -> dict:
    f = {}
    xs = lambda t: [r["value"] for r in curves[t]]  # noqa: E731
    col = lambda t, c, k: [r[c][k] for r in curves[t]]  # noqa: E731
    for axle in ("front", "rear"):
        left, right = _axle(axle)
        g = f.setdefault(axle, {})
        # bounce
        z = xs("bounce")
        g["wheel_rate_Npm"] = float(np.mean([_slope(z, col("bounce", c, "pad_force_N"))
                                             for c in (left, right)]))
        g["bump_steer_rad_per_m"] = _slope(z, col("bounce", left, "toe_rad"))
        g["camber_gain_rad_per_m"] = _slope(z, col("bounce", left, "camber_rad"))
        # roll (phi ISO: left side up; pads -/+ phi t/2)
        phi = xs("roll")
        moment = [(r[right]["pad_force_N"] - r[left]["pad_force_N"]) * half_track[left]
                  for r in curves["roll"]]
        g["roll_stiffness_Nm_per_rad"] = _slope(phi, moment)
        steer = [0.5 * (_steer(left, r[left]["toe_rad"]) + _steer(right, r[right]["toe_rad"]))
                 for r in curves["roll"]]
        # in a left turn the body rolls to the right, left side up (phi > 0, ISO 8855):
        # understeer is the front axle steering right and the rear axle left, i.e.
        # d(steer)/d(phi) < 0 at the front, > 0 at the rear
        sign = -1.0 if axle == "front" else 1.0
        g["roll_steer_understeer_rad_per_rad"] = sign * _slope(phi, steer)
        # camber of the outer wheel (the right one in that left turn, in bump), relative to
        # the body, and relative to the road (the body's roll tilts it by +phi outwards)
        cam = _slope(phi, col("roll", right, "camber_rad"))
        g["roll_camber_body_rad_per_rad"] = cam
        g["roll_camber_ground_rad_per_rad"] = 1.0 + cam
        # braking: + force forward; report per kN of *braking* (rearward) force
        fx = xs("braking")
        g["brake_steer_toe_in_rad_per_N"] = -_slope(fx, col("braking", left, "toe_rad"))
        g["brake_camber_rad_per_N"] = -_slope(fx, col("braking", left, "camber_rad"))
        # the wheel centre's rearward displacement per braking force
        g["brake_wc_longitudinal_m_per_N"] = _slope(fx, [r[left]["wc_m"][0]
                                                        for r in curves["braking"]])
        # force anti-dive (front) / anti-lift (rear): the pad load change per braking force
        # (the jacking force; virtual work: dF_pad/dF_brake = dx_cp/dz, the tangent of the
        # side-view force angle): anti-dive when it rises at the front, anti-lift when it
        # falls at the rear
        jack = -_slope(fx, col("braking", left, "pad_force_N"))
        g["brake_jacking_N_per_N"] = jack
        sgn = 1.0 if axle == "front" else -1.0
        g["force_anti_brake_geometric"] = sgn * jack / (hp.CG_HEIGHT_M / hp.WHEELBASE_M)
        if left in {"front": hp.FRONT_CORNERS, "rear": hp.REAR_CORNERS,
                    "all": hp.CORNERS}[driven]:
            ft = xs("traction")
            g["traction_steer_toe_in_rad_per_N"] = _slope(ft, col("traction", left, "toe_rad"))
            g["traction_wc_longitudinal_m_per_N"] = _slope(ft, [r[left]["wc_m"][0]
                                                              for r in curves["traction"]])
        # lateral parallel: + force to the left on every tyre
        fy = xs("lateral_parallel")
        steer = [0.5 * (_steer(left, r[left]["toe_rad"]) + _steer(right, r[right]["toe_rad"]))
                 for r in curves["lateral_parallel"]]
        # cornering left, the tyre forces point left: understeer = front steers right,
        # rear steers left
        g["lateral_steer_understeer_rad_per_N"] = sign * _slope(fy, steer)
        g["lateral_wc_m_per_N"] = _slope(fy, [r[left]["wc_m"][1]
                                              for r in curves["lateral_parallel"]])
        # opposed, + inboard: per-wheel toe and camber (outer wheel of a turn: inboard force)
        fo = xs("lateral_opposed")
        g["lateral_toe_in_rad_per_N"] = _slope(fo, col("lateral_opposed", left, "toe_rad"))
        g["lateral_camber_rad_per_N"] = _slope(fo, col("lateral_opposed", left, "camber_rad"))
        # force-based roll centre: jacking dF_z per inboard dF_y (virtual work: = dy_out/dz
        # of the contact point), h = (t/2) dF_z/dF_y
        jack_y = _slope(fo, col("lateral_opposed", left, "pad_force_N"))
        g["force_roll_centre_m"] = jack_y * half_track[left]
        # aligning moment: toe-out per N m (a moment that toes the wheel out)
        mo = xs("aligning_opposed")
        g["aligning_steer_opposed_rad_per_Nm"] = -_slope(mo, col("aligning_opposed", left,
                                                                 "toe_rad"))
        mp = xs("aligning_parallel")
        g["aligning_steer_parallel_rad_per_Nm"] = _slope(mp, [
            0.5 * (_steer(left, r[left]["toe_rad"]) + _steer(right, r[right]["toe_rad"]))
            for r in curves["aligning_parallel"]])
    # steering gain
    rack = xs("steering")
    mean_steer = [0.5 * (_steer("FL", r["FL"]["toe_rad"]) + _steer("FR", r["FR"]["toe_rad"]))
                  for r in curves["steering"]]
    gain = _slope(rack, mean_steer)  # rad per m of rack travel (+ left)
    f["steering"] = {"road_wheel_rad_per_rack_m": gain,
                     "c_factor_m_per_rev": 2 * math.pi / (steering_ratio * gain),
                     "overall_ratio": steering_ratio}
    kf, kr = f["front"]["roll_stiffness_Nm_per_rad"], f["rear"]["roll_stiffness_Nm_per_rad"]
    f["roll"] = {"front_share": kf / (kf + kr), "total_Nm_per_rad": kf + kr}
    return f


# --- report, CSV, figure (human units) -------------------------------------------------------
_UNITS = (  # SI figure -> (report name, scale)
    ("wheel_rate_Npm", "wheel_rate_N_per_mm", 1e-3),
    ("bump_steer_rad_per_m", "bump_steer_deg_per_m", DEG),
    ("camber_gain_rad_per_m", "camber_gain_deg_per_m", DEG),
    ("roll_stiffness_Nm_per_rad", "roll_stiffness_Nm_per_deg", 1.0 / DEG),
    ("roll_steer_understeer_rad_per_rad", "roll_steer_understeer_pct", 100.0),
    ("roll_camber_body_rad_per_rad", "roll_camber_body_pct", 100.0),
    ("roll_camber_ground_rad_per_rad", "roll_camber_ground_pct", 100.0),
    ("brake_steer_toe_in_rad_per_N", "brake_steer_toe_in_deg_per_kN", DEG * 1e3),
    ("brake_camber_rad_per_N", "brake_camber_deg_per_kN", DEG * 1e3),
    ("brake_wc_longitudinal_m_per_N", "brake_wc_longitudinal_mm_per_kN", 1e6),
    ("force_anti_brake_geometric", "force_anti_brake_geometric_pct", 100.0),
    ("traction_steer_toe_in_rad_per_N", "traction_steer_toe_in_deg_per_kN", DEG * 1e3),
    ("traction_wc_longitudinal_m_per_N", "traction_wc_longitudinal_mm_per_kN", 1e6),
    ("lateral_steer_understeer_rad_per_N", "lateral_steer_understeer_deg_per_kN", DEG * 1e3),
    ("lateral_toe_in_rad_per_N", "lateral_toe_in_opposed_deg_per_kN", DEG * 1e3),
    ("lateral_camber_rad_per_N", "lateral_camber_deg_per_kN", DEG * 1e3),
    ("lateral_wc_m_per_N", "lateral_wc_mm_per_kN", 1e6),
    ("force_roll_centre_m", "force_roll_centre_mm", 1e3),
    ("aligning_steer_opposed_rad_per_Nm", "aligning_steer_opposed_deg_per_kNm", DEG * 1e3),
    ("aligning_steer_parallel_rad_per_Nm", "aligning_steer_parallel_deg_per_kNm", DEG * 1e3),
)


def human_figures(figures: dict) -> dict:
    """The K&C figures of :func:`run_tests` in the report's units (degrees, millimetres,
    kilonewtons, per cent), per axle."""
    out = {}
    for axle in ("front", "rear"):
        g = figures[axle]
        out[axle] = {name: g[key] * scale for key, name, scale in _UNITS if key in g}
    return out


def kc_report(suspension: str = "compliant", overrides: dict | None = None,
              brake_front_share: float = 0.65, driven: str = "front",
              steering_ratio: float | None = None) -> dict:
    """The virtual K&C rig's tests (:func:`run_tests`), the kinematic ride-height figures
    (``mjroll kinematics``, rigid joints) and every published range of
    :mod:`mjroll.multibody.published` beside them. JSON-ready (``curves`` aside)."""
    from mjroll.multibody import published
    from mjroll.multibody.kinematics import kinematics_report

    res = run_tests(suspension, overrides, driven, steering_ratio)
    comp = human_figures(res["figures"])
    kin_rep = kinematics_report(travel_m=0.08, step_m=0.004,
                                brake_front_share=brake_front_share, driven=driven)
    kin = {}
    for axle, c in (("front", "FL"), ("rear", "RL")):
        k = dict(kin_rep["summary"]["corners"][c])
        cam = np.degrees(kin_rep["corners"][c]["camber_rad"])
        k["camber_monotonic_in_travel"] = bool(np.all(np.diff(cam) < 0))
        k["camber_at_minus80_plus80_deg"] = [float(cam[0]), float(cam[-1])]
        kin[axle] = k
    f = res["figures"]
    # roll gradient: the whole car's roll moment over the axles' roll stiffness in series
    # with the tyres' (k_t t^2/2 per axle); the roll axis through the kinematic roll centres
    kt = {a: 0.5 * hp.TYRE_VERTICAL_STIFFNESS_NPM * (2 * res["half_track_m"][c]) ** 2
          for a, c in (("front", "FL"), ("rear", "RL"))}
    k_tot = sum(1.0 / (1.0 / f[a]["roll_stiffness_Nm_per_rad"] + 1.0 / kt[a])
                for a in ("front", "rear"))
    hf = kin["front"]["roll_centre_height_mm"] / 1e3
    hr = kin["rear"]["roll_centre_height_mm"] / 1e3
    h_axis = hf + (hr - hf) * hp.LF_M / hp.WHEELBASE_M
    grad = hp.MASS_KG * hp.GRAVITY_MPS2 * (hp.CG_HEIGHT_M - h_axis) / k_tot * DEG
    vehicle = {
        "roll_stiffness_front_share_pct": 100.0 * f["roll"]["front_share"],
        "roll_gradient_deg_per_g": grad,
        "steering_ratio": f["steering"]["overall_ratio"],
        "road_wheel_deg_per_rack_mm": f["steering"]["road_wheel_rad_per_rack_m"] * DEG / 1e3,
        "c_factor_mm_per_rev": abs(f["steering"]["c_factor_m_per_rev"]) * 1e3,
    }
    report = {"suspension": suspension, "compliance": comp, "kinematics": kin,
              "vehicle": vehicle,
              "conventions": "ISO 8855; toe-in +, camber - top inboard (relative to the "
                             "body); steer + left; compliance steer positive in the "
                             "understeer sense; gradients at the design state (central "
                             "steps of each sweep); forces at the contact patch, pads at "
                             "ride height; roll + left side up"}
    report["ranges"] = published.check(report)
    report["curves"] = res["curves"]
    return report


def kc_frame(report: dict):
    """The rig's curves as a long table: test, load step, corner and what was measured."""
    import pandas as pd

    units = {"bounce": "pad_m", "roll": "roll_rad", "braking": "fx_N", "traction": "fx_N",
             "lateral_parallel": "fy_N", "lateral_opposed": "fy_inboard_N",
             "aligning_parallel": "mz_Nm", "aligning_opposed": "mz_toe_out_Nm",
             "steering": "rack_m"}
    rows = []
    for test, sweep in report["curves"].items():
        for r in sweep:
            for c in hp.CORNERS:
                m = r[c]
                rows.append({"test": test, "input": units[test], "value": r["value"],
                             "corner": c, "toe_deg": m["toe_rad"] * DEG,
                             "camber_deg": m["camber_rad"] * DEG,
                             "wc_x_mm": m["wc_m"][0] * 1e3, "wc_y_mm": m["wc_m"][1] * 1e3,
                             "wc_z_mm": m["wc_m"][2] * 1e3, "pad_force_N": m["pad_force_N"]})
    return pd.DataFrame(rows)


def kc_figure(report: dict):
    """Six panels of the rig's curves (left corners; the right mirror them)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cur = report["curves"]
    fig, axes = plt.subplots(2, 3, figsize=(14, 8), constrained_layout=True)
    col = {"FL": ("C0", "front (McPherson)"), "RL": ("C3", "rear (double wishbone)")}

    def plot(ax, test, xs, key, scale, xlabel, ylabel, xscale=1.0):
        for c, (color, label) in col.items():
            x = [r["value"] * xscale for r in cur[test]]
            y = [r[c][key] * scale if key != "wc_x" else r[c]["wc_m"][0] * scale
                 for r in cur[test]]
            y0 = y[int(np.argmin(np.abs(np.asarray(x))))]
            ax.plot(x, np.asarray(y) - y0, color=color, marker="o", ms=3, label=label)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)

    plot(axes[0, 0], "braking", None, "toe_rad", DEG, "longitudinal force at the contact "
         "patch (+ forward) [kN]", "toe-in change [deg]", 1e-3)
    plot(axes[0, 1], "braking", None, "wc_x", 1e3, "longitudinal force at the contact "
         "patch (+ forward) [kN]", "wheel-centre x change [mm]", 1e-3)
    for ax, what in zip(axes.ravel(), ("braking: compliance steer", "braking: wheel-centre "
                                       "recession", "lateral force: compliance steer",
                                       "lateral force: camber compliance",
                                       "aligning moment: compliance steer",
                                       "roll: axle roll moment")):
        ax.set_title(what, fontsize=10)
    plot(axes[0, 2], "lateral_opposed", None, "toe_rad", DEG, "lateral force, inboard "
         "(opposed) [kN]", "toe-in change [deg]", 1e-3)
    plot(axes[1, 0], "lateral_opposed", None, "camber_rad", DEG, "lateral force, inboard "
         "(opposed) [kN]", "camber change [deg]", 1e-3)
    plot(axes[1, 1], "aligning_opposed", None, "toe_rad", DEG, "aligning moment, toe-out "
         "sense (opposed) [N m]", "toe-in change [deg]")
    # roll moment per axle
    ax = axes[1, 2]
    for axle, (left, right), color in (("front", ("FL", "FR"), "C0"),
                                       ("rear", ("RL", "RR"), "C3")):
        phi = [r["value"] * DEG for r in cur["roll"]]
        m = [(r[right]["pad_force_N"] - r[left]["pad_force_N"]) * 0.8 / 1e3 for r in cur["roll"]]
        ax.plot(phi, np.asarray(m) - m[len(m) // 2], color=color, marker="o", ms=3, label=axle)
    ax.set_xlabel("body roll (+ left side up) [deg]")
    ax.set_ylabel("axle roll moment [kN m]")
    ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"mjroll SUV on the virtual K&C rig ({report['suspension']} suspension)")
    return fig


def write_kc(report: dict, out_dir) -> list:
    """``kc.csv`` (the curves), ``kc.png`` and ``summary.json`` (figures and ranges)."""
    from mjroll.output import write_table_figure_summary

    return write_table_figure_summary(out_dir, "kc", kc_frame(report), kc_figure(report),
                                      {k: v for k, v in report.items() if k != "curves"})
