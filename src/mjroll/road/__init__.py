"""Roads beyond the flat straight line: routes (centre line by distance), their surfaces
(ISO 8608 roughness, OpenCRG grids), GPS tracks, the International Roughness Index, and the
per-step road lookup of the simulation. See ``docs/roads.md``.

:func:`load_route` reads a route file by its suffix (``.csv``, ``.gpx``, ``.crg``) or a
shipped example by name (:data:`EXAMPLES`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from mjroll.errors import InputError
from mjroll.road.route import Route, read_route_csv

if TYPE_CHECKING:
    from mjroll.road.roughness import TrackProfiles

__all__ = ["EXAMPLES", "Route", "cycle_road", "is_route", "load_route", "load_surface",
           "prepare_route", "read_route_csv"]

#: Shipped example routes (``roads/`` of the repository, ``roads/SOURCES.md``).
EXAMPLES = {
    "rural": "rural_road.csv",
    "crg-sample": "handmade_curved_banked_sloped.crg",
    "iso-c": "iso8608_class_c_400m.crg",
    "gps-drive": "synthetic_drive.gpx",
}


def load_route(name_or_path, **kw) -> Route:
    """A route from a file (``.csv`` route table, ``.gpx`` GPS track, ``.crg`` OpenCRG) or a
    shipped example name (:data:`EXAMPLES`). Keyword arguments go to the reader."""
    if isinstance(name_or_path, Route):
        return name_or_path
    text = str(name_or_path)
    key = text.strip().lower()
    if key in EXAMPLES and not Path(text).exists():
        from mjroll.resources import data_file
        path = data_file("roads", EXAMPLES[key])
    else:
        path = Path(text)
    suffix = path.suffix.lower()
    if not path.exists() and suffix not in (".csv", ".gpx", ".crg"):
        raise InputError(f"unknown route {text!r}; examples: {', '.join(EXAMPLES)} "
                         "(or give a .csv, .gpx or .crg file)")
    if suffix == ".gpx":
        from mjroll.road.gpx import read_gpx
        # a track without time stamps is a route without a speed trace of its own: the
        # speed may come from a cycle or a limit (route_cycle says so if it comes from none)
        kw.setdefault("require_time", False)
        return read_gpx(path, **kw)
    if suffix == ".crg":
        from mjroll.road.crg import read_crg_route
        return read_crg_route(path, **kw)
    if suffix == ".csv":
        return read_route_csv(path, **kw)
    raise InputError(f"unknown route file type {suffix!r} (expected .csv, .gpx or .crg)",
                     source=text)


def is_route(name_or_path) -> bool:
    """Whether a command-line argument names a route rather than a cycle: a ``.gpx`` or
    ``.crg`` file, a shipped example (:data:`EXAMPLES`), or a CSV whose header (its first
    line that is not a comment) has a ``distance_m`` column."""
    text = str(name_or_path)
    path = Path(text)
    suffix = path.suffix.lower()
    if suffix in (".gpx", ".crg"):
        return True
    if text.strip().lower() in EXAMPLES and not path.exists():
        return True
    if suffix == ".csv" and path.is_file():
        try:
            with open(path, encoding="utf-8-sig", errors="replace") as f:
                for line in f:
                    if line.strip() and not line.lstrip().startswith("#"):
                        return "distance_m" in [c.strip().lower() for c in line.split(",")]
        except OSError:
            return False
    return False


def load_surface(path, track_m: float = 1.6) -> TrackProfiles:
    """Roughness from a file: a two-track CSV, or an OpenCRG file's grid (its reference line
    ignored: the route gives the geometry)."""
    if Path(path).suffix.lower() == ".crg":
        from mjroll.road.crg import crg_surface, read_crg
        return crg_surface(read_crg(path))
    from mjroll.road.roughness import read_profiles_csv

    return read_profiles_csv(path, track_m)


def prepare_route(route, *, roughness: str | None = None, seed: int = 1, surface=None,
                  track_m: float = 1.6, iri_m_per_km: float | None = None):
    """A route (file, example name or :class:`mjroll.road.Route`) with the surface asked
    for: an ISO 8608 class laid on it (``roughness``, ``seed``) or a surface file; with
    ``iri_m_per_km`` that surface scaled to this mean IRI of its wheel tracks
    (:func:`mjroll.road.iri.scaled_to_iri`)."""
    from mjroll.road.roughness import roughness_for_route

    rt = load_route(route)
    if roughness and surface:
        raise InputError("give a roughness class or a surface file, not both", source="surface")
    if iri_m_per_km is not None and not (roughness or surface):
        raise InputError("scales a surface: give --roughness A-H or --surface FILE with it",
                         source="--iri")
    if roughness:
        rt = rt.with_surface(roughness_for_route(rt, roughness, seed=seed, track_m=track_m))
    elif surface:
        srf = load_surface(surface, track_m)
        if srf.s0_m > 1e-6 or srf.end_m < rt.length_m - 1e-6:
            raise InputError(f"the surface covers {srf.s0_m:.1f}-{srf.end_m:.1f} m, the route "
                             f"0-{rt.length_m:.1f} m ({rt.name})", source=str(surface))
        rt = rt.with_surface(srf)
    if iri_m_per_km is not None:
        from mjroll.road.iri import scaled_to_iri

        rt = rt.with_surface(scaled_to_iri(rt.surface, iri_m_per_km, track_m))
    return rt


def cycle_road(cycle, *, roughness: str | None = None, seed: int = 1, surface=None,
               track_m: float = 1.6, iri_m_per_km: float | None = None):
    """A straight, flat road for a cycle (a :class:`mjroll.cycles.Cycle`): as long as the
    distance the cycle covers (rounded up to the station grid), with the surface asked for
    (:func:`prepare_route`). ``mjroll run CYCLE --roughness C`` drives the cycle on it."""
    import math

    from mjroll.road.route import DS_DEFAULT_M, route_from_rows

    ds = DS_DEFAULT_M
    length = max(math.ceil(cycle.distance_m / ds - 1e-9) * ds, 2.0 * ds)
    rt = route_from_rows(f"{cycle.name} road", [0.0, length], ds_m=ds,
                         source=f"a straight flat road of {length:.1f} m, the distance "
                                f"{cycle.name} covers")
    return prepare_route(rt, roughness=roughness, seed=seed, surface=surface, track_m=track_m,
                         iri_m_per_km=iri_m_per_km)
