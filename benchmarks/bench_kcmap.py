"""The K&C-map vehicle against the multibody car: accuracy on every run kind, and speed.

For each case of ``--cases`` (default all three of docs/kcmap.md; ``mjroll.kcmap_validation``):

  * ``ftp75``: FTP-75 with static toe 0.2 deg and camber -1 deg on both axles, the run's
    default cold start: the rolling loss (target within 0.1 %), every wheel's toe (within
    0.003 deg RMS) and load (within 1 % of its static load, RMS);
  * ``rural``: ``mjroll run rural`` (curves, grades, bank; the route's driver profile): the
    rolling loss (within 0.5 %) and the path following (the largest lateral offset at most
    10 % above the multibody car's);
  * ``iso-c``: ``mjroll run iso-c`` (the ISO 8608 class C example road): the drive work
    (within 1 %);

it runs the K&C-map vehicle and the multibody car with the same inputs, ``--repeat`` times
(interleaved: the speed ratio is measured in one run, the best of the repeats by wall and
CPU time), and prints one table (``--json``: one JSON object on stdout). ``--fresh-maps``
first derives the maps in an empty cache folder and then reads them back in a fresh
process (the cost of the first run of a vehicle, and of every other).

``--bitwise`` runs a short trace and a short curved route compiled and interpreted
(``MJROLL_PURE_PYTHON=1``), each in a fresh process, and compares every series column and
audit term (``--cases ""`` for that alone).

    .venv/bin/python benchmarks/bench_kcmap.py [--cases ftp75,rural,iso-c] [--repeat 1]
        [--fresh-maps] [--bitwise] [--json]

The machine is shared (2 cores): the ratios compare runs of one invocation.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

from mjroll.kcmap_validation import MODELS, TARGETS, figures, run_pair, verdicts


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def fresh_maps() -> dict:
    """Derive the default car's maps in an empty cache, then read them in a new process."""
    code = ("import time; t = time.perf_counter()\n"
            "from mjroll.kcmap import maps\n"
            "from mjroll.vehicle import load_vehicle\n"
            "import math\n"
            "from mjroll.vehicle import Alignment\n"
            "a = Alignment.from_deg(toe_front_deg=0.2, toe_rear_deg=0.2, camber_front_deg=-1.0,"
            " camber_rear_deg=-1.0)\n"
            "m = maps.vehicle_maps(load_vehicle(None), alignment=a)\n"
            "print(time.perf_counter() - t, len(maps.DERIVED))\n")
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, MJROLL_CACHE_DIR=tmp)
        for name in ("derive", "read"):
            p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                               text=True, check=True)
            wall, derived = p.stdout.split()
            out[name] = {"wall_s": float(wall), "derived": int(derived)}
    return out


def _probe(out_path: str) -> None:
    """Every number of two short K&C-map runs, in the mode of this process: a trace with toe
    and camber from a cold start, and a 150 m curved, graded, banked class B road (the path
    follower's law inside the vehicle's step)."""
    import math

    import numpy as np

    from mjroll import compiled
    from mjroll.cycles import Cycle
    from mjroll.road.roughness import roughness_for_route
    from mjroll.road.route import route_from_rows
    from mjroll.run import run_cycle, run_route

    al = {"toe_front_rad": math.radians(0.2), "toe_rear_rad": math.radians(0.2),
          "camber_front_rad": math.radians(-1.0), "camber_rear_rad": math.radians(-1.0)}
    cyc = Cycle("probe", np.array([0.0, 1.0, 4.0, 6.0, 8.0, 9.0]),
                np.array([0.0, 0.0, 6.0, 6.0, 0.0, 0.0]))
    rt = route_from_rows("probe road", [0, 40, 70, 150],
                         curvature_1pm=[0, 0, 1 / 60.0, 1 / 60.0], grade=[0, 0, 0.03, 0.03],
                         bank=[0, 0, -0.04, -0.04])
    rt = rt.with_surface(roughness_for_route(rt, "B", seed=2))
    out = {}
    runs = {"cycle": run_cycle(cyc, "kcmap", alignment=al, thermal="cold"),
            "route": run_route(rt, "kcmap", speed_limit_kmh=30.0, thermal="off")}
    for name, res in runs.items():
        for col in res.timeseries.columns:
            out[f"{name}_{col}"] = res.timeseries[col].to_numpy(dtype=float)
        for k, v in res.summary["energy_audit_J"].items():
            out[f"{name}_audit_{k}"] = np.array([v])
        out[f"{name}_rolling_loss_J"] = np.array([res.summary["rolling_loss_J"]])
    np.savez(out_path, **out)
    print("interpreted" if compiled.INTERPRETED else "compiled")


def bitwise() -> dict:
    """The probe (:func:`_probe`) compiled and interpreted (``MJROLL_PURE_PYTHON=1``), each
    in a fresh process: the columns and audit terms that differ (none, bit for bit)."""
    import numpy as np

    got = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("compiled", "interpreted"):
            env = dict(os.environ)
            env.pop("MJROLL_PURE_PYTHON", None)
            if name == "interpreted":
                env["MJROLL_PURE_PYTHON"] = "1"
            path = os.path.join(tmp, f"{name}.npz")
            t = time.perf_counter()
            p = subprocess.run([sys.executable, __file__, "--probe-out", path], env=env,
                               capture_output=True, text=True)
            if p.returncode != 0 or p.stdout.strip() != name:
                raise SystemExit(f"the {name} probe failed: {p.stderr.strip()[-2000:]}")
            log(f"bitwise: {name} probe {time.perf_counter() - t:.1f} s")
            with np.load(path) as z:
                got[name] = {k: np.array(z[k]) for k in z.files}
    a, b = got["compiled"], got["interpreted"]
    differ = sorted(k for k in a.keys() | b.keys()
                    if k not in a or k not in b or a[k].shape != b[k].shape
                    or not np.array_equal(a[k], b[k]))
    return {"quantities": len(a), "differ": differ,
            "route_rolling_loss_J": float(a["route_rolling_loss_J"][0]),
            "cycle_rolling_loss_J": float(a["cycle_rolling_loss_J"][0])}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(TARGETS))
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--fresh-maps", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--bitwise", action="store_true",
                    help="also run a short trace and route compiled and interpreted "
                    "(MJROLL_PURE_PYTHON=1) and compare every number")
    ap.add_argument("--probe-out", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.probe_out:
        _probe(args.probe_out)
        return 0
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    bad = [c for c in cases if c not in TARGETS]
    if bad:
        print(f"--cases: unknown {', '.join(bad)} (known: {', '.join(TARGETS)})",
              file=sys.stderr)
        return 2
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    report = {"load_average": list(load), "cases": {}}
    if args.fresh_maps:
        log("maps: derive in an empty cache, then read them in a fresh process ...")
        report["maps"] = fresh_maps()
    if args.bitwise:
        report["bitwise"] = bitwise()
    # the kernels compiled (or loaded from the disk cache) before any timed run: the
    # ratios are of the steady state (--fresh-maps, and bench_multibody's --compile-cost,
    # time the first run of a machine)
    if cases:
        import numpy as np

        from mjroll.cycles import Cycle

        t = time.perf_counter()
        run_pair("cycle", cycle=Cycle("warm-up", np.array([0.0, 1.0, 3.0, 4.0]),
                                      np.array([0.0, 0.0, 3.0, 3.0])))
        log(f"warm-up (kernels compiled or loaded): {time.perf_counter() - t:.1f} s")
    for case in cases:
        best = {m: {"wall": float("inf"), "cpu": float("inf")} for m in MODELS}
        figs = None
        for rep in range(args.repeat):
            t = time.perf_counter()
            runs = run_pair(case)
            log(f"{case} [{rep + 1}/{args.repeat}]: {time.perf_counter() - t:.1f} s")
            f = figures(runs["kcmap"], runs["multibody"])
            figs = figs or f
            for m in MODELS:
                best[m]["wall"] = min(best[m]["wall"], f["wall_time_s"][m])
                best[m]["cpu"] = min(best[m]["cpu"], f["cpu_time_s"][m])
        figs["best_wall_time_s"] = {m: best[m]["wall"] for m in MODELS}
        figs["best_cpu_time_s"] = {m: best[m]["cpu"] for m in MODELS}
        figs["speed_ratio_wall_best"] = best["multibody"]["wall"] / best["kcmap"]["wall"]
        figs["speed_ratio_cpu_best"] = best["multibody"]["cpu"] / best["kcmap"]["cpu"]
        figs["verdicts"] = {k: {"value": v, "bound": b, "met": ok}
                            for k, (v, b, ok) in verdicts(case, figs).items()}
        report["cases"][case] = figs
    if args.json:
        print(json.dumps(report, indent=2, default=float))
        return 0
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (2 shared cores)")
    if "maps" in report:
        m = report["maps"]
        print(f"maps: derived in {m['derive']['wall_s']:.1f} s (an empty cache), read in "
              f"{m['read']['wall_s']:.2f} s by the next process (derived again: "
              f"{m['read']['derived']})")
    if "bitwise" in report:
        b = report["bitwise"]
        print(f"bitwise: {b['quantities']} series and audit terms of a short trace and route, "
              f"compiled against interpreted: {len(b['differ'])} differ"
              + (f" ({', '.join(b['differ'][:8])})" if b["differ"] else " (bit for bit)"))
    for case, f in report["cases"].items():
        print(f"{case}: {TARGETS[case]['what']}")
        print(f"  rolling loss kcmap {f['rolling_loss_J']['kcmap'] / 1e3:.2f} kJ, multibody "
              f"{f['rolling_loss_J']['multibody'] / 1e3:.2f} kJ ({f['rolling_loss_rel']:+.4%});"
              f" drive work {f['drive_work_rel']:+.4%}; toe RMS difference "
              f"{f['toe_rms_deg']:.4f} deg; wheel load RMS {f['wheel_load_rms_rel']:.3%}")
        if "lateral_offset_max_m" in f:
            lo = f["lateral_offset_max_m"]
            lr = f["lateral_offset_rms_m"]
            print(f"  path: lateral offset max kcmap {lo['kcmap']:.3f} m, multibody "
                  f"{lo['multibody']:.3f} m; rms {lr['kcmap']:.3f} / {lr['multibody']:.3f} m")
        r = f["energy_residual_rel"]
        print(f"  energy residual kcmap {r['kcmap']:.2e}, multibody {r['multibody']:.2e}")
        w, c = f["best_wall_time_s"], f["best_cpu_time_s"]
        print(f"  cost: wall {w['kcmap']:.2f} s against {w['multibody']:.2f} s "
              f"(x{f['speed_ratio_wall_best']:.1f}); loop CPU {c['kcmap']:.2f} s against "
              f"{c['multibody']:.2f} s (x{f['speed_ratio_cpu_best']:.1f})")
        for k, v in f["verdicts"].items():
            print(f"  {k:24s} {v['value']:+.5g}  bound {v['bound']:g}  "
                  f"{'met' if v['met'] else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
