"""Global sensitivity and uncertainty of the rolling loss: ``mjroll study sensitivity``.

How far does a finding move when the car, the tyre and the conditions vary within what is
known of them, and which inputs move it most? A study draws the inputs of many runs from
their ranges (:data:`PARAMETERS`; the default table :func:`default_table`, every range with
its published source in docs/sensitivity.md), runs them on the sweep engine
(:func:`mjroll.sweep.run_sweep`: local worker processes or a Dask cluster, every run kept
under the key of its inputs, so a study resumes), and reports per output
(:data:`OUTPUTS`) the 5-50-95 % band and the sensitivity indices:

* ``method="sobol"``: Saltelli's design on a scrambled Sobol' sequence, N (2 D + 2) runs
  for D parameters, and the first-order and total indices S1, ST (Saltelli et al. 2010,
  Jansen 1999) with bootstrap confidence intervals, and the second-order S2;
* ``method="morris"``: r Morris trajectories of D + 1 runs each on a 4-level grid, and the
  elementary effects' mean of absolute values mu*, its bootstrap interval, mu and sigma
  (Morris 1991, Campolongo et al. 2007): a screening of every parameter at a few runs each.

The designs and the estimators are SALib's (Herman & Usher 2017, Iwanaga et al. 2022), each
tested and cited; nothing of them is rewritten here.

A study's run is the ``mjroll run`` of the same values: everything not varied is taken as
``mjroll run`` takes it (the vehicle file, the tyre model, the static alignment, the tyres'
thermal start, ...), and a varied value goes where the run's own option or the vehicle
file's key puts it (:class:`Parameter`, ``kind``). Outputs that compare two states of one
sample:

* ``cold_start_penalty_rel``, ``cold_vs_thermal_off_rel``: the run's cold start against the
  warm start, and against thermal off, of the same sample; both come from the run itself
  (the thermal model integrates the counterfactual starts on the same mechanical run: exact
  for the half-car, from the time series for the multibody car, docs/thermal.md sec. 4);
* ``toe_effect_rel``: the sample's loss against the same sample with both axles at zero
  toe, E / E(toe 0) - 1; that is a second run, shared by every sample that differs only in
  its toe (in Saltelli's design, the rows that take only a toe from the other matrix).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mjroll.errors import InputError
from mjroll.sweep import BUILD, RunSpec, canonical_json, cycle_fingerprint

METHODS = ("sobol", "morris")
#: Morris's grid: 4 levels (the usual choice; Saltelli et al., Global Sensitivity Analysis:
#: The Primer, 2008, ch. 3), so a trajectory's step is 2/3 of each range.
MORRIS_LEVELS = 4
#: Bootstrap resamples of the confidence intervals (95 %).
RESAMPLES = 200
CONF_LEVEL = 0.95
#: Sample sizes a study takes: Sobol' N a power of 2 (the sequence's balance properties hold
#: for powers of 2), Morris r trajectories.
SAMPLES_LIMITS = {"sobol": (8, 65536), "morris": (2, 1000)}
DEFAULT_SAMPLES = {"sobol": 128, "morris": 8}


# ---------------------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Parameter:
    """One uncertain input: its name (as the CLI, the vehicle file or the summary name it),
    the default range [low, high] (uniform) with its source, and where a value goes.

    kind : ``"run"`` (an option of ``mjroll run``: the static alignment, the ambient, the
        cold inflation pressure), ``"vehicle"`` (a key of the vehicle file, ``body.mass_kg``:
        the sample's vehicle is the base vehicle with this key set, validated as the file
        is) or ``"route"`` (the surface's IRI).
    limits : the values a ``--vary`` range may take (checked before any work).
    models : the vehicle models whose default table holds it (None: every model).
    quantum : values are rounded to this step (a parameter whose every value needs its own
        tyre table: the rolling-resistance coefficient, at the EU label's resolution).
    """

    name: str
    low: float
    high: float
    unit: str
    source: str
    kind: str = "run"
    limits: tuple[float, float] = (-math.inf, math.inf)
    models: tuple[str, ...] | None = None
    route_only: bool = False
    tyre_models: tuple[str, ...] | None = None
    quantum: float | None = None
    distribution: str = "uniform"
    label: str = ""

    def with_range(self, low: float, high: float) -> Parameter:
        return dataclasses.replace(self, low=float(low), high=float(high),
                                   source="--vary (chosen for this study)")

    def to_dict(self) -> dict:
        return {"name": self.name, "low": self.low, "high": self.high, "unit": self.unit,
                "distribution": self.distribution, "source": self.source}

    def snap(self, x: np.ndarray) -> np.ndarray:
        """Values on the parameter's grid (``quantum``), kept in [low, high]."""
        if not self.quantum:
            return x
        q = self.quantum
        lo, hi = math.ceil(self.low / q - 1e-9), math.floor(self.high / q + 1e-9)
        k = np.clip(np.round(x / q), lo, hi)
        inv = round(1.0 / q)
        # a decimal step (1e-4): k / 10000 is the double nearest the decimal value, as a
        # file or the command line writes it
        return k / inv if abs(inv * q - 1.0) < 1e-12 else k * q


_ALIGN = "VW Passat B7 (2012) workshop data, 'Wheel Alignment Specified Values' (a front-drive \
midsize car, McPherson front, multi-link rear)"

#: Every parameter a study knows by name (a vehicle-file key not listed here is taken by its
#: dotted path too, :func:`parameter`). The ranges are the default table's.
PARAMETERS: dict[str, Parameter] = {p.name: p for p in (
    Parameter("toe_front_deg", 0.0, 1.0 / 6.0, "deg",
              f"{_ALIGN}: front total toe 10' +- 10', i.e. 0 to +10' per wheel",
              limits=(-5.0, 5.0), label="front toe"),
    Parameter("toe_rear_deg", 0.0, 1.0 / 6.0, "deg",
              f"{_ALIGN}: rear total toe +10' +- 10', i.e. 0 to +10' per wheel",
              limits=(-5.0, 5.0), label="rear toe"),
    Parameter("camber_front_deg", -1.0, 0.0, "deg",
              f"{_ALIGN}: front camber -30' +- 30'", limits=(-10.0, 10.0),
              label="front camber"),
    Parameter("camber_rear_deg", -1.0 - 50.0 / 60.0, -1.0 + 10.0 / 60.0, "deg",
              f"{_ALIGN}: rear camber -1 deg 20' +- 30'", limits=(-10.0, 10.0),
              label="rear camber"),
    Parameter("ambient_c", -7.0, 30.0, "degC",
              "the regulatory test temperatures: the low-temperature Type 6 test at "
              "-7 degC (UN Regulation No. 83, Annex 8) to the top of the Type 1 test's "
              "20-30 degC (UN R83, Annex 4a)", limits=(-40.0, 50.0), label="ambient"),
    Parameter("set_pressure_kPa", 157.5, 210.0, "kPa",
              "the cold inflation: from 25 % below the ISO 28580 test pressure, where a "
              "tyre-pressure monitor must warn (FMVSS No. 138, 49 CFR 571.138 S4.2), to the "
              "210 kPa the ISO 28580 test sets for a standard-load tyre",
              limits=(50.0, 600.0), label="cold inflation"),
    Parameter("body.mass_kg", 1936.0, 1936.0 + 5 * 68.0, "kg",
              "the paper's vehicle mass (Davari et al. 2017, Table 2) as the car in running "
              "order, to it plus five occupants of 68 kg (150 lb), the least gross vehicle "
              "weight rating 49 CFR 567.4(g)(3) allows a five-seat car before its rated "
              "cargo", kind="vehicle", limits=(100.0, 60000.0), models=("halfcar",),
              label="vehicle mass"),
    Parameter("body.cg_height_m", 0.506, round((1936.0 * 0.506 + 340.0 * 0.70) / 2276.0, 4),
              "m", "the paper's 0.506 m (Table 2), to the CG of the same car with the "
              "340 kg of occupants of the mass range seated 0.70 m above the road (chosen: "
              "a midsize SUV's seated occupant)", kind="vehicle", limits=(0.1, 3.0),
              models=("halfcar",), label="CG height"),
    Parameter("tyre.params.rrc_iso_target", 0.0065, 0.0104, "-",
              "the EU tyre label's rolling-resistance classes of C1 tyres, A (<= 6.5 N/kN) "
              "to E (9.1-10.5 N/kN) (Regulation (EU) 2020/740, Annex I, Part A), on the "
              "label's 0.1 N/kN resolution (10.4: Morris's four levels then fall on it)",
              kind="vehicle", limits=(0.001, 0.099), tyre_models=("ebm",), quantum=1e-4,
              label="ISO RRC"),
    Parameter("tyre.thermal.h0_W_per_m2K", 8.0, 14.0, "W/(m^2 K)",
              "the standstill coefficient: radiation 4 eps sigma T^3 = 6.1-6.4 W/(m^2 K) at "
              "eps 0.90-0.95 and 310 K (Incropera et al. 2007, eq. 1.9) plus natural "
              "convection of 2-8 W/(m^2 K) (the low end of the 2-25 W/(m^2 K) of free "
              "convection of gases, Incropera Table 1.1; chosen for a tyre a few tens of "
              "kelvin above the air)", kind="vehicle", limits=(1.0, 50.0),
              label="still-air convection"),
    Parameter("tyre.thermal.convection_factor", 0.75, 1.25, "-",
              "the forced convection h = h0 + beta V^0.8: the turbulent flat plate "
              "(Incropera eq. 7.38) and McAdams' wind formula 7.2 V^0.78 differ by up to "
              "25 % (docs/thermal.md sec. 1)", kind="vehicle", limits=(0.25, 4.0),
              label="forced convection"),
    Parameter("tyre.thermal.tyre_mass_kg", 12.5, 14.5, "kg",
              "the tyre's heat capacity C_t = m c through its mass: 12.5-14.5 kg for "
              "235/75 R15 SL tyres (manufacturers' data sheets, docs/thermal.md sec. 2)",
              kind="vehicle", limits=(5.0, 30.0), label="tyre heat capacity"),
    Parameter("suspension.bushings.rear.LCA_B.axial_N_per_m", 0.125e6, 0.5e6, "N/m",
              "the rear lateral compliance steer, through the axial rate of the rear lower "
              "arm's rear bushing (with the front one's, what sets it: docs/kc.md): half to "
              "twice its 0.25 MN/m (chosen: the spread of a rubber bushing's rate between "
              "compounds of 50 and 70 Shore A, a factor 2.2 by Gent's hardness-modulus "
              "relation, Rubber Chem. Technol. 31:896, 1958), giving 0.049 to 0.016 deg/kN "
              "on the K&C rig (0.032 at 0.25 MN/m; docs/sensitivity.md), inside the "
              "0.01-0.05 deg/kN measured on production rear axles (Olschewski & Fang, World "
              "Electric Vehicle Journal 15(7):310, 2024); on a 25 kN/m grid (16 values over the "
              "range; Morris's four levels fall on it): each value is a suspension whose K&C "
              "maps the K&C-map vehicle derives once, about 20 s", kind="vehicle",
              limits=(1e5, 1e9), models=("multibody", "kcmap"), quantum=25e3,
              label="rear compliance steer"),
    Parameter("iri_m_per_km", 1.0, 2.7, "m/km",
              "the route's ISO 8608 surface scaled to this IRI: from a new pavement's "
              "(about 1 m/km, chosen) to the 170 in/mi = 2.7 m/km above which US highway "
              "statistics rate a pavement poor (FHWA, Highway Statistics, HPMS ride "
              "quality: good below 95 in/mi = 1.5 m/km)", kind="route", limits=(0.1, 20.0),
              route_only=True, label="road roughness"),
    # varied on request only (both axles at once, as the command line's --toe, --camber)
    Parameter("toe_deg", 0.0, 0.5, "deg", "--vary only", limits=(-5.0, 5.0),
              models=(), label="toe (both axles)"),
    Parameter("camber_deg", -1.0, 0.0, "deg", "--vary only", limits=(-10.0, 10.0),
              models=(), label="camber (both axles)"),
)}

ALIGNMENT_NAMES = ("toe_deg", "camber_deg", "toe_front_deg", "toe_rear_deg",
                   "camber_front_deg", "camber_rear_deg")
TOE_NAMES = ("toe_deg", "toe_front_deg", "toe_rear_deg")


def default_table(model: str, route: bool = False, tyre_model: str = "ebm") -> list[Parameter]:
    """The default parameter table of a study of ``model`` (a route study adds the road's
    roughness); a parameter of one tyre model only (the EBM's ISO coefficient) is left out
    for another."""
    out = []
    for p in PARAMETERS.values():
        if p.models is not None and model not in p.models:
            continue
        if p.route_only and not route:
            continue
        if p.tyre_models is not None and tyre_model not in p.tyre_models:
            continue
        out.append(p)
    return out


def parameter(name: str) -> Parameter:
    """The :class:`Parameter` named ``name``: one of :data:`PARAMETERS`, or any numeric key
    of the vehicle file by its dotted path (``axle.front.stiffness_N_per_m``)."""
    if name in PARAMETERS:
        return PARAMETERS[name]
    from mjroll.vehicle import default_vehicle

    head = name.split(".")[0]
    if "." in name and head in default_vehicle().to_dict() | {"tyre": 1}:
        return Parameter(name, math.nan, math.nan, "(the vehicle file's)", "--vary",
                         kind="vehicle", models=(), label=name)
    known = ", ".join(PARAMETERS)
    raise InputError(f"unknown parameter {name!r} (known: {known}, or a key of the vehicle "
                     "file by its path, e.g. axle.front.stiffness_N_per_m)", source="--vary")


def parse_vary(text: str) -> Parameter:
    """``NAME=LOW:HIGH`` -> the :class:`Parameter` with that range (checked: two finite
    numbers, LOW < HIGH, both within the parameter's limits)."""
    name, sep, rng = str(text).partition("=")
    lo_text, sep2, hi_text = rng.partition(":")
    if not (sep and sep2 and name.strip()):
        raise InputError(f"expected NAME=LOW:HIGH, got {text!r}", source="--vary")
    p = parameter(name.strip())
    try:
        lo, hi = float(lo_text), float(hi_text)
    except ValueError:
        raise InputError(f"{text!r}: LOW and HIGH must be numbers", source="--vary") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
        raise InputError(f"{text!r}: needs finite LOW < HIGH", source="--vary")
    a, b = p.limits
    if not (a <= lo and hi <= b):
        raise InputError(f"{text!r}: {p.name} must lie in {a:g}..{b:g} {p.unit}",
                         source="--vary")
    if p.quantum and math.floor(hi / p.quantum + 1e-9) < math.ceil(lo / p.quantum - 1e-9):
        raise InputError(f"{text!r}: no value on {p.name}'s {p.quantum:g} grid in the range",
                         source="--vary")
    return p.with_range(lo, hi)


# ---------------------------------------------------------------------------------------
# Outputs
# ---------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Output:
    name: str
    label: str
    unit: str
    scale: float = 1.0          # for people: J -> kJ, relative -> %
    shown_unit: str = ""


OUTPUTS: dict[str, Output] = {o.name: o for o in (
    Output("rolling_loss_J", "rolling loss", "J", 1e-3, "kJ"),
    Output("rolling_loss_rel_diff", "loss against the conventional approach", "-", 100.0, "%"),
    Output("cold_start_penalty_rel", "cold start against warm start", "-", 100.0, "%"),
    Output("cold_vs_thermal_off_rel", "cold start against thermal off", "-", 100.0, "%"),
    Output("toe_effect_rel", "toe effect: against the same sample at zero toe", "-", 100.0,
           "%"),
    Output("drive_work_J", "drive work", "J", 1e-3, "kJ"),
)}


def summary_outputs(summary: dict) -> dict[str, float]:
    """The study's outputs one run gives by itself (the toe effect needs its partner)."""
    out = {}
    for k in ("rolling_loss_J", "rolling_loss_rel_diff", "cold_start_penalty_rel",
              "cold_vs_thermal_off_rel"):
        if isinstance(summary.get(k), (int, float)):
            out[k] = float(summary[k])
    audit = summary.get("energy_audit_J")
    if isinstance(audit, dict) and isinstance(audit.get("drive_work_J"), (int, float)):
        out["drive_work_J"] = float(audit["drive_work_J"])
    return out


# ---------------------------------------------------------------------------------------
# The study's inputs and its runs
# ---------------------------------------------------------------------------------------

@dataclasses.dataclass
class Study:
    """What a study is: the method and size, the model and its subject (a cycle or a route),
    the varied parameters and everything held fixed (as ``mjroll run`` takes it).

    cycle : a built-in cycle or a cycle CSV path (None for a route study).
    route : a route (file or example) with its surface options ``route_options``
        (``roughness``, ``seed``, ``surface``, ``track_m``, ``cycle`` (its speed trace),
        ``speed_limit_kmh``), or None.
    vehicle : a vehicle TOML path or None (the built-in SUV).
    thermal : the fixed tyre thermal conditions (mode, ambient, tyre start, set pressure),
        a dict of :class:`mjroll.tyre.thermal.ThermalConditions` fields.
    alignment_deg : the fixed static alignment (toe/camber front/rear) [deg].
    """

    method: str
    model: str
    params: list[Parameter]
    samples: int
    seed: int = 1
    cycle: str | None = None
    route: str | None = None
    route_options: dict = dataclasses.field(default_factory=dict)
    vehicle: str | None = None
    tyre_model: str | None = None
    suspension: str | None = None
    thermal: dict = dataclasses.field(default_factory=lambda: {"mode": "cold"})
    alignment_deg: dict = dataclasses.field(default_factory=lambda: {
        "toe_front_deg": 0.0, "toe_rear_deg": 0.0, "camber_front_deg": 0.0,
        "camber_rear_deg": 0.0})

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.params]

    def problem(self) -> dict:
        """SALib's problem definition."""
        return {"num_vars": len(self.params), "names": self.names,
                "bounds": [[p.low, p.high] for p in self.params]}

    def n_rows(self) -> int:
        d = len(self.params)
        return self.samples * (2 * d + 2) if self.method == "sobol" else self.samples * (d + 1)

    def to_dict(self) -> dict:
        return {"method": self.method, "model": self.model, "samples": self.samples,
                "seed": self.seed, "cycle": self.cycle, "route": self.route,
                "route_options": self.route_options, "vehicle": self.vehicle,
                "tyre_model": self.tyre_model, "suspension": self.suspension,
                "thermal": self.thermal, "alignment_deg": self.alignment_deg,
                "parameters": [p.to_dict() for p in self.params],
                "rows": self.n_rows(), "morris_levels": MORRIS_LEVELS,
                "second_order": self.method == "sobol"}


@dataclasses.dataclass(frozen=True)
class SampleSpec(RunSpec):
    """A study's run: a :class:`mjroll.sweep.RunSpec` with the sample's values
    (``values``: (name, value) pairs, in the records and the results table), the tyre's
    start (``set_pressure_kPa``, ``tyre_start_c``), the multibody suspension variant and,
    for a route study, the route with its surface (``route_ref``, loaded and kept by each
    worker) and the surface's IRI."""

    values: tuple = ()
    set_pressure_kPa: float | None = None
    tyre_start_c: float | None = None
    suspension: str | None = None
    route_ref: tuple | None = None
    iri_m_per_km: float | None = None
    zero_toe: bool = False

    def inputs(self) -> dict:
        d = super().inputs()
        d.update({"set_pressure_kPa": self.set_pressure_kPa, "tyre_start_c": self.tyre_start_c,
                  "suspension": self.suspension, "iri_m_per_km": self.iri_m_per_km,
                  "zero_toe_partner": self.zero_toe})
        d.update({f"x_{k}": v for k, v in self.values})
        return d


def check_study(study: Study) -> None:
    """Every limit checked before any work: method, size, model, the parameters (known,
    for this model, not also fixed), their ranges' ends as whole inputs (the vehicle at both
    ends of each vehicle-file range is built and validated as the file would be)."""
    from mjroll.run import MODELS

    if study.method not in METHODS:
        raise InputError(f"unknown method {study.method!r} (choose from "
                         f"{', '.join(METHODS)})", source="--method")
    lo, hi = SAMPLES_LIMITS[study.method]
    n = study.samples
    if not lo <= n <= hi or (study.method == "sobol" and n & (n - 1)):
        what = "a power of 2 " if study.method == "sobol" else ""
        raise InputError(f"must be {what}in {lo}..{hi} for --method {study.method}, got {n}",
                         source="--samples")
    if study.model not in MODELS:
        raise InputError(f"unknown model {study.model!r} (known: {', '.join(MODELS)})",
                         source="--model")
    if study.model == "conventional":
        raise InputError("the conventional approach is every run's reference, not a model "
                         "to study (use halfcar, kcmap or multibody)", source="--model")
    if not study.params:
        raise InputError("no parameter to vary (the default table of this model is empty)",
                         source="--vary")
    seen = set()
    mode = str(study.thermal.get("mode", "cold"))
    for p in study.params:
        if p.name in seen:
            raise InputError(f"{p.name} is varied twice", source="--vary")
        seen.add(p.name)
        if p.route_only and study.route is None:
            raise InputError(f"{p.name} needs a route (--route)", source="--vary")
        if p.name in ("toe_deg", "camber_deg"):
            what = p.name.split("_")[0]
            clash = [q for q in (f"{what}_front_deg", f"{what}_rear_deg") if q in seen
                     or q in [r.name for r in study.params]]
            if clash:
                raise InputError(f"{p.name} sets both axles; do not vary {clash[0]} too",
                                 source="--vary")
        if p.name == "ambient_c" and mode == "off":
            raise InputError("the ambient temperature has no effect with --thermal off",
                             source="--vary")
        if p.name == "set_pressure_kPa" and mode != "cold":
            raise InputError("the cold inflation pressure applies to a cold start (not with "
                             "--warm-start or --thermal off)", source="--vary")
    ds = [p.name for p in study.params]
    for p in study.params:
        if p.kind == "vehicle":
            for v in (p.low, p.high):
                vehicle_for(study, {p.name: v})
    if "ambient_c" in ds and study.thermal.get("ambient_c") is not None:
        raise InputError("ambient_c is varied; do not fix it with --ambient-c too",
                         source="--ambient-c")
    if "set_pressure_kPa" in ds and study.thermal.get("set_pressure_kPa") is not None:
        raise InputError("set_pressure_kPa is varied; do not fix it with --set-pressure-kpa",
                         source="--set-pressure-kpa")


# -- the sample's vehicle --------------------------------------------------------------------
_VEHICLES: dict = {}


def _base_vehicle_dict(path: str | None) -> dict:
    from mjroll.vehicle import load_vehicle

    return load_vehicle(path).to_dict()


def vehicle_for(study: Study, values: dict):
    """The vehicle of a sample: the study's vehicle with the varied vehicle-file keys set
    (``body.mass_kg`` -> ``[body] mass_kg``), validated as a vehicle file is (an
    :class:`InputError` naming ``--vary`` and the key for a value it refuses); one object
    per distinct set in this process."""
    keys = tuple(sorted((k, float(v)) for k, v in values.items()
                        if _kind(k) == "vehicle"))
    ck = (study.vehicle, keys, study.model)     # the model's own check is part of it
    got = _VEHICLES.get(ck)
    if got is not None:
        return got
    from mjroll.vehicle import load_vehicle, vehicle_from_dict

    if not keys:
        got = load_vehicle(study.vehicle)
    else:
        d = _base_vehicle_dict(study.vehicle)
        for name, v in keys:
            node = d
            *path, leaf = name.split(".")
            for part in path:
                node = node.setdefault(part, {})
                if not isinstance(node, dict):
                    raise InputError(f"{name} is not a key of the vehicle file", source="--vary")
            if leaf not in node and not name.startswith(("tyre.thermal.", "tyre.params.",
                                                          "suspension.bushings.")):
                raise InputError(f"{name} is not a key of the vehicle file", source="--vary")
            node[leaf] = v
        from mjroll.vehicle import default_vehicle

        try:
            got = vehicle_from_dict(d, source=study.vehicle or "builtin",
                                    base=default_vehicle())
        except InputError as exc:
            raise InputError(f"{', '.join(f'{k}={v:g}' for k, v in keys)}: {exc}",
                             source="--vary") from None
    check = _model_vehicle_check(study.model)
    if check is not None:
        try:
            check(got)
        except InputError as exc:
            raise InputError(f"{', '.join(k for k, _ in keys) or 'the vehicle'}: {exc}",
                             source="--vary") from None
    if len(_VEHICLES) >= 512:
        _VEHICLES.pop(next(iter(_VEHICLES)))
    _VEHICLES[ck] = got
    return got


def _model_vehicle_check(model: str):
    """The vehicle model's own check of a vehicle, ``check_vehicle(vehicle)`` in its module
    (the multibody car's: the MJCF is built for one body), or None."""
    from mjroll.run import MODELS

    import importlib

    ref = MODELS.get(str(model).lower())
    if ref is None:
        return None
    return getattr(importlib.import_module(ref.partition(":")[0]), "check_vehicle", None)


def _kind(name: str) -> str:
    p = PARAMETERS.get(name)
    if p is not None:
        return p.kind
    return "vehicle" if "." in name else "run"


def _vehicle_fp(vehicle) -> str:
    return hashlib.sha256(canonical_json(vehicle.to_dict()).encode()).hexdigest()


# -- the design -----------------------------------------------------------------------------
def design(study: Study) -> np.ndarray:
    """The sample matrix (rows x D) of the study's method, SALib's, in the parameters' units
    (values on a parameter's grid where it has one). The Sobol' rows of N are the first rows
    of 2N (the sequence is extended, not redrawn), so a larger study reuses the runs of a
    smaller one with the same seed."""
    problem = study.problem()
    if study.method == "sobol":
        from SALib.sample import sobol

        x = sobol.sample(problem, study.samples, calc_second_order=True, scramble=True,
                         seed=study.seed)
    else:
        from SALib.sample import morris

        x = morris.sample(problem, study.samples, num_levels=MORRIS_LEVELS, seed=study.seed)
    x = np.array(x, dtype=float)
    for j, p in enumerate(study.params):
        x[:, j] = p.snap(x[:, j])
    return x


def row_roles(study: Study) -> list[str]:
    """What each design row is: Sobol' ``A``, ``AB:NAME`` (A with NAME from B), ``BA:NAME``,
    ``B``; Morris ``trajectory k, point j``."""
    d = len(study.params)
    if study.method == "sobol":
        one = (["A"] + [f"AB:{n}" for n in study.names] + [f"BA:{n}" for n in study.names]
               + ["B"])
        return one * study.samples
    return [f"trajectory {k}, point {j}" for k in range(study.samples) for j in range(d + 1)]


def band_rows(study: Study) -> np.ndarray:
    """The rows the bands are taken over: Sobol' A and B (2N rows drawn independently from
    the inputs' distribution; the cross rows repeat their columns), Morris every point."""
    n = study.n_rows()
    if study.method == "sobol":
        k = 2 * len(study.params) + 2
        idx = np.arange(n).reshape(-1, k)
        return np.sort(np.concatenate([idx[:, 0], idx[:, -1]]))
    return np.arange(n)


# -- specs ----------------------------------------------------------------------------------
def _route_ref(study: Study) -> tuple | None:
    if study.route is None:
        return None
    o = study.route_options
    return (str(study.route), o.get("roughness"), int(o.get("seed", 1)), o.get("surface"),
            float(o.get("track_m", 1.6)), o.get("cycle"), o.get("speed_limit_kmh"))


def subject_fingerprint(study: Study) -> dict:
    """The study's subject by content: a cycle's name and trace; a route's file (or
    example) bytes with its surface options (and the surface file's bytes)."""
    if study.route is None:
        return {"cycle": cycle_fingerprint(study.cycle)}
    from mjroll.road import EXAMPLES
    from mjroll.resources import data_file

    key = str(study.route).strip().lower()
    path = (data_file("roads", EXAMPLES[key]) if key in EXAMPLES
            and not Path(study.route).exists() else Path(study.route))
    o = dict(study.route_options)
    doc = {"route": path.name, "route_sha256": _file_sha(path), "options": o}
    if o.get("surface"):
        doc["surface_sha256"] = _file_sha(o["surface"])
    if o.get("cycle"):
        doc["speed_cycle"] = cycle_fingerprint(o["cycle"])
    return doc


def _file_sha(path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def _spec(study: Study, values: dict, subject_fp: dict, zero_toe: bool = False,
          cycle_obj=None) -> SampleSpec:
    al = dict(study.alignment_deg)
    for name in ALIGNMENT_NAMES:
        if name in values:
            if name in ("toe_deg", "camber_deg"):
                what = name.split("_")[0]
                al[f"{what}_front_deg"] = al[f"{what}_rear_deg"] = float(values[name])
            else:
                al[name] = float(values[name])
    if zero_toe:
        al["toe_front_deg"] = al["toe_rear_deg"] = 0.0
    al = {k: (0.0 if v == 0.0 else float(v)) for k, v in al.items()}
    th = dict(study.thermal)
    mode = str(th.get("mode", "cold"))
    ambient = values.get("ambient_c", th.get("ambient_c"))
    pressure = values.get("set_pressure_kPa", th.get("set_pressure_kPa"))
    vehicle = vehicle_for(study, values)
    iri = values.get("iri_m_per_km")
    route = _route_ref(study)
    subject = study.cycle if route is None else route[0]
    doc = {
        "study_run": 1, "subject": subject_fp, "model": study.model,
        "tyre_model": study.tyre_model, "alignment_deg": al,
        "vehicle": _vehicle_fp(vehicle), "suspension": study.suspension,
        "thermal": {"mode": mode, "ambient_c": None if ambient is None else float(ambient),
                    "tyre_start_c": th.get("tyre_start_c"),
                    "set_pressure_kPa": None if pressure is None else float(pressure)},
        "iri_m_per_km": None if iri is None else float(iri), "mjroll_version": BUILD,
    }
    key = hashlib.sha256(canonical_json(doc).encode()).hexdigest()[:20]
    if route is None:
        from mjroll.cycles import builtin_name

        if builtin_name(str(study.cycle)) is None:
            subject = str(Path(study.cycle).resolve())
        else:
            subject = builtin_name(str(study.cycle))
            cycle_obj = None
    return SampleSpec(
        cycle=subject, model=study.model, tyre_model=study.tyre_model,
        vehicle=study.vehicle, key=key, mjroll_version=BUILD, thermal=mode,
        ambient_c=None if ambient is None else float(ambient), cycle_obj=cycle_obj,
        vehicle_obj=vehicle, keep_loss_series=False,
        values=tuple((k, float(v)) for k, v in values.items()),
        set_pressure_kPa=None if pressure is None else float(pressure),
        tyre_start_c=th.get("tyre_start_c"), suspension=study.suspension, route_ref=route,
        iri_m_per_km=None if iri is None else float(iri), zero_toe=zero_toe, **al)


def needs_toe_partner(study: Study) -> bool:
    """Whether the toe effect is an output: a toe is varied or fixed away from zero."""
    return (any(p.name in TOE_NAMES for p in study.params)
            or bool(study.alignment_deg.get("toe_front_deg"))
            or bool(study.alignment_deg.get("toe_rear_deg")))


@dataclasses.dataclass
class Plan:
    """A study's design and runs: the sample matrix ``x``, each row's run key and its
    zero-toe partner's (None without a toe effect), and the distinct runs ``specs`` in the
    order they should go to the workers (runs sharing a tyre table together)."""

    study: Study
    x: np.ndarray
    keys: list[str]
    partners: list[str | None]
    specs: list[SampleSpec]


def plan(study: Study) -> Plan:
    """The design (:func:`design`) and its distinct runs (:class:`SampleSpec`)."""
    check_study(study)
    x = design(study)
    subject_fp = subject_fingerprint(study)
    toe = needs_toe_partner(study)
    # a cycle file is read once and its object shared by every run (one object travels with
    # each batch of runs, and a worker keeps what depends on the trace by its arrays)
    from mjroll.cycles import builtin_name, load_cycle

    cyc = (load_cycle(study.cycle) if study.cycle is not None
           and builtin_name(str(study.cycle)) is None else None)
    names = study.names
    by_key: dict[str, SampleSpec] = {}
    keys, partners = [], []
    for row in x.tolist():
        values = dict(zip(names, row))
        s = _spec(study, values, subject_fp, cycle_obj=cyc)
        by_key.setdefault(s.key, s)
        keys.append(s.key)
        if toe:
            # the partner's own values: the sample's, its toes at zero (so a partner
            # shared by several rows reads the same whichever made it)
            zv = {k: (0.0 if k in TOE_NAMES else v) for k, v in values.items()}
            z = _spec(study, zv, subject_fp, zero_toe=True, cycle_obj=cyc)
            z = by_key.setdefault(z.key, z)
            partners.append(z.key)
        else:
            partners.append(None)
    # runs with the same tyre (its parameters: one table each) next to each other, so a
    # worker's batch builds or loads it once; otherwise in design order
    order = sorted(by_key.values(), key=lambda s: _tyre_group(s))
    return Plan(study, x, keys, partners, order)


def _tyre_group(spec: SampleSpec) -> str:
    return repr(spec.vehicle_obj.tyre.params) if spec.vehicle_obj is not None else ""


# ---------------------------------------------------------------------------------------
# One run (in a worker)
# ---------------------------------------------------------------------------------------

_ROUTES: dict = {}


def _route(ref: tuple, iri: float | None):
    """The route of a route study with its surface (scaled to ``iri``), kept per process."""
    key = (ref, iri)
    got = _ROUTES.get(key)
    if got is None:
        from mjroll.road import prepare_route

        name, roughness, seed, surface, track, _, _ = ref
        if iri is not None and not (roughness or surface):
            roughness = "C"        # the realisation scaled to the IRI (docs/sensitivity.md)
        got = prepare_route(name, roughness=roughness, seed=seed, surface=surface,
                            track_m=track, iri_m_per_km=iri)
        if len(_ROUTES) >= 8:
            _ROUTES.pop(next(iter(_ROUTES)))
        _ROUTES[key] = got
    return got


def run_sample(spec: SampleSpec):
    """Run one of a study's samples (the runner the sweep engine calls in its workers):
    :func:`mjroll.run.run_cycle` or :func:`mjroll.run.run_route` with the sample's
    vehicle, alignment and thermal conditions, as ``mjroll run`` would with those values."""
    from mjroll.run import run_cycle, run_route
    from mjroll.vehicle import Alignment

    alignment = Alignment.from_deg(spec.toe_front_deg, spec.toe_rear_deg,
                                   spec.camber_front_deg, spec.camber_rear_deg)
    thermal: dict[str, Any] = {"mode": spec.thermal}
    if spec.thermal != "off":
        thermal["ambient_c"] = spec.ambient_c
        thermal["tyre_start_c"] = spec.tyre_start_c
        if spec.set_pressure_kPa is not None:
            thermal["set_pressure_kPa"] = spec.set_pressure_kPa
    options: dict[str, Any] = {}
    if spec.suspension:
        options["suspension"] = spec.suspension
    common = dict(vehicle=spec.vehicle_obj, tyre_model=spec.tyre_model, alignment=alignment,
                  options=options, thermal=thermal)
    if spec.route_ref is None:
        cycle = spec.cycle_obj if spec.cycle_obj is not None else spec.cycle
        return run_cycle(cycle, spec.model, **common)
    rt = _route(spec.route_ref, spec.iri_m_per_km)
    _, _, _, _, _, speed_cycle, limit = spec.route_ref
    return run_route(rt, spec.model, cycle=speed_cycle, speed_limit_kmh=limit, **common)


# ---------------------------------------------------------------------------------------
# The study
# ---------------------------------------------------------------------------------------

#: Seconds of compute a batch of runs should take: long against a task's round trip to a
#: worker (a few ms) and its results' pickling, short against the study (so the workers
#: share the last batches).
BATCH_TARGET_S = 1.0


def build_tyre(vehicle) -> str:
    """Build (or load) the tyre model of ``vehicle`` and its table (the EBM's: kept on disk
    by :mod:`mjroll.tyre.fast`); the worker task of :func:`prebuild_tyres`."""
    from mjroll.run import make_tyre

    _, tyre = make_tyre(vehicle)
    if hasattr(tyre, "table"):
        tyre.table()
    return repr(vehicle.tyre.params)


def prebuild_tyres(specs: Sequence[SampleSpec], workers: int,
                   log: Callable[[str], None] | None = None) -> None:
    """Build the distinct tyres of ``specs`` (a varied ISO coefficient: one EBM table of
    about 10 s each, kept on disk) on ``workers`` processes, one tyre a task, before the
    runs: else the workers, taking the runs of one tyre side by side, would each build the
    same table. A no-op with one tyre (the workers' warm-up builds it) or one worker."""
    tyres = {}
    for s in specs:
        if s.vehicle_obj is not None:
            tyres.setdefault(repr(s.vehicle_obj.tyre.params), s.vehicle_obj)
    if len(tyres) < 2 or workers < 2:
        return
    from mjroll.sweep import prebuild

    prebuild("mjroll.sensitivity:build_tyre", list(tyres.values()), workers,
             "tyre models (one per ISO coefficient)", log)


def batch_size(specs: Sequence[SampleSpec], workers: int) -> int:
    """Runs per task: about :data:`BATCH_TARGET_S` of estimated compute, and at least four
    tasks per worker so the last ones balance."""
    from mjroll.sweep import estimated_cost_s

    if not specs:
        return 1
    cost = max(min(estimated_cost_s(s) for s in specs), 1e-3)
    per = max(1, int(BATCH_TARGET_S / cost))
    return max(1, min(per, len(specs) // (4 * max(1, workers)) or 1, 256))


@dataclasses.dataclass
class StudyResult:
    """A study's outcome: the samples table (inputs and outputs of every design row), the
    indices per output, the bands, the counts."""

    study: Study
    samples: Any                      # pandas DataFrame
    indices: dict[str, list[dict]]
    second_order: dict[str, list[dict]]
    outputs: dict[str, dict]
    drivers: dict[str, list[str]]
    runs: dict
    failed: list[dict]

    def summary(self) -> dict:
        """``summary.json``: the study, the bands, the indices (an index SALib cannot
        estimate, NaN, is null), the drivers, the runs."""
        return _finite_or_none({
            "study": self.study.to_dict(),
            "outputs": self.outputs,
            "indices": self.indices,
            **({"second_order": self.second_order} if self.second_order else {}),
            "drivers": self.drivers,
            "runs": self.runs,
            "definitions": {k: OUTPUTS[k].label for k in self.outputs},
            "mjroll_build": BUILD,
        })


def _finite_or_none(obj):
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_or_none(v) for v in obj]
    return obj


def run_study(study: Study, out_dir: str | os.PathLike, *, workers: int | None = None,
              scheduler: str | None = None, progress=None,
              log: Callable[[str], None] | None = None, force: bool = False,
              the_plan: Plan | None = None) -> StudyResult:
    """Plan the study, run what is not finished in ``out_dir/sweep`` (the sweep engine:
    records, resuming, worker processes or Dask, batches of runs per task), then assemble
    the samples and compute the bands and indices. Failed runs leave no indices: the
    result lists them (``failed``) and the caller stops."""
    from mjroll import sweep

    pl = the_plan or plan(study)
    n_work = 1 if scheduler else (workers or os.cpu_count() or 1)
    batch = batch_size(pl.specs, n_work)
    if not scheduler:
        prebuild_tyres(pl.specs, n_work, log)
    res = sweep.run_sweep(pl.specs, Path(out_dir) / "sweep", workers=workers,
                          scheduler=scheduler, runner="mjroll.sensitivity:run_sample",
                          progress=progress, log=log, force=force, batch=batch)
    runs = {"distinct": res.n_runs, "ran": res.n_ran, "skipped": res.n_skipped,
            "failed": res.n_failed, "design_rows": len(pl.keys), "batch": batch}
    if res.n_failed:
        return StudyResult(study, None, {}, {}, {}, {}, runs, res.failed)
    return assemble(pl, _outputs_by_key(Path(out_dir) / "sweep", pl), runs)


def run_studies(plans: Sequence[Plan], sweep_dir: str | os.PathLike, *,
                workers: int | None = None, scheduler: str | None = None,
                progress_for: Callable[[str], Any] | None = None,
                log: Callable[[str], None] | None = None,
                force: bool = False) -> list[StudyResult]:
    """Several planned studies' runs, one sweep per vehicle model in ``sweep_dir/MODEL`` (the
    same worker processes serve every study of a model, and each model's runs get their own
    batch size), then each study assembled. ``progress_for(label)`` makes the progress
    reporter of a model's sweep (None: silent). A study with a failed run has no indices
    (its result's ``failed``)."""
    from mjroll import sweep

    out = []
    by_model: dict[str, list[SampleSpec]] = {}
    for pl in plans:
        for s in pl.specs:
            by_model.setdefault(s.model, {})[s.key] = s
    failed_keys: dict[str, dict] = {}
    n_work = 1 if scheduler else (workers or os.cpu_count() or 1)
    for model, specs in by_model.items():
        specs = sorted(specs.values(), key=_tyre_group)
        if not scheduler:
            prebuild_tyres(specs, n_work, log)
        res = sweep.run_sweep(specs, Path(sweep_dir) / model, workers=workers,
                              scheduler=scheduler, runner="mjroll.sensitivity:run_sample",
                              progress=progress_for(f"{model} runs") if progress_for else None,
                              log=log, force=force, batch=batch_size(specs, n_work))
        failed_keys.update({f["key"]: f for f in res.failed})
    for pl in plans:
        failed = [failed_keys[s.key] for s in pl.specs if s.key in failed_keys]
        runs = {"distinct": len(pl.specs), "design_rows": len(pl.keys), "failed": len(failed)}
        if failed:
            out.append(StudyResult(pl.study, None, {}, {}, {}, {}, runs, failed))
        else:
            out.append(assemble(pl, _outputs_by_key(Path(sweep_dir) / pl.study.model, pl),
                                runs))
    return out


def _outputs_by_key(sweep_dir: Path, pl: Plan) -> dict[str, dict]:
    from mjroll import sweep

    out = {}
    for spec in pl.specs:
        rec = sweep.read_record(sweep_dir, spec)
        out[spec.key] = summary_outputs((rec or {}).get("summary") or {})
    return out


def assemble(pl: Plan, outputs_by_key: dict[str, dict], runs: dict) -> StudyResult:
    """The samples table, bands and indices of a planned study from each run's outputs."""
    import pandas as pd

    study = pl.study
    names = study.names
    rows = []
    roles = row_roles(study)
    for i, (xrow, key, partner) in enumerate(zip(pl.x.tolist(), pl.keys, pl.partners)):
        o = dict(outputs_by_key.get(key, {}))
        if partner is not None:
            e0 = outputs_by_key.get(partner, {}).get("rolling_loss_J")
            e = o.get("rolling_loss_J")
            o["toe_effect_rel"] = (e / e0 - 1.0) if e is not None and e0 else math.nan
        rows.append({"row": i, "role": roles[i], **dict(zip(names, xrow)), **o,
                     "run_key": key, "toe_partner_key": partner})
    frame = pd.DataFrame(rows)
    present = [k for k in OUTPUTS if k in frame.columns and frame[k].notna().all()]
    band = band_rows(study)
    outputs, indices, second, drivers = {}, {}, {}, {}
    for name in present:
        y = frame[name].to_numpy(dtype=float)
        yb = y[band]
        o = OUTPUTS[name]
        outputs[name] = {"label": o.label, "unit": o.unit,
                         "p5": float(np.percentile(yb, 5)), "p50": float(np.percentile(yb, 50)),
                         "p95": float(np.percentile(yb, 95)), "mean": float(np.mean(yb)),
                         "std": float(np.std(yb, ddof=1)) if yb.size > 1 else 0.0,
                         "min": float(np.min(yb)), "max": float(np.max(yb)),
                         "n": int(yb.size)}
        rows_i, rows_2 = analyse(study, pl.x, y)
        indices[name] = rows_i
        if rows_2:
            second[name] = rows_2
        drivers[name] = strongest(study.method, rows_i)
    return StudyResult(study, frame, indices, second, outputs, drivers, runs, [])


def analyse(study: Study, x: np.ndarray, y: np.ndarray) -> tuple[list[dict], list[dict]]:
    """SALib's indices of one output ``y`` (one value per design row): Sobol' rows
    ``parameter, S1, S1_conf, ST, ST_conf`` and the second-order pairs; Morris rows
    ``parameter, mu, mu_star, mu_star_conf, sigma``. An output that does not vary has no
    indices (their denominators are its variance)."""
    problem = study.problem()
    y = np.asarray(y, dtype=float)
    if not np.all(np.isfinite(y)):
        raise ValueError("analyse: every output must be finite")
    spread = float(np.max(y) - np.min(y))
    flat = spread <= 1e-12 * max(1.0, float(np.max(np.abs(y))))
    names = study.names
    if study.method == "sobol":
        if flat:
            return ([{"parameter": n, "S1": 0.0, "S1_conf": 0.0, "ST": 0.0, "ST_conf": 0.0}
                     for n in names], [])
        from SALib.analyze import sobol

        r = sobol.analyze(problem, y, calc_second_order=True, num_resamples=RESAMPLES,
                          conf_level=CONF_LEVEL, seed=study.seed)
        rows = [{"parameter": n, "S1": float(r["S1"][j]), "S1_conf": float(r["S1_conf"][j]),
                 "ST": float(r["ST"][j]), "ST_conf": float(r["ST_conf"][j])}
                for j, n in enumerate(names)]
        pairs = []
        for a in range(len(names)):
            for b in range(a + 1, len(names)):
                pairs.append({"parameters": [names[a], names[b]], "S2": float(r["S2"][a, b]),
                              "S2_conf": float(r["S2_conf"][a, b])})
        return rows, pairs
    if flat:
        return ([{"parameter": n, "mu": 0.0, "mu_star": 0.0, "mu_star_conf": 0.0,
                  "sigma": 0.0} for n in names], [])
    from SALib.analyze import morris

    r = morris.analyze(problem, x, y, num_resamples=RESAMPLES, conf_level=CONF_LEVEL,
                       num_levels=MORRIS_LEVELS, seed=study.seed)
    return ([{"parameter": n, "mu": float(r["mu"][j]), "mu_star": float(r["mu_star"][j]),
              "mu_star_conf": float(r["mu_star_conf"][j]), "sigma": float(r["sigma"][j])}
             for j, n in enumerate(names)], [])


def strongest(method: str, rows: list[dict], k: int = 2) -> list[str]:
    """The ``k`` parameters with the largest total index ST (Sobol') or mu* (Morris)."""
    key = "ST" if method == "sobol" else "mu_star"
    ranked = sorted(rows, key=lambda r: -abs(r[key]))
    return [r["parameter"] for r in ranked[:k] if abs(r[key]) > 0]


def indices_frame(result: StudyResult):
    """``indices.csv``: one row per output and parameter."""
    import pandas as pd

    rows = [{"output": name, **r} for name, rs in result.indices.items() for r in rs]
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------

def subject_name(study: Study) -> str:
    """The study's cycle or route as a person names it: a built-in name, a file's stem."""
    from mjroll.cycles import builtin_name

    text = str(study.cycle or study.route)
    return (builtin_name(text) if study.cycle else None) or (
        Path(text).stem if ("/" in text or "\\" in text or "." in text) else text)


def _label(name: str) -> str:
    p = PARAMETERS.get(name)
    return f"{p.label} ({name})" if p is not None and p.label else name


def indices_figure(result: StudyResult):
    """One panel per output: the parameters' indices as horizontal bars, largest on top
    (a tornado): Sobol' ST and S1 with their 95 % intervals, or Morris mu* with its
    interval and sigma; one legend for all panels, under them."""
    from matplotlib.figure import Figure

    study = result.study
    names = list(result.indices)
    n = max(1, len(names))
    d = len(study.params)
    cols = 2 if n > 1 else 1
    nrow = math.ceil(n / cols)
    fig = Figure(figsize=(13.0 if cols == 2 else 7.5, 1.6 + nrow * (1.0 + 0.3 * d)),
                 layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrow, cols, squeeze=False).ravel())
    handles = None
    for ax, name in zip(axes, names):
        rows = result.indices[name]
        o = OUTPUTS[name]
        yy = np.arange(d)
        if study.method == "sobol":
            order = sorted(range(d), key=lambda j: (rows[j]["ST"], rows[j]["S1"]))
            h1 = ax.barh(yy + 0.2, [rows[j]["ST"] for j in order], height=0.4,
                         xerr=[rows[j]["ST_conf"] for j in order], color="tab:blue",
                         label="total index ST, with its 95 % bootstrap interval",
                         capsize=2)
            h2 = ax.barh(yy - 0.2, [rows[j]["S1"] for j in order], height=0.4,
                         xerr=[rows[j]["S1_conf"] for j in order], color="tab:orange",
                         label="first-order index S1, with its 95 % bootstrap interval",
                         capsize=2)
            ax.set_xlabel("Sobol' index [-]: share of the output's variance", fontsize=8)
            ax.set_title(f"{o.label} [{o.shown_unit or o.unit}]", fontsize=9)
        else:
            order = sorted(range(d), key=lambda j: rows[j]["mu_star"])
            h1 = ax.barh(yy + 0.2, [rows[j]["mu_star"] * o.scale for j in order],
                         height=0.4, xerr=[rows[j]["mu_star_conf"] * o.scale for j in order],
                         color="tab:blue", label="mu*: mean |elementary effect|, with its "
                         "95 % bootstrap interval", capsize=2)
            h2 = ax.barh(yy - 0.2, [rows[j]["sigma"] * o.scale for j in order], height=0.4,
                         color="tab:gray", label="sigma: spread of the effects "
                         "(interactions, curvature)")
            u = o.shown_unit or o.unit
            ax.set_xlabel(f"change over the parameter's range [{u}]", fontsize=8)
            ax.set_title(o.label, fontsize=9)
        handles = [h1, h2]
        ax.set_yticks(yy, [study.params[j].label or study.params[j].name for j in order],
                      fontsize=8)
        ax.tick_params(axis="x", labelsize=8)
        ax.grid(axis="x", alpha=0.3)
    for ax in axes[len(names):]:
        ax.set_visible(False)
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    where = subject_name(study)
    fig.suptitle(f"Sensitivity indices: {study.model}, {where}, "
                 f"{'Sobol' if study.method == 'sobol' else 'Morris'} "
                 f"({'N' if study.method == 'sobol' else 'r'} = {study.samples}, "
                 f"{study.n_rows()} design rows)", fontsize=11)
    return fig


def outputs_figure(result: StudyResult):
    """One histogram per output over the band rows, with the 5, 50 and 95 % values marked
    and written in the panel's title."""
    from matplotlib.figure import Figure

    study = result.study
    names = list(result.outputs)
    n = max(1, len(names))
    cols = min(3, n)
    nrow = math.ceil(n / cols)
    fig = Figure(figsize=(4.8 * cols, 0.9 + 3.2 * nrow), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrow, cols, squeeze=False).ravel())
    band = band_rows(study)
    for ax, name in zip(axes, names):
        o = OUTPUTS[name]
        u = o.shown_unit or o.unit
        y = result.samples[name].to_numpy(dtype=float)[band] * o.scale
        ax.hist(y, bins=min(40, max(8, int(np.sqrt(y.size)))), color="tab:blue", alpha=0.75)
        q = {k: result.outputs[name][k] * o.scale for k in ("p5", "p50", "p95")}
        for k, style in (("p5", ":"), ("p50", "-"), ("p95", ":")):
            ax.axvline(q[k], color="k", ls=style, lw=1.0)
        ax.set_title(f"median {q['p50']:.4g}, 5-95 % {q['p5']:.4g} .. {q['p95']:.4g} {u}",
                     fontsize=8)
        ax.set_xlabel(f"{o.label} [{u}]", fontsize=8)
        ax.set_ylabel(f"samples (of {y.size})", fontsize=8)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
    for ax in axes[len(names):]:
        ax.set_visible(False)
    where = subject_name(study)
    fig.suptitle(f"Outputs over the inputs' ranges: {study.model}, {where} (solid line: "
                 "median; dotted: 5 and 95 %)", fontsize=11)
    return fig


def write_study(result: StudyResult, out_dir: str | os.PathLike) -> list[Path]:
    """``samples.parquet``, ``indices.csv``, ``indices.png``, ``outputs.png`` and
    ``summary.json`` into ``out_dir`` (inside a :func:`mjroll.output.transaction` they appear
    together)."""
    from mjroll.output import save_figure, write_csv, write_json, write_parquet

    out = Path(out_dir)
    paths = [out / "samples.parquet", out / "indices.csv", out / "indices.png",
             out / "outputs.png", out / "summary.json"]
    write_parquet(paths[0], result.samples)
    write_csv(paths[1], indices_frame(result))
    save_figure(paths[2], indices_figure(result))
    save_figure(paths[3], outputs_figure(result))
    write_json(paths[4], result.summary())
    return paths
