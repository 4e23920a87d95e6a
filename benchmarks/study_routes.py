"""Study (issue 15): one speed trace on a flat straight road, on a route with curves and
grades, and on ISO 8608 classes A, B and C; the drive work by mechanism and the rolling loss
against the conventional approach; the roughness effect against NCHRP Report 720.

    .venv/bin/python benchmarks/study_routes.py [--seed 1] [--json FILE]

The trace is the rural road's driver profile (``roads/rural_road.csv``: 5 km, radii
120-600 m, limits 100/70 km/h, comfort lateral acceleration 2 m/s^2; ``route_cycle``). The
multibody SUV (aero drag on, tyres warm: the ISO 28580 state, so that the thermal model's
cold start does not blur the comparison) drives it on:

* ``flat``: the flat straight road of the regulated cycles (no route);
* ``straight``: a straight smooth route of the same length (the route machinery on the
  flat road's geometry: a check, it must give the flat road's figures);
* ``curves``: the rural road's curves, no grade or bank;
* ``rural``: the rural road as it is (curves, grades -3..+5 %, superelevation);
* ``iso A``, ``iso B``, ``iso C``: the straight route with an ISO 8608 surface of that class
  (seed ``--seed``, isotropic coherence between the wheel tracks, tandem-cam enveloping).

Printed per case: the tyre model's rolling loss, the conventional approach's (fixed
coefficient times the static load), the drive work and its split by mechanism
(``mjroll.energy.MECHANISMS``), the IRI of the surface. Then the roughness effect: the
change of the drive work per m/km of IRI against the smooth straight route, set beside the
field result for passenger cars, about +2 % fuel per m/km (Chatti and Zaabar, NCHRP Report
720, 2012), with what makes the two differ (docs/roads.md, "Study").
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import numpy as np

from mjroll.road import load_route
from mjroll.road.roughness import roughness_for_route, surface_report
from mjroll.road.route import route_cycle, route_from_rows
from mjroll.run import run_cycle
from mjroll.vehicle import load_vehicle

MECH_SHOWN = ("rolling_resistance_J", "longitudinal_slip_J", "lateral_slip_J",
              "tyre_vertical_J", "suspension_damping_J", "grade_J", "aero_J", "brakes_J",
              "integrator_J", "residual_J")


def cases(seed: int):
    rural = load_route("rural")
    n = rural.curvature_1pm.size
    straight = route_from_rows("straight", [0.0, rural.length_m])
    curves = dataclasses.replace(
        route_from_rows("curves", np.arange(n) * rural.ds_m, curvature_1pm=rural.curvature_1pm),
        source="rural road, curves only")
    out = {"flat": None, "straight": straight, "curves": curves, "rural": rural}
    for cls in ("A", "B", "C"):
        out[f"iso {cls}"] = straight.with_surface(
            roughness_for_route(straight, cls, seed=seed))
    return rural, out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", metavar="FILE")
    args = ap.parse_args()
    rural, routes = cases(args.seed)
    cyc = route_cycle(rural)
    veh = load_vehicle(None)
    veh = dataclasses.replace(veh, aero=dataclasses.replace(veh.aero, enabled=True))
    cs = cyc.stats()
    print(f"trace: {cyc.name}, {cs.duration_s:.0f} s, {cs.distance_m:.0f} m, mean "
          f"{cs.mean_speed_kmh:.1f} km/h, max {cs.max_speed_kmh:.1f} km/h; multibody SUV, "
          "aero on, tyres warm")
    rows = {}
    for name, route in routes.items():
        t0 = time.perf_counter()
        opts = {} if route is None else {"route": route}
        r = run_cycle(cyc, "multibody", vehicle=veh, options=opts, thermal="warm")
        s = r.summary
        iri = None
        if route is not None and route.surface is not None:
            rep = surface_report(route.surface)
            iri = float(np.mean([t["iri_m_per_km"] for t in rep]))
        m = s["energy_by_mechanism_J"]
        rows[name] = {
            "rolling_loss_kJ": s["rolling_loss_J"] / 1e3,
            "conventional_kJ": s["rolling_loss_conventional_J"] / 1e3,
            "vs_conventional_pct": 100 * s["rolling_loss_rel_diff"],
            "drive_work_kJ": s["energy_audit_J"]["drive_work_J"] / 1e3,
            "residual_rel": s["energy_balance_residual_rel"],
            "iri_m_per_km": iri,
            "lateral_offset_max_m": s.get("lateral_offset_max_m"),
            **{k[:-2] + "_kJ": m[k] / 1e3 for k in MECH_SHOWN},
            "wall_s": time.perf_counter() - t0,
        }
        q = rows[name]
        print(f"{name:<9} loss {q['rolling_loss_kJ']:7.1f} kJ (conventional "
              f"{q['conventional_kJ']:6.1f}, {q['vs_conventional_pct']:+5.1f} %)  drive "
              f"{q['drive_work_kJ']:7.1f} kJ  " + "  ".join(
                  f"{k[:-2].replace('_', ' ')} {m[k] / 1e3:.1f}" for k in MECH_SHOWN)
              + (f"  IRI {iri:.2f} m/km" if iri is not None else "")
              + f"  [{q['wall_s']:.1f} s]", flush=True)
    base = rows["straight"]
    pts = [(rows[f"iso {c}"]["iri_m_per_km"],
            100 * (rows[f"iso {c}"]["drive_work_kJ"] / base["drive_work_kJ"] - 1),
            100 * ((rows[f"iso {c}"]["rolling_loss_kJ"] + rows[f"iso {c}"]["tyre_vertical_kJ"]
                    + rows[f"iso {c}"]["suspension_damping_kJ"])
                   - (base["rolling_loss_kJ"] + base["tyre_vertical_kJ"]
                      + base["suspension_damping_kJ"])) / base["drive_work_kJ"])
           for c in ("A", "B", "C")]
    iri = np.array([p[0] for p in pts])
    dw = np.array([p[1] for p in pts])
    # the dissipated power goes with the profile's variance, IRI^2 (ISO 8608, w = 2): fit
    # dW = a IRI^2 through the smooth road's 0, and quote the marginal effect d(dW)/dIRI
    a = float(np.sum(iri ** 2 * dw) / np.sum(iri ** 4))
    print("roughness: drive work against the smooth straight route")
    for c, (i, d, td) in zip("ABC", pts):
        print(f"  class {c}: IRI {i:.2f} m/km, drive work {d:+.2f} % (tyres and dampers "
              f"{td:+.2f} % of the drive work); {d / i:+.2f} % per m/km")
    print(f"  fit dW = {a:.4f} % (IRI / m/km)^2 (least squares, through 0; worst point "
          f"{np.max(np.abs(a * iri ** 2 - dw)):.2f} points): marginal +{2 * a * 2:.2f} % per "
          f"m/km at IRI 2, +{2 * a * 4:.2f} % at 4, +{2 * a * 8:.2f} % at 8 m/km; NCHRP 720: "
          "about +2 % fuel per m/km for passenger cars")
    out = {"trace": cyc.name, "cases": rows, "roughness_pct_per_iri2": a,
           "roughness_points": pts}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
