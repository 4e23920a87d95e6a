"""Road, trace, GPS, OpenCRG, roughness and K&C inputs at their limits: a table of bad and
unusual inputs, each through the command line's ``main()`` in this process, each ending as
the README's contract says: exit 2 (bad input) or 3 (a simulation or demand no car can
meet), one line on stderr naming the file with its line, point, cross section or key, or
the option, and the problem; nothing on stdout; no traceback; no numpy warning; nothing
written anywhere (the whole folder, inputs included, unchanged).

Below the table, the statics of the grade against hand computations, and the inputs that
must work: a byte-order mark, a GPX without times given a limit, a 2 m OpenCRG grid, a
cycle on a rough road.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from mjroll.cli import main
from mjroll.vehicle import default_vehicle
from test_bad_inputs import _fill, _snapshot, _status   # the battery's helpers

BASE_TOML = default_vehicle().to_toml()
GENTLE = "time_s,speed_kmh\n0,0\n10,36\n20,36\n30,0\n"


def suspension(lines: str) -> str:
    """The built-in vehicle with ``lines`` added to its [suspension] section."""
    head = '[suspension]\nmodel = "compliant"'
    assert head in BASE_TOML
    return BASE_TOML.replace(head, head + "\n" + lines, 1)


def bushing(axle: str, name: str, key: str, value: str) -> str:
    return suspension(f"\n[suspension.bushings.{axle}.{name}]\n{key} = {value}")


def gpx(points) -> str:
    return ('<?xml version="1.0"?><gpx version="1.1" creator="t" '
            'xmlns="http://www.topografix.com/GPX/1/1"><trk><trkseg>' + "".join(points)
            + "</trkseg></trk></gpx>")


def pt(k: int, *, lat: float | None = None, ele: float | str = 500.0, time: bool = True,
       zone: str = "Z", dt_s: float = 1.0) -> str:
    """Track point ``k`` (11.1 m a step north of 48 N, 11 E), ``dt_s`` seconds apart."""
    lat = 48.0 + k * 1e-4 if lat is None else lat
    s = int(round(k * dt_s))
    stamp = (f"<time>2024-05-01T{9 + s // 3600:02d}:{s // 60 % 60:02d}:{s % 60:02d}{zone}"
             "</time>") if time else ""
    return f'<trkpt lat="{lat:.7f}" lon="11.0"><ele>{ele}</ele>{stamp}</trkpt>'


TRACK = [pt(k) for k in range(40)]


def edit(points, k, text):
    out = list(points)
    out[k] = text
    return out


def crg(rows, *, du=1.0, extra="", slope=True) -> str:
    """An LRFI file: channels heading, slope (unless ``slope`` is False), banking and two
    long sections at +-1 m; ``extra`` lines go into $ROAD_CRG."""
    head = ["$CT", "test road", "$", "$ROAD_CRG", f"REFERENCE_LINE_INCREMENT = {du}",
            "LONG_SECTION_V_RIGHT = -1.0", "LONG_SECTION_V_LEFT = 1.0",
            "LONG_SECTION_V_INCREMENT = 2.0", *([extra] if extra else []), "$",
            "$KD_Definition", "#:LRFI", "D:reference line phi,rad",
            *(["D:reference line slope,m/m"] if slope else []),
            "D:reference line banking,m/m", "D:long section 1,m", "D:long section 2,m", "$",
            "$" * 80]
    if not slope:
        rows = [r[:1] + r[2:] for r in rows]
    body = ["".join(f"{v:10.5f}" if abs(v) < 1e4 else f"{v:10.3E}" for v in r) for r in rows]
    return "\n".join(head + body) + "\n"


def crg_rows(n=30, *, phi=0.0, slope=0.02, bank=0.01, z=0.001, at=None, value=None,
             col=None):
    rows = [[phi, slope, bank, z * math.sin(i), -z * math.sin(i)] for i in range(n)]
    if at is not None:
        rows[at][col] = value
    return rows


# name -> content (str, or bytes); written into IN/
FILES = {
    "good.csv": GENTLE,
    "hour13.csv": "time_s,speed_kmh\n0,0\n49000,10\n50001,0\n",
    "bom_bad.csv": "\ufeffdistance_m,grade_pct\n0,0\nx,1\n",
    "long_route.csv": "distance_m,grade_pct\n0,0\n1e12,1\n",
    "far_route.csv": "distance_m,curvature_1pm\n0,0\n200001,0\n",
    "cliff_up.csv": "distance_m,elevation_m,speed_limit_kmh\n0,0,50\n10,150,50\n500,150,50\n",
    "cliff_down.csv": "distance_m,elevation_m\n0,100\n300,100\n305,90\n600,90\n",
    "g40.csv": "distance_m,grade_pct,speed_limit_kmh\n0,40,50\n500,40,50\n",
    "rural_like.csv": "distance_m,curvature_1pm,speed_limit_kmh\n0,0,50\n300,0.01,50\n"
                      "400,0,50\n",
    "ele_nan.gpx": gpx(edit(TRACK, 5, pt(5, ele="nan"))),
    "ele_huge.gpx": gpx(edit(TRACK, 7, pt(7, ele="1e308"))),
    "ele_deep.gpx": gpx(edit(TRACK, 9, pt(9, ele="-12000"))),
    "ele_spike.gpx": gpx(edit(TRACK, 20, pt(20, ele="2500"))),
    "zones.gpx": gpx(edit(TRACK, 3, pt(3, zone=""))),
    "far.gpx": gpx(TRACK[:10] + [pt(10, lat=57.0)] + TRACK[11:]),
    "jump.gpx": gpx(TRACK[:10] + [pt(10, lat=48.03)] + TRACK[11:]),
    "long_log.gpx": gpx([pt(k, dt_s=1300.0) for k in range(40)]),
    "notime.gpx": gpx([pt(k, time=False) for k in range(40)]),
    "slope.crg": crg(crg_rows(at=12, col=1, value=5.0)),
    "banking.crg": crg(crg_rows(at=8, col=2, value=2.0)),
    "turn.crg": crg(crg_rows(at=15, col=0, value=1.5)),
    "grid_huge.crg": crg(crg_rows(at=4, col=3, value=1e30)),
    "header_slope.crg": crg(crg_rows(), slope=False, extra="REFERENCE_LINE_START_S = 0.9"),
    "huge_increment.crg": crg(crg_rows(n=3), du=1e6),
    "kc_radial_huge.toml": bushing("front", "LCA_B", "radial_N_per_m", "1e300"),
    "kc_radial_tiny.toml": bushing("rear", "LCA_F", "radial_N_per_m", "1e-3"),
    "kc_axial_zero.toml": bushing("rear", "UCA_B", "axial_N_per_m", "0.0"),
    "kc_conical.toml": bushing("front", "LCA_F", "conical_Nm_per_rad", "1e9"),
    "kc_torsional.toml": bushing("rear", "LCA_B", "torsional_Nm_per_rad", "1e6"),
    "kc_top_mount.toml": bushing("front", "TOP_MOUNT", "radial_N_per_m", "1.0"),
    "kc_tierod.toml": bushing("front", "TIEROD", "axial_N_per_m", "6e12"),
    "kc_toe_link.toml": bushing("rear", "TIEROD", "axial_N_per_m", "9000"),
    "kc_loss.toml": bushing("front", "LCA_B", "loss_factor", "2.0"),
    "kc_arb.toml": suspension("anti_roll_bar_front_Nm_per_deg = 1e12"),
    "kc_arb_rear.toml": suspension("anti_roll_bar_rear_Nm_per_deg = -5.0"),
    "kc_rack.toml": suspension("rack_stiffness_N_per_m = 0.01"),
    "kc_radial_text.toml": bushing("front", "LCA_F", "radial_N_per_m", '"stiff"'),
}
# the junk bytes of a binary CRG whose header promises two rows of five channels
FILES["junk.crg"] = (crg(crg_rows(n=2)).split("$" * 80)[0].replace("#:LRFI", "#:KRBI")
                     .encode() + b"$" * 80 + b"\n"
                     + np.random.default_rng(3).bytes(4 * 5 * 40 + 3))


def _profile_csv() -> str:
    lines = ["# track_m = 1.6", "distance_m,z_right_m,z_left_m"]
    lines += [f"{0.5 * i:.1f},0.001,0.002" for i in range(201)]          # 100 m
    return "\n".join(lines) + "\n"


FILES["short_profile.csv"] = _profile_csv()

# (id, argv; {IN}, {OUT}, {FILE} substituted; exit status; text the one stderr line holds;
#  optional text it must not hold)
RUN = ["--out", "{OUT}"]
CASES = [
    # --- seeds ------------------------------------------------------------------------------
    ("seed-show", ["road", "show", "rural", "--roughness", "C", "--seed", "-1"], 2, "--seed"),
    ("seed-run", ["run", "rural", "--roughness", "C", "--seed", "-1", *RUN], 2, "--seed"),
    ("seed-profile", ["road", "profile", "--class", "C", "--length-m", "100", "--seed", "-1",
                      "--out", "{OUT}/p.csv"], 2, "--seed"),
    ("seed-study", ["study", "routes", "--seed", "-1", *RUN], 2, "--seed"),
    ("seed-text", ["road", "show", "rural", "--roughness", "C", "--seed", "one"], 2, "--seed"),
    ("seed-huge", ["road", "show", "rural", "--roughness", "C", "--seed", str(2**64)], 2,
     "--seed"),
    ("seed-no-roughness-show", ["road", "show", "rural", "--seed", "3"], 2,
     "--seed: seeds the ISO 8608 surface of --roughness"),
    ("seed-no-roughness-cycle", ["run", "hwfet", "--seed", "3", *RUN], 2, "--seed"),
    # --- output locations, checked before the work -------------------------------------------
    ("profile-out-proc", ["road", "profile", "--class", "C", "--length-m", "100", "--out",
                          "/proc/mjroll-p.csv"], 2, "--out /proc/mjroll-p.csv"),
    ("profile-out-under-file", ["road", "profile", "--class", "C", "--length-m", "100",
                                "--out", "{FILE}/p.crg"], 2, "--out {FILE}/p.crg"),
    ("profile-out-dir", ["road", "profile", "--class", "C", "--length-m", "100", "--out",
                         "{IN}"], 2, "--out {IN}: is a directory"),
    ("profile-out-suffix", ["road", "profile", "--class", "C", "--length-m", "100", "--out",
                            "{OUT}/p.txt"], 2, ".csv or .crg"),
    ("show-plot-proc", ["road", "show", "rural", "--plot", "/proc/mjroll-r.png"], 2,
     "--plot /proc/mjroll-r.png"),
    ("show-plot-under-file", ["road", "show", "rural", "--plot", "{FILE}/r.png"], 2,
     "--plot {FILE}/r.png"),
    ("show-plot-suffix", ["road", "show", "rural", "--plot", "{OUT}/r.txt"], 2, "--plot"),
    # --- K&C and [suspension] stiffnesses -----------------------------------------------------
    *[(f"kc-{name[3:-5]}", ["kc", "--vehicle", "{IN}/" + name, *RUN], 2,
       f"{{IN}}/{name}, key suspension.{key}") for name, key in (
        ("kc_radial_huge.toml", "bushings.front.LCA_B.radial_N_per_m"),
        ("kc_radial_tiny.toml", "bushings.rear.LCA_F.radial_N_per_m"),
        ("kc_axial_zero.toml", "bushings.rear.UCA_B.axial_N_per_m"),
        ("kc_conical.toml", "bushings.front.LCA_F.conical_Nm_per_rad"),
        ("kc_torsional.toml", "bushings.rear.LCA_B.torsional_Nm_per_rad"),
        ("kc_top_mount.toml", "bushings.front.TOP_MOUNT.radial_N_per_m"),
        ("kc_tierod.toml", "bushings.front.TIEROD.axial_N_per_m"),
        ("kc_toe_link.toml", "bushings.rear.TIEROD.axial_N_per_m"),
        ("kc_loss.toml", "bushings.front.LCA_B.loss_factor"),
        ("kc_arb.toml", "anti_roll_bar_front_Nm_per_deg"),
        ("kc_arb_rear.toml", "anti_roll_bar_rear_Nm_per_deg"),
        ("kc_rack.toml", "rack_stiffness_N_per_m"),
        ("kc_radial_text.toml", "bushings.front.LCA_F.radial_N_per_m"))],
    ("kc-via-run", ["run", "{IN}/good.csv", "--vehicle", "{IN}/kc_rack.toml", *RUN], 2,
     "key suspension.rack_stiffness_N_per_m"),
    ("kc-via-show", ["vehicle", "show", "--vehicle", "{IN}/kc_arb.toml"], 2,
     "plausible range 0..10000"),
    # --- byte-order mark: the header is read, the bad line named ------------------------------
    ("bom-route-line", ["road", "show", "{IN}/bom_bad.csv"], 2,
     "{IN}/bom_bad.csv, line 3: distance_m 'x' is not a number"),
    # --- lengths and durations ------------------------------------------------------------------
    ("route-1e12", ["road", "show", "{IN}/long_route.csv"], 2,
     "{IN}/long_route.csv, line 3: distance_m 1e+12 makes the route 1e+09 km long; mjroll "
     "drives routes up to 200 km"),
    ("route-200km", ["run", "{IN}/far_route.csv", "--speed-limit-kmh", "100", *RUN], 2,
     "line 3"),
    ("limit-0.001", ["road", "show", "rural", "--speed-limit-kmh", "0.001"], 2,
     "mjroll runs traces up to 50000 s"),
    ("limit-0.001-run", ["run", "rural", "--speed-limit-kmh", "0.001", *RUN], 2,
     "up to 50000 s"),
    ("cycle-14h", ["run", "{IN}/hour13.csv", "--model", "halfcar", *RUN], 2,
     "{IN}/hour13.csv, line 4: time_s 50001 makes the trace 13.89 h long"),
    ("gpx-16h", ["road", "show", "{IN}/long_log.gpx"], 2,
     "{IN}/long_log.gpx, track 1 segment 1 point 40: the track lasts"),
    ("profile-length", ["road", "profile", "--class", "C", "--length-m", "200000", "--out",
                        "{OUT}/p.csv"], 2, "length_m: 200 km of two tracks"),
    ("crg-length", ["road", "show", "{IN}/huge_increment.crg"], 2,
     "mjroll drives routes up to 200 km"),
    # --- elevation cliffs ------------------------------------------------------------------------
    ("cliff-csv-up", ["road", "show", "{IN}/cliff_up.csv"], 2,
     "{IN}/cliff_up.csv, line 3: elevation_m 150 after 0 over 10 m is a grade of +1500 %"),
    ("cliff-csv-down", ["run", "{IN}/cliff_down.csv", "--speed-limit-kmh", "30", *RUN], 2,
     "{IN}/cliff_down.csv, line 4: elevation_m 90 after 100 over 5 m is a grade of -200 %"),
    ("cliff-gpx", ["road", "show", "{IN}/ele_spike.gpx"], 2,
     "{IN}/ele_spike.gpx, track 1 segment 1 point 21: <ele> 2500 m gives the heights"),
    ("cliff-crg-slope", ["road", "show", "{IN}/slope.crg"], 2,
     "{IN}/slope.crg, line 31: reference line slope +500 % is beyond 40 %"),
    ("cliff-crg-banking", ["road", "show", "{IN}/banking.crg"], 2,
     "{IN}/banking.crg, line 27: reference line banking +200 % is beyond 100 %"),
    ("cliff-crg-header-slope", ["road", "show", "{IN}/header_slope.crg"], 2,
     "reference line slope +90 %"),
    ("crg-turn", ["road", "show", "{IN}/turn.crg"], 2,
     "{IN}/turn.crg, line 34: the reference line turns 85.94 deg in 1 m"),
    # --- GPX ---------------------------------------------------------------------------------------
    ("gpx-ele-nan", ["road", "show", "{IN}/ele_nan.gpx"], 2,
     "{IN}/ele_nan.gpx, track 1 segment 1 point 6: elevation <ele> nan m"),
    ("gpx-ele-1e308", ["run", "{IN}/ele_huge.gpx", *RUN], 2,
     "{IN}/ele_huge.gpx, track 1 segment 1 point 8: elevation <ele> 1e+308 m"),
    ("gpx-ele-deep", ["road", "show", "{IN}/ele_deep.gpx"], 2, "point 10: elevation"),
    ("gpx-zones", ["road", "show", "{IN}/zones.gpx"], 2,
     "{IN}/zones.gpx, track 1 segment 1 point 4: time 2024-05-01T09:00:03 has no time zone"),
    ("gpx-1000km", ["road", "show", "{IN}/far.gpx"], 2,
     "{IN}/far.gpx, track 1 segment 1 point 11: the fix is 997.4 km from the first"),
    ("gpx-jump", ["run", "{IN}/jump.gpx", *RUN], 2,
     "{IN}/jump.gpx, track 1 segment 1 point 11: the fix is 3.236 km from the previous one 1 s later"),
    ("gpx-no-time-no-speed", ["run", "{IN}/notime.gpx", *RUN], 2,
     "{IN}/notime.gpx, track 1 segment 1 point 1: no time stamp (<time>), so no speed "
     "trace of the track's own: give a cycle or a speed limit"),
    # --- OpenCRG data --------------------------------------------------------------------------------
    ("crg-junk", ["road", "show", "{IN}/junk.crg"], 2, "{IN}/junk.crg"),
    ("crg-grid-huge", ["road", "show", "{IN}/grid_huge.crg"], 2,
     "{IN}/grid_huge.crg, line 23: a grid height of 1e+30 m"),
    # --- surfaces and roughness options ----------------------------------------------------------
    ("roughness-empty-show", ["road", "show", "rural", "--roughness", ""], 2,
     "--roughness: unknown ISO 8608 class ''"),
    ("roughness-empty-run", ["run", "rural", "--roughness", "", *RUN], 2, "--roughness"),
    ("roughness-empty-cycle", ["run", "hwfet", "--roughness", "", *RUN], 2, "--roughness"),
    ("roughness-letter", ["run", "hwfet", "--roughness", "Z", *RUN], 2, "--roughness"),
    ("surface-empty", ["run", "hwfet", "--surface", "", *RUN], 2, "--surface"),
    ("surface-short", ["run", "hwfet", "--surface", "{IN}/short_profile.csv", "--model",
                       "halfcar", *RUN], 2,
     "{IN}/short_profile.csv: the surface covers 0.0-100.0 m, the route 0-16507.0 m "
     "(hwfet road)"),
    ("roughness-and-surface", ["run", "hwfet", "--roughness", "C", "--surface",
                               "{IN}/short_profile.csv", *RUN], 2, "--surface: give"),
    # --- route-only options on a cycle: applied or refused ----------------------------------------
    ("cycle-a-lat", ["run", "hwfet", "--a-lat", "3", *RUN], 2,
     "--a-lat: shapes the driver's profile from a speed limit"),
    ("cycle-track", ["run", "hwfet", "--track-m", "1.5", *RUN], 2,
     "--track-m: has no effect on a smooth road"),
    ("cycle-envelope", ["run", "hwfet", "--envelope", "point", *RUN], 2,
     "--envelope: has no effect on a smooth road"),
    ("cycle-cycle", ["run", "hwfet", "--cycle", "nedc", *RUN], 2,
     "--cycle: applies to a route"),
    ("cycle-limit", ["run", "hwfet", "--speed-limit-kmh", "50", *RUN], 2,
     "--speed-limit-kmh: applies to a route"),
    ("cycle-mu-grip", ["run", "us06", "--mu", "0.2", "--model", "halfcar", *RUN], 2,
     "needs mu"),
    # --- route options that would change nothing ---------------------------------------------------
    ("route-a-lat-cycle", ["road", "show", "rural", "--cycle", "{IN}/good.csv", "--a-lat",
                           "3"], 2, "--a-lat"),
    ("route-a-lat-gps", ["road", "show", "gps-drive", "--a-lat", "3"], 2,
     "--a-lat: shapes the driver's profile from a speed limit; here the speed is the "
     "route's own"),
    ("route-track-smooth", ["road", "show", "rural", "--track-m", "1.8"], 2, "--track-m"),
    ("route-envelope-smooth", ["run", "rural", "--envelope", "average", *RUN], 2,
     "--envelope"),
    ("route-mu-no-trace", ["road", "show", "crg-sample", "--mu", "0.5"], 2,
     "--mu: sets the grip check of a speed trace"),
    ("show-cycle-and-limit", ["road", "show", "rural", "--cycle", "{IN}/good.csv",
                              "--speed-limit-kmh", "50"], 2,
     "--speed-limit-kmh: the speed comes from --cycle or from --speed-limit-kmh"),
    ("run-cycle-and-limit", ["run", "rural", "--cycle", "{IN}/good.csv",
                             "--speed-limit-kmh", "50", *RUN], 2, "--speed-limit-kmh"),
    # --- study routes advises only what it has -----------------------------------------------------
    ("study-no-speed", ["study", "routes", "--route", "iso-c", *RUN], 2,
     "study routes drives the route's own speed", "--cycle"),
    ("study-no-times", ["study", "routes", "--route", "{IN}/notime.gpx", *RUN], 2,
     "point 1: no time stamp", "--speed-limit"),
    ("study-infeasible", ["study", "routes", "--route", "{IN}/g40.csv", *RUN], 3,
     "traction", "--allow-infeasible"),
    # --- the grade in the checks: a 40 % climb ---------------------------------------------------
    ("grade-grip", ["road", "show", "{IN}/g40.csv", "--mu", "0.45"], 2,
     "straight, grade +40 % needs mu 0.51"),
    ("grade-halfcar", ["run", "{IN}/g40.csv", "--model", "halfcar", *RUN], 3,
     "physically impossible at t = 0.000 s: traction"),
    ("grade-multibody", ["run", "{IN}/g40.csv", *RUN], 3,
     "0.48 m g from the driven front axle, whose tyres give at most 0.37 m g"),
    ("grade-constant-speed", ["run", "{IN}/g40.csv", "--model", "halfcar", "--cycle",
                              "{IN}/good.csv", *RUN], 3, "traction"),
]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    root = tmp_path_factory.mktemp("inputs")
    folder = root / "IN"
    folder.mkdir()
    for name, content in FILES.items():
        path = folder / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
    (root / "FILE").write_text("an ordinary file in the way\n")
    return root


def test_the_table_is_large():
    assert len(CASES) >= 60
    assert len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_input_ends_cleanly(inputs, capsys, monkeypatch, case):
    case_id, argv, status, expected, *absent = case
    monkeypatch.chdir(inputs)        # default output folders (runs/...) would land here
    before = _snapshot(inputs)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)   # no numpy warning on stderr
        code = _status([_fill(a, inputs) for a in argv])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == status, captured.err
    assert len(lines) == 1, lines
    assert "Traceback" not in captured.err and lines[0].startswith("mjroll")
    assert _fill(expected, inputs) in lines[0], lines[0]
    for text in absent:
        assert text not in lines[0], lines[0]
    assert captured.out == ""
    assert _snapshot(inputs) == before        # no output, no temporary file, no folder


def test_a_rig_that_does_not_converge_exits_3_naming_the_load_case(tmp_path, capsys,
                                                                    monkeypatch):
    """A load case without a static equilibrium (here: the Newton solve given no step) stops
    the K&C rig with exit 3 naming the test and its load step; nothing is written."""
    import functools

    from mjroll.multibody import statics

    monkeypatch.setattr(statics.PadRig, "solve",
                        functools.partialmethod(statics.PadRig.solve, max_iter=0))
    assert _status(["kc", "--out", str(tmp_path / "kc"), "--json"]) == 3
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    assert captured.out == ""
    assert "K&C rig, load case bounce (pad travel -50 mm)" in lines[0]
    assert "did not converge" in lines[0]
    assert not (tmp_path / "kc").exists()


# --- the grade and the bank in the checks, against hand computations -------------------------
def _route(grade=0.0, bank=0.0, curvature=0.0, length=500.0):
    from mjroll.road.route import route_from_rows

    return route_from_rows("r", [0.0, length], grade=[grade, grade], bank=[bank, bank],
                           curvature_1pm=[curvature, curvature])


def test_a_40_percent_climb_against_the_statics_by_hand():
    """Front drive on a 40 % grade at 1 m/s^2 (Gillespie 1992 ch. 2): the front axle carries
    N_f = m (g cos(gamma) l_r - (a + g sin(gamma)) h) / L and must give m_c a + rrc m g +
    m g sin(gamma); the figures of the SUV by hand, and the check's first violation."""
    from mjroll import feasibility as F
    from mjroll.cycles import Cycle

    v = default_vehicle()
    m, g, h, L, lr = v.mass_kg, 9.81, v.cg_height_m, v.wheelbase_m, v.lr_m
    gam = math.atan(0.40)
    a = 1.0
    nf = m * (g * math.cos(gam) * lr - (a + g * math.sin(gam)) * h) / L
    mc = m + 2 * v.wheel_spin_inertia_kgm2 / v.tyre.unloaded_radius_m ** 2
    need = mc * a + 0.009 * m * g + m * g * math.sin(gam)
    # the SUV: m = 1936 kg, h = 0.506 m, L = 2.774 m, l_r = 1.473 m (53.1 % on the front)
    assert (m, h, L) == (1936.0, 0.506, 2.774) and lr == pytest.approx(1.473, abs=1e-3)
    # by hand: (9.81 * 0.9285 * 1.473 - (1 + 9.81 * 0.3714) * 0.506) / 2.774 / 9.81
    assert nf / (m * g) == pytest.approx(0.4067, abs=2e-4)
    assert need / (m * g) == pytest.approx(0.102 + 0.009 + 0.3714, abs=2e-3)
    cyc = Cycle("c", np.array([0.0, 10.0]), np.array([0.0, 10.0]))
    f = F.check_trace(cyc, v, mu=0.9, rrc=0.009, road=_route(grade=0.40))
    first = f.first()
    assert first is not None and first.kind == "traction" and first.time_s == 0.0
    assert f"{need / (m * g):.2f} m g" in first.message
    assert f"at most {0.9 * nf / (m * g):.2f} m g" in first.message
    # the same trace on the flat, and on a 10 % climb (front load 0.50 m g): drivable
    assert F.check_trace(cyc, v, mu=0.9, rrc=0.009, road=_route()).ok
    assert F.check_trace(cyc, v, mu=0.9, rrc=0.009, road=_route(grade=0.10)).ok
    assert F.check_trace(cyc, v, mu=0.9, rrc=0.009).ok


def test_the_road_check_on_a_flat_road_is_the_flat_check():
    """On a straight flat route the road check's traction and braking limits are the flat
    road's closed forms (mjroll.feasibility.vehicle_limits)."""
    from mjroll import feasibility as F
    from mjroll.cycles import Cycle

    v = default_vehicle()
    lim = F.vehicle_limits(v, mu=1.0, rrc=0.0)
    flat = _route()
    for v0, accel, kind in ((2.0, lim.accel_max_mps2, "traction"),
                            (20.0, -lim.decel_max_mps2, "braking")):
        for scale, ok in ((0.999, True), (1.001, False)):
            v1 = v0 + accel * scale * 2.0
            cyc = Cycle("c", np.array([0.0, 2.0]), np.array([v0, v1]))
            f = F.check_trace(cyc, v, mu=1.0, rrc=0.0, road=flat)
            assert F.check_trace(cyc, v, mu=1.0, rrc=0.0).ok is ok, (kind, scale)
            assert f.ok is ok and (ok or f.first().kind == kind), (kind, scale)


def test_holding_speed_on_a_grade_needs_mu_equal_to_the_grade():
    """Constant speed on a straight grade: the tyres hold m g sin(gamma) on m g cos(gamma),
    mu = tan(gamma) = the grade; on a bank at rest the same across."""
    from mjroll.cycles import Cycle
    from mjroll.road.route import check_grip

    cyc = Cycle("c", np.array([0.0, 30.0]), np.array([10.0, 10.0]))
    assert check_grip(_route(grade=0.2), cyc).max_mu_required == pytest.approx(0.2, rel=1e-9)
    assert check_grip(_route(bank=0.15), cyc).max_mu_required == pytest.approx(0.15, rel=1e-9)


def test_a_curve_takes_grip_from_the_axles_and_its_bank_gives_some_back():
    """A front-driven climb out of a left curve (R = 60 m, 10 % grade) at 1.5 m/s^2 to
    20 m/s: drivable straight; in the curve the front axle's side force takes its share of
    the friction circle, sqrt((mu N_f)^2 - F_y,f^2) by hand with the signed bank: on the flat
    curve 0.24 m g against the 0.26 m g needed (refused), banked 5 % outwards 0.16 (refused),
    banked 5 % towards the inside 0.30 (the bank carries part of the side force and adds to
    the normal load: drivable)."""
    from mjroll import feasibility as F
    from mjroll.cycles import Cycle

    v = default_vehicle()
    m, g, h, L, lr = v.mass_kg, 9.81, v.cg_height_m, v.wheelbase_m, v.lr_m
    cyc = Cycle("c", np.array([0.0, 10 / 1.5]), np.array([10.0, 20.0]))
    assert F.check_trace(cyc, v, mu=0.9, rrc=0.009, road=_route(grade=0.10)).ok
    mc = m + 2 * v.wheel_spin_inertia_kgm2 / v.tyre.unloaded_radius_m ** 2
    gam = math.atan(0.10)
    need = (mc * 1.5 + 0.009 * m * g + m * g * math.sin(gam)) / (m * g)
    caps = {}
    for bank, ok in ((-0.05, True), (0.0, False), (0.05, False)):
        f = F.check_trace(cyc, v, mu=0.9, rrc=0.009,
                          road=_route(grade=0.10, curvature=1 / 60.0, bank=bank))
        # by hand at the end speed, 20 m/s: a_y = 400 / 60 = 6.67 m/s^2
        phi, ay = math.atan(bank), 400 / 60.0
        n = m * (g * math.cos(gam) * math.cos(phi) - ay * math.sin(phi))
        nf = (n * lr - m * (1.5 + g * math.sin(gam)) * h) / L
        fy = m * (ay * math.cos(phi) + g * math.cos(gam) * math.sin(phi)) * lr / L
        caps[bank] = math.sqrt(max((0.9 * nf) ** 2 - fy ** 2, 0.0)) / (m * g)
        assert (need <= caps[bank]) is ok and f.ok is ok, (bank, caps[bank], need)
        if not ok:
            msg = f.first().message
            assert f.first().kind == "traction" and "radius 60 m" in msg
            assert f"{need:.2f} m g from the driven front axle" in msg
            assert f"at most {caps[bank]:.2f} m g" in msg
    assert caps[-0.05] == pytest.approx(0.301, abs=1e-3) and need == pytest.approx(0.263, abs=1e-3)
    assert caps[0.0] == pytest.approx(0.241, abs=1e-3) and caps[0.05] == pytest.approx(0.157, abs=1e-3)


# --- inputs that must work ---------------------------------------------------------------------
def test_a_byte_order_mark_is_accepted_in_route_profile_and_crg_files(tmp_path, capsys):
    from mjroll.road import is_route, load_route, load_surface

    text = "distance_m,grade_pct,speed_limit_kmh\n0,0,50\n300,2,50\n"
    (tmp_path / "plain.csv").write_text(text)
    (tmp_path / "bom.csv").write_text("\ufeff" + text, encoding="utf-8")
    assert is_route(tmp_path / "bom.csv")
    a, b = load_route(tmp_path / "bom.csv"), load_route(tmp_path / "plain.csv")
    assert np.array_equal(a.grade, b.grade)
    assert main(["road", "show", str(tmp_path / "bom.csv"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["route"]["length_m"] == 300.0
    prof = _profile_csv()
    (tmp_path / "p.csv").write_text("\ufeff" + prof, encoding="utf-8")
    assert load_surface(tmp_path / "p.csv").n == 201
    c = crg(crg_rows())
    (tmp_path / "c.crg").write_bytes(b"\xef\xbb\xbf" + c.encode())
    (tmp_path / "d.crg").write_text(c)
    assert np.array_equal(load_route(tmp_path / "c.crg").bank, load_route(tmp_path / "d.crg").bank)


def test_a_gpx_without_times_takes_a_limit_or_a_cycle(tmp_path, capsys):
    from mjroll.road import load_route
    from mjroll.road.route import route_cycle

    f = tmp_path / "u.gpx"
    f.write_text(FILES["notime.gpx"])
    assert main(["road", "show", str(f), "--speed-limit-kmh", "50", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["speed_trace"]["max_speed_kmh"] == pytest.approx(50.0)
    from mjroll.cycles import Cycle

    rt = load_route(f)
    short = Cycle("short", np.array([0.0, 10.0, 20.0]), np.array([0.0, 10.0, 0.0]))
    assert route_cycle(rt, short) is short and rt.cycle is None


def test_a_2_m_crg_grid_is_shown_with_the_iri_not_available(tmp_path, capsys):
    from mjroll.road.crg import write_crg
    from mjroll.road.roughness import TrackProfiles, iso8608_profiles

    p = iso8608_profiles("C", 400.0, dx_m=0.05, seed=2)
    coarse = TrackProfiles(0.0, 2.0, p.v_m, p.z_m[::40])
    f = tmp_path / "coarse.crg"
    write_crg(f, coarse)
    flat = tmp_path / "flat.crg"
    write_crg(flat, TrackProfiles(0.0, 0.05, p.v_m, np.zeros_like(p.z_m)))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        assert main(["road", "show", str(f), "--json"]) == 0
        tracks = json.loads(capsys.readouterr().out)["surface"]["tracks"]
        assert all(t["iri_m_per_km"] is None for t in tracks)
        assert all("samples 2 m apart, the IRI needs at most 1 m" in t["iri_note"]
                   for t in tracks)
        assert main(["road", "show", str(flat)]) == 0
    out, err = capsys.readouterr()
    assert err == "" and "class A (Gd(n0) 0e-6 m^3)" in out and "IRI 0.00 m/km" in out


def test_a_cycle_on_a_rough_road_as_a_user_types_it(tmp_path, capsys):
    """mjroll run CYCLE --roughness C: the cycle on a straight road of its length with that
    surface, said on a line and in summary.json; the same seed the same road, another seed
    another; --surface FILE and --mu the same way (half-car: fast)."""
    trace = tmp_path / "t.csv"
    trace.write_text("time_s,speed_kmh\n0,0\n8,40\n30,40\n38,0\n")
    runs = {}
    for key, extra in (("c1", ["--roughness", "C"]), ("c1b", ["--roughness", "c"]),
                       ("c2", ["--roughness", "C", "--seed", "2"])):
        out = tmp_path / key
        assert main(["run", str(trace), "--model", "halfcar", "--out", str(out), "--quiet",
                     *extra]) == 0
        text = capsys.readouterr().out
        assert "road              t on a straight flat road of 333.5 m" in text
        runs[key] = json.loads((out / "summary.json").read_text())
    s = runs["c1"]
    assert "ISO 8608 class C" in s["cycle_road"] and "seed 1" in s["route_surface"]
    # the trace covers 44.4 + 244.4 + 44.4 = 333.3 m: the road the next station beyond
    assert s["route_length_m"] == pytest.approx(333.5) and s["distance_m"] <= 333.5
    assert s["suspension_damping_J"] > 0.0
    assert runs["c1b"]["suspension_damping_J"] == s["suspension_damping_J"]
    assert runs["c2"]["suspension_damping_J"] != s["suspension_damping_J"]
    assert main(["road", "profile", "--class", "B", "--length-m", "400", "--out",
                 str(tmp_path / "b.csv"), "--json"]) == 0
    capsys.readouterr()
    assert main(["run", str(trace), "--model", "halfcar", "--surface", str(tmp_path / "b.csv"),
                 "--mu", "0.5", "--out", str(tmp_path / "b"), "--json"]) == 0
    sb = json.loads(capsys.readouterr().out)
    assert "b.csv" in sb["cycle_road"] and sb["route_grip_mu"] == 0.5
    assert 0.0 < sb["suspension_damping_J"] < s["suspension_damping_J"]   # B is smoother


def test_the_gpx_plane_scale_error_at_the_50_km_limit():
    """The tangent plane shortens a meridian's 1 km by (d/R)^2/2 at d from the first fix:
    against the meridian arc (the integral of the meridian's radius of curvature) 4.9e-6 at
    20 km and 3.1e-5 at 50 km, the limit (mjroll.road.gpx.MAX_RADIUS_M)."""
    from scipy.integrate import quad

    from mjroll.road.gpx import MAX_RADIUS_M, WGS84_A_M, WGS84_F, geodetic_to_enu

    e2 = WGS84_F * (2 - WGS84_F)

    def radius(p):
        return WGS84_A_M * (1 - e2) / (1 - e2 * math.sin(p) ** 2) ** 1.5

    for d_m, err in ((20e3, 4.93e-6), (MAX_RADIUS_M, 3.08e-5)):
        mid = 48.0 + d_m / 111_200.0
        la, lb = mid - 0.0045, mid + 0.0045
        arc = quad(radius, math.radians(la), math.radians(lb))[0]
        east, north, _ = geodetic_to_enu([la, lb], [11.0, 11.0], [0.0, 0.0], 48.0, 11.0, 0.0)
        proj = math.hypot(east[1] - east[0], north[1] - north[0])
        assert 1.0 - proj / arc == pytest.approx(err, rel=0.01)
        assert 1.0 - proj / arc == pytest.approx((d_m / 6.371e6) ** 2 / 2, rel=0.01)
