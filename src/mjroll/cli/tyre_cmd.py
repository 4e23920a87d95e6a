"""``mjroll tyre eval`` (one operating point) and ``mjroll tyre map`` (Fig. 5/6 maps)."""

from __future__ import annotations

import math

from mjroll.cli.common import print_json, report_written
from mjroll.errors import InputError, SimulationError
from mjroll.tyre import MODEL_NAMES, get_model

#: Vertical load of ``tyre eval``: a tyre in contact carries a positive load, and 100 kN is
#: twice a heavy truck tyre's rating (a car tyre of load index 105 is rated 9.1 kN).
MAX_FZ_N = 1e5


def register(sub) -> None:
    p = sub.add_parser("tyre", help="evaluate tyre rolling-loss models, draw tyre maps",
                       description="Tyre rolling-loss models: ebm (reconstructed Extended "
                       "Brush Model), constant (ISO 28580), j2452 (SAE J2452), mf61 (Magic "
                       "Formula rolling resistance from a .tir file).")
    tsub = p.add_subparsers(dest="tyre_command", metavar="ACTION")
    tsub.required = True
    e = tsub.add_parser("eval", help="evaluate a model at one operating point",
                        description="Evaluate a tyre model at one operating point of a left "
                        "wheel of the car, with the angles as mjroll run takes them: --toe "
                        "positive toe-in, --camber negative when the wheel's top leans "
                        "inboard (so --toe 0.2 --camber -1 is the front-left wheel of "
                        "mjroll run --toe 0.2 --camber -1). The lateral force and aligning "
                        "moment are in the tyre's axes (y left, z up): toe-in and negative "
                        "camber push the left wheel inboard (negative). The tyre model's "
                        "own slip angle is printed beside the toe: minus the toe, for a left "
                        "wheel. A right wheel is the mirror image: the same losses, the "
                        "lateral force and aligning moment of the opposite sign.")
    e.add_argument("--fz", type=float, required=True, metavar="N",
                   help=f"vertical load [N], 0 < N <= {MAX_FZ_N:g}")
    e.add_argument("--speed-kmh", type=float, required=True, metavar="V", help="speed [km/h]")
    e.add_argument("--toe", type=float, default=0.0, metavar="DEG",
                   help="static toe [deg] (toe-in +), default 0")
    e.add_argument("--camber", type=float, default=0.0, metavar="DEG",
                   help="camber [deg] (top inboard -), default 0")
    _model_args(e)
    e.add_argument("--json", action="store_true", help="print JSON only")
    e.set_defaults(func=run_eval)
    m = tsub.add_parser("map", help="write the paper's Fig. 5 and Fig. 6 maps (PNG + CSV)",
                        description="Write fig5.png (RRC against load; RRC against toe and "
                        "camber), fig6.png (dissipation against toe x camber at the front "
                        "static load, 80 km/h) and their data as CSV into DIR (all five "
                        "files together, or none; inputs.json beside them).")
    m.add_argument("--out", required=True, metavar="DIR", help="output directory")
    m.add_argument("--force", action="store_true",
                   help="replace a result of other inputs in --out")
    _model_args(m)
    m.set_defaults(func=run_map)


def _model_args(p) -> None:
    p.add_argument("--model", default="ebm", metavar="NAME",
                   help=f"tyre model: {', '.join(MODEL_NAMES)} (default ebm)")
    p.add_argument("--tir", metavar="FILE", help=".tir property file (model mf61; default: "
                   "the shipped 235/75 R15 file)")


def _model(args):
    name = str(args.model).strip().lower()
    if name not in MODEL_NAMES:
        raise InputError(f"unknown tyre model {args.model!r} (choose from "
                         f"{', '.join(MODEL_NAMES)})", source="--model")
    if args.tir is not None and name != "mf61":
        raise InputError("applies to --model mf61 only", source="--tir")
    return get_model(name, tir_path=args.tir) if name == "mf61" else get_model(name)


def _finite(value: float, option: str, lo: float, hi: float, open_low: bool = False) -> float:
    if not math.isfinite(value) or not lo <= value <= hi or (open_low and value == lo):
        span = f"({lo:g}, {hi:g}]" if open_low else f"[{lo:g}, {hi:g}]"
        raise InputError(f"must be a number in {span}, got {value:g}", source=option)
    return value


def _check_result(out: dict, model) -> None:
    """A non-finite output (a parameter out of range in the model's own files) is an error,
    never a number: JSON has no Infinity, and an engineer must not read one."""
    bad = {k: v for k, v in out.items() if isinstance(v, float) and not math.isfinite(v)}
    for k, v in out.get("loss_breakdown_W", {}).items():
        if not math.isfinite(v):
            bad[f"loss_breakdown_W.{k}"] = v
    if bad:
        k, v = next(iter(bad.items()))
        src = getattr(model, "tir_path", None)
        raise SimulationError(f"tyre model {model.name} gives {k} = {v} at Fz = {out['fz_N']:g} "
                              f"N, {out['speed_mps'] * 3.6:g} km/h"
                              + (f": check the parameters of {src}" if src else ""))


def run_eval(args) -> int:
    from mjroll.api import tyre_point

    fz = _finite(args.fz, "--fz", 0.0, MAX_FZ_N, open_low=True)
    vk = _finite(args.speed_kmh, "--speed-kmh", 0.0, 400.0)
    toe = _finite(args.toe, "--toe", -30.0, 30.0)
    cam = _finite(args.camber, "--camber", -30.0, 30.0)
    model = _model(args)
    out = tyre_point(fz, vk / 3.6, toe_deg=toe, camber_deg=cam, model=model)
    _check_result(out, model)
    if args.json:
        print_json(out)
        return 0
    print(f"model {out['model']}, left wheel: Fz {fz:.1f} N, V {vk:.2f} km/h, toe {toe:g} deg "
          f"(slip angle {out['slip_angle_deg']:g} deg), camber {cam:g} deg")
    print(f"  rolling resistance  {out['rolling_resistance_N']:10.3f} N")
    print(f"  lateral force       {out['lateral_force_N']:10.3f} N (y left)")
    print(f"  aligning moment     {out['aligning_moment_Nm']:10.3f} N m (z up)")
    print(f"  dissipated power    {out['loss_power_W']:10.3f} W")
    print(f"  rolling-loss coeff. {out['rrc']:10.6f}")
    for k, v in out.get("loss_breakdown_W", {}).items():
        print(f"    {k:<20} {v:10.3f} W")
    if "contact_half_length_m" in out:
        print(f"  contact half-length {1e3 * out['contact_half_length_m']:10.1f} mm")
    return 0


RESULT_FILES = ("fig5.png", "fig6.png", "fig5a_rrc_vs_load.csv")


def run_map(args) -> int:
    from mjroll.cli import locations as loc
    from mjroll.output import check_output_dir, transaction
    from mjroll.tyre.maps import write_maps

    out = check_output_dir(args.out, "--out")
    ident = loc.identity("tyre map", [], {"model": str(args.model).strip().lower(),
                                          "tir": loc.file_input(args.tir)})
    earlier = loc.claim(out, ident, RESULT_FILES, args.force)
    model = _model(args)
    with transaction():
        paths = list(write_maps(args.out, model))
        paths.append(loc.commit(out, ident, paths, earlier))
    report_written(paths)
    return 0
