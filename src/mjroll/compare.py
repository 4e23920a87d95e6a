"""The ladder of vehicle models on one cycle, side by side, each with its cost.

1. ``halfcar_paper``: the paper's half-car (Table 3: axle rates 2 k, damping 2 c, the whole
   vehicle's mass, pitch inertia and CG height).
2. ``halfcar_reduced``: a half-car reduced from the multibody model (the suspension the
   multibody run uses, compliant by default): mass, CG (height and axle distances) and pitch
   inertia about the CG from the MJCF bodies at the design pose; per-wheel rate = the
   suspension wheel rate of that suspension on the K&C rig's bounce test
   (:func:`mjroll.multibody.kc.wheel_rates_Npm`: with the bushings deflecting under the load)
   in series with the tyre's radial stiffness, ``k = k_w k_t / (k_w + k_t)`` (the half-car
   has no tyre of its own); per-wheel damping = damper rate times the damper motion ratio
   squared, ``c = c_d MR_d^2`` (kinematic motion ratio).
3. ``kcmap``: the K&C-map vehicle (:mod:`mjroll.kcmap`): a rigid body on four wheels whose
   suspension is the multibody car's maps, measured on its K&C rig (the same tyre element,
   driver, thermal model and audit).
4. ``multibody``: the MuJoCo SUV with the tyre forces in the loop.

For each reduction the distance from the full model: RMS difference of the front and rear
axle loads, of every wheel's load (relative to its static load), of the toe of every wheel,
of pitch and heave (on the multibody's time grid), and the rolling-loss difference relative
to the multibody's; and its cost: the run's wall time and its ratio to the multibody run's
(the maps' derivation or cache read before the K&C-map run is reported apart,
``kcmap_maps_s``). Written as ``comparison.csv`` (one row per model), ``comparison.json``
and ``comparison.png``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from mjroll.output import save_figure, write_csv, write_json

MODEL_LABELS = {
    "halfcar_paper": "half-car, paper Table 3",
    "halfcar_reduced": "half-car reduced from the multibody model",
    "kcmap": "K&C-map vehicle (the multibody car's maps)",
    "multibody": "multibody (MuJoCo)",
}
#: the ladder, from the cheapest reduction to the full model
LADDER = tuple(MODEL_LABELS)


def multibody_mass_properties(model, data) -> dict:
    """Whole-vehicle mass [kg], CG [m] and pitch inertia about the CG [kg m^2] of a compiled
    model in the state of ``data`` (after ``mj_forward``): sums over the bodies,
    ``I_yy = sum (R I_b R^T)_yy + m ((x - x_G)^2 + (z - z_G)^2)``."""
    m = np.asarray(model.body_mass[1:], dtype=float)
    pos = np.asarray(data.xipos[1:], dtype=float)
    total = float(m.sum())
    cg = (m[:, None] * pos).sum(axis=0) / total
    iyy = 0.0
    for b in range(1, model.nbody):
        R = np.asarray(data.ximat[b]).reshape(3, 3)
        I_world = R @ np.diag(model.body_inertia[b]) @ R.T
        dx, _, dz = pos[b - 1] - cg
        iyy += float(I_world[1, 1]) + float(model.body_mass[b]) * (dx * dx + dz * dz)
    return {"mass_kg": total, "cg_m": cg.tolist(), "iyy_kgm2": iyy}


def reduced_halfcar_vehicle(vehicle, suspension: str | None = None):
    """The vehicle of the reduced half-car (see the module docstring) and its derivation."""
    import mujoco

    from mjroll.multibody import hardpoints as hp
    from mjroll.multibody.kc import wheel_rates_Npm
    from mjroll.multibody.kinematics import parallel_travel
    from mjroll.multibody.model import load_model

    spec = getattr(vehicle, "suspension", None)
    suspension = suspension or (spec.model if spec is not None else "compliant")
    overrides = spec.overrides() if spec is not None else None
    model, info = load_model(suspension=suspension, overrides=overrides)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    mp = multibody_mass_properties(model, data)
    xg, _, zg = mp["cg_m"]
    wc = {c: np.asarray(data.xanchor[info.spin_joint[c]], dtype=float) for c in hp.CORNERS}
    road_z = float(wc["FL"][2]) - hp.ride_height_wheel_centre_m("FL")
    ride = parallel_travel(travel_m=0.01, step_m=0.002)["ride"]
    rates = wheel_rates_Npm(suspension, overrides)
    kt = hp.TYRE_VERTICAL_STIFFNESS_NPM
    axles = {}
    for axle, c in (("front", "FL"), ("rear", "RL")):
        kw = rates[axle]
        cd = float(model.tendon_damping[info.damper_tendon[c]])
        mr = ride[c]["damper_motion_ratio"]
        axles[axle] = {"suspension_wheel_rate_Npm": kw, "ride_rate_Npm": kw * kt / (kw + kt),
                       "damper_rate_Nspm": cd, "damper_motion_ratio": mr,
                       "wheel_damping_Nspm": cd * mr * mr}
    lf = float(wc["FL"][0]) - xg
    lr = xg - float(wc["RL"][0])
    veh = replace(
        vehicle, name=vehicle.name + " (half-car reduced from the multibody model)",
        mass_kg=mp["mass_kg"], iyy_kgm2=mp["iyy_kgm2"], cg_height_m=zg - road_z,
        lf_m=lf, lr_m=lr,
        front=replace(vehicle.front, stiffness_N_per_m=axles["front"]["ride_rate_Npm"],
                      damping_Ns_per_m=axles["front"]["wheel_damping_Nspm"]),
        rear=replace(vehicle.rear, stiffness_N_per_m=axles["rear"]["ride_rate_Npm"],
                     damping_Ns_per_m=axles["rear"]["wheel_damping_Nspm"]),
    )
    derivation = {"suspension": suspension, "mass_kg": mp["mass_kg"], "iyy_kgm2": mp["iyy_kgm2"],
                  "cg_height_m": zg - road_z, "lf_m": lf, "lr_m": lr, "axles": axles,
                  "tyre_radial_stiffness_Npm": kt}
    return veh, derivation


def _axle_loads(ts):
    if "fz_front_N" in ts.columns:
        return ts["fz_front_N"].to_numpy(), ts["fz_rear_N"].to_numpy()
    return ((ts["fz_FL_N"] + ts["fz_FR_N"]).to_numpy(), (ts["fz_RL_N"] + ts["fz_RR_N"]).to_numpy())


def _rms(a) -> float:
    a = np.asarray(a, dtype=float)
    return float(np.sqrt(np.mean(a * a))) if a.size else 0.0


def compare(cycle, *, vehicle=None, tyre_model: str | None = None, alignment=None,
            options: dict | None = None, thermal=None, models=LADDER) -> dict:
    """Run the ladder (:data:`LADDER`, or the rungs ``models`` of it; the multibody car is
    always run, the reference) on ``cycle`` (the same tyre ``thermal`` conditions for all,
    see :func:`mjroll.run.run_cycle`); returns ``{"rows": [...], "series": {...},
    "reduction": {...}, "cycle": name, "summaries": {model: scalars}, "runs": {model:
    RunResult}}`` (SI units)."""
    import time

    from mjroll.kcmap.maps import vehicle_maps
    from mjroll.run import resolve_cycle, run_cycle
    from mjroll.vehicle import Alignment, load_vehicle

    cyc = resolve_cycle(cycle)
    veh = load_vehicle(vehicle)
    opts = dict(options or {})
    reduced, derivation = reduced_halfcar_vehicle(veh, opts.get("suspension"))
    unknown = [m for m in models if m not in LADDER]
    if unknown:
        raise ValueError(f"not a rung of the ladder: {', '.join(unknown)}")
    t_maps = None
    if "kcmap" in models:
        t_maps = time.perf_counter()
        vehicle_maps(veh, opts.get("suspension"), Alignment.coerce(alignment))
        t_maps = time.perf_counter() - t_maps
    # the half-cars take a fraction of a second: the progress callback is the multibody's
    quick = {k: v for k, v in opts.items() if k != "progress"}
    common = dict(tyre_model=tyre_model, alignment=alignment, thermal=thermal)
    plan = {"halfcar_paper": ("halfcar", veh, quick), "halfcar_reduced": ("halfcar", reduced, quick),
            "kcmap": ("kcmap", veh, quick), "multibody": ("multibody", veh, opts)}
    runs = {key: run_cycle(cyc, plan[key][0], vehicle=plan[key][1], options=plan[key][2],
                           **common)
            for key in LADDER if key in models or key == "multibody"}
    mb = runs["multibody"].timeseries
    t = mb["time_s"].to_numpy()
    ref_front, ref_rear = _axle_loads(mb)
    ref = {"pitch_rad": mb["pitch_rad"].to_numpy(), "heave_m": mb["heave_m"].to_numpy(),
           "fz_front_N": ref_front, "fz_rear_N": ref_rear}
    static = veh.static_wheel_loads_N()
    loss_mb = runs["multibody"].summary["rolling_loss_J"]
    wall_mb = runs["multibody"].summary["wall_time_s"]
    rows = []
    series = {"time_s": t}
    for key, res in runs.items():
        ts = res.timeseries
        tt = ts["time_s"].to_numpy()
        front, rear = _axle_loads(ts)
        q = {"pitch_rad": ts["pitch_rad"].to_numpy(), "heave_m": ts["heave_m"].to_numpy(),
             "fz_front_N": front, "fz_rear_N": rear}
        on_t = {k: np.interp(t, tt, v) for k, v in q.items()}
        for k, v in on_t.items():
            series[f"{k.rsplit('_', 1)[0]}_{key}_{k.rsplit('_', 1)[1]}"] = v
        wheel_rms, toe_rms = [], []
        for c in ("FL", "FR", "RL", "RR"):
            fz = np.interp(t, tt, ts[f"fz_{c}_N"].to_numpy())
            wheel_rms.append(_rms(fz - mb[f"fz_{c}_N"].to_numpy()) / static[c])
            toe = np.interp(t, tt, ts[f"toe_{c}_deg"].to_numpy())
            toe_rms.append(_rms(toe - mb[f"toe_{c}_deg"].to_numpy()))
            series[f"toe_{c}_{key}_deg"] = toe
        s = res.summary
        loss = s["rolling_loss_J"]
        rows.append({
            "model": key,
            "description": MODEL_LABELS[key],
            "rolling_loss_J": loss,
            "rolling_loss_front_share": s["rolling_loss_front_share"],
            "rolling_loss_rel_diff_to_conventional": s["rolling_loss_rel_diff"],
            "rolling_loss_rel_diff_to_multibody": (loss - loss_mb) / loss_mb if loss_mb else 0.0,
            "rms_front_axle_load_diff_N": _rms(on_t["fz_front_N"] - ref["fz_front_N"]),
            "rms_rear_axle_load_diff_N": _rms(on_t["fz_rear_N"] - ref["fz_rear_N"]),
            "rms_wheel_load_diff_max_rel": float(max(wheel_rms)),
            "rms_toe_diff_max_deg": float(max(toe_rms)),
            "rms_pitch_diff_rad": _rms(on_t["pitch_rad"] - ref["pitch_rad"]),
            "rms_heave_diff_m": _rms(on_t["heave_m"] - ref["heave_m"]),
            "pitch_max_abs_rad": float(np.max(np.abs(q["pitch_rad"]))),
            "heave_max_abs_m": float(np.max(np.abs(q["heave_m"]))),
            "front_axle_load_range_N": float(front.max() - front.min()),
            "wall_time_s": float(s["wall_time_s"]),
            "cost_rel_to_multibody": float(s["wall_time_s"]) / wall_mb if wall_mb else 0.0,
        })
    # cumulative rolling loss, for the figure
    for key, res in runs.items():
        ts = res.timeseries
        tt = ts["time_s"].to_numpy()
        p = sum(ts[f"loss_power_{c}_W"].to_numpy() for c in ("FL", "FR", "RL", "RR"))
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(tt))])
        # scaled to end at the run's own loss (the multibody integrates at its time step,
        # finer than the stored series: 2e-5 apart), so the figure's totals are the table's
        if cum[-1]:
            cum = cum * (res.summary["rolling_loss_J"] / cum[-1])
        series[f"rolling_loss_{key}_J"] = np.interp(t, tt, cum)
    from mjroll.figures import thermal_label

    return {"cycle": cyc.name, "rows": rows, "series": series, "reduction": derivation,
            "kcmap_maps_s": t_maps,
            "kcmap_key": runs["kcmap"].summary.get("kcmap_key") if "kcmap" in runs else None,
            "tyres": thermal_label(runs["multibody"].summary),
            "multibody_summary": {k: v for k, v in runs["multibody"].summary.items()
                                  if isinstance(v, (int, float, str))},
            "summaries": {key: {k: v for k, v in res.summary.items()
                                if isinstance(v, (int, float, str))}
                          for key, res in runs.items()},
            "runs": runs}


def comparison_figure(result: dict):
    """Pitch, heave and axle loads of the ladder's models, then what the eye cannot separate
    on those scales: each reduction's front axle load minus the multibody's, the reduced
    half-car minus the paper's, each reduction's cumulative rolling loss minus the
    multibody's (the loss curves coincide within a few 0.01 %), and its toe (front and rear
    left wheel) minus the multibody's (the half-cars' is static)."""
    from matplotlib.figure import Figure

    s = {k: np.asarray(v, dtype=float) for k, v in result["series"].items()}
    t = s["time_s"]
    fig = Figure(figsize=(10, 18), layout="constrained")
    axes = fig.subplots(8, 1, sharex=True)
    panels = (("pitch_{}_rad", math.degrees(1.0), "pitch [deg] (+ nose down)"),
              ("heave_{}_m", 1e3, "heave [mm]"),
              ("fz_front_{}_N", 1e-3, "front axle load [kN]"),
              ("fz_rear_{}_N", 1e-3, "rear axle load [kN]"))
    # the paper's half-car wide and pale underneath, the reduced one dashed on top: both
    # stay visible where they coincide
    styles = {"halfcar_paper": {"color": "C0", "ls": "-", "lw": 2.6, "alpha": 0.45},
              "halfcar_reduced": {"color": "C1", "ls": "--", "lw": 1.0},
              "kcmap": {"color": "C2", "ls": "-.", "lw": 1.0},
              "multibody": {"color": "k", "ls": "-", "lw": 0.8}}
    for ax, (pat, scale, label) in zip(axes, panels):
        for key, style in styles.items():
            name = pat.format(key)
            if name in s:
                ax.plot(t, s[name] * scale, label=MODEL_LABELS[key], **style)
        ax.set_ylabel(label)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    half = tuple(k for k in ("halfcar_paper", "halfcar_reduced", "kcmap")
                 if f"fz_front_{k}_N" in s)
    for key in half:
        axes[4].plot(t, s[f"fz_front_{key}_N"] - s["fz_front_multibody_N"],
                     label=MODEL_LABELS[key], **styles[key])
        axes[6].plot(t, s[f"rolling_loss_{key}_J"] - s["rolling_loss_multibody_J"],
                     label=MODEL_LABELS[key], **styles[key])
    axes[4].set_ylabel("front axle load\nminus multibody [N]")
    axes[4].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    if "fz_front_halfcar_reduced_N" in s and "fz_front_halfcar_paper_N" in s:
        axes[5].plot(t, s["fz_front_halfcar_reduced_N"] - s["fz_front_halfcar_paper_N"],
                     color="C1", lw=0.8)
        twin = axes[5].twinx()
        twin.plot(t, (s["pitch_halfcar_reduced_rad"] - s["pitch_halfcar_paper_rad"])
                  * math.degrees(1.0), color="C2", lw=0.8)
        twin.set_ylabel("pitch [deg]", color="C2")
        axes[5].set_ylabel("front axle load [N]", color="C1")
        axes[5].set_title("reduced minus paper half-car: front axle load (left axis) and pitch "
                          "(right axis)", fontsize=9)
    else:
        axes[5].set_title("reduced minus paper half-car: not run (--ladder)", fontsize=9)
    axes[6].set_ylabel("cumulative rolling loss\nminus multibody [J]")
    loss_mb = s["rolling_loss_multibody_J"]
    total = float(loss_mb[-1]) if loss_mb.size else 0.0
    names = {"halfcar_paper": "paper half-car", "halfcar_reduced": "reduced half-car",
             "kcmap": "K&C map"}
    if total and half:
        # the series end at the runs' own totals, so these are the table's numbers
        rel = ", ".join(f"{names[k]} {(float(s[f'rolling_loss_{k}_J'][-1]) - total) / total:+.3%}"
                        for k in half)
        axes[6].set_title(f"cycle total: multibody {total / 1e3:.2f} kJ; against it: {rel}",
                          fontsize=9)
    axes[6].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    for key in half:
        for c, ls in (("FL", "-"), ("RL", ":")):
            name = f"toe_{c}_{key}_deg"
            if name in s:
                axes[7].plot(t, s[name] - s[f"toe_{c}_multibody_deg"],
                             label=f"{MODEL_LABELS[key]}, {c}", **dict(styles[key], ls=ls))
    axes[7].set_ylabel("toe minus\nmultibody [deg]")
    if axes[7].get_legend_handles_labels()[0]:
        axes[7].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    else:   # the half-cars hold the static toe: nothing to draw
        axes[7].set_title("toe minus multibody: only the K&C-map vehicle has a dynamic toe "
                          "(not run, --ladder)", fontsize=9)
    for ax in axes[4:]:
        ax.axhline(0.0, color="0.5", lw=0.5)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    tyres = result.get("tyres")
    fig.suptitle(f"{result['cycle']}: the ladder of vehicle models against the multibody car"
                 + (f"\ntyres: {tyres}" if tyres else ""))
    return fig


def write_comparison(result: dict, out_dir) -> list[Path]:
    """``comparison.csv``, ``comparison.json`` and ``comparison.png`` in ``out_dir``."""
    import pandas as pd

    out = Path(out_dir)
    paths = [out / "comparison.csv", out / "comparison.png", out / "comparison.json"]
    write_csv(paths[0], pd.DataFrame(result["rows"]))
    save_figure(paths[1], comparison_figure(result))
    write_json(paths[2], {"cycle": result["cycle"], "tyres": result.get("tyres"),
                          "models": result["rows"],
                          "reduced_halfcar": result["reduction"],
                          "kcmap_key": result.get("kcmap_key"),
                          "kcmap_maps_s": result.get("kcmap_maps_s"),
                          "multibody": result["multibody_summary"]})
    return paths
