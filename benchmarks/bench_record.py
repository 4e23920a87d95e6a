"""Benchmark: the cost of a Rerun recording of a whole cycle (FTP-75 by default).

Prints, for each vehicle model available:

* the wall time of ``run_cycle`` without a recording and with one (``frame_sampler`` in the
  options, then ``record_from_result`` writing the .rrd), the overhead ratio
  (goal: <= 1.20 for the multibody model) and the file size
  (goal: < 50 MB);
* the cost of one ``FrameSampler.sample`` call on ``mjcf/suv.xml`` and what it adds to a
  1 kHz simulation at the recording rate.

While the multibody simulation does not call the ``frame_sampler`` hook itself, the
benchmark offers it the state from a stand-in ``mj_step2`` (``_SamplingMujoco``), the place
where the hook belongs. A multibody-sized scene is also recorded without the simulation: ``mjcf/suv.xml`` posed along the half-car's trajectory (chassis
pitch, heave and travel, wheel spin, suspension joints moved with the heave) through
``mj_kinematics`` and sampled by the ``FrameSampler`` at the recording rate; that measures
the file size and the writing time of a full 3D recording (every hardpoint strip, 50 Hz).

    python benchmarks/bench_record.py [--cycle ftp75] [--rate 50] [--mb-repeats 2]
                                      [--skip-multibody]
"""

from __future__ import annotations

import argparse
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

from mjroll import record
from mjroll.run import MODELS, run_cycle


def timed(fn):
    """(result, wall s, CPU s of this process): CPU time is the steadier number on a
    machine shared with other jobs."""
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def bench_model(model: str, cycle: str, rate_hz: float, tmp: Path, repeats: int) -> None:
    """Runs without and with a recording, alternated (drift in the machine's load hits
    both alike); the best of each is reported."""
    base_w, base_c, rec_w, rec_c, write_w = [], [], [], [], []
    stats = None
    for _ in range(repeats):
        _, w, c = timed(lambda: run_cycle(cycle, model))
        base_w.append(w)
        base_c.append(c)
        sampler = record.FrameSampler(rate_hz)

        def go(sampler=sampler):
            if model == "multibody":
                res = run_multibody_sampled(cycle, sampler)
            else:
                res = run_cycle(cycle, model, options={"frame_sampler": sampler})
            t1 = time.perf_counter()
            st = record.record_from_result(tmp / f"{model}.rrd", res,
                                           frames=sampler.frames() if len(sampler) else None,
                                           rate_hz=rate_hz, exaggerate=10.0)
            return st, time.perf_counter() - t1

        (stats, t_write), w, c = timed(go)
        rec_w.append(w)
        rec_c.append(c)
        write_w.append(t_write)
    print(f"{model:>12s} {cycle}: run {min(base_w):7.2f} s wall / {min(base_c):7.2f} s CPU; "
          f"with recording {min(rec_w):7.2f} s wall / {min(rec_c):7.2f} s CPU (writing "
          f"{min(write_w):.2f} s); overhead ratio {min(rec_w) / min(base_w):5.2f} wall, "
          f"{min(rec_c) / min(base_c):5.2f} CPU; file {stats.file_size_bytes / 1e6:6.1f} MB, "
          f"{stats.n_frames} frames, {stats.n_series_samples} series samples")


class _SamplingMujoco:
    """Stand-in for the ``mujoco`` module inside ``mjroll.multibody.sim`` whose ``mj_step2``
    first offers the state to a FrameSampler: the place (after ``mj_step1`` and the tyre
    forces) where the simulation's own hook belongs. Used only while the simulation does
    not call ``options["frame_sampler"]`` itself; the clock is ``data.time - settle_s``."""

    def __init__(self, real, sampler, settle_s, wheel_radius_m):
        self._real, self._s, self._settle = real, sampler, settle_s
        self._radius = wheel_radius_m

    def __getattr__(self, name):
        return getattr(self._real, name)

    def mj_step2(self, m, d):
        s = self._s
        if not s._bound:
            s.bind(m, wheel_radius_m=self._radius)
        t = d.time - self._settle
        if t >= s.next_time_s:
            s.sample(d, t)
        self._real.mj_step2(m, d)


def run_multibody_sampled(cycle, sampler, **kw):
    """``run_cycle(cycle, "multibody")`` with the sampler filled (see _SamplingMujoco)."""
    from mjroll.multibody import sim
    from mjroll.vehicle import default_vehicle

    options = {"frame_sampler": sampler}
    real = sim.mujoco
    sim.mujoco = _SamplingMujoco(real, sampler, 1.5, default_vehicle().tyre.unloaded_radius_m)
    try:
        return run_cycle(cycle, "multibody", options=options, **kw)
    finally:
        sim.mujoco = real


def suv_model():
    import mujoco

    from mjroll.resources import data_file
    path = data_file("mjcf", "suv.xml")
    return mujoco, mujoco.MjModel.from_xml_path(str(path))


def bench_sampler_cost(rate_hz: float) -> None:
    mujoco, m = suv_model()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    s = record.FrameSampler(rate_hz, duration_s=200.0)
    s.bind(m)
    n = 20000
    clock = iter(np.arange(n + 10) / rate_hz)
    per_call = min(timeit.repeat(lambda: s.sample(d, next(clock)), number=n // 4, repeat=4))
    per_call /= n // 4
    check = timeit.timeit(lambda: 0.5 >= s.next_time_s, number=100000) / 100000
    print(f"FrameSampler.sample on suv.xml ({m.nsite} sites): {per_call * 1e6:.1f} us per "
          f"sample; the per-step test {check * 1e9:.0f} ns; at {rate_hz:g} Hz in a 1 kHz loop "
          f"that is {(per_call * rate_hz + check * 1000) * 100:.2f} % of one second of "
          f"wall time per simulated second")


def bench_replay(cycle: str, rate_hz: float, tmp: Path) -> None:
    mujoco, m = suv_model()
    d = mujoco.MjData(m)
    res = run_cycle(cycle, "halfcar")
    ts = res.timeseries
    t = ts["time_s"].to_numpy()
    v = ts["speed_mps"].to_numpy()
    dist = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    grid = np.arange(0.0, t[-1] + 1e-9, 1.0 / rate_hz)
    x = np.interp(grid, t, dist)
    pitch = np.interp(grid, t, ts["pitch_rad"])
    heave = np.interp(grid, t, ts["heave_m"])
    spin_q = [int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"spin_{w}")])
              for w in record.WHEELS]
    susp_q = [int(m.jnt_qposadr[j]) for j in range(m.njnt)
              if m.jnt_type[j] in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
              and int(m.jnt_qposadr[j]) not in spin_q]
    sampler = record.FrameSampler(rate_hz, duration_s=float(t[-1]))
    sampler.bind(m, wheel_radius_m=res.vehicle.tyre.unloaded_radius_m)
    q0 = m.qpos0.copy()
    t0 = time.perf_counter()
    for i, tt in enumerate(grid):
        d.qpos[:] = q0
        d.qpos[0] = x[i]
        d.qpos[2] += heave[i]
        d.qpos[3:7] = (np.cos(pitch[i] / 2), 0.0, np.sin(pitch[i] / 2), 0.0)
        for a in spin_q:
            d.qpos[a] = x[i] / 0.367
        for a in susp_q:  # joints swing with the body (not loop-consistent: looks only)
            d.qpos[a] += 2.0 * heave[i]
        mujoco.mj_kinematics(m, d)
        sampler.sample(d, tt)
    t_replay = time.perf_counter() - t0
    frames = sampler.frames()
    stats, t_rec, _ = timed(lambda: record.record_run(tmp / "replay.rrd", ts, frames=frames,
                                                      exaggerate=10.0))
    print(f"multibody-sized scene (suv.xml replay, {len(frames.suspension_strips())} strips, "
          f"{len(frames)} frames at {rate_hz:g} Hz): writing {t_rec:.2f} s, file "
          f"{stats.file_size_bytes / 1e6:.1f} MB (replay itself {t_replay:.1f} s, not counted)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycle", default="ftp75")
    ap.add_argument("--rate", type=float, default=record.DEFAULT_RATE_HZ)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--mb-repeats", type=int, default=2)
    ap.add_argument("--skip-multibody", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        bench_model("halfcar", args.cycle, args.rate, tmp, args.repeats)
        if "multibody" in MODELS and not args.skip_multibody:
            bench_model("multibody", args.cycle, args.rate, tmp, args.mb_repeats)
        else:
            print("multibody model not registered (or skipped): recording a replayed scene")
        try:
            bench_sampler_cost(args.rate)
            bench_replay(args.cycle, args.rate, tmp)
        except FileNotFoundError as exc:
            print(f"no suv.xml: {exc}")


if __name__ == "__main__":
    main()
