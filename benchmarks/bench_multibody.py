"""Multibody loop speed and time-step accuracy.

For a whole cycle (default FTP-75) on the MJCF SUV with the EBM tyre, for each suspension
of ``--suspension`` (default ``compliant,rigid``), at the run's default settings
(``mjroll.multibody.sim.DEFAULT_*``: 5 ms, ``discrete``, the model's solver, the tyre's fast
path every 4th step, steering at 50 Hz, the thermal model's cold start) unless told
otherwise, it measures:

  * RTF: the real-time factor of the full loop (tyre elements, driver, steering, thermal
    model, audit, output) by wall time, the best of ``--repeat`` runs (targets: >= 100 for
    the rigid car; >= 50 for the compliant car), and by the loop's CPU
    time (what it gets on a core of its own);
  * LOOP/BARE: the loop's CPU time per step against a bare ``mj_step(model, data, nstep)``
    loop (no callback) of the same model at the same options (time step, integrator,
    solver, disable flags), from the run's own states (see *The bare loop*); best against
    best, the bare loop timed after each timed run (target <= 1.15); MuJoCo's timers (inside
    mj_step, and its constraint solve) of the run and of the bare loop beside them;
  * the step-halving check (``--no-halving`` skips it): the same cycle at half the step;
    the change of the rolling loss (target < 0.01 %; limit 0.1 %), the
    largest difference of any wheel's dynamic toe on the common samples (target
    0.005 deg), the energy-audit residual (<= 0.05 % of the drive work) and the loop-closure
    gap (<= 0.1 mm) at both steps;
  * ``--compile-cost``: the kernels' first-run compile time (a fresh process on an empty
    cache) and a second process's (which must compile nothing).

    .venv/bin/python benchmarks/bench_multibody.py [--cycle ftp75] [--suspension compliant,rigid]
        [--repeat 3] [--no-halving] [--compile-cost] [--json]
        [--dt S] [--integrator I] [--solver PGS|CG|Newton] [--tyre ebm] [--tyre-every K]
        [--steering-hz HZ] [--thermal default|off|cold|warm]

It prints a compact table (``--json``: one JSON object, nothing else, on stdout); progress
goes to stderr.

The bare loop. A step's cost depends on the state through the constraint rows (joint limits
that become active, the brakes' friction rows, the parking lock) and on the iterations the
solver needs from its warm start. A bare loop from the run's physics state alone (without
the applied tyre and drive forces) lets the car fall and run its wheels into the limits, and
costs more than the run's own MuJoCo work, which flatters the ratio. So once a simulated
second the bench keeps the run's whole integration state (``mjSTATE_INTEGRATION``:
positions, velocities, the applied tyre and drive forces, the solver's warm start) and the
model inputs the loop moves between steps (brake friction, parking-lock limits, the rack),
and the bare loop runs 20 steps (0.1 s) from each with those inputs held. The table shows
the constraint rows and solver iterations of the run and of the bare loop, which must
agree for the comparison to be fair.

The machine is shared (2 cores): the best of the repeats is the code's figure, and the
ratios compare loops measured in one invocation.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np

from mjroll.cycles import load_cycle
from mjroll.multibody import sim
from mjroll.run import run_cycle

INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION
#: model inputs the loop changes between steps: brakes, parking lock, rack (steering)
MODEL_INPUTS = ("dof_frictionloss", "jnt_limited", "jnt_range", "qpos_spring", "eq_data")


class Snapshots:
    """A frame sampler that keeps, once a second, the run's whole integration state and
    the model inputs the loop sets, with the constraint rows and solver iterations of the
    step that led there."""

    def __init__(self, period_s=1.0):
        self.period_s = period_s
        self.next_time_s = 0.0
        self.states = []
        self.rows = []
        self.iters = []

    def bind(self, model, **_):
        self.model = model
        self.size = mujoco.mj_stateSize(model, INTEGRATION)

    def sample(self, data, t):
        s = np.empty(self.size)
        mujoco.mj_getState(self.model, data, s, INTEGRATION)
        self.states.append((s, {k: getattr(self.model, k).copy() for k in MODEL_INPUTS}))
        m = self.model
        self.run_opt = (float(m.opt.timestep), int(m.opt.integrator), int(m.opt.solver),
                        int(m.opt.disableflags))
        self.rows.append(int(data.nefc))
        self.iters.append(int(data.solver_niter[0]))
        self.timers = _timers(data)      # cumulative over the run so far
        self.next_time_s = t + self.period_s


STAGES = ("POSITION", "VELOCITY", "ACTUATION", "CONSTRAINT", "ADVANCE")


def _timers(data):
    """Wall seconds per step inside ``mj_step`` (the control callback included), in
    MuJoCo's own stages (position, velocity, actuation, constraint, advance: everything
    but the callback and a few small parts) and in its constraint solve, from MuJoCo's
    timers (cumulative since the data was made or reset)."""
    def per_step(name):
        t = data.timer[int(getattr(mujoco.mjtTimer, f"mjTIMER_{name}"))]
        return float(t.duration) / n
    n = max(1, int(data.timer[int(mujoco.mjtTimer.mjTIMER_STEP)].number))
    return {"step": per_step("STEP"), "stages": sum(per_step(x) for x in STAGES),
            "constraint": per_step("CONSTRAINT")}


def _settings(model, run_opt):
    """Set the run's options (``run_opt``: timestep, integrator, solver, disableflags as the
    run had them) on ``model``; return what to restore."""
    saved = (model.opt.timestep, model.opt.integrator, model.opt.disableflags,
             model.opt.solver, {k: getattr(model, k).copy() for k in MODEL_INPUTS})
    (model.opt.timestep, model.opt.integrator, model.opt.solver,
     model.opt.disableflags) = run_opt
    return saved


def _restore(model, saved):
    model.opt.timestep, model.opt.integrator, model.opt.disableflags, model.opt.solver = \
        saved[:4]
    for k, v in saved[4].items():
        getattr(model, k)[:] = v


def bare_loop(snap, steps_each=20):
    """CPU and wall seconds per step of ``mj_step(model, data, nstep)`` from the run's
    states with their inputs, no callback (the run's options set on the model); the mean
    constraint rows and solver iterations at the end of each burst."""
    model = snap.model
    if mujoco.get_mjcb_control() is not None:
        raise RuntimeError("a control callback is installed: the bare loop would call it")
    saved = _settings(model, snap.run_opt)
    data = mujoco.MjData(model)
    cpu = wall = 0.0
    n = 0
    rows, iters = [], []
    try:
        for s, inputs in snap.states:
            mujoco.mj_setState(model, data, s, INTEGRATION)
            for k, v in inputs.items():
                getattr(model, k)[:] = v
            c0, w0 = time.process_time(), time.perf_counter()
            mujoco.mj_step(model, data, steps_each)
            cpu += time.process_time() - c0
            wall += time.perf_counter() - w0
            n += steps_each
            rows.append(int(data.nefc))
            iters.append(int(data.solver_niter[0]))
    finally:
        _restore(model, saved)
    return {"cpu": cpu / n, "wall": wall / n, "rows": float(np.mean(rows)),
            "iters": float(np.mean(iters)), **_timers(data)}



def log(msg):
    print(msg, file=sys.stderr, flush=True)


def one(cycle, a, suspension, dt=None, snap=None):
    opts = {"timestep_s": dt or a.dt, "integrator": a.integrator, "suspension": suspension}
    for key, val in (("solver", a.solver), ("tyre_eval_every", a.tyre_every),
                     ("steering_rate_hz", a.steering_hz), ("frame_sampler", snap)):
        if val is not None:
            opts[key] = val
    thermal = None if a.thermal == "default" else a.thermal
    return run_cycle(cycle, "multibody", tyre_model=a.tyre, options=opts, thermal=thermal)


def compile_cost():
    """Seconds of a 20 s segment's run in a fresh process on an empty cache, and in a second
    process on that cache, with the number of kernels each compiled."""
    code = ("import time; t = time.perf_counter()\n"
            "from mjroll.cycles import Cycle, load_cycle\n"
            "from mjroll.run import run_cycle\n"
            "from mjroll import compiled\n"
            "c = load_cycle('ftp75'); k = c.time_s <= 20\n"
            "run_cycle(Cycle('x', c.time_s[k], c.speed_mps[k]), 'multibody', tyre_model='ebm')\n"
            "print(time.perf_counter() - t, len(compiled.compile_stats()['compiled']))\n")
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, MJROLL_CACHE_DIR=tmp)
        env.pop("MJROLL_PURE_PYTHON", None)
        # the EBM table is built once first, so that only the kernels' compile is timed
        subprocess.run([sys.executable, "-c", "from mjroll.tyre import get_model; "
                        "get_model('ebm').table()"], env=env, check=True)
        out = []
        for _ in range(2):
            p = subprocess.run([sys.executable, "-c", code], env=env, check=True,
                               capture_output=True, text=True)
            w, k = p.stdout.split()
            out.append((float(w), int(k)))
    (w1, k1), (w2, k2) = out
    return {"first_s": w1, "first_kernels": k1, "second_s": w2, "second_kernels": k2,
            "compile_s": w1 - w2}


def toe_difference(ts1, ts2):
    """Largest difference of any wheel's dynamic toe on the samples common to both runs,
    and the largest range of a wheel's toe over the cycle (of ``ts2``), deg."""
    t1 = np.round(ts1["time_s"].to_numpy(), 9)
    t2 = np.round(ts2["time_s"].to_numpy(), 9)
    common = np.intersect1d(t1, t2)
    i1, i2 = np.isin(t1, common), np.isin(t2, common)
    corners = ("FL", "FR", "RL", "RR")
    diff = max(float(np.abs(ts1[f"toe_{c}_deg"].to_numpy()[i1]
                            - ts2[f"toe_{c}_deg"].to_numpy()[i2]).max()) for c in corners)
    rng = max(float(np.ptp(ts2[f"toe_{c}_deg"])) for c in corners)
    return diff, rng


def bench_one(cyc, a, suspension):
    """One cycle, one suspension: the timed runs alternating with the bare loop, then the
    run at half the step; returns the figures (a dict)."""
    # every timed run keeps its states once a second (mj_getState and mj_kinematics at
    # 1 Hz: about 0.2 % of the run); the runs are identical, the first one's states feed
    # the bare loop, which is timed after every run; MuJoCo's timers are taken from the
    # run of least wall time and the bare loop of least CPU time (the least disturbed by
    # the other jobs)
    runs, snaps, bares = [], [], []
    for i in range(a.repeat):
        log(f"{cyc.name} [{suspension}]: timed run {i + 1}/{a.repeat}, then the bare loop")
        snaps.append(Snapshots())
        runs.append(one(cyc, a, suspension, snap=snaps[-1]))
        bares.append(bare_loop(snaps[0]))
    # MuJoCo's timers are wall clock: the run of least wall time (the least preempted)
    best = min(range(a.repeat), key=lambda i: runs[i].summary["duration_s"]
               / runs[i].summary["real_time_factor"])
    snap, bare_best = snaps[best], min(bares, key=lambda b: b["cpu"])
    s = runs[0].summary
    n_steps = round(cyc.duration_s / s["timestep_s"])
    cpu_step = min(r.summary["cpu_time_s"] for r in runs) / n_steps
    wall_step = min(r.summary["duration_s"] / r.summary["real_time_factor"]
                    for r in runs) / n_steps
    rb = runs[best].summary
    wall_best = rb["duration_s"] / rb["real_time_factor"] / n_steps
    bare_cpu = min(b["cpu"] for b in bares)
    bare_wall = min(b["wall"] for b in bares)
    sim_s = s["duration_s"]
    out = {
        "cycle": cyc.name, "suspension": suspension, "duration_s": sim_s,
        "timestep_s": s["timestep_s"], "integrator": s["integrator"], "solver": s["solver"],
        "control_rate_hz": s["control_rate_hz"], "steering_rate_hz": s["steering_rate_hz"],
        "step_mode": s["step_mode"], "thermal_mode": s.get("thermal_mode"),
        "tyre_eval_every": a.tyre_every or sim.DEFAULT_TYRE_EVAL_EVERY,
        "steps": n_steps, "repeat": a.repeat,
        "rtf_wall": sim_s / (wall_step * n_steps),
        "rtf_wall_all": sorted(r.summary["real_time_factor"] for r in runs),
        "rtf_cpu": sim_s / (cpu_step * n_steps),
        "rtf_target": 100.0 if suspension == "rigid" else 50.0,
        "loop_cpu_us": cpu_step * 1e6, "bare_cpu_us": bare_cpu * 1e6,
        "bare_cpu_us_all": sorted(b["cpu"] * 1e6 for b in bares),
        "loop_over_bare_cpu": cpu_step / bare_cpu,
        "loop_wall_us": wall_step * 1e6, "bare_wall_us": bare_wall * 1e6,
        "loop_over_bare_wall": wall_step / bare_wall,
        "loop_over_bare_target": 1.15,
        # the held inputs make the solver's problem easier than the run's, where the tyre
        # forces change every step (fewer iterations): the bare loop with the run's own
        # constraint-solve time in place of its own (MuJoCo's timers, wall clock)
        "step_run_us": snap.timers["step"] * 1e6, "step_bare_us": bare_best["step"] * 1e6,
        # within the run (its own timers against its own wall time, so the other jobs'
        # load is in both): the callback's kernels are what mj_step spends beyond its
        # stages, less the bare loop's remainder; the Python events what the loop spends
        # beyond mj_step; mjroll's overhead over MuJoCo's own work in the same run
        "kernels_us": ((snap.timers["step"] - snap.timers["stages"])
                       - (bare_best["step"] - bare_best["stages"])) * 1e6,
        "python_us": (wall_best - snap.timers["step"]) * 1e6,
        "loop_over_mujoco_in_run": wall_best / (snap.timers["step"]
                                                - ((snap.timers["step"] - snap.timers["stages"])
                                                   - (bare_best["step"] - bare_best["stages"]))),
        "solve_run_us": snap.timers["constraint"] * 1e6,
        "solve_bare_us": bare_best["constraint"] * 1e6,
        "loop_over_bare_run_solve": cpu_step / (bare_cpu + snap.timers["constraint"]
                                                - bare_best["constraint"]),
        # the run the timers are from: wall over CPU time (1: not preempted; the timers'
        # figures are only as good as this)
        "timed_run_wall_over_cpu": wall_best * n_steps / rb["cpu_time_s"],
        "rows_run": float(np.mean(snap.rows)), "rows_bare": bare_best["rows"],
        "iters_run": float(np.mean(snap.iters)), "iters_bare": bare_best["iters"],
        "rolling_loss_J": s["rolling_loss_J"],
        "rolling_loss_conventional_J": s["rolling_loss_conventional_J"],
        "energy_residual_rel": s["energy_balance_residual_rel"],
        "loop_closure_max_m": s["loop_closure_max_m"],
        "speed_error_max_kmh": s["speed_error_max_kmh"],
        "speed_error_rms_kmh": s["speed_error_rms_kmh"],
    }
    if a.halving:
        log(f"{cyc.name} [{suspension}]: the run at half the step")
        r2 = one(cyc, a, suspension, dt=0.5 * s["timestep_s"])
        s2 = r2.summary
        toe, rng = toe_difference(runs[0].timeseries, r2.timeseries)
        out.update({
            "half_timestep_s": s2["timestep_s"], "half_rolling_loss_J": s2["rolling_loss_J"],
            "half_loss_rel_diff": (s["rolling_loss_J"] - s2["rolling_loss_J"])
            / s2["rolling_loss_J"],
            "half_toe_diff_deg": toe, "toe_range_deg": rng,
            "half_energy_residual_rel": s2["energy_balance_residual_rel"],
            "half_loop_closure_max_m": s2["loop_closure_max_m"],
            "half_rtf_wall": s2["real_time_factor"],
            "targets": {"loss_rel": 1e-4, "toe_deg": 0.005, "residual_rel": 5e-4,
                        "closure_m": 1e-4},
        })
    return out


def _ok(x, bound, above=False):
    good = x >= bound if above else x <= bound
    return "ok" if good else "MISSED"


def table(res, cc, load0, load1):
    lines = [f"machine: {os.cpu_count()} cores, load average {load0:.2f} at the start, "
             f"{load1:.2f} at the end; best of {res[0]['repeat']} runs"]
    for r in res:
        lines.append(f"{r['cycle']} {r['suspension']}: {r['duration_s']:.0f} s, "
                     f"dt {r['timestep_s'] * 1000:g} ms {r['integrator']} {r['solver']}, "
                     f"tyre every {r['tyre_eval_every']}, steering "
                     f"{r['steering_rate_hz']:g} Hz, thermal {r['thermal_mode']}, "
                     f"step mode {r['step_mode']}")
    w = max(len(r["suspension"]) for r in res) + 2
    hdr = (f"{'':{w}}{'RTF wall':>9}{'RTF cpu':>9}{'target':>13}  {'loop us':>8}"
           f"{'bare us':>8}{'ratio':>7}{'':>7}{'rows run/bare':>15}{'iters run/bare':>16}"
           f"{'mj_step us run/bare':>21}{'solve us run/bare':>19}{'ratio*':>8}"
           f"{'kernels us':>12}{'python us':>11}{'in-run':>8}")
    lines += ["", hdr]
    for r in res:
        lines.append(
            f"{r['suspension']:{w}}{r['rtf_wall']:9.1f}{r['rtf_cpu']:9.1f}"
            f"{'>=' + format(r['rtf_target'], 'g'):>6} {_ok(r['rtf_wall'], r['rtf_target'], True):>6}"
            f"  {r['loop_cpu_us']:8.1f}{r['bare_cpu_us']:8.1f}{r['loop_over_bare_cpu']:7.3f}"
            f" {_ok(r['loop_over_bare_cpu'], 1.15):>6}"
            f"{r['rows_run']:8.1f}/{r['rows_bare']:<6.1f}{r['iters_run']:9.2f}/{r['iters_bare']:<6.2f}"
            f"{r['step_run_us']:13.1f}/{r['step_bare_us']:<6.1f}"
            f"{r['solve_run_us']:11.1f}/{r['solve_bare_us']:<6.1f}{r['loop_over_bare_run_solve']:8.3f}"
            f"{r['kernels_us']:12.1f}{r['python_us']:11.1f}{r['loop_over_mujoco_in_run']:8.3f}")
    lines.append("timers' run: wall / CPU time " + ", ".join(
        f"{r['suspension']} {r['timed_run_wall_over_cpu']:.3f}" for r in res)
        + " (above 1: preempted, the timer columns less certain)")
    lines.append("ratio: loop / bare by CPU time a step (target <= 1.15); mj_step: inside "
                 "mj_step (the run's includes its control callback, the compiled kernels), "
                 "solve: its constraint solve (MuJoCo's timers, wall clock); ratio*: against "
                 "the bare loop with the run's solve time in place of its own; kernels: the "
                 "callback's time a step, python: the loop's time outside mj_step, in-run: "
                 "the loop's wall time over MuJoCo's own work in the same run")
    if "compliant" in {r["suspension"] for r in res} and "rigid" in {r["suspension"] for r in res}:
        c = next(r for r in res if r["suspension"] == "compliant")
        g = next(r for r in res if r["suspension"] == "rigid")
        lines.append(f"compliant / rigid: {c['loop_cpu_us'] / g['loop_cpu_us']:.2f} x the CPU "
                     f"time a step, {c['loop_wall_us'] / g['loop_wall_us']:.2f} x the wall time")
    if "half_loss_rel_diff" in res[0]:
        lines += ["", f"{'':{w}}{'loss J':>13}{'loss J (dt/2)':>15}{'rel diff':>10}"
                      f"{'toe diff deg':>14}{'residual %':>15}{'closure mm':>15}"]
        for r in res:
            ok = all((abs(r["half_loss_rel_diff"]) < 1e-4, r["half_toe_diff_deg"] <= 0.005,
                      max(r["energy_residual_rel"], r["half_energy_residual_rel"]) <= 5e-4,
                      max(r["loop_closure_max_m"], r["half_loop_closure_max_m"]) <= 1e-4))
            lines.append(
                f"{r['suspension']:{w}}{r['rolling_loss_J']:13.1f}{r['half_rolling_loss_J']:15.1f}"
                f"{r['half_loss_rel_diff']:10.1e}{r['half_toe_diff_deg']:14.5f}"
                f"{r['energy_residual_rel'] * 100:8.4f}/{r['half_energy_residual_rel'] * 100:<6.4f}"
                f"{r['loop_closure_max_m'] * 1000:8.4f}/{r['half_loop_closure_max_m'] * 1000:<6.4f}"
                f" {'ok' if ok else 'MISSED'}")
        lines.append("targets: rel diff < 1e-4, toe diff <= 0.005 deg, residual <= 0.05 %, "
                     "closure <= 0.1 mm (at dt / dt/2)")
    if cc is not None:
        lines.append(f"compile: first run {cc['first_s']:.1f} s ({cc['first_kernels']} kernels "
                     f"compiled), second process {cc['second_s']:.1f} s "
                     f"({cc['second_kernels']} compiled); compile cost {cc['compile_s']:.1f} s")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cycle", default="ftp75")
    ap.add_argument("--suspension", default="compliant,rigid",
                    help="comma-separated: compliant, rigid (default both)")
    ap.add_argument("--thermal", default="default",
                    help="default (the run's: a cold start at the cycle's regulatory "
                         "temperature), off, cold or warm")
    ap.add_argument("--dt", type=float, default=sim.DEFAULT_TIMESTEP_S)
    ap.add_argument("--integrator", default=sim.DEFAULT_INTEGRATOR)
    ap.add_argument("--solver", default=None, help="PGS, CG or Newton (default: the model's)")
    ap.add_argument("--tyre", default="ebm")
    ap.add_argument("--tyre-every", type=int, default=None)
    ap.add_argument("--steering-hz", type=float, default=None)
    ap.add_argument("--no-halving", dest="halving", action="store_false")
    ap.add_argument("--compile-cost", action="store_true")
    ap.add_argument("--repeat", type=int, default=3,
                    help="timed runs per suspension, alternating with the bare loop")
    ap.add_argument("--json", action="store_true", help="machine-readable output only")
    a = ap.parse_args()
    suspensions = [x.strip() for x in a.suspension.split(",") if x.strip()]
    bad = [x for x in suspensions if x not in ("compliant", "rigid")]
    if bad or not suspensions or a.repeat < 1:
        print(f"bench_multibody: --suspension must list compliant and/or rigid, --repeat >= 1 "
              f"(got {a.suspension!r}, {a.repeat})", file=sys.stderr)
        sys.exit(2)
    load0 = os.getloadavg()[0]
    cc = None
    if a.compile_cost:
        log("compile cost (fresh processes, empty cache)")
        cc = compile_cost()
    cyc = load_cycle(a.cycle)
    log("warm-up run (caches loaded, the EBM table built)")
    one(load_cycle("nedc"), a, suspensions[0])
    res = [bench_one(cyc, a, susp) for susp in suspensions]
    load1 = os.getloadavg()[0]
    if a.json:
        print(json.dumps({"load_start": load0, "load_end": load1, "cores": os.cpu_count(),
                          "compile": cc, "runs": res}, indent=1))
    else:
        print(table(res, cc, load0, load1))


if __name__ == "__main__":
    main()
