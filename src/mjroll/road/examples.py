"""The shipped example roads of ``roads/``, made reproducibly (``roads/SOURCES.md``).

``python -m mjroll.road.examples DIR`` writes them; ``tests/test_road_examples.py`` checks
that the shipped files are what this module makes.

* ``rural_road.csv``: a 5 km two-lane rural road designed here with the AASHTO Green Book
  relations (A Policy on Geometric Design of Highways and Streets, 2011): curve radius
  ``R >= V^2 / (127 (e + f))`` [m, km/h] with superelevation ``e`` up to 7 % and side friction
  ``f`` of 0.12 (100 km/h) and 0.15 (70 km/h), clothoid transitions, superelevation run
  along them from the lane's 2.5 % crossfall, parabolic vertical curves, grades up to 5 %.
  Every curve meets the minimum radius for its limit and superelevation (500 and 600 m at
  100 km/h; 250 and 180 m at 70 km/h) except one: the 120 m curve, tighter than the 70 km/h
  minimum (175 m at e = 7 %), as on older roads; a driver slows for it.
* ``iso8608_class_c_400m.crg``: 400 m of ISO 8608 class C roughness, two tracks 1.6 m apart,
  seed 1 (``mjroll road profile --class C --length-m 400 --seed 1``), as OpenCRG LRFI.
* ``synthetic_drive.gpx``: the first 2 km of the rural road driven at its speed limits
  from rest, after 10 s logged parked, logged at 1 Hz with a smartphone-like GPS error (2.0 m Gauss-Markov with a 60 s
  correlation time plus 0.7 m white noise per horizontal axis, i.e. about 5 m 95 % radius,
  the figure of open-sky smartphone fixes; 4 m + 1.5 m vertically), placed near 48 N 11 E.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

#: Design of the rural road: (start distance [m], curvature [1/m] at the start of the piece
#: and at its end, i.e. clothoids where they differ). Left turns positive.
_ALIGNMENT = [
    (0, 0.0), (400, 0.0), (480, 1 / 500), (780, 1 / 500), (860, 0.0),
    (1300, 0.0), (1370, -1 / 250), (1620, -1 / 250), (1690, 0.0),
    (2300, 0.0), (2360, 1 / 120), (2520, 1 / 120), (2580, 0.0),
    (2700, 0.0), (2760, -1 / 180), (2880, -1 / 180), (2940, 0.0),
    (3600, 0.0), (3700, 1 / 600), (4200, 1 / 600), (4300, 0.0), (5000, 0.0),
]
#: Grade [%] at distances (linear between: parabolic vertical curves).
_GRADE = [(0, 0.0), (1000, 0.0), (1150, 5.0), (2100, 5.0), (2300, -3.0), (3400, -3.0),
          (3600, 1.0), (4800, 0.0), (5000, 0.0)]
#: Cross slope [%], left edge up positive: 2.5 % crossfall of the right-hand lane on
#: straights; superelevation towards the inside of each curve (the AASHTO e for the radius
#: and speed, at most 7 %), run linearly along the clothoids.
_BANK = [(0, 2.5), (400, 2.5), (480, -5.0), (780, -5.0), (860, 2.5),
         (1300, 2.5), (1370, 6.0), (1620, 6.0), (1690, 2.5),
         (2300, 2.5), (2360, -7.0), (2520, -7.0), (2580, 2.5),
         (2700, 2.5), (2760, 7.0), (2880, 7.0), (2940, 2.5),
         (3600, 2.5), (3700, -4.0), (4200, -4.0), (4300, 2.5), (5000, 2.5)]
#: Speed limits [km/h] from a distance on.
_LIMIT = [(0, 100.0), (1150, 70.0), (3000, 100.0)]


def rural_road_rows() -> list[tuple[float, float, float, float, float]]:
    """Rows (distance_m, curvature_1pm, grade_pct, bank_pct, speed_limit_kmh) at every
    break point of the design."""
    pts = sorted({d for d, _ in _ALIGNMENT} | {d for d, _ in _GRADE} | {d for d, _ in _BANK}
                 | {d for d, _ in _LIMIT})
    ad, ak = zip(*_ALIGNMENT)
    gd, gv = zip(*_GRADE)
    bd, bv = zip(*_BANK)
    rows = []
    for d in pts:
        lim = [v for s, v in _LIMIT if s <= d][-1]
        rows.append((float(d), float(np.interp(d, ad, ak)), float(np.interp(d, gd, gv)),
                     float(np.interp(d, bd, bv)), lim))
    return rows


def write_rural_road(path) -> None:
    from mjroll.output import write_text

    lines = ["# A 5 km two-lane rural road designed with the AASHTO Green Book relations",
             "# (mjroll.road.examples; roads/SOURCES.md). Values at the break points, linear",
             "# between them: clothoids, superelevation runs, parabolic vertical curves.",
             "# Curvature positive to the left; bank positive when the left edge is higher.",
             "distance_m,curvature_1pm,grade_pct,bank_pct,speed_limit_kmh"]
    for d, k, g, b, v in rural_road_rows():
        lines.append(f"{d:.1f},{k:.8f},{g:.3f},{b:.3f},{v:.0f}")
    write_text(path, "\n".join(lines) + "\n")


def write_iso_c(path) -> None:
    from mjroll.road.crg import write_crg
    from mjroll.road.roughness import iso8608_profiles

    prof = iso8608_profiles("C", 400.0, seed=1)
    write_crg(path, prof, comment=f"mjroll road profile: {prof.source}")


GPS_NOISE = {"sigma_m": 2.0, "tau_s": 60.0, "white_m": 0.7, "sigma_z_m": 4.0,
             "tau_z_s": 120.0, "white_z_m": 1.5}


#: Seconds of the synthetic GPS drive logged parked before the car moves off.
PARKED_S = 10.0


def write_gps_drive(path, rural_csv) -> None:

    from mjroll.cycles import Cycle
    from mjroll.road.gpx import write_gpx
    from mjroll.road.route import cycle_from_speed, read_route_csv, speed_profile

    r = read_route_csv(rural_csv)
    part = r.head(2000.0)
    drive = cycle_from_speed(part, speed_profile(part))
    # The logger runs before the car moves off, as on a real drive: without the parked fixes
    # the speed smoothing's one-sided start reads 10 km/h at t = 0, and the multibody car,
    # which starts from rest, would refuse the example.
    t = np.concatenate([[0.0], drive.time_s + PARKED_S])
    v = np.concatenate([[0.0], drive.speed_mps])
    cyc = Cycle(drive.name, t, v, source=drive.source)
    write_gpx(path, part, cyc, noise=GPS_NOISE, seed=1, name="synthetic drive, rural road")


def make_examples(out_dir) -> list[Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_rural_road(out / "rural_road.csv")
    write_iso_c(out / "iso8608_class_c_400m.crg")
    write_gps_drive(out / "synthetic_drive.gpx", out / "rural_road.csv")
    return [out / n for n in ("rural_road.csv", "iso8608_class_c_400m.crg",
                              "synthetic_drive.gpx")]


if __name__ == "__main__":  # pragma: no cover
    for p in make_examples(sys.argv[1] if len(sys.argv) > 1 else "roads"):
        print(p)
