"""Options shared by several sub-commands: static alignment, output folders, progress,
tyre temperature, routes."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from mjroll.errors import InputError


# Plausible static alignment ranges; beyond them the input is a typo, not a chassis setting.
MAX_TOE_DEG = 5.0
MAX_CAMBER_DEG = 10.0


def bounded_number(limit: float, unit: str, low: float | None = None):
    """An argparse type: a finite number in ``[-limit, limit]`` (or ``(low, limit]``)."""
    lo = -limit if low is None else low

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
        if not lo <= v <= limit or (low is not None and v == low):
            raise argparse.ArgumentTypeError(f"{text} {unit} is outside {lo:g}..{limit:g} {unit}")
        return v
    return parse


def add_alignment_options(p: argparse.ArgumentParser) -> None:
    """``--toe``/``--camber`` for both axles and ``--toe-front`` ... to set one axle [deg]."""
    toe = bounded_number(MAX_TOE_DEG, "deg")
    camber = bounded_number(MAX_CAMBER_DEG, "deg")
    p.add_argument("--toe", type=toe, metavar="DEG", help="static toe, both axles (toe-in +)")
    p.add_argument("--camber", type=camber, metavar="DEG",
                   help="static camber, both axles (top inboard -)")
    p.add_argument("--toe-front", type=toe, metavar="DEG", help="front toe (overrides --toe)")
    p.add_argument("--toe-rear", type=toe, metavar="DEG", help="rear toe (overrides --toe)")
    p.add_argument("--camber-front", type=camber, metavar="DEG",
                   help="front camber (overrides --camber)")
    p.add_argument("--camber-rear", type=camber, metavar="DEG",
                   help="rear camber (overrides --camber)")


def alignment_from_args(args):
    """The :class:`mjroll.vehicle.Alignment` of the options of :func:`add_alignment_options`."""
    from mjroll.vehicle import Alignment

    def pick(specific, both):
        v = specific if specific is not None else both
        return 0.0 if v is None else v

    return Alignment.from_deg(
        toe_front_deg=pick(args.toe_front, args.toe), toe_rear_deg=pick(args.toe_rear, args.toe),
        camber_front_deg=pick(args.camber_front, args.camber),
        camber_rear_deg=pick(args.camber_rear, args.camber))


def print_json(obj) -> None:
    """Print ``obj`` as a command's JSON output (``--json``: the only thing on stdout), in
    the form of every JSON file mjroll writes (:func:`mjroll.output.json_text`)."""
    from mjroll.output import json_text

    print(json_text(obj))


def add_plot_option(p, what: str, default: str) -> None:
    """``--plot [FILE]``, the same in every command that draws on request: without FILE the
    figures go to ``default`` (the command's default location); FILE (.png, .pdf or .svg)
    is the figure, or with several figures the stem of each (``out.png`` ->
    ``out_fig08_body_dynamics.png``, ...: :func:`mjroll.output.figures_as`)."""
    p.add_argument("--plot", nargs="?", const="", default=None, metavar="FILE",
                   help=f"draw {what}: into FILE (.png, .pdf or .svg) if given, else {default}")


def plot_file(args, option: str = "--plot"):
    """The checked FILE of ``--plot FILE`` (:func:`mjroll.output.check_output_file`), or
    None when ``--plot`` has no value or is not given."""
    from mjroll.output import FIGURE_SUFFIXES, check_output_file

    value = getattr(args, "plot", None)
    if not value:
        return None
    return check_output_file(value, option, FIGURE_SUFFIXES)


def report_written(paths) -> None:
    """A line ``wrote PATH`` on stdout for each file a command wrote (results and these
    lines share stdout in every command; progress goes to stderr)."""
    for p in paths:
        print(f"wrote {p}")


def out_dir(option: str | None, default: Path, name: str = "--out") -> Path:
    """The output folder of ``--out`` (or ``default``), checked before any work starts: a
    file in its place or a folder that cannot be written is bad input naming the option."""
    from mjroll.output import check_output_dir

    return check_output_dir(Path(option) if option else default, name)


# Progress: on a terminal one line rewritten in place; into a file or a pipe (a batch log)
# a line every PROGRESS_INTERVAL_S seconds, so that a long job is never silent.
PROGRESS_INTERVAL_S = 5.0


def _fmt_s(seconds: float) -> str:
    if seconds < 100:
        return f"{seconds:.0f} s"
    minutes, sec = divmod(int(round(seconds)), 60)
    return f"{minutes} min {sec:02d} s"


class Progress:
    """A progress callback taking a fraction 0..1, written to stderr.

    ``tty`` (default: whether the stream is a terminal) chooses the form: in place, or a
    new line at most every ``interval_s`` seconds. :meth:`done` ends it.
    """

    def __init__(self, label: str = "", stream=None, tty: bool | None = None,
                 interval_s: float = PROGRESS_INTERVAL_S, clock=None):
        import time

        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.interval_s = interval_s
        self.clock = clock or time.monotonic
        self.start = self.clock()
        self.last_line = None   # time of the last line written (non-tty)
        self.fraction = 0.0
        self.open = False

    def text(self, fraction: float) -> str:
        elapsed = self.clock() - self.start
        eta = ""
        if 0.02 <= fraction < 1.0 and elapsed > 1.0:
            eta = f", about {_fmt_s(elapsed / fraction * (1.0 - fraction))} left"
        head = f"mjroll: {self.label} " if self.label else "mjroll: "
        return f"{head}{fraction:6.1%}, {_fmt_s(elapsed)}{eta}"

    def __call__(self, fraction: float) -> None:
        self.fraction = min(max(float(fraction), 0.0), 1.0)
        if self.tty:
            self.stream.write("\r" + self.text(self.fraction) + "   ")
            self.stream.flush()
            self.open = True
            return
        now = self.clock()
        if self.last_line is None:
            self.last_line = now          # first line after one interval, not at 0 %
            return
        if now - self.last_line >= self.interval_s:
            self.last_line = now
            print(self.text(self.fraction), file=self.stream, flush=True)

    def done(self) -> None:
        """End the progress output (a newline on a terminal)."""
        if self.tty and self.open:
            self.stream.write("\n")
            self.stream.flush()
            self.open = False


def progress_printer(label: str = "") -> Progress:
    """A :class:`Progress` on stderr (kept for callers of the earlier name)."""
    return Progress(label)


def wants_progress(args) -> bool:
    """Progress unless ``--quiet`` or ``--json``: in place on a terminal, and as a line every
    few seconds into a log file or pipe (see :class:`Progress`)."""
    return not getattr(args, "quiet", False) and not getattr(args, "json", False)


def make_progress(args, label: str = "") -> Progress | None:
    """The progress reporter of a command, or None when it is silenced."""
    return Progress(label) if wants_progress(args) else None


# --- tyre temperature and pressure (mjroll.tyre.thermal) --------------------------------------
AMBIENT_LIMITS_C = (-40.0, 50.0)
TYRE_START_LIMITS_C = (-40.0, 90.0)


def _temperature(bounds):
    lo, hi = bounds

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(v) or not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{text} degC is outside {lo:g}..{hi:g} degC")
        return v
    return parse


#: Cold inflation pressures a run accepts (mjroll.tyre.thermal.ThermalConditions).
SET_PRESSURE_LIMITS_KPA = (50.0, 600.0)


def _pressure(text: str) -> float:
    lo, hi = SET_PRESSURE_LIMITS_KPA
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v) or not lo <= v <= hi:
        raise argparse.ArgumentTypeError(f"{text} kPa is outside {lo:g}..{hi:g} kPa")
    return v


def add_thermal_options(p: argparse.ArgumentParser) -> None:
    """``--ambient-c``, ``--tyre-start-c``, ``--set-pressure-kpa``, ``--warm-start``,
    ``--thermal on|off``."""
    p.add_argument("--ambient-c", type=_temperature(AMBIENT_LIMITS_C), metavar="DEGC",
                   help="ambient (air and road) temperature (default: the cycle's regulatory "
                   "test temperature: 23 degC WLTC, 25 degC NEDC and the EPA cycles)")
    p.add_argument("--tyre-start-c", type=_temperature(TYRE_START_LIMITS_C), metavar="DEGC",
                   help="temperature of the soaked tyres at the start (default: the ambient)")
    p.add_argument("--set-pressure-kpa", type=_pressure, metavar="KPA",
                   help="cold inflation pressure (gauge) the soaked tyres are set to at their "
                   f"start temperature, {SET_PRESSURE_LIMITS_KPA[0]:g}..."
                   f"{SET_PRESSURE_LIMITS_KPA[1]:g} kPa (default 210, the ISO 28580 test "
                   "pressure of a standard-load tyre)")
    p.add_argument("--warm-start", action="store_true",
                   help="start with the tyres in their ISO 28580 warm-up state (their "
                   "rolling-resistance multiplier 1 at the start; they then follow the "
                   "cycle and the ambient)")
    p.add_argument("--thermal", choices=("on", "off"), default="on",
                   help="tyre temperature and pressure model (off: the paper's constant "
                   "operating condition; default on)")


def thermal_from_args(args):
    """The :class:`mjroll.tyre.thermal.ThermalConditions` of :func:`add_thermal_options`;
    contradictory options are an :class:`InputError` naming the option."""
    from mjroll.tyre.thermal import ThermalConditions

    if args.thermal == "off":
        for name, flag in (("ambient_c", "--ambient-c"), ("tyre_start_c", "--tyre-start-c"),
                           ("set_pressure_kpa", "--set-pressure-kpa"),
                           ("warm_start", "--warm-start")):
            if getattr(args, name, None) is not None and getattr(args, name) is not False:
                raise InputError("has no effect with --thermal off", source=flag)
        return ThermalConditions(mode="off")
    if args.warm_start and args.tyre_start_c is not None:
        raise InputError("a warm start has the ISO 28580 tyre state; give one of "
                         "--warm-start and --tyre-start-c", source="--tyre-start-c")
    pressure = getattr(args, "set_pressure_kpa", None)
    if args.warm_start and pressure is not None:
        raise InputError("a warm start has the ISO 28580 tyre state (210 kPa set at 25 degC); "
                         "give one of --warm-start and --set-pressure-kpa",
                         source="--set-pressure-kpa")
    extra = {} if pressure is None else {"set_pressure_kPa": pressure}
    return ThermalConditions(mode="warm" if args.warm_start else "cold",
                             ambient_c=args.ambient_c, tyre_start_c=args.tyre_start_c, **extra)


# --- routes (mjroll road show, mjroll run ROUTE) ----------------------------------------------
def seed_number(text: str) -> int:
    """An argparse type: a seed, an integer 0..:data:`mjroll.road.roughness.MAX_SEED`."""
    from mjroll.road.roughness import MAX_SEED

    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= v <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"{text} is outside 0..2^63-1 (a seed is a "
                                         "non-negative integer)")
    return v


def road_class(text: str) -> str:
    """An argparse type: an ISO 8608 class letter A-H (any case)."""
    key = text.strip().upper()
    if len(key) != 1 or key not in "ABCDEFGH":
        raise argparse.ArgumentTypeError(f"unknown ISO 8608 class {text!r} (A-H)")
    return key


def file_name(text: str) -> str:
    """An argparse type: a non-empty file name."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty file name")
    return text


def add_route_options(p, cycle_dest: str = "cycle", mu_note: str = "") -> None:
    """A route's speed trace (``--cycle`` into ``cycle_dest``, ``--speed-limit-kmh``,
    ``--a-lat``), its grip check (``--mu``; ``mu_note`` is added to its help) and its surface
    (``--roughness``, ``--seed``, ``--surface``, ``--track-m``): the arguments of
    :func:`mjroll.road.prepare_route` and :func:`mjroll.road.route.route_cycle`. Their
    defaults are None (so that an option given where it has no effect is refused, never
    ignored: :func:`route_option_values`); the help states the value taken."""
    from mjroll.road.route import A_LAT_COMFORT_MPS2, MU_DRY

    p.add_argument("--cycle", dest=cycle_dest, metavar="NAME_OR_PATH",
                   help="drive this cycle's speed trace along the route (mapped by distance)")
    p.add_argument("--speed-limit-kmh", type=bounded_number(400.0, "km/h", low=0.0),
                   metavar="V", help="legal limit: the driver's speed profile follows it")
    p.add_argument("--a-lat", type=bounded_number(15.0, "m/s^2", low=0.0), metavar="M/S2",
                   help=f"comfort lateral acceleration of the speed profile from a limit "
                   f"(default {A_LAT_COMFORT_MPS2})")
    p.add_argument("--mu", type=bounded_number(3.0, "", low=0.0),
                   help=f"tyre-road friction of the grip check and the axles' traction and "
                   f"braking limits (default {MU_DRY}{mu_note})")
    p.add_argument("--roughness", type=road_class, metavar="A-H",
                   help="lay an ISO 8608 random surface of this class on the route")
    p.add_argument("--seed", type=seed_number, help="seed of --roughness (default 1)")
    p.add_argument("--surface", type=file_name, metavar="FILE",
                   help="lay this surface on the route (two-track CSV or OpenCRG grid)")
    p.add_argument("--iri", type=bounded_number(20.0, "m/km", low=0.0), metavar="M_PER_KM",
                   help="scale the surface of --roughness or --surface to this mean IRI of "
                   "its wheel tracks (0.1..20 m/km; the IRI is linear in the heights)")
    p.add_argument("--track-m", type=bounded_number(5.0, "m", low=0.0), metavar="M",
                   help="wheel-track distance of the surface (default 1.6, the SUV's)")


def route_option_values(args, route=None, *, cycle_dest: str = "cycle",
                        surface_needed_for=("--track-m", "--iri")) -> dict:
    """The route options of :func:`add_route_options` resolved for ``route`` (a
    :class:`mjroll.road.Route` before its surface is laid, or None for a cycle driven on a
    straight road), each given option checked to have an effect: an option that would
    change nothing is bad input naming it (``--seed`` without ``--roughness``, ``--a-lat``
    where the speed does not come from a limit, ``--track-m`` without a surface, both a
    cycle and a limit). Returns ``cycle``, ``speed_limit_kmh``, ``a_lat_mps2``, ``mu``,
    ``roughness``, ``seed``, ``surface``, ``track_m``, ``iri_m_per_km`` (None where not given)."""
    from mjroll.road.route import A_LAT_COMFORT_MPS2

    cycle = getattr(args, cycle_dest)
    if cycle is not None and args.speed_limit_kmh is not None:
        raise InputError("the speed comes from --cycle or from --speed-limit-kmh: give one",
                         source="--speed-limit-kmh")
    if args.roughness is not None and args.surface is not None:
        raise InputError("give a roughness class or a surface file, not both",
                         source="--surface")
    if args.seed is not None and args.roughness is None:
        raise InputError("seeds the ISO 8608 surface of --roughness, and there is none",
                         source="--seed")
    has_surface = (args.roughness is not None or args.surface is not None
                   or (route is not None and route.surface is not None))
    for flag in surface_needed_for:
        if getattr(args, flag[2:].replace("-", "_"), None) is not None and not has_surface:
            raise InputError("has no effect on a smooth road (give --roughness or --surface)",
                             source=flag)
    if args.a_lat is not None:
        from_limit = args.speed_limit_kmh is not None or (
            cycle is None and route is not None and route.speed_mps is None
            and route.speed_limit_mps is not None)
        if not from_limit:
            if route is None or cycle is not None:
                where = "the speed is the cycle's trace"
            elif route.speed_mps is not None:
                where = "the speed is the route's own (a speed column or GPS times)"
            else:
                where = "there is no speed limit (give --speed-limit-kmh)"
            raise InputError(f"shapes the driver's profile from a speed limit; here {where}",
                             source="--a-lat")
    return {"cycle": cycle, "speed_limit_kmh": args.speed_limit_kmh,
            "a_lat_mps2": A_LAT_COMFORT_MPS2 if args.a_lat is None else args.a_lat,
            "mu": args.mu, "roughness": args.roughness,
            "seed": 1 if args.seed is None else args.seed, "surface": args.surface,
            "track_m": 1.6 if args.track_m is None else args.track_m,
            "iri_m_per_km": args.iri}
