"""Vehicle definition: a TOML file holding everything the vehicle models need.

The built-in default (``mjroll/data/suv.toml``) is the midsize SUV of Davari, Jerrelind and
Stensson Trigell (2017), Tables 2, 3 and 5. A user file has the same layout::

    name = "..."
    [body]        mass_kg, ixx_kgm2, iyy_kgm2, izz_kgm2, cg_height_m,
                  cg_to_front_axle_m, cg_to_rear_axle_m                     (all required)
    [axle.front]  stiffness_N_per_m, damping_Ns_per_m                       (required)
                  unsprung_mass_kg, track_m                                 (optional)
    [axle.rear]   same as [axle.front]
    [wheel]       spin_inertia_kgm2, unloaded_radius_m                      (optional)
    [tyre]        model (optional), [tyre.params] keyword arguments of mjroll.tyre.get_model
    [tyre.thermal] h0_W_per_m2K, convection_factor, tyre_mass_kg,
                  tyre_specific_heat_J_per_kgK, inner_h_W_per_m2K                (optional:
                  the tyre thermal model's parameters, :data:`THERMAL_KEYS`; default
                  mjroll.tyre.thermal.ThermalParams)
    [driveline]   driven_axle ("front" | "rear" | "all"), brake_front_share (optional)
    [powertrain]  max_power_W, max_wheel_torque_Nm, driveline_efficiency    (optional)
    [aero]        enabled (bool), cda_m2, air_density_kgpm3                 (optional)
    [suspension]  model ("compliant" | "rigid"), rack_stiffness_N_per_m,
                  anti_roll_bar_front_Nm_per_deg, anti_roll_bar_rear_Nm_per_deg,
                  steering_ratio (optional; the multibody model's)
    [suspension.bushings.<axle>.<NAME>]  overrides of one bushing or link of
                  ``mjroll.multibody.hardpoints.BUSHINGS`` (optional): arm bushings
                  (front LCA_F, LCA_B; rear LCA_F, LCA_B, UCA_F, UCA_B) take radial_N_per_m,
                  axial_N_per_m, conical_Nm_per_rad, torsional_Nm_per_rad, loss_factor;
                  TOP_MOUNT (front) radial_N_per_m, loss_factor; TIEROD (front tie rod,
                  rear toe link) axial_N_per_m, loss_factor

Suspension rates and damping are per wheel (the half-car uses 2 k_f, 2 c_f per axle, as the
paper's Table 3). ``mass_kg`` is the whole vehicle (the half-car's m); the multibody body is
``sprung_mass_kg = mass_kg - sum of the unsprung masses``. Optional keys take the default
vehicle's values. Unknown keys, missing required keys, wrong types, values outside their
plausible range (:data:`BOUNDS`), a CG above the track and bad ``[tyre.params]`` (checked
by :func:`mjroll.tyre.params.check_params`) raise :class:`mjroll.errors.InputError` naming
the file and the key. This one validation serves every command that reads a vehicle file.
The powertrain limits feed :mod:`mjroll.feasibility` (is a trace drivable?).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from mjroll.errors import InputError

GRAVITY_MPS2 = 9.81  # the paper's value (static axle loads 10 085 N / 8 907 N)

DEFAULT_VEHICLE_FILE = Path(__file__).resolve().parent / "data" / "suv.toml"

DRIVEN_AXLES = ("front", "rear", "all")
CORNERS = ("FL", "FR", "RL", "RR")


@dataclass(frozen=True)
class Axle:
    """Per-axle data; rates and masses are per wheel / per corner."""

    stiffness_N_per_m: float
    damping_Ns_per_m: float
    unsprung_mass_kg: float
    track_m: float


@dataclass(frozen=True)
class TyreSpec:
    """Tyre model name and its keyword parameters (a tuple of pairs, so it stays hashable)."""

    model: str
    params: tuple[tuple[str, Any], ...] = ()
    unloaded_radius_m: float = 0.367
    #: overrides of the thermal model's parameters ([tyre.thermal]), sorted (key, value)
    thermal: tuple[tuple[str, float], ...] = ()

    def kwargs(self) -> dict[str, Any]:
        return dict(self.params)

    def thermal_params(self):
        """The :class:`mjroll.tyre.thermal.ThermalParams` of this tyre: the shipped ones
        with the ``[tyre.thermal]`` overrides (one instance per distinct set in a process,
        so the thermal model's kept parts, found by the parameters' identity, are shared)."""
        return thermal_params(self.thermal)


@dataclass(frozen=True)
class Powertrain:
    """What the engine and driveline can deliver (the defaults are ``data/suv.toml``'s).

    max_power_W : engine rated power, W.
    max_wheel_torque_Nm : total torque at the driven wheels in first gear, N m (engine peak
        torque x first gear x final drive x driveline efficiency).
    driveline_efficiency : wheel power / engine power, -.
    """

    max_power_W: float = 179e3
    max_wheel_torque_Nm: float = 3820.0
    driveline_efficiency: float = 0.90

    @property
    def wheel_power_max_W(self) -> float:
        return self.driveline_efficiency * self.max_power_W


@dataclass(frozen=True)
class Aero:
    """Aerodynamic drag F = 0.5 rho CdA v^2; off by default (the paper studies rolling loss)."""

    enabled: bool = False
    cda_m2: float = 0.95
    air_density_kgpm3: float = 1.2


SUSPENSION_MODELS = ("compliant", "rigid")

# [suspension.bushings.<axle>.<NAME>] keys -> fields of the multibody model's parts
# (mjroll.multibody.hardpoints.Bushing / LinkStiffness); kept here so that reading a
# vehicle file needs no MuJoCo.
_ARM_BUSHING_KEYS = {"radial_N_per_m": "radial_Npm", "axial_N_per_m": "axial_Npm",
                     "conical_Nm_per_rad": "conical_Nmprad",
                     "torsional_Nm_per_rad": "torsional_Nmprad", "loss_factor": "loss_factor"}
_BUSHING_KEYS = {
    "front": {"LCA_F": _ARM_BUSHING_KEYS, "LCA_B": _ARM_BUSHING_KEYS,
              "TOP_MOUNT": {"radial_N_per_m": "axial_Npm", "loss_factor": "loss_factor"},
              "TIEROD": {"axial_N_per_m": "axial_Npm", "loss_factor": "loss_factor"}},
    "rear": {"LCA_F": _ARM_BUSHING_KEYS, "LCA_B": _ARM_BUSHING_KEYS,
             "UCA_F": _ARM_BUSHING_KEYS, "UCA_B": _ARM_BUSHING_KEYS,
             "TIEROD": {"axial_N_per_m": "axial_Npm", "loss_factor": "loss_factor"}},
}
_SUSPENSION = {"model": "str", "rack_stiffness_N_per_m": "pos",
               "anti_roll_bar_front_Nm_per_deg": "nonneg",
               "anti_roll_bar_rear_Nm_per_deg": "nonneg", "steering_ratio": "pos"}


@dataclass(frozen=True)
class SuspensionSpec:
    """The multibody suspension: variant and overrides of its elastic elements.

    ``bushings`` is a tuple of ``(axle, name, key, value)`` with the vehicle file's keys
    (hashable); :meth:`overrides` gives the dict :func:`mjroll.multibody.model.load_model`
    takes (None when nothing is overridden). ``steering_ratio`` (steering-wheel angle over
    the mean road-wheel angle, -; None: the model's 16:1) is not part of the MJCF: the
    steering (:class:`mjroll.multibody.steering.RackSteering`), the driver's lateral
    controller and the K&C report take it from here.
    """

    model: str = "compliant"
    rack_stiffness_N_per_m: float | None = None
    anti_roll_bar_front_Nm_per_deg: float | None = None
    anti_roll_bar_rear_Nm_per_deg: float | None = None
    bushings: tuple = ()
    steering_ratio: float | None = None

    def overrides(self) -> dict | None:
        out: dict = {}
        if self.bushings:
            b: dict = {}
            for axle, name, key, value in self.bushings:
                field_name = _BUSHING_KEYS[axle][name][key]
                b.setdefault(axle, {}).setdefault(name, {})[field_name] = value
            out["bushings"] = b
        if self.rack_stiffness_N_per_m is not None:
            out["rack_stiffness_Npm"] = self.rack_stiffness_N_per_m
        arb = {k: v for k, v in (("front", self.anti_roll_bar_front_Nm_per_deg),
                                 ("rear", self.anti_roll_bar_rear_Nm_per_deg)) if v is not None}
        if arb:
            out["anti_roll_bar_Nm_per_deg"] = arb
        return out or None

    def to_dict(self) -> dict:
        d: dict = {"model": self.model}
        for k in ("rack_stiffness_N_per_m", "anti_roll_bar_front_Nm_per_deg",
                  "anti_roll_bar_rear_Nm_per_deg", "steering_ratio"):
            if getattr(self, k) is not None:
                d[k] = getattr(self, k)
        if self.bushings:
            b: dict = {}
            for axle, name, key, value in self.bushings:
                b.setdefault(axle, {}).setdefault(name, {})[key] = value
            d["bushings"] = b
        return d


@dataclass(frozen=True)
class Vehicle:
    """A vehicle for the half-car and multibody models (SI units, ISO 8855 axes)."""

    name: str
    mass_kg: float
    ixx_kgm2: float
    iyy_kgm2: float
    izz_kgm2: float
    cg_height_m: float
    lf_m: float  # CG to front axle
    lr_m: float  # CG to rear axle
    front: Axle
    rear: Axle
    wheel_spin_inertia_kgm2: float
    tyre: TyreSpec
    driven_axle: str = "front"
    brake_front_share: float = 0.65
    aero: Aero = field(default_factory=Aero)
    powertrain: Powertrain = field(default_factory=Powertrain)
    suspension: SuspensionSpec = field(default_factory=SuspensionSpec)
    source: str = field(default="builtin", compare=False)

    # --- derived quantities ------------------------------------------------------------
    @property
    def wheelbase_m(self) -> float:
        return self.lf_m + self.lr_m

    @property
    def unsprung_mass_kg(self) -> float:
        return 2.0 * (self.front.unsprung_mass_kg + self.rear.unsprung_mass_kg)

    @property
    def sprung_mass_kg(self) -> float:
        return self.mass_kg - self.unsprung_mass_kg

    def static_axle_loads_N(self, g_mps2: float = GRAVITY_MPS2) -> tuple[float, float]:
        """Static axle loads (front, rear) [N]: m g l_r / L and m g l_f / L."""
        w = self.mass_kg * g_mps2 / self.wheelbase_m
        return w * self.lr_m, w * self.lf_m

    def static_wheel_loads_N(self, g_mps2: float = GRAVITY_MPS2) -> dict[str, float]:
        """Static wheel loads [N] by corner (each axle load split equally)."""
        f, r = self.static_axle_loads_N(g_mps2)
        return {"FL": f / 2, "FR": f / 2, "RL": r / 2, "RR": r / 2}

    def axle(self, corner_or_axle: str) -> Axle:
        return self.front if corner_or_axle.upper().startswith("F") else self.rear

    def with_tyre_model(self, model: str, **params) -> "Vehicle":
        """A copy with another tyre model (``params`` replace the old model's parameters)."""
        return replace(self, tyre=replace(self.tyre, model=model,
                                          params=tuple(sorted(params.items()))))

    # --- serialisation -------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The vehicle in the TOML file's layout (``load_vehicle`` reads it back)."""
        return {
            "name": self.name,
            "body": {
                "mass_kg": self.mass_kg,
                "ixx_kgm2": self.ixx_kgm2,
                "iyy_kgm2": self.iyy_kgm2,
                "izz_kgm2": self.izz_kgm2,
                "cg_height_m": self.cg_height_m,
                "cg_to_front_axle_m": self.lf_m,
                "cg_to_rear_axle_m": self.lr_m,
            },
            "axle": {
                side: {
                    "stiffness_N_per_m": a.stiffness_N_per_m,
                    "damping_Ns_per_m": a.damping_Ns_per_m,
                    "unsprung_mass_kg": a.unsprung_mass_kg,
                    "track_m": a.track_m,
                }
                for side, a in (("front", self.front), ("rear", self.rear))
            },
            "wheel": {
                "spin_inertia_kgm2": self.wheel_spin_inertia_kgm2,
                "unloaded_radius_m": self.tyre.unloaded_radius_m,
            },
            "tyre": {"model": self.tyre.model, "params": self.tyre.kwargs(),
                     **({"thermal": dict(self.tyre.thermal)} if self.tyre.thermal else {})},
            "driveline": {
                "driven_axle": self.driven_axle,
                "brake_front_share": self.brake_front_share,
            },
            "powertrain": {
                "max_power_W": self.powertrain.max_power_W,
                "max_wheel_torque_Nm": self.powertrain.max_wheel_torque_Nm,
                "driveline_efficiency": self.powertrain.driveline_efficiency,
            },
            "aero": {
                "enabled": self.aero.enabled,
                "cda_m2": self.aero.cda_m2,
                "air_density_kgpm3": self.aero.air_density_kgpm3,
            },
            "suspension": self.suspension.to_dict(),
        }

    def derived(self) -> dict:
        """Derived figures for summaries (``mjroll vehicle show``)."""
        f, r = self.static_axle_loads_N()
        return {
            "wheelbase_m": self.wheelbase_m,
            "sprung_mass_kg": self.sprung_mass_kg,
            "static_axle_load_front_N": f,
            "static_axle_load_rear_N": r,
            "load_transfer_N_per_mps2": self.mass_kg * self.cg_height_m / self.wheelbase_m,
            "gravity_mps2": GRAVITY_MPS2,
        }

    def to_toml(self) -> str:
        """The vehicle as a TOML file (same layout as the input)."""
        d = self.to_dict()
        lines = [f"name = {_toml_value(d['name'])}", ""]

        def table(header: str, items: dict):
            lines.append(f"[{header}]")
            for k, v in items.items():
                if not isinstance(v, dict):
                    lines.append(f"{k} = {_toml_value(v)}")
            lines.append("")

        table("body", d["body"])
        table("axle.front", d["axle"]["front"])
        table("axle.rear", d["axle"]["rear"])
        table("wheel", d["wheel"])
        table("tyre", {"model": d["tyre"]["model"]})
        table("tyre.params", d["tyre"]["params"])
        if d["tyre"].get("thermal"):
            table("tyre.thermal", d["tyre"]["thermal"])
        table("driveline", d["driveline"])
        table("powertrain", d["powertrain"])
        table("aero", d["aero"])
        table("suspension", d["suspension"])
        for axle, parts in d["suspension"].get("bushings", {}).items():
            for name, items in parts.items():
                table(f"suspension.bushings.{axle}.{name}", items)
        return "\n".join(lines)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


# --- schema ------------------------------------------------------------------------------
# key -> (kind, constraint). kinds: "pos" (> 0), "nonneg" (>= 0), "share" (0..1),
# "str", "bool", "axle" (a DRIVEN_AXLES member), "table" (free keyword table).
_BODY = {
    "mass_kg": "pos", "ixx_kgm2": "pos", "iyy_kgm2": "pos", "izz_kgm2": "pos",
    "cg_height_m": "pos", "cg_to_front_axle_m": "pos", "cg_to_rear_axle_m": "pos",
}
_AXLE_REQUIRED = {"stiffness_N_per_m": "pos", "damping_Ns_per_m": "nonneg"}
_AXLE_OPTIONAL = {"unsprung_mass_kg": "nonneg", "track_m": "pos"}
_WHEEL = {"spin_inertia_kgm2": "pos", "unloaded_radius_m": "pos"}
_DRIVELINE = {"driven_axle": "axle", "brake_front_share": "share"}
_POWERTRAIN = {"max_power_W": "pos", "max_wheel_torque_Nm": "pos",
               "driveline_efficiency": "share"}
_AERO = {"enabled": "bool", "cda_m2": "nonneg", "air_density_kgpm3": "pos"}
#: [tyre.thermal] keys (fields of mjroll.tyre.thermal.ThermalParams) and the range each must
#: lie in: a value outside is a typo or a unit mistake (the shipped value and its source:
#: docs/thermal.md sec. 2; the uncertainty ranges a study uses: docs/sensitivity.md).
THERMAL_KEYS = {
    # radiation alone is 4 eps sigma T^3 = 5-7 W/(m^2 K) near ambient; free convection
    # of gases 2-25 W/(m^2 K) (Incropera et al. 2007, Table 1.1)
    "h0_W_per_m2K": (1.0, 50.0),
    # multiplier on the flat-plate coefficient beta of h = h0 + beta V^0.8
    "convection_factor": (0.25, 4.0),
    # a passenger or light-truck tyre of this size: 12.5-14.5 kg; beyond 5-30 kg it is
    # another tyre
    "tyre_mass_kg": (5.0, 30.0),
    # steel 460, elastomers 1800-2000 J/(kg K) (Incropera Table A.3): a tyre's composite
    # lies between
    "tyre_specific_heat_J_per_kgK": (500.0, 2500.0),
    "inner_h_W_per_m2K": (1.0, 200.0),
}

_TOP = ("name", "body", "axle", "wheel", "tyre", "driveline", "powertrain", "aero", "suspension")

#: Plausible range of each number [low, high] (by the key's last part): outside it the value
#: is a typo or a unit mistake, not a road vehicle. Generous on purpose: from a small car
#: to a heavy truck.
BOUNDS = {
    "mass_kg": (100.0, 60000.0),
    "ixx_kgm2": (1.0, 1e6), "iyy_kgm2": (1.0, 1e6), "izz_kgm2": (1.0, 1e6),
    "cg_height_m": (0.1, 3.0),
    "cg_to_front_axle_m": (0.1, 10.0), "cg_to_rear_axle_m": (0.1, 10.0),
    # per wheel, k = m_corner (2 pi f_ride)^2: a 100 kg corner at 0.5 Hz (1 kN/m) to a 6 t
    # truck corner at 6.5 Hz (10 MN/m); passenger cars ride at 1-1.5 Hz, 15-60 kN/m
    # (Gillespie 1992, Fundamentals of Vehicle Dynamics, ch. 5)
    "stiffness_N_per_m": (1e3, 1e7),
    "damping_Ns_per_m": (0.0, 1e6),
    "unsprung_mass_kg": (0.0, 2000.0),
    "track_m": (0.5, 3.5),
    "spin_inertia_kgm2": (0.01, 200.0),
    "unloaded_radius_m": (0.15, 1.5),
    "cda_m2": (0.0, 20.0),
    "air_density_kgpm3": (0.5, 1.5),         # sea level 1.225; 4000 m about 0.82
    "max_power_W": (1e3, 2e6),
    "max_wheel_torque_Nm": (10.0, 1e6),
    "driveline_efficiency": (0.3, 1.0),
    # [suspension]: the multibody model's elastic elements (docs/kc.md, "Plausible ranges").
    # Each range holds the published passenger-car magnitudes (a D-segment car's hydraulic
    # control-arm bushing 0.8-1.5 kN/mm radially) and the model's own values (0.5-12 kN/mm
    # radial, 0.6-9 kN/mm axial, 100-1 200 N m/rad) with a margin; the K&C rig (mjroll kc)
    # was measured to converge with every key at its low end at once, and at its high end
    # at once: beyond them a value is a typo or a unit mistake (N/mm for N/m).
    # The strut top mount's 0.23 kN/mm lumps the mount, the damper rod's bending and the
    # tower (docs/kc.md); the rear lower arm's 0.25-0.28 kN/mm axially stand in for the
    # subframe mounts, and the compliance study takes them to 0.75 x.
    "radial_N_per_m": (1e5, 3e7),            # arm bushings, strut top mount
    "axial_N_per_m": (1e5, 3e7),             # arm bushings, tie rod, toe link
    "conical_Nm_per_rad": (10.0, 1e4),
    "torsional_Nm_per_rad": (10.0, 3e3),
    # rack against the held steering wheel: 4 kN/mm shipped (an EPS torsion bar of about
    # 2 N m/deg and the housing's mounts in series); 0.1-30 kN/mm
    "rack_stiffness_N_per_m": (1e5, 3e7),
    # roll stiffness of one axle's bar: none, up to 10 kN m/deg (a race-car setup tool
    # warns of a "very stiff" bar at 8.7 kN m/deg: Applied Racing Dynamics, "Anti-Roll
    # Bars"); the shipped SUV's 800 / 130 N m/deg beside springs of 369 / 626 N m/deg
    "anti_roll_bar_front_Nm_per_deg": (0.0, 1e4),
    "anti_roll_bar_rear_Nm_per_deg": (0.0, 1e4),
    # steering-wheel angle over road-wheel angle: passenger cars 12-20:1, around 16:1
    # (Milliken Research Associates; docs/kc.md), generous either side like the others
    "steering_ratio": (8.0, 30.0),
}


class _Reader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, message: str):
        raise InputError(message, source=self.source, where=f"key {key}")

    def table(self, data: dict, key: str, required: bool) -> dict:
        if key.split(".")[-1] not in data:
            if required:
                self.fail(key, "missing required table")
            return {}
        value = data[key.split(".")[-1]]
        if not isinstance(value, dict):
            self.fail(key, f"must be a table, not {_type_name(value)}")
        return value

    def check_keys(self, table: dict, prefix: str, allowed) -> None:
        for k in table:
            if k not in allowed:
                near = ", ".join(sorted(allowed))
                self.fail(f"{prefix}{k}", f"unknown key (allowed here: {near})")

    def value(self, table: dict, prefix: str, key: str, kind: str, default=None, required=False):
        full = f"{prefix}{key}"
        if key not in table:
            if required:
                self.fail(full, "missing required key")
            return default
        v = table[key]
        if kind in ("pos", "nonneg", "share"):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                self.fail(full, f"must be a number, not {_type_name(v)}")
            v = float(v)
            if not math.isfinite(v):
                self.fail(full, f"must be finite, got {v}")
            if kind == "pos" and v <= 0.0:
                self.fail(full, f"must be > 0, got {v:g}")
            if kind == "nonneg" and v < 0.0:
                self.fail(full, f"must be >= 0, got {v:g}")
            if kind == "share" and not 0.0 <= v <= 1.0:
                self.fail(full, f"must be between 0 and 1, got {v:g}")
            lo_hi = BOUNDS.get(key)
            if lo_hi is not None and not lo_hi[0] <= v <= lo_hi[1]:
                self.fail(full, f"{v:g} is outside the plausible range {lo_hi[0]:g}.."
                                f"{lo_hi[1]:g} for a road vehicle (a typo or a unit mistake?)")
            return v
        if kind == "bool":
            if not isinstance(v, bool):
                self.fail(full, f"must be true or false, not {_type_name(v)}")
            return v
        if kind == "str":
            if not isinstance(v, str) or not v.strip():
                self.fail(full, "must be a non-empty string")
            return v
        if kind == "axle":
            if not isinstance(v, str) or v.lower() not in DRIVEN_AXLES:
                self.fail(full, f"must be one of {', '.join(DRIVEN_AXLES)}, got {v!r}")
            return v.lower()
        raise AssertionError(kind)


def _type_name(v) -> str:
    return {bool: "a boolean", str: "a string", int: "an integer", float: "a number",
            dict: "a table", list: "an array"}.get(type(v), type(v).__name__)


def vehicle_from_dict(data: dict, source: str = "<dict>", base: Vehicle | None = None) -> Vehicle:
    """Build and validate a :class:`Vehicle` from the TOML layout (see the module docstring).

    Optional keys missing from ``data`` take their values from ``base`` (the default vehicle
    when ``base`` is None and ``data`` is not the default file itself).
    """
    r = _Reader(source)
    if not isinstance(data, dict):
        raise InputError("a vehicle file must be a TOML table", source=source)
    r.check_keys(data, "", _TOP)
    name = r.value(data, "", "name", "str", default=Path(source).stem if base else "vehicle")

    body = r.table(data, "body", required=True)
    r.check_keys(body, "body.", _BODY)
    b = {k: r.value(body, "body.", k, kind, required=True) for k, kind in _BODY.items()}

    axle_tab = r.table(data, "axle", required=True)
    r.check_keys(axle_tab, "axle.", ("front", "rear"))
    axles = {}
    for side in ("front", "rear"):
        t = r.table(axle_tab, f"axle.{side}", required=True)
        prefix = f"axle.{side}."
        r.check_keys(t, prefix, {**_AXLE_REQUIRED, **_AXLE_OPTIONAL})
        base_axle = getattr(base, side) if base else None
        axles[side] = Axle(
            stiffness_N_per_m=r.value(t, prefix, "stiffness_N_per_m", "pos", required=True),
            damping_Ns_per_m=r.value(t, prefix, "damping_Ns_per_m", "nonneg", required=True),
            unsprung_mass_kg=r.value(t, prefix, "unsprung_mass_kg", "nonneg",
                                     default=base_axle.unsprung_mass_kg if base else None,
                                     required=base is None),
            track_m=r.value(t, prefix, "track_m", "pos",
                            default=base_axle.track_m if base else None, required=base is None),
        )

    wheel = r.table(data, "wheel", required=base is None)
    r.check_keys(wheel, "wheel.", _WHEEL)
    spin = r.value(wheel, "wheel.", "spin_inertia_kgm2", "pos",
                   default=base.wheel_spin_inertia_kgm2 if base else None, required=base is None)
    radius = r.value(wheel, "wheel.", "unloaded_radius_m", "pos",
                     default=base.tyre.unloaded_radius_m if base else None,
                     required=base is None)

    tyre_tab = r.table(data, "tyre", required=base is None)
    r.check_keys(tyre_tab, "tyre.", ("model", "params", "thermal"))
    model = r.value(tyre_tab, "tyre.", "model", "str",
                    default=base.tyre.model if base else None, required=base is None)
    model = model.lower()
    _check_tyre_model(r, model)
    params = r.table(tyre_tab, "tyre.params", required=False)
    if "model" not in tyre_tab and "params" not in tyre_tab and base is not None:
        params = base.tyre.kwargs()
    for k, v in params.items():
        if isinstance(v, dict):
            r.fail(f"tyre.params.{k}", "must be a value, not a table")
    params = _check_tyre_params(r, model, params)
    thermal_tab = r.table(tyre_tab, "tyre.thermal", required=False)
    r.check_keys(thermal_tab, "tyre.thermal.", THERMAL_KEYS)
    thermal = dict(base.tyre.thermal) if base is not None else {}
    for k in thermal_tab:
        v = r.value(thermal_tab, "tyre.thermal.", k, "pos")
        lo, hi = THERMAL_KEYS[k]
        if not lo <= v <= hi:
            r.fail(f"tyre.thermal.{k}", f"{v:g} is outside the plausible range {lo:g}..{hi:g} "
                   "for this tyre (a typo or a unit mistake?)")
        thermal[k] = v
    tyre = TyreSpec(model=model, params=tuple(sorted(params.items())), unloaded_radius_m=radius,
                    thermal=tuple(sorted(thermal.items())))

    drive = r.table(data, "driveline", required=base is None)
    r.check_keys(drive, "driveline.", _DRIVELINE)
    driven = r.value(drive, "driveline.", "driven_axle", "axle",
                     default=base.driven_axle if base else None, required=base is None)
    brake = r.value(drive, "driveline.", "brake_front_share", "share",
                    default=base.brake_front_share if base else None, required=base is None)

    pt_tab = r.table(data, "powertrain", required=False)
    r.check_keys(pt_tab, "powertrain.", _POWERTRAIN)
    base_pt = base.powertrain if base else Powertrain()
    powertrain = Powertrain(**{
        k: r.value(pt_tab, "powertrain.", k, kind, default=getattr(base_pt, k))
        for k, kind in _POWERTRAIN.items()})
    if powertrain.driveline_efficiency == 0.0:
        r.fail("powertrain.driveline_efficiency", "must be > 0")

    aero_tab = r.table(data, "aero", required=False)
    r.check_keys(aero_tab, "aero.", _AERO)
    base_aero = base.aero if base else Aero()
    aero = Aero(
        enabled=r.value(aero_tab, "aero.", "enabled", "bool", default=base_aero.enabled),
        cda_m2=r.value(aero_tab, "aero.", "cda_m2", "nonneg", default=base_aero.cda_m2),
        air_density_kgpm3=r.value(aero_tab, "aero.", "air_density_kgpm3", "pos",
                                  default=base_aero.air_density_kgpm3),
    )

    suspension = _read_suspension(r, data, base)

    v = Vehicle(
        name=name, mass_kg=b["mass_kg"], ixx_kgm2=b["ixx_kgm2"], iyy_kgm2=b["iyy_kgm2"],
        izz_kgm2=b["izz_kgm2"], cg_height_m=b["cg_height_m"], lf_m=b["cg_to_front_axle_m"],
        lr_m=b["cg_to_rear_axle_m"], front=axles["front"], rear=axles["rear"],
        wheel_spin_inertia_kgm2=spin, tyre=tyre, driven_axle=driven, brake_front_share=brake,
        aero=aero, powertrain=powertrain, suspension=suspension, source=source,
    )
    if v.unsprung_mass_kg >= v.mass_kg:
        r.fail("axle.front.unsprung_mass_kg",
               f"the four unsprung masses ({v.unsprung_mass_kg:g} kg) must be less than "
               f"body.mass_kg ({v.mass_kg:g} kg)")
    track = min(v.front.track_m, v.rear.track_m)
    if v.cg_height_m >= track:
        # static stability factor T / 2h below 0.5: the car rolls over at under 0.5 g of
        # lateral acceleration (production SUVs: 1.0-1.3, NHTSA rollover ratings)
        r.fail("body.cg_height_m", f"the CG ({v.cg_height_m:g} m) is not below the track "
                                   f"({track:g} m): no road vehicle is built like that")
    return v


def _check_tyre_params(r: _Reader, model: str, params: dict) -> dict:
    """``[tyre.params]`` checked by :func:`mjroll.tyre.params.check_params` (unknown keys,
    types, ranges), errors naming this file and ``tyre.params.KEY``; a ``tir_path`` is
    relative to the vehicle file."""
    try:
        from mjroll.tyre.params import ParamError, check_params
    except ImportError:  # the tyre package is optional for reading a vehicle file
        return dict(params)
    src = Path(r.source)
    base_dir = src.parent if src.suffix else None
    try:
        return check_params(model, params, base_dir=base_dir)
    except ParamError as exc:
        r.fail(f"tyre.params.{exc.key}", exc.message)


def _read_suspension(r: _Reader, data: dict, base: Vehicle | None) -> SuspensionSpec:
    """The ``[suspension]`` section (multibody model only): the variant, the steering's and
    bars' stiffness and ``[suspension.bushings.<axle>.<NAME>]`` overrides. Missing keys take
    the base vehicle's values."""
    tab = r.table(data, "suspension", required=False)
    base_s = base.suspension if base else SuspensionSpec()
    r.check_keys(tab, "suspension.", {**_SUSPENSION, "bushings": "table"})
    model = r.value(tab, "suspension.", "model", "str", default=base_s.model)
    if model.lower() not in SUSPENSION_MODELS:
        r.fail("suspension.model", f"must be one of {', '.join(SUSPENSION_MODELS)}, "
               f"got {model!r}")
    kw = {k: r.value(tab, "suspension.", k, kind, default=getattr(base_s, k))
          for k, kind in _SUSPENSION.items() if k != "model"}
    bushings = dict(((a, n, k), v) for a, n, k, v in base_s.bushings)
    btab = r.table(tab, "suspension.bushings", required=False)
    r.check_keys(btab, "suspension.bushings.", _BUSHING_KEYS)
    for axle, parts in btab.items():
        prefix = f"suspension.bushings.{axle}."
        if not isinstance(parts, dict):
            r.fail(prefix[:-1], f"must be a table, not {_type_name(parts)}")
        r.check_keys(parts, prefix, _BUSHING_KEYS[axle])
        for name, items in parts.items():
            p2 = f"{prefix}{name}."
            if not isinstance(items, dict):
                r.fail(p2[:-1], f"must be a table, not {_type_name(items)}")
            r.check_keys(items, p2, _BUSHING_KEYS[axle][name])
            for key in items:
                kind = "share" if key == "loss_factor" else "pos"
                bushings[(axle, name, key)] = r.value(items, p2, key, kind)
    return SuspensionSpec(model=model.lower(), bushings=tuple(
        (a, n, k, v) for (a, n, k), v in sorted(bushings.items())), **kw)


def _check_tyre_model(r: _Reader, model: str) -> None:
    try:
        from mjroll.tyre import MODEL_NAMES
    except ImportError:  # the tyre package is optional for reading a vehicle file
        return
    if model not in MODEL_NAMES:
        r.fail("tyre.model", f"unknown tyre model {model!r} (known: {', '.join(MODEL_NAMES)})")


_THERMAL_PARAMS: dict = {}


def thermal_params(overrides: tuple = ()):
    """The :class:`mjroll.tyre.thermal.ThermalParams` with ``overrides`` (sorted ``(key,
    value)`` pairs of :data:`THERMAL_KEYS`), one instance per distinct set in this process."""
    got = _THERMAL_PARAMS.get(overrides)
    if got is None:
        from mjroll.tyre.thermal import DEFAULT_PARAMS

        got = (DEFAULT_PARAMS if not overrides
               else replace(DEFAULT_PARAMS, **dict(overrides)))
        if len(_THERMAL_PARAMS) >= 256:
            _THERMAL_PARAMS.pop(next(iter(_THERMAL_PARAMS)))
        _THERMAL_PARAMS[overrides] = got
    return got


_DEFAULT: Vehicle | None = None


def default_vehicle() -> Vehicle:
    """The paper's SUV (``mjroll/data/suv.toml``)."""
    global _DEFAULT
    if _DEFAULT is None:
        with open(DEFAULT_VEHICLE_FILE, "rb") as fh:
            data = tomllib.load(fh)
        _DEFAULT = vehicle_from_dict(data, source="builtin")
    return _DEFAULT


def load_vehicle(path: str | Path | Vehicle | None = None) -> Vehicle:
    """Read and validate a vehicle file; ``None`` gives :func:`default_vehicle`.

    A :class:`Vehicle` is returned unchanged (so callers can pass either). Errors are
    :class:`~mjroll.errors.InputError` naming the file and the key.
    """
    if path is None:
        return default_vehicle()
    if isinstance(path, Vehicle):
        return path
    p = Path(path)
    src = str(p)
    try:
        raw = p.read_bytes()
        # a UTF-8 byte-order mark (what some editors and spreadsheet programs write)
        data = tomllib.loads(raw.decode("utf-8-sig"))
    except FileNotFoundError:
        raise InputError("no such file", source=src) from None
    except IsADirectoryError:
        raise InputError("is a directory, not a vehicle file", source=src) from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML: {exc}", source=src) from None
    except UnicodeDecodeError:
        raise InputError("not a text (UTF-8) file", source=src) from None
    except OSError as exc:   # permission, a FIFO gone away, ...
        raise InputError(f"cannot read the vehicle file ({exc.strerror or exc})",
                         source=src) from None
    return vehicle_from_dict(data, source=src, base=default_vehicle())


# --- static wheel alignment ----------------------------------------------------------------
LEFT_CORNERS = ("FL", "RL")


@dataclass(frozen=True)
class Alignment:
    """Static toe and camber per axle [rad], vehicle convention (ISO 8855).

    Toe-in is positive (the wheel's front points towards the vehicle's centre line); camber
    is negative when the wheel's top leans inboard. The CLI converts from degrees.
    """

    toe_front_rad: float = 0.0
    toe_rear_rad: float = 0.0
    camber_front_rad: float = 0.0
    camber_rear_rad: float = 0.0

    def __post_init__(self):
        for name in ("toe_front_rad", "toe_rear_rad", "camber_front_rad", "camber_rear_rad"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InputError(f"must be a finite number, got {v!r}", source="alignment",
                                 where=f"key {name}")
            object.__setattr__(self, name, float(v))

    @classmethod
    def from_deg(cls, toe_front_deg=0.0, toe_rear_deg=0.0, camber_front_deg=0.0,
                 camber_rear_deg=0.0) -> "Alignment":
        return cls(math.radians(toe_front_deg), math.radians(toe_rear_deg),
                   math.radians(camber_front_deg), math.radians(camber_rear_deg))

    @classmethod
    def coerce(cls, value) -> "Alignment":
        """An Alignment from None (zero), an Alignment, or a dict of its fields."""
        if value is None:
            return cls()
        if isinstance(value, cls):
            return value
        if isinstance(value, dict):
            unknown = set(value) - set(cls.__dataclass_fields__)
            if unknown:
                raise InputError(f"unknown key(s) {', '.join(sorted(unknown))}",
                                 source="alignment")
            return cls(**value)
        raise InputError(f"expected an Alignment or a dict, got {type(value).__name__}",
                         source="alignment")

    @property
    def is_zero(self) -> bool:
        return not (self.toe_front_rad or self.toe_rear_rad or self.camber_front_rad
                    or self.camber_rear_rad)

    def toe_rad(self, corner: str) -> float:
        return self.toe_front_rad if corner[0] == "F" else self.toe_rear_rad

    def camber_rad(self, corner: str) -> float:
        return self.camber_front_rad if corner[0] == "F" else self.camber_rear_rad

    def tyre_angles_rad(self, corner: str) -> tuple[float, float]:
        """(slip angle, inclination) in the tyre's own frame for a corner.

        Left wheels: alpha = -toe, gamma = +camber; right wheels: alpha = +toe,
        gamma = -camber. Toe-in on the left wheel points it to the right of its travel,
        i.e. a negative slip angle; negative camber tilts the left wheel's top to the right.
        """
        toe, camber = self.toe_rad(corner), self.camber_rad(corner)
        if corner in LEFT_CORNERS:
            return -toe, camber
        return toe, -camber

    def to_deg_dict(self) -> dict[str, float]:
        return {
            "toe_front_deg": math.degrees(self.toe_front_rad),
            "toe_rear_deg": math.degrees(self.toe_rear_rad),
            "camber_front_deg": math.degrees(self.camber_front_rad),
            "camber_rear_deg": math.degrees(self.camber_rear_rad),
        }
