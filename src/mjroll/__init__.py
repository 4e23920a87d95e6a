"""mjroll: tyre rolling losses over driving cycles, from a half-car and a MuJoCo multibody car.

The entry points for Python (docs/api.md), imported on first use so that ``import mjroll``
stays quick:

- ``mjroll.simulate(cycle_or_route, model, toe_deg=..., camber_deg=..., ...)``: one run
  (a :class:`RunResult`: ``summary`` dict, ``timeseries`` DataFrame);
- ``mjroll.sweep_grid(cycles, models, toe_deg=[...], camber_deg=[...], ...)``: a grid of
  runs (``results`` DataFrame);
- ``mjroll.kc_rig(suspension=...)``: the virtual K&C rig (``summary`` dict, ``curves``
  DataFrame);
- ``mjroll.tyre_point(fz_N, speed_mps, toe_deg=..., camber_deg=..., model=...)``: a tyre
  model at an operating point (a dict);
- ``mjroll.load_cycle``, ``mjroll.load_vehicle``, ``mjroll.Alignment``.

The physics modules (``cycles``, ``tyre``, ``halfcar``, ``multibody``, ``energy``) are plain
Python and know nothing of the command line (``mjroll.cli``).
"""

from importlib import import_module



# name -> the module that defines it (imported when the name is first used)
_LAZY = {
    "simulate": "mjroll.api",
    "sweep_grid": "mjroll.api",
    "kc_rig": "mjroll.api",
    "tyre_point": "mjroll.api",
    "KCResult": "mjroll.api",
    "RunResult": "mjroll.run",
    "load_cycle": "mjroll.cycles",
    "load_vehicle": "mjroll.vehicle",
    "Alignment": "mjroll.vehicle",
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str):
    if name == "__version__":
        from mjroll.resources import package_version

        value = package_version()
        globals()[name] = value
        return value
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'mjroll' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value     # found once; later look-ups do not come here
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
