"""How the bushings are represented, decided by measurement (docs/kc.md).

1. Cost: MuJoCo's step (body fixed, 4 ms, the model's discrete integrator and Newton
   solver) of the rigid suspension, of the condensed bushings of ``compliance.py`` (the
   model) and of bushings as six joints each (a free body between every arm and the body:
   three slides and two hinges besides the pivot), timed back to back, best of several.
2. Stability: the compliant car on vertical tyre springs (a 25 mm drop) for 0.5 s under
   the discrete, implicitfast and Euler integrators at 4, 1 and 0.5 ms.

    .venv/bin/python benchmarks/bench_bushing_formulations.py
"""

from __future__ import annotations

import os
import time

import mujoco
import numpy as np

from mjroll.multibody import hardpoints as hp
from mjroll.multibody.contact import apply_vertical_tyre_springs
from mjroll.multibody.model import build_spec, make_info
from mjroll.vehicle import Alignment


def six_joint_spec(k_lin: float = 5e6, k_rot: float = 2e4) -> mujoco.MjSpec:
    """The rigid model with every arm (and strut top) given a free elastic mount: three
    slides and two hinges per arm, three slides per strut top, one slide per link mount."""
    spec = build_spec(fixed_body=True, suspension="rigid")
    for c in hp.CORNERS:
        arms = ["lca"] + (["uca"] if c[0] == "R" else [])
        for a in arms:
            b = spec.body(f"{a}_{c}")
            pivot = b.joints[0].pos
            for i in range(3):
                b.add_joint(name=f"six_{a}_{c}_t{i}", type=mujoco.mjtJoint.mjJNT_SLIDE,
                            axis=np.eye(3)[i], stiffness=[k_lin, 0, 0], damping=[5e3, 0, 0])
            for i in (1, 2):
                b.add_joint(name=f"six_{a}_{c}_r{i}", type=mujoco.mjtJoint.mjJNT_HINGE,
                            axis=np.eye(3)[i], pos=pivot, stiffness=[k_rot, 0, 0],
                            damping=[20.0, 0, 0])
        if c[0] == "F":
            b = spec.body(f"topmount_{c}")
            for i in range(3):
                b.add_joint(name=f"six_top_{c}_t{i}", type=mujoco.mjtJoint.mjJNT_SLIDE,
                            axis=np.eye(3)[i], stiffness=[k_lin, 0, 0], damping=[5e3, 0, 0])
        b = spec.body(f"tiemount_{c}")
        b.add_joint(name=f"six_tie_{c}", type=mujoco.mjtJoint.mjJNT_SLIDE,
                    axis=[0.0, 1.0, 0.0], stiffness=[k_lin, 0, 0], damping=[5e3, 0, 0])
    return spec


def step_cost_us(models: dict, n: int = 1500, reps: int = 6) -> dict:
    best = {k: float("inf") for k in models}
    for _ in range(reps):
        for k, m in models.items():
            d = mujoco.MjData(m)
            mujoco.mj_forward(m, d)
            t0 = time.perf_counter()
            mujoco.mj_step(m, d, nstep=n)
            best[k] = min(best[k], (time.perf_counter() - t0) / n * 1e6)
    return best


def stable(integrator, dt: float, t_end: float = 0.5) -> str:
    spec = build_spec()
    m = spec.compile()
    m.opt.timestep = dt
    m.opt.integrator = integrator
    info = make_info(m, Alignment(), False)
    d = mujoco.MjData(m)
    d.qpos[info.chassis_qpos_adr + 2] += 0.025
    mujoco.mj_forward(m, d)
    for i in range(int(t_end / dt)):
        mujoco.mj_step1(m, d)
        apply_vertical_tyre_springs(m, d, info, damping_Nspm=1500.0)
        mujoco.mj_step2(m, d)
        if not np.all(np.isfinite(d.qvel)) or np.max(np.abs(d.qvel)) > 1e3:
            return f"diverges at {i * dt:.3f} s"
    return "stable"


def main() -> None:
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"machine: {os.cpu_count()} cores, load average {load[0]:.2f} (one run)")
    models = {}
    for name, spec in (("rigid", build_spec(fixed_body=True, suspension="rigid")),
                       ("condensed (the model)", build_spec(fixed_body=True)),
                       ("six joints per arm", six_joint_spec())):
        m = spec.compile()
        m.opt.timestep = 0.004
        models[name] = m
    cost = step_cost_us(models)
    base = cost["rigid"]
    for name, us in cost.items():
        print(f"  {name:24s} nv {models[name].nv:3d}  mj_step {us:6.1f} us  "
              f"({us / base:.2f} x rigid)")
    for integ in (mujoco.mjtIntegrator.mjINT_DISCRETE, mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                  mujoco.mjtIntegrator.mjINT_EULER):
        res = [f"{dt * 1e3:g} ms: {stable(integ, dt)}" for dt in (0.004, 0.001, 0.0005)]
        print(f"  compliant car, {integ.name[6:].lower():12s} " + "; ".join(res))


if __name__ == "__main__":
    main()
