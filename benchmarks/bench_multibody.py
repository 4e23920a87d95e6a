"""Multibody loop speed and time-step accuracy (issues 6, 12 and 13).

Prints, for a whole cycle (default FTP-75) on the MJCF SUV with the EBM tyre, for each
suspension of ``--suspension`` (default: compliant, then rigid), at the run's default
settings (``mjroll.multibody.sim.DEFAULT_*``: time step, integrator, the suspension's
solver, tyre evaluation, steering rate) unless told otherwise:

  * the real-time factor of the full loop (tyre elements, driver, steering, thermal model,
    audit, output), by wall time and by the loop's CPU time (what it gets on a free core);
  * the overhead ratio: the loop's CPU time per step against a bare ``mj_step(model, data,
    nstep)`` loop of the same model at the same settings (time step, integrator, solver,
    flags), run from the run's own states with the run's own inputs (see *The bare loop*),
    timed right before and right after the run and averaged (by wall time too);
  * what makes the bare loop a fair comparison: the constraint rows and the solver's
    iterations of the run against those of the bare loop, and the cost of the former bare
    loop (issue 13's: the run's states without their forces, 100 steps each);
  * the tracking, loop-closure and energy-balance figures of the run;
  * the compliant suspension's cost against the rigid one's (same run, back to back; by
    CPU time per step, the load-independent figure, and by wall time);
  * ``--halving``: the same cycle at half the time step: the change of the rolling loss
    (issue 13's target < 0.01 %, issue 12's limit < 0.1 %), the largest dynamic-toe
    difference (target 0.005 deg), the closure and the energy residual at both steps;
  * ``--compile-cost``: the first-run compile time (a fresh process on an empty cache) and
    a second process's (which must compile nothing);
  * ``--modes``: the same run step by step from Python (``python`` step mode);
  * the machine's load average at the start and the end (2 shared cores: say it with the
    figures).

    .venv/bin/python benchmarks/bench_multibody.py [--cycle ftp75 | --all-cycles]
        [--suspension compliant,rigid] [--thermal default|off|cold|warm] [--dt S]
        [--integrator I] [--solver S] [--tyre ebm] [--tyre-every K] [--steering-hz HZ]
        [--halving] [--compile-cost] [--modes] [--repeat 3]

The bare loop. A loop's cost per step depends on the state through the constraint rows
(joint limits that become active, the brakes' friction rows, the parking lock) and the
iterations the solver needs from its warm start. Issue 12 timed the car at rest on frozen
tyre forces (a car in free fall from the design state ran its suspension into the
limits: 77 against 45 us a step); issue 13 timed 100 steps from each of the run's states
once a second, but restored only the physics state (``mjSTATE_FULLPHYSICS``), without the
applied tyre and drive forces: the car then falls, its wheels drop to the limits, and the
bare step costs up to 1.6 times the run's own MuJoCo work (measured below), which flatters
the ratio. The honest comparison is the run's own states *with* their inputs: the whole
integration state (``mjSTATE_INTEGRATION``: positions, velocities, the applied tyre and
drive forces, the solver's warm start) plus the model inputs the loop moves between steps
(brake friction, parking-lock limits, the rack's position), 20 steps (0.1 s) from each
snapshot with those inputs held. The bench prints the run's and the bare loop's constraint
rows and solver iterations side by side, which must agree.

The machine is shared: the ratios (both loops measured in one run, by CPU time) are the
robust figures.
"""

from __future__ import annotations

import argparse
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
FULLPHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS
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
        self.rows.append(int(data.nefc))
        self.iters.append(int(data.solver_niter[0]))
        self.timers = _timers(data)      # MuJoCo's own timers, cumulative over the run
        self.next_time_s = t + self.period_s


def _timers(data):
    """Seconds per step inside ``mj_step`` (the control callback included) and in its
    constraint solve, from MuJoCo's timers (wall clock)."""
    st = data.timer[int(mujoco.mjtTimer.mjTIMER_STEP)]
    con = data.timer[int(mujoco.mjtTimer.mjTIMER_CONSTRAINT)]
    n = max(1, int(st.number))
    return {"step": float(st.duration) / n, "constraint": float(con.duration) / n}


def _settings(model, dt, integrator, solver):
    saved = (model.opt.timestep, model.opt.integrator, model.opt.disableflags,
             model.opt.solver, {k: getattr(model, k).copy() for k in MODEL_INPUTS})
    model.opt.timestep = dt
    model.opt.integrator = sim.INTEGRATORS[integrator]
    model.opt.solver = sim.SOLVERS[solver]
    model.opt.disableflags |= (mujoco.mjtDisableBit.mjDSBL_CONTACT
                               | mujoco.mjtDisableBit.mjDSBL_ISLAND)
    return saved


def _restore(model, saved):
    model.opt.timestep, model.opt.integrator, model.opt.disableflags, model.opt.solver = \
        saved[:4]
    for k, v in saved[4].items():
        getattr(model, k)[:] = v


def bare_loop(snap, dt, integrator, solver, steps_each=20, with_inputs=True):
    """CPU and wall seconds per step of ``mj_step(model, data, nstep)`` from the run's
    states, no callback; the constraint rows and solver iterations at the end of each
    burst. ``with_inputs=False``: issue 13's former bare loop (the physics state only, no
    applied forces, no warm start, the model inputs as left after the run)."""
    model = snap.model
    saved = _settings(model, dt, integrator, solver)
    data = mujoco.MjData(model)
    full = np.empty(mujoco.mj_stateSize(model, FULLPHYSICS))
    cpu = wall = 0.0
    n = 0
    rows, iters = [], []
    try:
        for s, inputs in snap.states:
            if with_inputs:
                mujoco.mj_setState(model, data, s, INTEGRATION)
                for k, v in inputs.items():
                    getattr(model, k)[:] = v
            else:
                mujoco.mj_resetData(model, data)
                mujoco.mj_setState(model, data, s, INTEGRATION)
                mujoco.mj_getState(model, data, full, FULLPHYSICS)
                mujoco.mj_resetData(model, data)
                mujoco.mj_setState(model, data, full, FULLPHYSICS)
                model.dof_frictionloss[:] = inputs["dof_frictionloss"]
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


def one(cycle, a, suspension, dt=None, mode=None, snap=None):
    opts = {"timestep_s": dt or a.dt, "integrator": a.integrator, "suspension": suspension}
    for key, val in (("solver", a.solver), ("tyre_eval_every", a.tyre_every),
                     ("steering_rate_hz", a.steering_hz), ("step_mode", mode),
                     ("frame_sampler", snap)):
        if val is not None:
            opts[key] = val
    thermal = None if a.thermal == "default" else a.thermal
    return run_cycle(cycle, "multibody", tyre_model=a.tyre, options=opts, thermal=thermal)


def compile_cost():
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
    print(f"  first run (empty cache)  {w1:.1f} s for a 20 s segment, {k1} kernels compiled")
    print(f"  second process           {w2:.1f} s, {k2} kernels compiled (must be 0); "
          f"compile cost {w1 - w2:.1f} s", flush=True)


def toe_difference(ts1, ts2):
    """Largest difference of the dynamic toe of any wheel on the common samples, and the
    largest range of a wheel's toe over the cycle (of ``ts2``), deg."""
    t1 = np.round(ts1["time_s"].to_numpy(), 9)
    t2 = np.round(ts2["time_s"].to_numpy(), 9)
    common = np.intersect1d(t1, t2)
    i1, i2 = np.isin(t1, common), np.isin(t2, common)
    corners = ("FL", "FR", "RL", "RR")
    diff = max(float(np.abs(ts1[f"toe_{c}_deg"].to_numpy()[i1]
                            - ts2[f"toe_{c}_deg"].to_numpy()[i2]).max()) for c in corners)
    rng = max(float(np.ptp(ts2[f"toe_{c}_deg"])) for c in corners)
    return diff, rng


def bench_one(name, cyc, a, suspension):
    """One cycle, one suspension: the timed runs, the bare loops, the figures; returns the
    loop's CPU and wall seconds per step (best of the repeats)."""
    solver = a.solver_of(suspension)
    snap = Snapshots()
    one(cyc, a, suspension, snap=snap)                   # the states (not timed)
    # the timed run and the bare loop alternately, ``--repeat`` times, then the bare loop
    # once more: on a shared machine the best of each is the figure of the code, the
    # medians say how much the other jobs took
    bares = [bare_loop(snap, a.dt, a.integrator, solver)]
    runs = []
    for _ in range(a.repeat):
        runs.append(one(cyc, a, suspension))
        bares.append(bare_loop(snap, a.dt, a.integrator, solver))
    fall = bare_loop(snap, a.dt, a.integrator, solver, steps_each=100, with_inputs=False)
    res = runs[0]
    s = res.summary
    n_steps = round(cyc.duration_s / a.dt)
    cpu_steps = sorted(r.summary["cpu_time_s"] / n_steps for r in runs)
    wall_steps = sorted(r.summary["duration_s"] / r.summary["real_time_factor"] / n_steps
                        for r in runs)
    bare_cpus = sorted(b["cpu"] for b in bares)
    bare_walls = sorted(b["wall"] for b in bares)
    cpu_step, wall_step, bare_cpu, bare_wall = (cpu_steps[0], wall_steps[0], bare_cpus[0],
                                                bare_walls[0])

    def med(x):
        return x[len(x) // 2]

    sim_s = s["duration_s"]
    print(f"{name} [{suspension}]: {cyc.duration_s:.0f} s at dt = {a.dt * 1000:.2f} ms "
          f"({s['integrator']}, {s['solver']}), control {s['control_rate_hz']:.0f} Hz, "
          f"steering {s['steering_rate_hz']:.0f} Hz, tyre {a.tyre} every "
          f"{a.tyre_every or 'default'} step(s), step mode {s['step_mode']}, thermal "
          f"{s.get('thermal_mode', a.thermal)}, {n_steps} steps; {a.repeat} timed run(s)")
    print(f"  REAL-TIME FACTOR      {sim_s / (wall_step * n_steps):.1f} by wall time, best of "
          f"{a.repeat} (median {sim_s / (med(wall_steps) * n_steps):.1f}; target >= 100, issue "
          f"12's limit for the compliant car >= 50); by CPU time "
          f"{sim_s / (cpu_step * n_steps):.1f}")
    print(f"  OVERHEAD RATIO        {cpu_step / bare_cpu:.3f} by CPU time, best against best "
          f"({cpu_step * 1e6:.1f} / {bare_cpu * 1e6:.1f} us a step; medians "
          f"{med(cpu_steps) * 1e6:.1f} / {med(bare_cpus) * 1e6:.1f} us: "
          f"{med(cpu_steps) / med(bare_cpus):.3f}), {wall_step / bare_wall:.3f} by wall time "
          f"({wall_step * 1e6:.1f} / {bare_wall * 1e6:.1f} us); target <= 1.15")
    print(f"  bare loop             {len(bares)} timings, {' '.join(f'{x * 1e6:.1f}' for x in bare_cpus)}"
          f" us a step (CPU), {len(snap.states)} states x 20 steps each; constraint rows "
          f"{bares[-1]['rows']:.1f} (run {np.mean(snap.rows):.1f}), solver iterations "
          f"{bares[-1]['iters']:.2f} (run {np.mean(snap.iters):.2f})")
    # the held inputs make the solver's problem a little easier than the run's, where the
    # tyre forces change every step (CG: fewer iterations; PGS: the same): the bare loop
    # with the run's own constraint-solve time instead of its own (MuJoCo's timers)
    solve = snap.timers["constraint"] - bares[-1]["constraint"]
    print(f"  with the run's solve  the run's constraint solve {snap.timers['constraint'] * 1e6:.1f}"
          f" us a step against the bare loop's {bares[-1]['constraint'] * 1e6:.1f} us (MuJoCo's "
          f"timers, wall clock): against the bare loop with the run's solve the ratio is "
          f"{cpu_step / (bare_cpu + solve):.3f}")
    print(f"  former bare loop      states without their forces (issue 13): "
          f"{fall['cpu'] * 1e6:.1f} us a step, constraint rows {fall['rows']:.1f}, "
          f"iterations {fall['iters']:.2f}: the ratio would read "
          f"{cpu_step / fall['cpu']:.3f}")
    print(f"  tracking              max {s['speed_error_max_kmh']:.3f} km/h, "
          f"rms {s['speed_error_rms_kmh']:.4f} km/h (bounds 0.5 / 0.1)")
    print(f"  loop closure max      {s['loop_closure_max_m'] * 1000:.4f} mm (bound 0.1 mm)")
    print(f"  energy residual       {s['energy_balance_residual_rel'] * 100:.4f} % of drive "
          f"work (bound 0.05 %)")
    print(f"  rolling loss          {s['rolling_loss_J'] / 1000:.3f} kJ "
          f"(conventional {s['rolling_loss_conventional_J'] / 1000:.3f} kJ, "
          f"{s['rolling_loss_rel_diff'] * 100:+.4f} %)", flush=True)
    if a.modes:
        m = one(cyc, a, suspension, mode="python").summary
        print(f"  step mode python      real-time factor {m['real_time_factor']:.1f}, "
              f"{m['cpu_time_s'] / n_steps * 1e6:.1f} us a step (CPU), loss "
              f"{'equal' if m['rolling_loss_J'] == s['rolling_loss_J'] else 'DIFFERS'}",
              flush=True)
    if a.halving:
        r2 = one(cyc, a, suspension, dt=a.dt / 2)
        s2 = r2.summary
        rel = (s["rolling_loss_J"] - s2["rolling_loss_J"]) / s2["rolling_loss_J"]
        toe, rng = toe_difference(res.timeseries, r2.timeseries)
        print(f"  dt halved to {a.dt * 500:.2f} ms: rolling loss "
              f"{s2['rolling_loss_J'] / 1000:.3f} kJ, the loss at dt {rel * 100:+.5f} % off it "
              f"(target 0.01 %); dynamic toe differs by at most {toe:.5f} deg (target "
              f"0.005 deg; its range {rng:.4f} deg); closure "
              f"{s2['loop_closure_max_m'] * 1000:.4f} mm; energy residual "
              f"{s2['energy_balance_residual_rel'] * 100:.4f} %; rtf "
              f"{s2['real_time_factor']:.1f}", flush=True)
    return cpu_step, wall_step


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cycle", default="ftp75")
    ap.add_argument("--all-cycles", action="store_true")
    ap.add_argument("--suspension", default="compliant,rigid",
                    help="comma-separated suspension variants (default compliant,rigid)")
    ap.add_argument("--thermal", default="default",
                    help="default (the run's: a cold start at the cycle's regulatory "
                         "temperature), off, cold or warm")
    ap.add_argument("--dt", type=float, default=sim.DEFAULT_TIMESTEP_S)
    ap.add_argument("--integrator", default=sim.DEFAULT_INTEGRATOR)
    ap.add_argument("--solver", default=None,
                    help="PGS, CG or Newton (default: sim.DEFAULT_SOLVER)")
    ap.add_argument("--tyre", default="ebm")
    ap.add_argument("--tyre-every", type=int, default=None)
    ap.add_argument("--steering-hz", type=float, default=None)
    ap.add_argument("--halving", action="store_true")
    ap.add_argument("--compile-cost", action="store_true")
    ap.add_argument("--modes", action="store_true")
    ap.add_argument("--repeat", type=int, default=3,
                    help="timed runs per cycle and suspension, alternating with the bare loop")
    a = ap.parse_args()
    a.solver_of = lambda susp: a.solver or sim.DEFAULT_SOLVER
    suspensions = [x.strip() for x in a.suspension.split(",") if x.strip()]
    cycles = ["nedc", "ftp75", "hwfet", "wltc", "us06"] if a.all_cycles else [a.cycle]
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"machine: {os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} "
          f"{load[2]:.2f} at the start (the figures below are from one run)", flush=True)
    if a.compile_cost:
        print("compile cost of the kernels (numba, cached on disk):")
        compile_cost()
    one(load_cycle("nedc"), a, suspensions[0])   # warm: caches loaded, the EBM table built
    for name in cycles:
        cyc = load_cycle(name)
        per_step = {susp: bench_one(name, cyc, a, susp) for susp in suspensions}
        if "compliant" in per_step and "rigid" in per_step:
            (cc, cw), (rc, rw) = per_step["compliant"], per_step["rigid"]
            print(f"{name}: the compliant suspension costs {cc / rc:.2f} x the rigid one's CPU "
                  f"time a step ({cc * 1e6:.1f} / {rc * 1e6:.1f} us), {cw / rw:.2f} x its wall "
                  f"time (same run, back to back)", flush=True)
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"machine: load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at the end")


if __name__ == "__main__":
    main()
