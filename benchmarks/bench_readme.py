"""The README's speed and duration figures, measured on this machine, with the commands.

Each part runs the command a user runs (``mjroll ...`` in a fresh process) and times it;
the ratios are of numbers measured back to back in one invocation, which is what holds on
a shared machine (its load average is printed beside them):

  first    ``mjroll run nedc --quiet`` on an empty cache folder (``MJROLL_CACHE_DIR``, a new
           temporary one: kernels compiled, EBM table built) and then on that cache: wall
           and CPU time, their ratio, and when the compile notice appeared on stderr;
           ``--repeat`` pairs
  ftp75    ``mjroll run ftp75 --suspension compliant|rigid --json`` (cached): the real-time
           factor (wall, and by the loop's CPU time) and, in this process right after, the
           bare ``mj_step`` loop of the same MJCF (``mjcf/scene.xml``; the rigid variant as
           the run builds it) at the same time step from rest, its real-time factors and
           the ratios of the two (by CPU: what holds on a shared machine)
  halfcar  ``mjroll run ftp75 --model halfcar --json`` and ``... nedc ...``: wall time
  interp   ``mjroll run CSV --json`` on FTP-75's first 125 s, compiled and with
           ``MJROLL_PURE_PYTHON=1``: the loop's CPU time a step, and their ratio
  paper    ``mjroll paper --quick`` (kernels cached, the default workers): wall time and
           the duration it stated before it started; ``--full`` also the whole
           ``mjroll paper`` (long)
  studies  ``mjroll study routes`` (the 5 km rural road) and ``mjroll study compliance
           --quick``; ``--full`` also the whole ``mjroll study compliance``: wall and CPU
  kcmap    the K&C-map vehicle: ``mjroll run ftp75 --model kcmap --toe 0.2 --camber -1``
           on an empty cache (its kernels compiled, its maps derived, the EBM table built)
           and then on that cache, and the multibody car's same run (cached): wall, CPU,
           the run's own CPU time (``cpu_time_s``) and the ratios; ``--repeat`` of each

    .venv/bin/python benchmarks/bench_readme.py
        [--parts first,ftp75,halfcar,interp,paper,studies,kcmap] [--repeat 2] [--full]
        [--json]

Progress on stderr; the table (``--json``: one JSON object) on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PARTS = ("first", "ftp75", "halfcar", "interp", "paper", "studies", "kcmap")


def log(msg):
    print(f"bench_readme: {msg}", file=sys.stderr, flush=True)


def mjroll(*args, env=None, watch=None):
    """Run ``mjroll ARGS``; returns (wall s, CPU s of the process and its children, stdout,
    seconds from start to the first stderr line containing ``watch``, that line)."""
    exe = [sys.executable, "-m", "mjroll", *map(str, args)]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.Popen(exe, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, cwd=ROOT)
    seen, seen_line, err = None, None, []
    for line in p.stderr:
        err.append(line)
        if watch and seen is None and watch in line:
            seen, seen_line = time.perf_counter() - t0, line.strip()
    out = p.stdout.read()
    p.wait()
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        sys.exit(f"bench_readme: `mjroll {' '.join(map(str, args))}` failed:\n{''.join(err)[-3000:]}")
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return wall, cpu, out, seen, seen_line


def environ(**kw):
    env = dict(os.environ, **{k: str(v) for k, v in kw.items()})
    env.pop("MJROLL_PURE_PYTHON", None)
    env.setdefault("MPLBACKEND", "Agg")
    return env


def part_first(a, tmp):
    pairs = []
    for i in range(a.repeat):
        cache = Path(tmp) / f"empty{i}"
        cache.mkdir()
        env = environ(MJROLL_CACHE_DIR=cache)
        log(f"first run {i + 1}/{a.repeat}: mjroll run nedc on an empty cache, then cached")
        load = os.getloadavg()[0]
        cold = mjroll("run", "nedc", "--quiet", "--out", Path(tmp) / f"first{i}", env=env,
                      watch="compiling")
        warm = mjroll("run", "nedc", "--quiet", "--out", Path(tmp) / f"cached{i}", env=env,
                      watch="compiling")
        shutil.rmtree(cache)
        pairs.append({"load": load, "first_wall_s": cold[0], "first_cpu_s": cold[1],
                      "notice_s": cold[3], "cached_wall_s": warm[0], "cached_cpu_s": warm[1],
                      "cached_notice": warm[3] is not None,
                      "ratio_wall": cold[0] / warm[0], "ratio_cpu": cold[1] / warm[1]})
    return pairs


def bare_loop_rtf(suspension: str, dt: float, seconds: float = 60.0) -> tuple[float, float]:
    """Real-time factors (wall, CPU; best of 3) of ``mj_step`` on the model alone, no
    callback, from its initial state (the car standing on the road)."""
    import mujoco

    if suspension == "compliant":
        model = mujoco.MjModel.from_xml_path(str(ROOT / "mjcf" / "scene.xml"))
    else:
        from mjroll.multibody.model import load_model

        model, _ = load_model(suspension=suspension)
    model.opt.timestep = dt
    data = mujoco.MjData(model)
    n = int(round(seconds / dt))
    best, best_cpu = float("inf"), float("inf")
    for _ in range(3):
        mujoco.mj_resetData(model, data)
        t0, c0 = time.perf_counter(), time.process_time()
        mujoco.mj_step(model, data, n)
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return seconds / best, seconds / best_cpu


def part_ftp75(a, tmp, env):
    out = {}
    for susp in ("compliant", "rigid"):
        runs = []
        for i in range(a.repeat):
            log(f"ftp75 multibody {susp} {i + 1}/{a.repeat}")
            load = os.getloadavg()[0]
            wall, cpu, text, *_ = mjroll("run", "ftp75", "--suspension", susp, "--json", "--out",
                                        Path(tmp) / f"ftp_{susp}{i}", env=env)
            s = json.loads(text)
            bare, bare_cpu = bare_loop_rtf(susp, float(s["timestep_s"]))
            rtf_cpu = s["duration_s"] / s["cpu_time_s"]
            runs.append({"load": load, "wall_s": wall, "rtf": s["real_time_factor"],
                         "rtf_cpu": rtf_cpu, "bare_rtf": bare, "bare_rtf_cpu": bare_cpu,
                         "ratio_to_bare": s["real_time_factor"] / bare,
                         "ratio_to_bare_cpu": rtf_cpu / bare_cpu,
                         "timestep_s": s["timestep_s"]})
        out[susp] = runs
    return out


def part_halfcar(a, tmp, env):
    out = {}
    for cyc in ("nedc", "ftp75"):
        walls = []
        for i in range(a.repeat):
            wall, _, text, *_ = mjroll("run", cyc, "--model", "halfcar", "--json", "--out",
                                      Path(tmp) / f"hc_{cyc}{i}", env=env)
            walls.append({"wall_s": wall, "run_s": json.loads(text)["wall_time_s"]})
        out[cyc] = walls
    return out


def part_interp(a, tmp, env):
    from mjroll.cycles import load_cycle

    c = load_cycle("ftp75")
    k = c.time_s <= 125.0
    path = Path(tmp) / "ftp75_125s.csv"
    lines = ["time_s,speed_mps"] + [f"{t:.6g},{v:.9g}" for t, v in zip(c.time_s[k],
                                                                        c.speed_mps[k])]
    path.write_text("\n".join(lines) + "\n")
    out = []
    for i in range(a.repeat):
        row = {}
        for name, extra in (("compiled", {}), ("interpreted", {"MJROLL_PURE_PYTHON": "1"})):
            log(f"interp: FTP-75's first 125 s, {name}")
            e = dict(env, **extra)
            _, _, text, *_ = mjroll("run", path, "--json", "--out", Path(tmp) / f"i_{name}{i}", env=e)
            s = json.loads(text)
            row[f"{name}_us_per_step"] = s["cpu_time_s"] / (s["duration_s"] / s["timestep_s"]) * 1e6
        row["ratio"] = row["interpreted_us_per_step"] / row["compiled_us_per_step"]
        out.append(row)
    return out


def part_paper(a, tmp, env):
    out = {}
    for name, extra in (("quick", ["--quick"]),) + ((("full", []),) if a.full else ()):
        log(f"paper {name}: mjroll paper {' '.join(extra)}")
        load = os.getloadavg()[0]
        # not --quiet: the duration it states before it starts is on its progress stream
        wall, cpu, _, _, said = mjroll("paper", *extra, "--out", Path(tmp) / f"paper_{name}",
                                       env=env, watch="expected about")
        out[name] = {"load": load, "wall_s": wall, "cpu_s": cpu, "stated": said}
    return out


def part_studies(a, tmp, env):
    out = {}
    cases = [("routes", ["study", "routes"]), ("compliance --quick", ["study", "compliance",
                                                                      "--quick"])]
    if a.full:
        cases.append(("compliance", ["study", "compliance"]))
    for name, args in cases:
        log(f"studies: mjroll {' '.join(args)}")
        load = os.getloadavg()[0]
        wall, cpu, *_ = mjroll(*args, "--quiet", "--json", "--out",
                               Path(tmp) / f"study_{name.replace(' ', '_')}", env=env)
        out[name] = {"load": load, "wall_s": wall, "cpu_s": cpu}
    return out


def part_kcmap(a, tmp, env):
    args = ("run", "ftp75", "--toe", "0.2", "--camber", "-1", "--json")
    out = {"first": [], "runs": []}
    log("kcmap: warm-up (its kernels and maps into this run's cache)")
    mjroll(*args, "--model", "kcmap", "--quiet", "--out", Path(tmp) / "kc_warm", env=env)
    for i in range(a.repeat):
        cache = Path(tmp) / f"kc_empty{i}"
        cache.mkdir()
        log(f"kcmap {i + 1}/{a.repeat}: first run on an empty cache, then cached, then the "
            "multibody car")
        load = os.getloadavg()[0]
        cold = mjroll(*args, "--model", "kcmap", "--out", Path(tmp) / f"kc_first{i}",
                      env=environ(MJROLL_CACHE_DIR=cache), watch="compiling")
        shutil.rmtree(cache)
        warm = mjroll(*args, "--model", "kcmap", "--out", Path(tmp) / f"kc{i}", env=env)
        mb = mjroll(*args, "--model", "multibody", "--out", Path(tmp) / f"kc_mb{i}", env=env)
        kc_s, mb_s = json.loads(warm[2]), json.loads(mb[2])
        out["first"].append({"load": load, "first_wall_s": cold[0], "first_cpu_s": cold[1],
                             "notice_s": cold[3], "cached_wall_s": warm[0],
                             "ratio_wall": cold[0] / warm[0]})
        out["runs"].append({"load": load, "kcmap_wall_s": warm[0], "kcmap_cpu_s": warm[1],
                            "kcmap_run_cpu_s": kc_s["cpu_time_s"], "multibody_wall_s": mb[0],
                            "multibody_cpu_s": mb[1], "multibody_run_cpu_s": mb_s["cpu_time_s"],
                            "ratio_wall": mb[0] / warm[0],
                            "ratio_run_cpu": mb_s["cpu_time_s"] / kc_s["cpu_time_s"]})
    return out


def table(res) -> str:
    lines = [f"machine: {res['cores']} cores, load average {res['load_start']:.2f} at the start, "
             f"{res['load_end']:.2f} at the end"]
    if "first" in res:
        lines += ["", "first run: `mjroll run nedc` on an empty cache, then cached"]
        for p in res["first"]:
            notice = f"{p['notice_s']:.1f} s" if p["notice_s"] is not None else "none"
            lines.append(f"  load {p['load']:.1f}: first {p['first_wall_s']:.1f} s wall "
                         f"({p['first_cpu_s']:.1f} s CPU, notice at {notice}), cached "
                         f"{p['cached_wall_s']:.1f} s ({p['cached_cpu_s']:.1f} s CPU"
                         f"{', notice!' if p['cached_notice'] else ''}); first / cached "
                         f"{p['ratio_wall']:.2f} wall, {p['ratio_cpu']:.2f} CPU")
    if "ftp75" in res:
        lines += ["", "FTP-75 multibody (cached): real-time factor, and the bare mj_step loop "
                      "of the same MJCF at the same step"]
        for susp, runs in res["ftp75"].items():
            for r in runs:
                lines.append(f"  {susp:9s} load {r['load']:.1f}: {r['rtf']:.0f}x real time "
                             f"({r['rtf_cpu']:.0f}x by CPU), bare loop {r['bare_rtf']:.0f}x "
                             f"({r['bare_rtf_cpu']:.0f}x by CPU), run / bare "
                             f"{r['ratio_to_bare']:.2f} ({r['ratio_to_bare_cpu']:.2f} by CPU); "
                             f"{r['wall_s']:.1f} s wall")
    if "halfcar" in res:
        lines += ["", "half-car (`mjroll run CYCLE --model halfcar`): wall time of the command "
                      "(of which the run)"]
        for cyc, walls in res["halfcar"].items():
            lines.append(f"  {cyc}: " + ", ".join(f"{w['wall_s']:.1f} s ({w['run_s']:.2f} s)"
                                                 for w in walls))
    if "interp" in res:
        lines += ["", "interpreted / compiled (FTP-75's first 125 s, the loop's CPU a step)"]
        for r in res["interp"]:
            lines.append(f"  compiled {r['compiled_us_per_step']:.0f} us, interpreted "
                         f"{r['interpreted_us_per_step']:.0f} us: {r['ratio']:.2f}x")
    if "paper" in res:
        lines += ["", "mjroll paper (kernels cached, default workers)"]
        for name, r in res["paper"].items():
            lines.append(f"  {name}: {r['wall_s'] / 60:.1f} min wall ({r['cpu_s']:.0f} s CPU), "
                         f"load {r['load']:.1f} at its start; it said: {r['stated']}")
    if "studies" in res:
        lines += ["", "mjroll study (kernels cached)"]
        for name, r in res["studies"].items():
            lines.append(f"  {name}: {r['wall_s']:.0f} s wall ({r['cpu_s']:.0f} s CPU), "
                         f"load {r['load']:.1f} at its start")
    if "kcmap" in res:
        lines += ["", "K&C-map vehicle, `mjroll run ftp75 --toe 0.2 --camber -1 --model kcmap`"]
        for p in res["kcmap"]["first"]:
            notice = f"{p['notice_s']:.1f} s" if p["notice_s"] is not None else "none"
            lines.append(f"  load {p['load']:.1f}: first run {p['first_wall_s']:.1f} s wall "
                         f"({p['first_cpu_s']:.1f} s CPU, notice at {notice}), cached "
                         f"{p['cached_wall_s']:.1f} s: {p['ratio_wall']:.2f}x")
        for r in res["kcmap"]["runs"]:
            lines.append(f"  cached, against --model multibody: command {r['kcmap_wall_s']:.1f}"
                         f" s against {r['multibody_wall_s']:.1f} s wall ({r['ratio_wall']:.1f}x)"
                         f"; the run's CPU {r['kcmap_run_cpu_s']:.2f} s against "
                         f"{r['multibody_run_cpu_s']:.1f} s ({r['ratio_run_cpu']:.1f}x)")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--parts", default=",".join(PARTS),
                    help=f"comma-separated, of {', '.join(PARTS)} (default all)")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--full", action="store_true",
                    help="also time the whole `mjroll paper` and `mjroll study compliance`")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--keep", metavar="DIR",
                    help="keep the commands' outputs in DIR (default: a temporary folder)")
    a = ap.parse_args()
    parts = [p.strip() for p in a.parts.split(",") if p.strip()]
    bad = [p for p in parts if p not in PARTS]
    if bad or a.repeat < 1:
        sys.exit(f"bench_readme: --parts from {', '.join(PARTS)}, --repeat >= 1 (got "
                 f"{a.parts!r}, {a.repeat})")
    res = {"cores": os.cpu_count(), "load_start": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory() as tmp:
        if a.keep:
            Path(a.keep).mkdir(parents=True, exist_ok=True)
            tmp = a.keep
        cache = Path(tmp) / "cache"
        cache.mkdir()
        env = environ(MJROLL_CACHE_DIR=cache)
        if set(parts) - {"first"}:
            log("warm-up: the kernels and the EBM table into this run's cache")
            mjroll("run", "nedc", "--quiet", "--out", Path(tmp) / "warm", env=env)
        for part in parts:
            if part == "first":
                res["first"] = part_first(a, tmp)
            else:
                res[part] = globals()[f"part_{part}"](a, tmp, env)
    res["load_end"] = os.getloadavg()[0]
    print(json.dumps(res, indent=1) if a.json else table(res))


if __name__ == "__main__":
    main()
