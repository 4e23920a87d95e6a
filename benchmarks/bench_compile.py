"""Where a first multibody run's compile goes: kernel by kernel, on an empty cache.

In a fresh process with an empty cache folder (``MJROLL_CACHE_DIR``, a temporary one):

  * the EBM table's build (``get_model("ebm").table()``, cached as ``ebm_table_*.npz``);
  * the compile of every kernel a default run uses (``mjroll.multibody.stepper.
    compile_kernels``: the multibody callback's set; ``--mode python``: a Python tyre
    model's), each kernel's own compile time (numba's event API, ``numba:compile``, its
    callees' compiles taken out; the C callbacks timed around their build), the part of
    it in LLVM (llvmlite's calls), and the Python calls numba made (``--calls``: the
    compile under cProfile, a measure of its work that the machine's load does not move);

then a second fresh process on that cache: the time to load the same kernels, and the
kernels it compiled (none). ``--step``: in that process, what the compiled step costs once
compiled: the python mode's whole-step entry (``stepper._entry_step_table``: the element
with the EBM table, the loop's sums, the driver) called on a fixed moving state of the
SUV, per call, best of 7 x 20 000, less the cost of calling an entry from Python.

    .venv/bin/python benchmarks/bench_compile.py [--mode callback|python] [--route]
        [--calls] [--step] [--json]

On a tree without ``compile_kernels`` (an older mjroll on ``PYTHONPATH``) it compiles what
such a run compiled (the table lookup its tyre element probed, the chassis speed, the
closure gap and the callback), so that the same command measures the code before and after
a change. Times
are CPU seconds of the compiling thread (the machine is shared: its wall times are given
too, and the load average at the start).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = r'''
import collections, json, os, sys, time
t_start = time.perf_counter()
c_start = time.process_time()
mode, route, calls, phase = sys.argv[1], sys.argv[2] == "1", sys.argv[3] == "1", sys.argv[4]
step = sys.argv[5] == "1"
out = {"phase": phase}
if phase == "table":
    from mjroll.tyre import get_model
    m = get_model("ebm")
    c0, w0 = time.process_time(), time.perf_counter()
    m.table()
    out.update(table_cpu_s=time.process_time() - c0, table_wall_s=time.perf_counter() - w0)
    print(json.dumps(out)); sys.exit(0)
from numba.core import event as ev
from llvmlite.binding import ffi
from numba.core import ccallback

class Kernels(ev.Listener):
    def __init__(self):
        self.stack, self.cpu, self.wall, self.n = [], collections.Counter(), collections.Counter(), collections.Counter()
    def on_start(self, e):
        self.stack.append([time.thread_time(), time.perf_counter(), 0.0, 0.0])
    def on_end(self, e):
        self.done(e.data["dispatcher"].py_func.__qualname__)
    def done(self, name):
        c0, w0, cc, cw = self.stack.pop()
        dc, dw = time.thread_time() - c0, time.perf_counter() - w0
        self.cpu[name] += dc - cc; self.wall[name] += dw - cw; self.n[name] += 1
        if self.stack:
            self.stack[-1][2] += dc; self.stack[-1][3] += dw
kern = Kernels(); ev.register("numba:compile", kern)
_cfunc_compile = ccallback.CFunc.compile
def cfunc_compile(self):
    kern.stack.append([time.thread_time(), time.perf_counter(), 0.0, 0.0])
    try:
        return _cfunc_compile(self)
    finally:
        kern.done("(C function) " + self.__name__)
ccallback.CFunc.compile = cfunc_compile
llvm = [0.0]
_call = ffi._lib_fn_wrapper.__call__
def call(self, *a, **k):
    t = time.thread_time()
    try:
        return _call(self, *a, **k)
    finally:
        llvm[0] += time.thread_time() - t
ffi._lib_fn_wrapper.__call__ = call

c_import = time.process_time()
from mjroll import compiled
from mjroll.multibody import stepper
compiled._init_numba()
out["import_cpu_s"] = time.process_time() - c_import

def build():
    if mode == "kcmap":
        from mjroll.kcmap.kernels import compile_kernels
        compile_kernels()
        return
    if hasattr(stepper, "compile_kernels"):
        stepper.compile_kernels(mode, route)
        return
    from numba import types   # an older tree: what its first run compiles
    from mjroll.tyre.fast_kernel import lookup_at
    i64, f64 = types.int64, types.float64
    if mode == "callback":
        lookup_at.compile((i64, f64, f64, f64, f64))
    stepper._entry_speed.compile((i64,))
    stepper.max_gap.compile((types.Array(f64, 1, "C"), types.Array(i64, 2, "C")))
    if mode == "callback":
        stepper.compiled_callback()
    else:
        stepper._entry_pre.compile((i64, f64)); stepper._entry_post.compile((i64, f64))

c0, w0 = time.thread_time(), time.perf_counter()
if calls:
    import cProfile, pstats
    pr = cProfile.Profile(); pr.enable(); build(); pr.disable()
    out["python_calls"] = pstats.Stats(pr).total_calls
else:
    build()
out.update(compile_cpu_s=time.thread_time() - c0, compile_wall_s=time.perf_counter() - w0,
           llvm_cpu_s=llvm[0], kernels={k: [kern.cpu[k], kern.wall[k], kern.n[k]] for k in kern.cpu},
           compiled=len(compiled.compile_stats()["compiled"]),
           process_cpu_s=time.process_time() - c_start, process_wall_s=time.perf_counter() - t_start)
if phase == "second" and step:
    import mujoco
    from mjroll.multibody.model import load_model, Alignment
    from mjroll.multibody.sim import find_vehicle_parts
    from mjroll.multibody.tyre_element import TyreSet
    from mjroll.driver import Driver, DriverParams, Trace
    from mjroll.tyre import get_model
    model, _ = load_model(Alignment(0.002, 0.0, 0.002, -0.01), suspension="compliant")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    chassis, wheels = find_vehicle_parts(model)
    tyres = TyreSet(model, data, wheels, chassis, get_model("ebm").fast(), eval_every=4)
    drv = Driver(Trace([0, 1, 100], [0, 0, 20]), DriverParams(mass_kg=2000.0, wheel_radius_m=0.36))
    st = stepper.Stepper(model, data, tyres, drive_share=[0.25] * 4, brake_share=[0.25] * 4,
                         chassis=chassis, chassis_dof=0, chassis_qadr=0, rows=10, mode="python",
                         driver=drv)
    data.qvel[0] = 10.0
    for j in tyres.spin_joint:
        data.qvel[model.jnt_dofadr[j]] = 10.0 / 0.36
    mujoco.mj_step1(model, data)
    st.arrays.driver_on[0] = 1
    def best(fn, *args):
        b = float("inf")
        for _ in range(7):
            t = time.perf_counter()
            for _ in range(20000):
                fn(*args)
            b = min(b, (time.perf_counter() - t) / 20000)
        return b
    dt = float(model.opt.timestep)
    full = best(stepper._entry_step_table, st.address, dt)
    call = best(stepper._entry_speed, st.address)
    out.update(step_call_us=full * 1e6, entry_call_us=call * 1e6,
               step_loss_J=float(tyres.loss_energy_J.sum()))
print(json.dumps(out))
'''


def child(phase, a, env):
    p = subprocess.run([sys.executable, "-c", CHILD, a.mode, "1" if a.route else "0",
                        "1" if a.calls and phase == "first" else "0", phase,
                        "1" if a.step else "0"],
                       env=env, capture_output=True, text=True, check=False)
    if p.returncode != 0:
        sys.exit(f"bench_compile: the {phase} process failed:\n{p.stderr[-3000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mode", choices=("callback", "python", "kcmap"), default="callback",
                    help="the multibody callback's kernels, a Python tyre model's, or the "
                    "K&C-map vehicle's")
    ap.add_argument("--route", action="store_true", help="the kernels of a run on a route")
    ap.add_argument("--calls", action="store_true",
                    help="also count numba's Python calls (the compile under cProfile)")
    ap.add_argument("--step", action="store_true",
                    help="also time the compiled step on a fixed state (second process)")
    ap.add_argument("--json", action="store_true", help="machine-readable output only")
    a = ap.parse_args()
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, MJROLL_CACHE_DIR=tmp)
        env.pop("MJROLL_PURE_PYTHON", None)
        table = child("table", a, env)
        first = child("first", a, env)
        second = child("second", a, env)
    res = {"load_start": load, "cores": os.cpu_count(), "mode": a.mode, "route": a.route,
           "table": table, "first": first, "second": second}
    if a.json:
        print(json.dumps(res, indent=1))
        return
    f, s = first, second
    lines = [f"machine: {os.cpu_count()} cores, load average {load:.2f} at the start; "
             f"mode {a.mode}{' on a route' if a.route else ''}",
             f"EBM table build: {table['table_cpu_s']:.1f} s CPU ({table['table_wall_s']:.1f} s "
             "wall)",
             f"compile on an empty cache: {f['compile_cpu_s']:.1f} s CPU ({f['compile_wall_s']:.1f}"
             f" s wall), of which LLVM {f['llvm_cpu_s']:.1f} s; {f['compiled']} kernels"
             + (f"; {f['python_calls'] / 1e6:.1f} M Python calls (under cProfile)"
                if "python_calls" in f else "")
             + f"; importing numba and the kernel modules {f['import_cpu_s']:.1f} s",
             f"a second process on that cache: loads them in {s['compile_cpu_s']:.2f} s CPU "
             f"({s['compile_wall_s']:.2f} s wall), {s['compiled']} kernels compiled"]
    if "step_call_us" in s:
        lines.append(f"the compiled step (python mode's entry, fixed state): "
                     f"{s['step_call_us']:.2f} us a call, of which calling an entry "
                     f"{s['entry_call_us']:.2f} us: {s['step_call_us'] - s['entry_call_us']:.2f}"
                     f" us (loss sum {s['step_loss_J']!r} J)")
    lines += ["",
             f"{'kernel':<40}{'CPU s':>8}{'wall s':>8}"]
    for k, (cpu, wall, n) in sorted(f["kernels"].items(), key=lambda kv: -kv[1][0]):
        lines.append(f"{k + (f' (x{n})' if n > 1 else ''):<40}{cpu:8.2f}{wall:8.2f}")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
