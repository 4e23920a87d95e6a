"""Batch sweeps: a grid of runs (cycles x models x tyre models x toe x camber x vehicles x
tyre thermal modes x ambient temperatures).

Each run is identified by a **run key**: the SHA-256 of the canonical JSON of everything
that determines its result (the cycle's name and trace, the vehicle model, the tyre model,
the alignment, the vehicle file's content, the tyre thermal mode and ambient temperature,
the mjroll version). Runs are executed in local
worker processes (:class:`mjroll.workers.WorkerPool`: fresh interpreters that import and
build once and are reused for every run, and that end with the sweep however it ends) or,
when a scheduler address is given, on an existing Dask distributed cluster
(``dask.distributed`` is imported lazily, only then; the connection is tried for at most
:data:`DASK_CONNECT_TIMEOUT_S` before anything is written).

Layout of a sweep directory::

    OUT/runs/<key>/run.json          the run's record (inputs, status, summary or error);
                                     written atomically, last, as soon as the run finishes
    OUT/runs/<key>/loss_power.parquet  total/front/rear rolling-loss power, 1 s means
    OUT/runs/<key>/summary.json, timeseries.parquet   (only with ``keep_timeseries``)
    OUT/results.csv, OUT/results.parquet   one row per run of the grid
    OUT/sweep.json                   the grid and the counts

A repeated sweep skips every run whose ``run.json`` says it finished with identical inputs
(same key); failed runs are tried again. Results are written by the process that drives the
sweep, not by the workers, so a Dask cluster needs no shared file system.

Determinism: a run's numbers depend only on its inputs (the models are deterministic and
single-threaded), so the same key gives the same numbers on any worker; ``wall_time_s`` is
the only summary entry that differs.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import itertools
import json
import math
import os
import socket
import traceback
import uuid
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from mjroll.errors import InputError, MjrollError
from mjroll.output import (check_output_dir, rounded, transaction, write_csv, write_json,
                           write_parquet)
from mjroll.resources import code_fingerprint, package_version

# What made a result: the version and a fingerprint of the code and data that ran.
__version__ = package_version()
BUILD = f"{__version__}+code.{code_fingerprint()[:16]}"

WHEELS = ("FL", "FR", "RL", "RR")
RECORD_NAME = "run.json"
LOSS_SERIES_NAME = "loss_power.parquet"

# Bounds of the alignment a sweep accepts, degrees: far beyond any production setting
# (toe <= 0.5 deg, camber 1-2 deg), small enough that the small-angle tyre inputs still hold.
TOE_LIMIT_DEG = 5.0
CAMBER_LIMIT_DEG = 10.0
# How long a sweep tries to reach a Dask scheduler before it gives up (nothing is written
# before the connection stands).
DASK_CONNECT_TIMEOUT_S = 5.0

# Estimated compute of one run, for progress estimates and the default number of workers:
# (fixed s, s per simulated second) by model, measured on the 2-core machine
# (benchmarks/bench_sweep.py; a multibody run is about 60-90x real time, a half-car run
# about 25 000x; the K&C-map vehicle's 1 528 NEDC runs of docs/kcmap.md, "Studies", took
# 1.0 s of CPU each, its FTP-75 1.3-1.7 s). The progress bar rescales them by the runs
# that finished.
RUN_COST_S = {"halfcar": (0.03, 4e-5), "conventional": (0.02, 1e-5),
              "multibody": (0.3, 0.0135), "kcmap": (0.3, 0.0006)}
# CPU time a worker takes to start: a fresh interpreter importing numpy, pandas and mjroll
# (0.3 s), then the warm-up (0.15 s); measured 0.45-0.5 s.
WORKER_START_S = 0.5

# Summary entries that are unit suffixes: a nested summary entry such as
# ``rolling_loss_by_wheel_J = {"FL": ...}`` becomes the column ``rolling_loss_by_wheel_FL_J``
# so that the unit stays the last part of the name.
_UNIT_SUFFIXES = {"J", "N", "W", "Nm", "m", "s", "deg", "rad", "mps", "kmh", "kg", "Hz", "rel",
                  "degC", "kPa"}
# Ambient temperatures a sweep accepts, degC (mjroll.tyre.thermal.AMBIENT_RANGE_C).
AMBIENT_LIMITS_C = (-40.0, 50.0)


# ---------------------------------------------------------------------------------------
# Grid and run keys
# ---------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: plain, picklable inputs (angles in degrees, as the user gave them).

    ``cycle`` is a canonical built-in cycle name or the absolute path of a cycle CSV;
    ``vehicle`` is the absolute path of a vehicle TOML or None for the built-in vehicle;
    ``tyre_model`` None means the vehicle's own tyre model. ``key`` is the run key (see
    :func:`run_key`). A user's cycle or vehicle file travels as its loaded object
    (``cycle_obj``, ``vehicle_obj``), so that workers on other machines need not see the file.
    """

    cycle: str
    model: str
    tyre_model: str | None
    toe_front_deg: float
    toe_rear_deg: float
    camber_front_deg: float
    camber_rear_deg: float
    vehicle: str | None
    key: str
    mjroll_version: str
    keep_timeseries: bool = False
    thermal: str = "cold"              # tyre thermal mode: cold, warm, off
    # the run's 1 s loss-power series in its record (the paper's Fig. 14 reads it); a study
    # that needs only the summaries leaves it out (it costs the driving process a Parquet
    # file a run)
    keep_loss_series: bool = True
    ambient_c: float | None = None     # None: the cycle's regulatory temperature
    cycle_obj: Any = dataclasses.field(default=None, compare=False, repr=False)
    vehicle_obj: Any = dataclasses.field(default=None, compare=False, repr=False)

    @property
    def is_reference(self) -> bool:
        """True for the alignment-free run (all toe and camber zero)."""
        return not any(
            (self.toe_front_deg, self.toe_rear_deg, self.camber_front_deg, self.camber_rear_deg)
        )

    def group(self) -> tuple:
        """What a run shares with its reference run: cycle, model, tyre model, vehicle,
        thermal mode and ambient."""
        return (self.cycle, self.model, self.tyre_model, self.vehicle, self.thermal,
                self.ambient_c)

    def inputs(self) -> dict:
        return {
            "cycle": self.cycle,
            "model": self.model,
            "tyre_model": self.tyre_model,
            "toe_front_deg": self.toe_front_deg,
            "toe_rear_deg": self.toe_rear_deg,
            "camber_front_deg": self.camber_front_deg,
            "camber_rear_deg": self.camber_rear_deg,
            "vehicle": self.vehicle,
            "thermal": self.thermal,
            "ambient_c": self.ambient_c,
        }


def canonical_json(obj: Any) -> str:
    """The canonical JSON text of ``obj``: sorted keys, no spaces, floats by ``repr``."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def cycle_fingerprint(cycle) -> dict:
    """Name and content hash of a cycle (the trace itself, so an edited CSV changes the key).

    ``cycle``: a built-in name, a CSV path or a loaded :class:`mjroll.cycles.Cycle`.
    """
    from mjroll.cycles import load_cycle

    cyc = load_cycle(cycle)
    time_s = np.ascontiguousarray(cyc.time_s, dtype="<f8")
    speed_mps = np.ascontiguousarray(cyc.speed_mps, dtype="<f8")
    return {"name": str(cyc.name), "sha256": _sha256(time_s.tobytes() + speed_mps.tobytes())}


def vehicle_fingerprint(vehicle: str | None) -> str:
    """SHA-256 of the vehicle file's bytes, or of the built-in vehicle's canonical JSON."""
    if vehicle is not None:
        return _sha256(Path(vehicle).read_bytes())
    from mjroll.vehicle import default_vehicle

    return "builtin:" + _sha256(canonical_json(default_vehicle().to_dict()).encode())


def run_key(inputs: dict, *, cycle_fp: dict, vehicle_fp: str, version: str = BUILD) -> str:
    """The run key: SHA-256 (hex, first 20 digits) of the canonical JSON of a run's inputs.

    ``inputs`` is :meth:`RunSpec.inputs`; the cycle and the vehicle enter by content
    (``cycle_fp``, ``vehicle_fp``), not by path, and the mjroll build (version and code
    fingerprint, :data:`BUILD`) is part of it, so changed code recomputes everything.
    """
    doc = {
        "cycle": cycle_fp,
        "model": inputs["model"],
        "tyre_model": inputs["tyre_model"],
        "alignment_deg": {
            k: _clean_float(inputs[k])
            for k in ("toe_front_deg", "toe_rear_deg", "camber_front_deg", "camber_rear_deg")
        },
        "vehicle": vehicle_fp,
        "thermal": inputs.get("thermal", "cold"),
        "ambient_c": (None if inputs.get("ambient_c") is None
                      else _clean_float(inputs["ambient_c"])),
        "mjroll_version": version,
    }
    return _sha256(canonical_json(doc).encode())[:20]


def _clean_float(x: float) -> float:
    x = float(x)
    return 0.0 if x == 0.0 else x  # -0.0 and 0.0 are the same setting


def parse_list(text: str, option: str) -> list[str]:
    """Split a comma-separated option value; empty items are an error naming the option."""
    items = [s.strip() for s in str(text).split(",")]
    if not items or any(not s for s in items):
        raise InputError(f"expected a comma-separated list, got {text!r}", source=option)
    return list(dict.fromkeys(items))  # drop repeats, keep order


def parse_angles(text: str, option: str, limit_deg: float) -> list[float]:
    """Parse a comma-separated list of angles in degrees, each finite and within +-limit."""
    values = []
    for item in parse_list(text, option):
        try:
            value = float(item)
        except ValueError:
            raise InputError(f"{item!r} is not a number (degrees)", source=option) from None
        if not math.isfinite(value) or abs(value) > limit_deg:
            raise InputError(
                f"{item} deg is outside [-{limit_deg:g}, {limit_deg:g}] deg", source=option
            )
        values.append(_clean_float(value))
    return list(dict.fromkeys(values))


def parse_temperatures(text: str, option: str = "--ambient-c") -> list[float]:
    """Parse a comma-separated list of temperatures in degC, each finite and in range."""
    lo, hi = AMBIENT_LIMITS_C
    values = []
    for item in parse_list(text, option):
        try:
            value = float(item)
        except ValueError:
            raise InputError(f"{item!r} is not a number (degC)", source=option) from None
        if not math.isfinite(value) or not lo <= value <= hi:
            raise InputError(f"{item} degC is outside {lo:g}..{hi:g} degC", source=option)
        values.append(_clean_float(value))
    return list(dict.fromkeys(values))


def parse_thermal_modes(text: str, option: str = "--thermal") -> list[str]:
    """Parse a comma-separated list of tyre thermal modes (cold, warm, off)."""
    from mjroll.tyre.thermal import THERMAL_MODES

    modes = [m.lower() for m in parse_list(text, option)]
    bad = [m for m in modes if m not in THERMAL_MODES]
    if bad:
        raise InputError(f"unknown thermal mode(s) {', '.join(bad)} (choose from "
                         f"{', '.join(THERMAL_MODES)})", source=option)
    return list(dict.fromkeys(modes))


def available_models() -> list[str]:
    """The vehicle-model names ``mjroll.run`` registers."""
    from mjroll import run

    return list(run.MODELS)


def expand_grid(
    cycles: Sequence[str],
    models: Sequence[str],
    toe_deg: Sequence[float],
    camber_deg: Sequence[float],
    *,
    tyre_models: Sequence[str | None] = (None,),
    vehicles: Sequence[str | None] = (None,),
    keep_timeseries: bool = False,
    add_reference: bool = True,
    known_models: Sequence[str] | None = None,
    thermal: Sequence[str] = ("cold",),
    ambient_c: Sequence[float | None] = (None,),
) -> list[RunSpec]:
    """Expand a grid into run specs, in a fixed order (cycle, model, tyre, vehicle, thermal
    mode, ambient, toe, camber).

    ``thermal``: tyre thermal modes (``cold``, ``warm``, ``off``, mjroll.tyre.thermal);
    ``ambient_c``: ambient temperatures [degC] (None: each cycle's regulatory one). An
    ``off`` run has no ambient (it is dropped from that mode's axis), nor has the
    ``conventional`` model a thermal mode (it runs ``off``).

    Toe and camber apply to both axles. Every combination also gets its alignment-free
    reference run (toe 0, camber 0) when ``add_reference`` is true and the grid lacks it,
    because ``rel_change_vs_reference`` needs it. Unknown cycles, models (``known_models``,
    default: those ``mjroll.run`` registers), tyre models and unreadable vehicle files raise
    :class:`InputError` before anything runs.
    """
    known_models = list(known_models) if known_models is not None else available_models()
    models = [str(m).lower() for m in models]
    tyre_models = [None if t is None else str(t).lower() for t in tyre_models]
    for model in models:
        if model not in known_models:
            raise InputError(
                f"unknown model {model!r} (available: {', '.join(known_models)})",
                source="--model",
            )
    if any(t is not None for t in tyre_models):
        from mjroll.tyre import MODEL_NAMES

        for tyre in tyre_models:
            if tyre is not None and tyre not in MODEL_NAMES:
                raise InputError(
                    f"unknown tyre model {tyre!r} (available: {', '.join(MODEL_NAMES)})",
                    source="--tyre-model",
                )
    alignments = list(itertools.product(toe_deg, camber_deg))
    if add_reference and (0.0, 0.0) not in alignments:
        alignments.insert(0, (0.0, 0.0))

    from mjroll.cycles import builtin_name, load_cycle

    # Bad files fail here, naming the file and the row or key, before any run.
    cycle_objs, cycle_fps = {}, {}
    for cycle in cycles:
        name = builtin_name(str(cycle))
        obj = load_cycle(cycle)
        cycle = name or str(Path(cycle).resolve())
        cycle_objs[cycle] = None if name else obj
        cycle_fps[cycle] = cycle_fingerprint(obj)
    vehicle_objs, vehicle_fps = {}, {}
    for vehicle in vehicles:
        obj = None
        if vehicle is not None:
            from mjroll.vehicle import load_vehicle

            obj = load_vehicle(vehicle)
            vehicle = str(Path(vehicle).resolve())
        vehicle_objs[vehicle] = obj
        vehicle_fps[vehicle] = vehicle_fingerprint(vehicle)

    thermal = [str(m).lower() for m in thermal]
    ambient_c = [None if a is None else _clean_float(a) for a in ambient_c]

    def conditions(model):
        if model == "conventional":
            return [("off", None)]
        out = []
        for mode in thermal:
            for amb in ([None] if mode == "off" else ambient_c):
                if (mode, amb) not in out:
                    out.append((mode, amb))
        return out

    specs = []
    for cycle, model, tyre, vehicle in itertools.product(cycle_fps, models, tyre_models,
                                                         vehicle_fps):
        for (mode, amb), (toe, camber) in itertools.product(conditions(model), alignments):
            inputs = {
                "cycle": cycle, "model": model, "tyre_model": tyre,
                "toe_front_deg": toe, "toe_rear_deg": toe,
                "camber_front_deg": camber, "camber_rear_deg": camber,
                "vehicle": vehicle, "thermal": mode, "ambient_c": amb,
            }
            key = run_key(inputs, cycle_fp=cycle_fps[cycle], vehicle_fp=vehicle_fps[vehicle])
            specs.append(RunSpec(**inputs, key=key, mjroll_version=BUILD,
                                 keep_timeseries=keep_timeseries, cycle_obj=cycle_objs[cycle],
                                 vehicle_obj=vehicle_objs[vehicle]))
    return specs


# ---------------------------------------------------------------------------------------
# One run (executed in a worker)
# ---------------------------------------------------------------------------------------

def run_spec(spec: RunSpec):
    """Run one spec with :func:`mjroll.run.run_cycle`; returns its ``RunResult``."""
    from mjroll.run import run_cycle
    from mjroll.vehicle import Alignment

    alignment = Alignment.from_deg(spec.toe_front_deg, spec.toe_rear_deg,
                                   spec.camber_front_deg, spec.camber_rear_deg)
    cycle = spec.cycle_obj if spec.cycle_obj is not None else spec.cycle
    vehicle = spec.vehicle_obj if spec.vehicle_obj is not None else spec.vehicle
    return run_cycle(cycle, spec.model, vehicle=vehicle, tyre_model=spec.tyre_model,
                     alignment=alignment,
                     thermal={"mode": spec.thermal, "ambient_c": spec.ambient_c})


def loss_power_series(timeseries: pd.DataFrame) -> pd.DataFrame:
    """Rolling-loss power (total, front axle, rear axle) as 1 s means, W; for a run with
    the thermal model also the total at the tyres' operating condition
    (``loss_power_thermal_off_W``, :func:`mjroll.run.operating_condition_series`: the
    paper's figures are drawn with it).

    The mean over each second is the difference of the cumulative loss energy (trapezoidal
    integral of the sampled power) at whole seconds, so the series integrates to the same
    energy as the time series whatever its sample rate.
    """
    from mjroll.run import operating_condition_series

    t = timeseries["time_s"].to_numpy(dtype=float)
    out = {}
    edges = np.arange(math.ceil(t[0]), math.floor(t[-1]) + 1, dtype=float)
    columns = {f"loss_power_{w}_W": timeseries[f"loss_power_{w}_W"].to_numpy(dtype=float)
               for w in WHEELS}
    parts = [("loss_power_W", "loss_power_{}_W", WHEELS),
             ("loss_power_front_W", "loss_power_{}_W", WHEELS[:2]),
             ("loss_power_rear_W", "loss_power_{}_W", WHEELS[2:])]
    if "rr_scale_FL" in timeseries:
        op = operating_condition_series(timeseries)
        columns.update({f"off_{w}": op[f"loss_power_{w}_W"] for w in WHEELS})
        parts.append(("loss_power_thermal_off_W", "off_{}", WHEELS))
    for name, pattern, wheels in parts:
        p = sum(columns[pattern.format(w)] for w in wheels)
        energy = np.concatenate(([0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(t))))
        out[name] = np.diff(np.interp(edges, t, energy)) / np.diff(edges)
    return pd.DataFrame({"time_s": edges[:-1], **out})


def execute(spec: RunSpec, runner: str | Callable = "mjroll.sweep:run_spec") -> dict:
    """Execute one run and return its outcome as plain data; never raises for a failed run.

    ``runner`` (a top-level function, or its name as "module:function") maps a
    :class:`RunSpec` to a ``RunResult``. The outcome is ``{"key", "status": "ok",
    "summary", "loss_power", "timeseries"?}`` or ``{"key", "status": "failed", "error",
    "error_type", "traceback_tail"}``.
    """
    try:
        if spec.mjroll_version != BUILD:
            raise RuntimeError(
                f"worker runs mjroll {BUILD}, the sweep was planned with "
                f"{spec.mjroll_version}: results would not be comparable"
            )
        result = _resolve(runner)(spec)
        summary = _jsonable(result.summary)
        outcome = {"key": spec.key, "status": "ok", "summary": summary}
        if spec.keep_loss_series:
            outcome["loss_power"] = loss_power_series(result.timeseries)
        if spec.keep_timeseries:
            outcome["timeseries"] = result.timeseries
        return outcome
    except Exception as exc:  # noqa: BLE001 - a failed run is recorded, not raised
        return _failure(spec, exc)


def execute_batch(specs: Sequence[RunSpec], runner: str | Callable = "mjroll.sweep:run_spec"
                  ) -> list[dict]:
    """:func:`execute` of several runs in turn, as one task: short runs (a half-car run takes
    tens of milliseconds) travel to a worker and back together, and whatever the runner
    keeps from run to run in the worker (a tyre table, a trace's states) serves them all."""
    return [execute(spec, runner) for spec in specs]


def _batches(specs: Sequence[RunSpec], batch: int) -> list[list[RunSpec]]:
    return [list(specs[i:i + batch]) for i in range(0, len(specs), batch)]


def _resolve(runner: str | Callable) -> Callable:
    if callable(runner):
        return runner
    module, _, func = runner.partition(":")
    return getattr(importlib.import_module(module), func)


def _failure(spec: RunSpec, exc: BaseException) -> dict:
    if isinstance(exc, MjrollError):
        detail = None  # its message says it all
    else:
        detail = "".join(traceback.format_exception(exc)).strip().splitlines()[-6:]
    return {
        "key": spec.key, "status": "failed", "error": str(exc) or type(exc).__name__,
        "error_type": type(exc).__name__, "traceback_tail": detail,
    }


def _jsonable(obj: Any) -> Any:
    """Plain JSON types (numpy scalars to floats/ints), so records are portable."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


# ---------------------------------------------------------------------------------------
# Executors: each yields (spec, outcome) as runs finish
# ---------------------------------------------------------------------------------------

def _run_inline(specs: Sequence[RunSpec], runner) -> Iterator[tuple[RunSpec, dict]]:
    for spec in specs:
        yield spec, execute(spec, runner)


def _run_processes(
    specs: Sequence[RunSpec], runner, workers: int, tick=None, batch: int = 1
) -> Iterator[tuple[RunSpec, dict]]:
    from mjroll.workers import WorkerDied, WorkerPool

    # Leaving the block (the last run, Ctrl-C, SIGTERM, the generator closed) ends every
    # worker: no process outlives the sweep.
    models = tuple(sorted({s.model for s in specs}))
    with WorkerPool(workers, init_args=(models,)) as pool:
        try:
            if batch <= 1:
                for spec, ok, value in pool.imap_unordered(
                        execute, specs, args=lambda s: (s, runner), tick=tick):
                    yield spec, value if ok else _failure(
                        spec, RuntimeError(f"worker process failed: {value}"))
                return
            for chunk, ok, value in pool.imap_unordered(
                    execute_batch, _batches(specs, batch), args=lambda b: (b, runner),
                    tick=tick):
                for i, spec in enumerate(chunk):
                    yield spec, value[i] if ok else _failure(
                        spec, RuntimeError(f"worker process failed: {value}"))
        except WorkerDied as exc:
            raise MjrollError(f"the sweep's worker processes cannot start: {exc}") from None


def check_scheduler_address(address: str) -> tuple[str, str, int | None]:
    """``(scheme, host, port)`` of a Dask scheduler address (``tcp://HOST:PORT``, ``HOST:PORT``,
    ``tls://...``; other schemes such as ``inproc://`` pass with port None). Anything else
    is an :class:`InputError` naming ``--scheduler``."""
    text = str(address).strip()
    scheme, sep, loc = text.partition("://")
    if not sep:
        scheme, loc = "tcp", text
    scheme = scheme.lower()
    if scheme not in ("tcp", "tls"):
        if not loc:
            raise InputError(f"{address!r} is not a scheduler address (expected "
                             "tcp://HOST:PORT)", source="--scheduler")
        return scheme, loc, None
    host, _, port_text = loc.rpartition(":")
    host = host.strip("[]")
    ok = bool(host) and port_text.isdigit() and 0 < int(port_text) < 65536 \
        and not any(c.isspace() or c in "/\\" for c in host)
    if not ok:
        raise InputError(f"{address!r} is not a scheduler address (expected "
                         "tcp://HOST:PORT)", source="--scheduler")
    return scheme, host, int(port_text)


def _probe_scheduler(address: str) -> None:
    """Fail fast, before Dask is asked: a TCP connection to the scheduler's port must open
    within :data:`DASK_CONNECT_TIMEOUT_S` (a refused port or an unknown host fails at once)."""
    scheme, host, port = check_scheduler_address(address)
    if port is None:
        return
    try:
        with socket.create_connection((host, port), timeout=DASK_CONNECT_TIMEOUT_S):
            pass
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        if isinstance(exc, TimeoutError) or "timed out" in reason:
            reason = f"no answer within {DASK_CONNECT_TIMEOUT_S:g} s"
        raise InputError(f"cannot connect to the Dask scheduler at {host}:{port} ({reason})",
                         source="--scheduler") from None


def _handshake(address: str) -> None:
    """Open and close one Dask connection to ``address`` (with its protocol handshake) in a
    private event loop, within :data:`DASK_CONNECT_TIMEOUT_S`. Something that accepts the
    TCP connection but is no Dask scheduler (a proxy, another service) fails here, before a
    ``Client`` exists: a half-made client would hang on closing and print a traceback."""
    import asyncio

    from distributed.comm import connect

    async def once():
        comm = await connect(address, timeout=DASK_CONNECT_TIMEOUT_S)
        await comm.close()

    try:
        asyncio.run(asyncio.wait_for(once(), DASK_CONNECT_TIMEOUT_S + 1.0))
    except (Exception, asyncio.CancelledError) as exc:  # noqa: BLE001 - any failure: no
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if isinstance(exc, (TimeoutError, asyncio.TimeoutError)):
            text = f"no Dask answer within {DASK_CONNECT_TIMEOUT_S:g} s"
        elif isinstance(exc, MemoryError):
            text = "what answers there does not speak the Dask protocol"
        raise InputError(f"cannot connect to the Dask scheduler at {address} ({text})",
                         source="--scheduler") from None


def connect_dask(address: str):
    """A ``distributed.Client`` for ``address``, or an :class:`InputError` naming
    ``--scheduler`` within about :data:`DASK_CONNECT_TIMEOUT_S` (twice that for a scheduler
    that accepts the connection, then stops answering)."""
    try:
        from distributed import Client
    except ImportError:
        raise InputError(
            "needs dask.distributed, which is not installed (pip install 'mjroll[cluster]')",
            source="--scheduler",
        ) from None
    _probe_scheduler(address)
    _handshake(address)
    try:
        return Client(address, timeout=DASK_CONNECT_TIMEOUT_S, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - the scheduler went away since the handshake
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"cannot connect to the Dask scheduler at {address} ({text})",
                         source="--scheduler") from None


def _run_dask(
    specs: Sequence[RunSpec], runner, client, batch: int = 1
) -> Iterator[tuple[RunSpec, dict]]:
    from distributed import as_completed as dask_as_completed

    futures: dict = {}
    try:
        # Unique task keys: a scheduler shared with earlier sweeps must not hand back an
        # old (possibly failed) task's result.
        tag = uuid.uuid4().hex[:8]
        if batch <= 1:
            futures = {
                client.submit(execute, spec, runner, key=f"mjroll-run-{spec.key}-{tag}",
                              pure=False, retries=0): [spec]
                for spec in specs
            }
        else:
            futures = {
                client.submit(execute_batch, chunk, runner,
                              key=f"mjroll-batch-{chunk[0].key}-{tag}", pure=False,
                              retries=0): chunk
                for chunk in _batches(specs, batch)
            }
        for fut in dask_as_completed(list(futures), loop=client.loop):
            chunk = futures[fut]
            try:
                value = fut.result()
                outcomes = [value] if batch <= 1 else value
            except Exception as exc:  # noqa: BLE001 - KilledWorker, lost connection, ...
                outcomes = [_failure(spec, RuntimeError(f"Dask task failed: {exc!r}"))
                            for spec in chunk]
            yield from zip(chunk, outcomes)
    finally:
        if futures:
            client.cancel(list(futures))
        client.close()


# ---------------------------------------------------------------------------------------
# The sweep
# ---------------------------------------------------------------------------------------

@dataclasses.dataclass
class SweepResult:
    """What a sweep did: the results table and how many runs ran, were skipped, failed."""

    results: pd.DataFrame
    out_dir: Path
    n_runs: int
    n_skipped: int
    n_ran: int
    n_failed: int
    failed: list[dict]

    def to_dict(self) -> dict:
        return {
            "out_dir": str(self.out_dir), "runs": self.n_runs, "skipped": self.n_skipped,
            "ran": self.n_ran, "failed": self.n_failed,
            "failures": [{"key": f["key"], "error": f["error"]} for f in self.failed],
        }


def run_dir(out_dir: Path, spec: RunSpec) -> Path:
    return Path(out_dir) / "runs" / spec.key


def read_record(out_dir: Path, spec: RunSpec) -> dict | None:
    """The stored record of a run, or None if there is none (or it is unreadable)."""
    path = run_dir(out_dir, spec) / RECORD_NAME
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if record.get("key") == spec.key else None


def _is_done(out_dir: Path, spec: RunSpec, record: dict | None) -> bool:
    """Finished with identical inputs (and with its time series, if the spec wants it)."""
    if record is None or record.get("status") != "ok":
        return False
    return not spec.keep_timeseries or (run_dir(out_dir, spec) / "timeseries.parquet").is_file()


def write_record(out_dir: Path, spec: RunSpec, outcome: dict) -> dict:
    """Write a finished run's files; ``run.json`` last, so its presence means complete."""
    rdir = run_dir(out_dir, spec)
    record = {
        "key": spec.key, "status": outcome["status"], "inputs": spec.inputs(),
        "mjroll_version": spec.mjroll_version,
    }
    with transaction():   # a run's files appear together, run.json last
        if outcome["status"] == "ok":
            if "loss_power" in outcome:
                write_parquet(rdir / LOSS_SERIES_NAME, outcome["loss_power"])
            if "timeseries" in outcome:
                from mjroll import run

                run.write_outputs(run.RunResult(outcome["summary"], outcome["timeseries"]),
                                  rdir)
            record["summary"] = outcome["summary"]
        else:
            record.update({k: outcome[k] for k in ("error", "error_type", "traceback_tail")})
        # the record as written (floats rounded as in every JSON file): a finished sweep's
        # table and a resumed one's, read back from run.json, hold the same numbers
        record = rounded(record)
        write_json(rdir / RECORD_NAME, record)
    return record


def prepare_out_dir(out_dir: str | os.PathLike, option: str = "--out") -> Path:
    """Check the sweep directory (:func:`mjroll.output.check_output_dir`): a path that is a
    file or cannot be written is an InputError. Nothing is created here: the first finished
    run creates ``out_dir/runs/<key>``, so a sweep that fails to start leaves nothing."""
    return check_output_dir(out_dir, option)


def _minutes(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.0f} min"


def _warmups(specs: Sequence[RunSpec]) -> list:
    """The kernel sets ``specs`` need, as (name, start, estimate_s): the multibody
    callback's and the K&C-map vehicle's."""
    out = []
    models = {s.model for s in specs}
    if "multibody" in models:
        from mjroll.multibody import sim as mb

        out.append(("multibody-callback", mb.kernel_warmup, mb.COMPILE_ESTIMATE_S["callback"]))
    if "kcmap" in models:
        from mjroll.kcmap import sim as ks

        out.append(("kcmap", ks.kernel_warmup, ks.COMPILE_ESTIMATE_S))
    return out


def _compile_before_the_workers(specs: Sequence[RunSpec]) -> None:
    """The compiled kernels compiled once, here, before the local workers start (they then
    load them from the disk cache): on an empty cache every worker would otherwise compile
    them at once, and say so where no one sees it (a worker's stderr)."""
    for _, start, _ in _warmups(specs):
        warm = start()
        if warm is not None:
            warm.wait()


def build_maps(item) -> str:
    """Derive (or load) the K&C maps of ``item``, a (vehicle, suspension variant or None)
    pair (:func:`mjroll.kcmap.maps.vehicle_maps`, kept on disk); the worker task of
    :func:`prebuild_maps`."""
    from mjroll.kcmap.maps import vehicle_maps

    vehicle, suspension = item
    return vehicle_maps(vehicle, suspension).key


def prebuild_maps(specs: Sequence[RunSpec], workers: int,
                  log: Callable[[str], None] | None = None) -> None:
    """:func:`prebuild_suspensions` of the K&C-map vehicle's runs in ``specs``."""
    from mjroll.vehicle import load_vehicle

    loaded: dict = {}
    pairs = []
    for s in specs:
        if s.model != "kcmap":
            continue
        veh = s.vehicle_obj
        if veh is None:
            if s.vehicle not in loaded:
                loaded[s.vehicle] = load_vehicle(s.vehicle)
            veh = loaded[s.vehicle]
        pairs.append((veh, getattr(s, "suspension", None) or None))
    prebuild_suspensions(pairs, workers, log)


def prebuild_suspensions(pairs, workers: int,
                         log: Callable[[str], None] | None = None) -> None:
    """Derive the K&C maps of the distinct suspensions of ``pairs`` ((vehicle, suspension
    variant or None) each) that are not in the disk cache yet (about 20 s each; a study
    that varies a bushing has one per sample) on up to ``workers`` processes, before the
    runs: else the workers, each starting with runs of the same suspension, would each
    derive its maps."""
    from mjroll.kcmap.maps import maps_cached, maps_key

    todo: dict = {}
    for veh, variant in pairs:
        if not maps_cached(veh, variant):
            todo.setdefault(maps_key(veh, variant), (veh, variant))
    if todo:
        prebuild("mjroll.sweep:build_maps", list(todo.values()), workers,
                 "K&C maps (one per suspension) on the multibody car's rig", log)


def prebuild(task: str, items: list, workers: int, what: str,
             log: Callable[[str], None] | None = None) -> None:
    """``task`` (a worker function, ``module:name``) on each of ``items`` on up to
    ``workers`` processes, what it builds kept in the disk cache for the runs (with no
    disk cache there is nothing to share: the runs build their own). ``what`` names the
    items in the log ("tyre models (one per ...)")."""
    import time

    from mjroll.errors import MjrollError
    from mjroll.resources import cache_root
    from mjroll.workers import WorkerDied, WorkerPool

    if cache_root() is None or not items:
        return
    n = max(1, min(workers, len(items)))
    if log:
        log(f"building or loading {len(items)} {what} on {n} process{'es' if n > 1 else ''}")
    done, last = 0, time.monotonic()
    try:
        with WorkerPool(n, initializer=None) as pool:
            for _, ok, _value in pool.imap_unordered(task, items):
                if not ok:     # the run itself will build it, and report what went wrong
                    break
                done += 1
                if log and (time.monotonic() - last >= 5.0 or done == len(items)):
                    last = time.monotonic()
                    log(f"{done} of {len(items)} {what.split(' (')[0]} ready")
    except WorkerDied as exc:
        raise MjrollError(f"the worker processes cannot start: {exc}") from None


def _compile_s(specs: Sequence[RunSpec]) -> float:
    """The expected duration of :func:`_compile_before_the_workers` [s]: the kernels'
    compile when they are not in the disk cache yet, else nothing."""
    from mjroll import compiled

    return sum(0.0 if compiled.compiled_before(name) else est
               for name, _, est in _warmups(specs))


def default_workers(specs: Sequence[RunSpec]) -> int:
    """Worker processes for ``specs`` when the user names none: one per CPU, unless the
    runs are estimated to take less than :data:`WORKER_START_S` per extra worker (then the
    driving process runs them: a worker would cost more to start than it saves)."""
    cpus = os.cpu_count() or 1
    work = sum(estimated_cost_s(s) for s in specs)
    return cpus if cpus > 1 and work > 2.0 * WORKER_START_S else 1


def expected_wall_s(specs: Sequence[RunSpec], workers: int) -> float:
    """The wall time ``specs`` are expected to take on ``workers`` local workers of a 2-core
    machine [s]: the longest-first schedule's makespan, at least the longest run, from the
    measured costs (:func:`estimated_cost_s`) and the workers' start."""
    costs = sorted((estimated_cost_s(s) for s in specs), reverse=True)
    if not costs:
        return 0.0
    w = max(1, min(int(workers), len(costs)))
    loads = [0.0] * w
    for c in costs:
        loads[loads.index(min(loads))] += c
    return max(loads) + (WORKER_START_S if w > 1 else 0.0)


def estimated_cost_s(spec: RunSpec) -> float:
    """Estimated compute of a run [s] (:data:`RUN_COST_S`), for progress estimates."""
    fixed, per_s = RUN_COST_S.get(spec.model, (0.1, 1e-3))
    return fixed + per_s * _duration_s(spec)


def _duration_s(spec: RunSpec) -> float:
    if spec.cycle_obj is not None:
        return float(spec.cycle_obj.duration_s)
    from mjroll.cycles import load_cycle

    try:
        return float(load_cycle(spec.cycle).duration_s)
    except MjrollError:
        return 0.0


def run_sweep(
    specs: Sequence[RunSpec],
    out_dir: str | os.PathLike,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    runner: str | Callable = "mjroll.sweep:run_spec",
    progress: Callable[[int, int, int], None] | None = None,
    log: Callable[[str], None] | None = None,
    force: bool = False,
    batch: int = 1,
    then_what: str = "",
    then_s: float = 0.0,
) -> SweepResult:
    """Run every spec not already finished in ``out_dir``; write records and results tables.

    ``workers``: local worker processes (default: :func:`default_workers`, the number of
    CPUs unless the runs are too short to pay for starting workers; at most the number of
    runs to do); 1 runs in this process. ``scheduler``: address of a Dask distributed
    scheduler (``tcp://host:port``); the runs go there instead. ``progress(done, total,
    failed)`` is called after each run; ``log(message)`` for what the sweep decides (skips).
    ``force`` re-runs finished runs too (the key holds the mjroll version, not the code, so
    a development build needs it after a change). ``batch``: runs per task (a worker
    process or a Dask task runs that many in turn, :func:`execute_batch`; for runs much
    shorter than a task's round trip); each run's record is still written as it arrives.
    Runs on local workers expected to take a minute or more are announced with their
    expected duration (:func:`expected_wall_s`), ``then_s`` seconds added for what the
    caller does after them (``then_what``).
    Returns a :class:`SweepResult`; a failed run is recorded with its error and does not
    stop the others.
    """
    out_dir = prepare_out_dir(out_dir)
    log = log or (lambda message: None)
    records: dict[str, dict] = {}
    todo: list[RunSpec] = []
    n_retry = 0
    for spec in specs:
        record = None if force else read_record(out_dir, spec)
        if _is_done(out_dir, spec, record):
            records[spec.key] = record
        else:
            n_retry += record is not None and record.get("status") != "ok"
            todo.append(spec)
    n_skipped = len(specs) - len(todo)
    if n_skipped:
        log(f"skipping {n_skipped} of {len(specs)} runs already finished with identical "
            f"inputs in {out_dir}")
    if n_retry:
        log(f"retrying {n_retry} runs that failed before")

    # Longest runs first (their estimated cost, stable for equal costs): the short ones then
    # fill the workers at the end instead of one long run finishing alone. The results table
    # stays in grid order.
    order = sorted(todo, key=estimated_cost_s, reverse=True)
    if not todo:
        outcomes: Iterable = ()
    elif scheduler:
        # connected before anything is written: a bad address leaves nothing behind
        outcomes = _run_dask(order, runner, connect_dask(scheduler), batch)
    else:
        n = workers if workers is not None else default_workers(todo)
        if n < 1:
            raise InputError(f"must be at least 1, got {n}", source="--workers")
        n = min(n, -(-len(todo) // max(1, batch)))
        expected = expected_wall_s(todo, n) + then_s + (_compile_s(todo) if n > 1 else 0.0)
        if expected >= 60.0:
            log(f"{len(todo)} runs on {n} worker{'s' if n > 1 else ''}"
                f"{', then ' + then_what if then_what else ''}: expected about "
                f"{_minutes(expected)} (their cost measured on a 2-core machine)")
        if n > 1:
            _compile_before_the_workers(todo)
            prebuild_maps(todo, n, log)
        outcomes = (_run_inline(order, runner) if n == 1 else
                    _run_processes(order, runner, n, tick=getattr(progress, "tick", None),
                                   batch=batch))

    failed = []
    done = 0
    if progress:
        if hasattr(progress, "plan"):
            progress.plan(todo, workers=1 if scheduler else min(
                workers or os.cpu_count() or 1, max(len(todo), 1)))
        progress(0, len(todo), 0)
    try:
        for spec, outcome in outcomes:
            records[spec.key] = write_record(out_dir, spec, outcome)
            if outcome["status"] != "ok":
                failed.append(outcome)
            done += 1
            if progress:
                if hasattr(progress, "record"):
                    progress.record(spec, outcome)
                progress(done, len(todo), len(failed))
    finally:
        # On Ctrl-C: stop the workers now; every finished run is already on disk.
        if hasattr(outcomes, "close"):
            outcomes.close()

    results = results_table(specs, records)
    result = SweepResult(results, out_dir, len(specs), n_skipped, len(todo), len(failed), failed)
    with transaction():   # the tables appear together
        write_csv(out_dir / "results.csv", results)
        write_parquet(out_dir / "results.parquet", results)
        write_json(out_dir / "sweep.json", {
            **result.to_dict(), "mjroll_version": __version__, "mjroll_build": BUILD,
            "grid": [dict(spec.inputs(), key=spec.key) for spec in specs],
        })
    return result


# ---------------------------------------------------------------------------------------
# Results table
# ---------------------------------------------------------------------------------------

def flatten_summary(summary: dict) -> dict:
    """One level of nesting flattened, the unit kept last.

    ``rolling_loss_by_wheel_J = {"FL": ..}`` -> ``rolling_loss_by_wheel_FL_J``;
    ``energy_audit_J = {"drive_work_J": ..}`` -> ``energy_audit_drive_work_J`` (the inner
    key's own unit wins); lists become JSON text.
    """
    flat = {}
    for key, value in summary.items():
        if isinstance(value, dict):
            base, _, unit = key.rpartition("_")
            if not (base and unit in _UNIT_SUFFIXES):
                base, unit = key, ""
            for sub, v in value.items():
                sub = str(sub)
                inner_has_unit = "_" in sub and sub.rpartition("_")[2] in _UNIT_SUFFIXES
                flat[f"{base}_{sub}" if inner_has_unit or not unit else f"{base}_{sub}_{unit}"] = v
        elif isinstance(value, (list, tuple)):
            flat[key] = json.dumps(value)
        else:
            flat[key] = value
    return flat


def results_table(specs: Sequence[RunSpec], records: dict[str, dict]) -> pd.DataFrame:
    """One row per spec: inputs, status, error, the summary's keys, rel_change_vs_reference.

    ``rel_change_vs_reference`` = (loss - loss_ref) / loss_ref with loss_ref the
    ``rolling_loss_J`` of the alignment-free run of the same cycle, model, tyre model and
    vehicle (NaN when that run is missing or failed).
    """
    rows = []
    for spec in specs:
        record = records.get(spec.key) or {"status": "not run"}
        row = {"run_key": spec.key, "status": record["status"], "error": record.get("error")}
        row.update(spec.inputs())
        # every row names its cycle the same way, finished or not: the built-in name or the
        # file's stem (the summary's name); the file itself is in cycle_file
        row["cycle"] = cycle_name(spec)
        row["cycle_file"] = "" if spec.cycle == row["cycle"] else spec.cycle
        row["vehicle"] = spec.vehicle or "builtin"
        for k, v in flatten_summary(record.get("summary") or {}).items():
            if k in ("vehicle", "cycle"):
                continue  # the input columns say which file and cycle
            row[k] = v
        rows.append(row)
    table = pd.DataFrame(rows)
    if "rolling_loss_J" not in table:
        table["rolling_loss_J"] = np.nan
    ref_loss = {
        spec.group(): float(table.loc[i, "rolling_loss_J"])
        for i, spec in enumerate(specs)
        if spec.is_reference and table.loc[i, "status"] == "ok"
    }
    loss = pd.to_numeric(table["rolling_loss_J"], errors="coerce").to_numpy(dtype=float)
    ref = np.array([ref_loss.get(spec.group(), np.nan) for spec in specs], dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        table["rel_change_vs_reference"] = (loss - ref) / ref
    return table


def cycle_name(spec: RunSpec) -> str:
    """A run's cycle as a person names it: the built-in name or the CSV file's stem."""
    from mjroll.cycles import builtin_name

    return builtin_name(spec.cycle) or Path(spec.cycle).stem


def load_loss_series(out_dir: str | os.PathLike, key: str) -> pd.DataFrame | None:
    """The 1 s loss-power series a sweep stored for run ``key`` (None if absent)."""
    path = Path(out_dir) / "runs" / key / LOSS_SERIES_NAME
    return pd.read_parquet(path) if path.is_file() else None
