"""Rerun recordings of a run: time series on ``sim_time`` and a 3D view of the car.

A recording is written after the run, from what the run produced, so the simulation loop
never talks to Rerun:

* the run's time series (the ``timeseries.parquet`` DataFrame: ``time_s``,
  ``speed_target_mps``, ``speed_mps``, per wheel ``toe_W_deg``, ``camber_W_deg``, ``fz_W_N``,
  ``rolling_resistance_W_N``, ``loss_power_W_W``, ...) becomes scalar series, one entity
  per quantity with one line per wheel;
* :class:`Frames`, poses sampled during the run at ``rate_hz`` (default 50 Hz), becomes the
  3D scene: the road, the chassis, the wheels turning, the suspension parts as line strips
  between their hardpoints and the tyre force at each contact patch as an arrow. The
  multibody simulation fills a :class:`FrameSampler` through its optional sampling hook; the
  half-car, which has no suspension geometry, gets a schematic scene from
  :func:`halfcar_frames` (a box that heaves and pitches over four wheels).

Everything is sent column-wise (``rr.send_columns``), a whole entity's history per call, and
saved headless to a temporary file that is renamed into place (atomic). The default
blueprint puts the 3D view beside stacked time-series views. Entity paths (stable, the
tests check them)::

    /world/road                         16 m of road (static lines) following the car
    /world/chassis                      Transform3D per frame (world <- chassis)
    /world/chassis/body                 static wireframe box
    /world/chassis/wheel_W              Transform3D per frame (chassis <- wheel), W in FL..RR
    /world/chassis/wheel_W/tyre         static wireframe tyre (two rims, spokes, one red)
    /world/chassis/suspension           LineStrips3D per frame (chassis frame)
    /world/chassis/tyre_force           Arrows3D per frame (contact point, force * scale)
    /series/speed_kmh                   [target, actual]
    /series/toe_deg, camber_deg, slip_angle_deg, wheel_load_N, rolling_resistance_N  [FL..RR]
    /series/tread_temp_degC, gas_temp_degC, inflation_pressure_kPa, rr_scale  [FL..RR]
                                        (runs with the tyre thermal model)
    /series/loss_power_W, rolling_loss_kJ   [proposed, conventional]
    /series/pitch_deg, heave_mm

Geometry below ``/world/chassis`` is expressed in the chassis frame: Rerun stores positions
as float32, whose resolution at 17 km from the origin is 2 mm; chassis-frame coordinates
stay below a few metres, so the suspension keeps sub-millimetre detail and only the chassis
translation carries the large number.

Toe and camber of a few tenths of a degree are invisible at true scale, so the drawing can
exaggerate them by a factor ``exaggerate``: each wheel's spin axis, in the chassis frame,
has its x and z components (toe and camber, small-angle) multiplied by the factor, and the
wheel is turned by the smallest rotation that takes the true axis to the exaggerated one.
The time series always carry the true values.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

WHEELS = ("FL", "FR", "RL", "RR")
TIMELINE = "sim_time"
DEFAULT_RATE_HZ = 50.0
# 10 kN of tyre force is drawn as a 1 m arrow: a static wheel load (~5 kN) reads as half a metre.
DEFAULT_FORCE_SCALE_M_PER_N = 1.0e-4
# Suspension points and contact points are rounded to 0.25 mm, tyre forces to 10 N (1 mm of
# arrow), before they are stored: far below what the eye can see in the 3D view (the time
# series keep full precision). Rounded values repeat, a row equal to the one before is
# dropped, and what is left compresses (LZ4 in the file), which keeps a 50 Hz FTP-75 small.
SCENE_QUANTUM_M = 2.5e-4
FORCE_QUANTUM_N = 10.0

WHEEL_COLORS = {"FL": (31, 119, 180), "FR": (255, 127, 14), "RL": (44, 160, 44),
                "RR": (214, 39, 40)}

# Suspension parts as line strips between hardpoints (site names without the corner suffix),
# McPherson front / double-wishbone rear (the names of mjroll.multibody.hardpoints). A strip
# is drawn for a corner only when all of its sites exist, so a model that names fewer points
# still records what it has.
SUSPENSION_STRIPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("lca", ("LCA_F", "LCA_U", "LCA_B")),
    ("uca", ("UCA_F", "UCA_U", "UCA_B")),
    ("strut", ("SPRING_C", "SPRING_U")),
    ("upright", ("UCA_U", "SPINDLE", "LCA_U")),
    ("upright", ("SPRING_U", "SPINDLE", "LCA_U")),
    ("tierod", ("TIEROD_C", "TIEROD_U", "SPINDLE")),
    ("shock", ("SHOCK_C", "SHOCK_A")),
    ("spring", ("SPRING_C", "SPRING_A")),
)
PART_COLORS = {"lca": (160, 160, 160), "uca": (160, 160, 160), "strut": (230, 180, 40),
               "upright": (120, 120, 220), "tierod": (60, 200, 200), "shock": (230, 180, 40),
               "spring": (240, 90, 90), "halfcar_spring": (240, 90, 90)}


# ----------------------------------------------------------------------------------------
# The data contract between a simulation and the recorder
# ----------------------------------------------------------------------------------------
@dataclass
class Frames:
    """Poses sampled during a run, for the 3D scene (world frame, ISO 8855, SI units).

    ``n`` samples, wheels in the order FL, FR, RL, RR, quaternions scalar-first (w, x, y, z,
    MuJoCo's order).

    Attributes
    ----------
    time_s : (n,) simulated time [s], increasing.
    chassis_pos_m : (n, 3) chassis frame origin in the world [m].
    chassis_quat_wxyz : (n, 4) chassis orientation (world <- chassis).
    wheel_pos_m : (n, 4, 3) wheel centres in the world [m].
    wheel_quat_wxyz : (n, 4, 4) wheel body orientations (world <- wheel), spin included.
    wheel_axis_local : (4, 3) each wheel's spin axis in its own body frame (unit vectors).
    site_names : names of the hardpoint sites (``LCA_F_FL``, ..., ``SPINDLE_RR``).
    site_pos_m : (n, n_sites, 3) site positions in the world [m].
    contact_point_m : (n, 4, 3) contact-patch points in the world [m], or None (then the
        point below each wheel centre at one radius is used).
    tyre_force_N : (n, 4, 3) force of the road on each tyre, world frame [N], or None
        (then drawn from the time series' wheel load and rolling resistance).
    wheel_radius_m, wheel_width_m : tyre size for the drawing [m].
    strips : optional explicit strips ``(part, (site, ...))`` with full site names; by
        default they follow :data:`SUSPENSION_STRIPS`.
    """

    time_s: np.ndarray
    chassis_pos_m: np.ndarray
    chassis_quat_wxyz: np.ndarray
    wheel_pos_m: np.ndarray
    wheel_quat_wxyz: np.ndarray
    wheel_axis_local: np.ndarray = field(
        default_factory=lambda: np.tile(np.array([0.0, 1.0, 0.0]), (4, 1)))
    site_names: tuple[str, ...] = ()
    site_pos_m: np.ndarray | None = None
    contact_point_m: np.ndarray | None = None
    tyre_force_N: np.ndarray | None = None
    wheel_radius_m: float = 0.367
    wheel_width_m: float = 0.235
    strips: tuple[tuple[str, tuple[str, ...]], ...] | None = None

    def __len__(self) -> int:
        return len(self.time_s)

    def validate(self) -> None:
        n = len(self.time_s)
        shapes = {"chassis_pos_m": (n, 3), "chassis_quat_wxyz": (n, 4),
                  "wheel_pos_m": (n, 4, 3), "wheel_quat_wxyz": (n, 4, 4),
                  "wheel_axis_local": (4, 3)}
        if self.site_pos_m is not None:
            shapes["site_pos_m"] = (n, len(self.site_names), 3)
        if self.contact_point_m is not None:
            shapes["contact_point_m"] = (n, 4, 3)
        if self.tyre_force_N is not None:
            shapes["tyre_force_N"] = (n, 4, 3)
        for name, shape in shapes.items():
            arr = np.asarray(getattr(self, name))
            if arr.shape != shape:
                raise ValueError(f"Frames.{name} has shape {arr.shape}, expected {shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"Frames.{name} holds NaN or inf")
        if n > 1 and np.any(np.diff(self.time_s) <= 0):
            raise ValueError("Frames.time_s must increase strictly")

    def suspension_strips(self) -> list[tuple[str, str, list[int]]]:
        """``(corner, part, [site index, ...])`` for every strip whose sites all exist."""
        index = {name: i for i, name in enumerate(self.site_names)}
        out = []
        if self.strips is not None:
            for part, names in self.strips:
                if all(n in index for n in names):
                    corner = names[0][-2:] if names[0][-2:] in WHEELS else ""
                    out.append((corner, part, [index[n] for n in names]))
            return out
        for corner in WHEELS:
            for part, names in SUSPENSION_STRIPS:
                full = [f"{n}_{corner}" for n in names]
                if all(n in index for n in full):
                    out.append((corner, part, [index[n] for n in full]))
        return out


_GRID_SLACK_S = 1e-6
ROAD_DASH_PERIOD_M = 4.0
ROAD_HALF_LENGTH_M = 8.0
ROAD_HALF_WIDTH_M = 2.0


class FrameSampler:
    """Sampling hook for the multibody simulation: fills :class:`Frames` at ``rate_hz``.

    Usage inside a simulation loop (one attribute test per step; the copy happens only at
    the sampling rate and costs a few microseconds)::

        sampler = options.get("frame_sampler")     # None when no recording was asked for
        if sampler is not None:
            sampler.bind(model)                    # once, after the MjModel is built
        ...
        while ...:                                 # after mj_step1 and the tyre forces
            if sampler is not None and t >= sampler.next_time_s:
                sampler.sample(data, t)

    ``t`` is the run's own clock (cycle time; ``data.time`` if omitted). Samples fall on the
    grid ``k / rate_hz``. ``contact_point_m`` and ``tyre_force_N`` (world frame, (4, 3),
    wheel order FL, FR, RL, RR) may be passed; by default the contact point is the point
    one radius below each wheel centre and the tyre force is the force part of the wheel
    bodies' ``xfrc_applied`` (where a tyre element that acts through ``xfrc_applied`` puts
    the road's force on the tyre). The model needs bodies ``chassis`` and ``wheel_FL`` ...
    ``wheel_RR``; the spin axis is read from hinge joints ``spin_W`` (else the body y axis);
    every site is sampled (hardpoints ``LCA_F_FL`` ...).
    """

    def __init__(self, rate_hz: float = DEFAULT_RATE_HZ, duration_s: float | None = None):
        if not (rate_hz > 0 and math.isfinite(rate_hz)):
            raise ValueError(f"rate_hz must be positive, got {rate_hz!r}")
        self.rate_hz = float(rate_hz)
        self.period_s = 1.0 / self.rate_hz
        self.next_time_s = 0.0
        self._capacity = int(duration_s * self.rate_hz) + 2 if duration_s else 1024
        self._n = 0
        self._bound = False
        self.wheel_radius_m = 0.367
        self.wheel_width_m = 0.235

    def bind(self, model, *, wheel_radius_m: float | None = None,
             wheel_width_m: float | None = None) -> None:
        import mujoco

        def body_id(name: str) -> int:
            i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            if i < 0:
                raise ValueError(f"FrameSampler: the model has no body {name!r}")
            return i

        self._chassis = body_id("chassis")
        self._wheels = [body_id(f"wheel_{w}") for w in WHEELS]
        axes = []
        for w, b in zip(WHEELS, self._wheels):
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"spin_{w}")
            if j >= 0 and int(model.jnt_bodyid[j]) == b:
                a = np.array(model.jnt_axis[j], dtype=float)
            else:
                a = np.array([0.0, 1.0, 0.0])
            axes.append(a / np.linalg.norm(a))
        self.wheel_axis_local = np.array(axes)
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i) or f"site{i}"
                 for i in range(model.nsite)]
        self.site_names = tuple(names)
        self._nsite = model.nsite
        if wheel_radius_m is not None:
            self.wheel_radius_m = float(wheel_radius_m)
        if wheel_width_m is not None:
            self.wheel_width_m = float(wheel_width_m)
        # A new model starts a new recording: fresh buffers of its own shapes.
        self._n = 0
        for name in ("_t", "_cpos", "_cquat", "_wpos", "_wquat", "_spos", "_cp", "_f"):
            self.__dict__.pop(name, None)
        self._alloc(self._capacity)
        self.next_time_s = 0.0
        self._bound = True

    def __len__(self) -> int:
        return self._n

    def _alloc(self, cap: int) -> None:
        def grow(old, shape):
            new = np.zeros((cap,) + shape)
            if old is not None:
                new[: self._n] = old[: self._n]
            return new

        def g(name, shape):
            return grow(getattr(self, name, None), shape)

        self._t = g("_t", ())
        self._cpos = g("_cpos", (3,))
        self._cquat = g("_cquat", (4,))
        self._wpos = g("_wpos", (4, 3))
        self._wquat = g("_wquat", (4, 4))
        self._spos = g("_spos", (self._nsite, 3))
        self._cp = g("_cp", (4, 3))
        self._f = g("_f", (4, 3))
        self._capacity = cap

    def sample(self, data, time_s: float | None = None, contact_point_m=None,
               tyre_force_N=None) -> None:
        if not self._bound:
            raise RuntimeError("FrameSampler.sample called before bind(model)")
        t = float(data.time if time_s is None else time_s)
        if self._n and t <= self._t[self._n - 1]:
            return  # one sample per grid point; a repeated call is ignored
        if self._n == self._capacity:
            self._alloc(2 * self._capacity)
        i = self._n
        self._t[i] = t
        self._cpos[i] = data.xpos[self._chassis]
        self._cquat[i] = data.xquat[self._chassis]
        self._wpos[i] = data.xpos[self._wheels]
        self._wquat[i] = data.xquat[self._wheels]
        if self._nsite:
            self._spos[i] = data.site_xpos
        if contact_point_m is None:
            self._cp[i] = self._wpos[i]
            self._cp[i, :, 2] -= self.wheel_radius_m
        else:
            self._cp[i] = contact_point_m
        if tyre_force_N is None:
            self._f[i] = data.xfrc_applied[self._wheels, :3]
        else:
            self._f[i] = tyre_force_N
        self._n = i + 1
        # Next sample on the fixed grid k / rate (a late sample does not shift the grid),
        # a microsecond early so that a clock summed step by step (3 + 260 * 0.001 =
        # 3.2599999...) still meets it.
        k = math.floor(t * self.rate_hz + _GRID_SLACK_S * self.rate_hz)
        self.next_time_s = (k + 1) * self.period_s - _GRID_SLACK_S

    def frames(self) -> Frames:
        n = self._n
        return Frames(
            time_s=self._t[:n].copy(), chassis_pos_m=self._cpos[:n].copy(),
            chassis_quat_wxyz=self._cquat[:n].copy(), wheel_pos_m=self._wpos[:n].copy(),
            wheel_quat_wxyz=self._wquat[:n].copy(),
            wheel_axis_local=self.wheel_axis_local.copy(), site_names=self.site_names,
            site_pos_m=self._spos[:n].copy() if self._nsite else None,
            contact_point_m=self._cp[:n].copy(), tyre_force_N=self._f[:n].copy(),
            wheel_radius_m=self.wheel_radius_m, wheel_width_m=self.wheel_width_m,
        )


# ----------------------------------------------------------------------------------------
# Rotations (vectorised numpy; post-processing only, never in the simulation loop)
# ----------------------------------------------------------------------------------------
def quat_to_matrix(q_wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from unit quaternions (..., 4), scalar first."""
    q = np.asarray(q_wxyz, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    m = np.empty(q.shape[:-1] + (3, 3))
    m[..., 0, 0] = 1 - 2 * (y * y + z * z)
    m[..., 0, 1] = 2 * (x * y - z * w)
    m[..., 0, 2] = 2 * (x * z + y * w)
    m[..., 1, 0] = 2 * (x * y + z * w)
    m[..., 1, 1] = 1 - 2 * (x * x + z * z)
    m[..., 1, 2] = 2 * (y * z - x * w)
    m[..., 2, 0] = 2 * (x * z - y * w)
    m[..., 2, 1] = 2 * (y * z + x * w)
    m[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def matrix_to_quat_xyzw(m: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) in Rerun's order (x, y, z, w) from rotation matrices."""
    m = np.asarray(m, dtype=float)
    tr = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    # Four candidate formulas; each row uses the one with the largest (best-conditioned) root.
    cand = np.stack([1 + tr, 1 + m[..., 0, 0] - m[..., 1, 1] - m[..., 2, 2],
                     1 - m[..., 0, 0] + m[..., 1, 1] - m[..., 2, 2],
                     1 - m[..., 0, 0] - m[..., 1, 1] + m[..., 2, 2]], axis=-1)
    k = np.argmax(cand, axis=-1)
    r = np.sqrt(np.maximum(np.take_along_axis(cand, k[..., None], -1)[..., 0], 1e-300))
    s = 0.5 / r
    q = np.empty(m.shape[:-2] + (4,))
    w = np.select([k == 0, k == 1, k == 2, k == 3],
                  [0.5 * r, (m[..., 2, 1] - m[..., 1, 2]) * s,
                   (m[..., 0, 2] - m[..., 2, 0]) * s, (m[..., 1, 0] - m[..., 0, 1]) * s])
    x = np.select([k == 0, k == 1, k == 2, k == 3],
                  [(m[..., 2, 1] - m[..., 1, 2]) * s, 0.5 * r,
                   (m[..., 0, 1] + m[..., 1, 0]) * s, (m[..., 0, 2] + m[..., 2, 0]) * s])
    y = np.select([k == 0, k == 1, k == 2, k == 3],
                  [(m[..., 0, 2] - m[..., 2, 0]) * s, (m[..., 0, 1] + m[..., 1, 0]) * s,
                   0.5 * r, (m[..., 1, 2] + m[..., 2, 1]) * s])
    z = np.select([k == 0, k == 1, k == 2, k == 3],
                  [(m[..., 1, 0] - m[..., 0, 1]) * s, (m[..., 0, 2] + m[..., 2, 0]) * s,
                   (m[..., 1, 2] + m[..., 2, 1]) * s, 0.5 * r])
    q[..., 0], q[..., 1], q[..., 2], q[..., 3] = x, y, z, w
    return q


def _rot(axis: str, angle_rad: np.ndarray) -> np.ndarray:
    """Elementary rotations (..., 3, 3) about x, y or z."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    m = np.zeros(np.shape(angle_rad) + (3, 3))
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    k = 3 - i - j
    m[..., k, k] = 1.0
    m[..., i, i] = c
    m[..., j, j] = c
    m[..., i, j] = -s
    m[..., j, i] = s
    return m


def _align_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Smallest rotations (..., 3, 3) taking unit vectors ``a`` onto unit vectors ``b``.

    Rodrigues with v = a x b, c = a . b (unit vectors, never opposite here):
    R = c I + [v]x + v v^T / (1 + c).
    """
    v = np.cross(a, b)
    c = np.sum(a * b, axis=-1)
    f = 1.0 / (1.0 + c)
    r = v[..., :, None] * v[..., None, :] * f[..., None, None]
    r[..., 0, 0] += c
    r[..., 1, 1] += c
    r[..., 2, 2] += c
    r[..., 0, 1] -= v[..., 2]
    r[..., 0, 2] += v[..., 1]
    r[..., 1, 0] += v[..., 2]
    r[..., 1, 2] -= v[..., 0]
    r[..., 2, 0] -= v[..., 1]
    r[..., 2, 1] += v[..., 0]
    return r


def exaggerate_wheel_rotation(r_cw: np.ndarray, axis_local: np.ndarray,
                              factor: float) -> np.ndarray:
    """Wheel orientations in the chassis frame with toe and camber scaled by ``factor``.

    ``r_cw`` (n, 4, 3, 3) rotates wheel-frame vectors into the chassis frame; the spin axis
    ``a = r_cw @ axis_local`` points nearly along the chassis y axis, its x component is
    the toe angle and its z component the camber angle (small-angle). The exaggerated axis
    is ``a' = normalise(K a_x, a_y, K a_z)`` and the drawn orientation ``R(a -> a') r_cw``,
    which keeps the wheel's spin angle. ``factor = 1`` returns ``r_cw`` unchanged.
    """
    if factor == 1.0:
        return r_cw
    a = (r_cw @ np.asarray(axis_local, dtype=float)[..., None])[..., 0]
    b = a * np.array([factor, 1.0, factor])
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return _align_rotation(a, b) @ r_cw


# ----------------------------------------------------------------------------------------
# The half-car's schematic scene
# ----------------------------------------------------------------------------------------
def halfcar_frames(timeseries, vehicle=None, rate_hz: float = DEFAULT_RATE_HZ) -> Frames:
    """Schematic :class:`Frames` for the half-car: a body that heaves and pitches.

    The half-car has no unsprung masses and rigid tyres, so the wheel centres stay one
    radius above the road while the body (origin at the CG, ``cg_height_m + heave_m`` above
    the road at the distance travelled) pitches about its y axis (pitch positive nose-down,
    a positive rotation about ISO y). Wheels turn by distance / radius and carry the run's
    static toe and camber (``toe_W_deg``, ``camber_W_deg``); each corner's suspension is a
    line from the body above the axle to the wheel centre; the tyre force arrow is
    (-rolling_resistance_W_N, 0, fz_W_N) at the contact point. Quantities are interpolated
    linearly from the time series onto a ``rate_hz`` grid.
    """
    if vehicle is None:
        from mjroll.vehicle import default_vehicle
        vehicle = default_vehicle()
    ts = timeseries
    t_src = np.asarray(ts["time_s"], dtype=float)
    t = np.arange(0.0, t_src[-1] + 1e-9, 1.0 / rate_hz)
    def col(name, default=0.0):
        if name in ts:
            return np.interp(t, t_src, np.asarray(ts[name], float))
        return np.full(len(t), default)

    speed = np.asarray(ts["speed_mps"], dtype=float)
    dist_src = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t_src))])
    dist = np.interp(t, t_src, dist_src)
    radius = float(vehicle.tyre.unloaded_radius_m)
    lf, lr, h = float(vehicle.lf_m), float(vehicle.lr_m), float(vehicle.cg_height_m)
    heave, pitch = col("heave_m"), col("pitch_rad")
    n = len(t)

    cpos = np.stack([dist, np.zeros(n), h + heave], axis=-1)
    cquat = np.stack([np.cos(pitch / 2), np.zeros(n), np.sin(pitch / 2), np.zeros(n)], axis=-1)
    wpos = np.zeros((n, 4, 3))
    wrot = np.zeros((n, 4, 3, 3))
    spin = dist / radius
    sites, names = [], []
    r_c = quat_to_matrix(cquat)
    for k, w in enumerate(WHEELS):
        axle = vehicle.front if w[0] == "F" else vehicle.rear
        x = lf if w[0] == "F" else -lr
        side = 1.0 if w[1] == "L" else -1.0
        y = side * axle.track_m / 2
        wpos[:, k] = np.stack([dist + x, np.full(n, y), np.full(n, radius)], axis=-1)
        toe = np.radians(col(f"toe_{w}_deg"))
        camber = np.radians(col(f"camber_{w}_deg"))
        # Toe-in turns a left wheel's heading to the right (negative yaw); negative camber
        # (top inboard) leans a left wheel's top to -y (positive roll about x). Mirrored
        # on the right.
        wrot[:, k] = _rot("z", -side * toe) @ _rot("x", -side * camber) @ _rot("y", spin)
        # Body point above the wheel, at CG height in the body frame.
        top_local = np.array([x, y, 0.0])
        sites.append(cpos + np.einsum("nij,j->ni", r_c, top_local))
        names.append(f"SPRING_C_{w}")
        sites.append(wpos[:, k])
        names.append(f"SPINDLE_{w}")
    contact = wpos - np.array([0.0, 0.0, radius])
    force = np.zeros((n, 4, 3))
    for k, w in enumerate(WHEELS):
        force[:, k, 0] = -col(f"rolling_resistance_{w}_N")
        force[:, k, 2] = col(f"fz_{w}_N")
    strips = tuple(("halfcar_spring", (f"SPRING_C_{w}", f"SPINDLE_{w}")) for w in WHEELS)
    return Frames(
        time_s=t, chassis_pos_m=cpos, chassis_quat_wxyz=cquat, wheel_pos_m=wpos,
        wheel_quat_wxyz=_matrix_to_quat_wxyz(wrot), site_names=tuple(names),
        site_pos_m=np.stack(sites, axis=1), contact_point_m=contact, tyre_force_N=force,
        wheel_radius_m=radius, strips=strips,
    )


def _matrix_to_quat_wxyz(m: np.ndarray) -> np.ndarray:
    q = matrix_to_quat_xyzw(m)
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


# ----------------------------------------------------------------------------------------
# Time-series helpers
# ----------------------------------------------------------------------------------------
def cumulative_energy_J(time_s: np.ndarray, power_W: np.ndarray) -> np.ndarray:
    """Cumulative energy [J] of a power trace by the trapezoidal rule, 0 at the first sample.

    E_i = sum_{k<i} (P_k + P_{k+1}) / 2 (t_{k+1} - t_k).
    """
    t = np.asarray(time_s, dtype=float)
    p = np.asarray(power_W, dtype=float)
    return np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(t))])


# ----------------------------------------------------------------------------------------
# The recording
# ----------------------------------------------------------------------------------------
def _series_specs(ts) -> list[tuple[str, list[str], list[np.ndarray], list[tuple]]]:
    """(entity, line names, arrays, colors) of the time series present in ``ts``."""
    specs = []
    if "speed_target_mps" in ts or "speed_mps" in ts:
        names, arrs, cols = [], [], []
        for name, key, color in (("target", "speed_target_mps", (120, 120, 120)),
                                 ("actual", "speed_mps", (31, 119, 180))):
            if key in ts:
                names.append(name)
                arrs.append(np.asarray(ts[key], float) * 3.6)
                cols.append(color)
        specs.append(("series/speed_kmh", names, arrs, cols))
    for entity, fmt in (("toe_deg", "toe_{}_deg"), ("camber_deg", "camber_{}_deg"),
                        ("slip_angle_deg", "slip_angle_{}_deg"), ("wheel_load_N", "fz_{}_N"),
                        ("rolling_resistance_N", "rolling_resistance_{}_N"),
                        ("tread_temp_degC", "tread_temp_{}_degC"),
                        ("gas_temp_degC", "gas_temp_{}_degC"),
                        ("inflation_pressure_kPa", "inflation_pressure_{}_kPa"),
                        ("rr_scale", "rr_scale_{}")):
        present = [w for w in WHEELS if fmt.format(w) in ts]
        if present:
            specs.append((f"series/{entity}", present,
                          [np.asarray(ts[fmt.format(w)], float) for w in present],
                          [WHEEL_COLORS[w] for w in present]))
    if "pitch_rad" in ts:
        specs.append(("series/pitch_deg", ["pitch"], [np.degrees(np.asarray(ts["pitch_rad"], float))],
                      [(148, 103, 189)]))
    if "heave_m" in ts:
        specs.append(("series/heave_mm", ["heave"], [np.asarray(ts["heave_m"], float) * 1e3],
                      [(140, 86, 75)]))
    return specs


def _strip_array(points: np.ndarray, lengths: Sequence[int]):
    """Arrow array of LineStrip3D from (n_frames, n_points, 3) points, strips of ``lengths``."""
    import pyarrow as pa
    import rerun as rr

    dtype = rr.components.LineStrip3DBatch._ARROW_DATATYPE
    n = points.shape[0]
    values = pa.FixedSizeListArray.from_arrays(
        pa.array(points.astype(np.float32).reshape(-1), pa.float32()), type=dtype.value_type)
    per_frame = np.asarray(lengths, dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(np.tile(per_frame, n))]).astype(np.int32)
    return pa.ListArray.from_arrays(pa.array(offsets), values, type=dtype)


def _quantise(x: np.ndarray, quantum: float) -> np.ndarray:
    return np.round(x / quantum) * quantum


def _tyre_wireframe(radius_m: float, width_m: float, axis: np.ndarray, n_seg: int = 36):
    """Line strips of a tyre in its wheel frame: two rims and six spokes (the first red)."""
    axis = axis / np.linalg.norm(axis)
    ref = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    u = ref - axis * (ref @ axis)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    ang = np.linspace(0.0, 2 * np.pi, n_seg + 1)
    strips, colors = [], []
    for side in (-0.5, 0.5):
        ring = (radius_m * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)
                + side * width_m * axis)
        strips.append(ring)
        colors.append((40, 40, 40))
    for k in range(6):
        a = 2 * np.pi * k / 6
        d = np.cos(a) * u + np.sin(a) * v
        strips.append(np.array([np.zeros(3), 0.95 * radius_m * d]))
        colors.append((230, 30, 30) if k == 0 else (150, 150, 150))
    return strips, colors


def default_blueprint(series_entities: Iterable[str]):
    """3D view (tracking the chassis) beside the stacked time-series views."""
    import rerun.blueprint as rrb

    series_entities = list(series_entities)
    titles = {"speed_kmh": "Speed [km/h]", "toe_deg": "Toe [deg] (toe-in +)",
              "camber_deg": "Camber [deg] (top-in -)", "slip_angle_deg": "Slip angle [deg]",
              "wheel_load_N": "Wheel load Fz [N]",
              "rolling_resistance_N": "Rolling resistance [N]",
              "loss_power_W": "Rolling-loss power [W]",
              "rolling_loss_kJ": "Cumulative rolling loss [kJ]",
              "pitch_deg": "Pitch [deg] (nose-down +)", "heave_mm": "Heave [mm]",
              "tread_temp_degC": "Tread/carcass temperature [degC]",
              "gas_temp_degC": "Inflation gas temperature [degC]",
              "inflation_pressure_kPa": "Inflation pressure [kPa] (gauge)",
              "rr_scale": "Rolling-resistance multiplier [-] (temperature, pressure)"}
    main = ["speed_kmh", "toe_deg", "camber_deg", "wheel_load_N", "rolling_resistance_N",
            "rolling_loss_kJ"]
    views = []
    for key in main:
        if f"series/{key}" in series_entities:
            views.append(rrb.TimeSeriesView(origin=f"/series/{key}", name=titles[key]))
    extra = [rrb.TimeSeriesView(origin=f"/series/{k}", name=titles[k])
             for k in ("loss_power_W", "slip_angle_deg", "pitch_deg", "heave_mm",
                       "tread_temp_degC", "gas_temp_degC", "inflation_pressure_kPa", "rr_scale")
             if f"series/{k}" in series_entities]
    right = rrb.Vertical(*views)
    if extra:
        right = rrb.Vertical(*views, rrb.Tabs(*extra, name="More"))
    return rrb.Blueprint(
        rrb.Horizontal(_view3d(), right, column_shares=[3, 2]),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
        collapse_panels=True,
    )


def _view3d():
    import rerun.blueprint as rrb

    return rrb.Spatial3DView(
        name="Vehicle", origin="/world",
        eye_controls=rrb.EyeControls3D(tracking_entity="/world/chassis"),
    )


@dataclass
class RecordStats:
    """What :func:`record_run` wrote."""

    path: str
    n_series_samples: int
    n_frames: int
    file_size_bytes: int
    entities: list[str]


def record_run(path: str | os.PathLike, timeseries, *, frames: Frames | None = None,
               conventional_loss_power_W: np.ndarray | None = None,
               exaggerate: float = 1.0,
               force_scale_m_per_N: float = DEFAULT_FORCE_SCALE_M_PER_N,
               title: str | None = None, route=None) -> RecordStats:
    """Write a Rerun recording of a run to ``path`` (atomically) and return what it holds.

    Parameters
    ----------
    path : destination ``.rrd`` file.
    timeseries : mapping of column name -> 1-D array (a pandas DataFrame works), with at
        least ``time_s`` [s]; the columns of ``timeseries.parquet`` that are present become
        series (see the module docstring).
    frames : poses for the 3D scene (:class:`FrameSampler` or :func:`halfcar_frames`);
        None records the time series only.
    conventional_loss_power_W : conventional-approach loss power [W] at the time series'
        samples; by default the sum of the ``loss_power_conv_W_W`` columns that
        :func:`mjroll.run.run_cycle` adds. Drawn beside the proposed loss in
        ``loss_power_W`` and, integrated, in ``rolling_loss_kJ``.
    exaggerate : factor on toe and camber in the 3D drawing (>= 1 typically; 1 = true).
    force_scale_m_per_N : arrow length per newton of tyre force [m/N].
    title : recording name shown in the viewer.
    route : the :class:`mjroll.road.Route` the run drove: the road is drawn as the
        route's edges and centre line in the world frame (``/world/road``, static) and the
        car's path as ``/world/path``, instead of the moving piece of straight road.
    """
    import rerun as rr

    from mjroll.output import atomic_path

    if not (math.isfinite(exaggerate) and exaggerate > 0):
        raise ValueError(f"exaggerate must be a positive number, got {exaggerate!r}")
    ts = timeseries
    if "time_s" not in ts:
        raise ValueError("the time series has no 'time_s' column")
    t = np.asarray(ts["time_s"], dtype=float)
    if t.ndim != 1 or len(t) == 0 or np.any(np.diff(t) <= 0):
        raise ValueError("time_s must be a non-empty, strictly increasing 1-D array")
    if frames is not None:
        frames.validate()

    specs = _series_specs(ts)
    loss_cols = [f"loss_power_{w}_W" for w in WHEELS]
    if all(c in ts for c in loss_cols):
        proposed = sum(np.asarray(ts[c], float) for c in loss_cols)
        names, arrs, cols = ["proposed"], [proposed], [(31, 119, 180)]
        conv_cols = [f"loss_power_conv_{w}_W" for w in WHEELS]
        if conventional_loss_power_W is None and all(c in ts for c in conv_cols):
            conventional_loss_power_W = sum(np.asarray(ts[c], float) for c in conv_cols)
        if conventional_loss_power_W is not None:
            conv = np.asarray(conventional_loss_power_W, dtype=float)
            if conv.shape != t.shape:
                raise ValueError("conventional_loss_power_W must have one value per time_s")
            names.append("conventional")
            arrs.append(conv)
            cols.append((120, 120, 120))
        specs.append(("series/loss_power_W", names, arrs, cols))
        specs.append(("series/rolling_loss_kJ", names,
                      [cumulative_energy_J(t, a) / 1e3 for a in arrs], cols))

    rec = rr.RecordingStream("mjroll", recording_id=f"mjroll-{os.getpid()}-{id(ts):x}",
                             send_properties=False)
    entities: list[str] = []
    final = Path(path)
    with atomic_path(final, suffix=".rrd.tmp") as tmp:
        rec.save(tmp, default_blueprint=default_blueprint([s[0] for s in specs]))
        if title:
            rec.send_recording_name(title)
        time_col = rr.TimeColumn(TIMELINE, duration=t)
        for entity, names, arrs, colors in specs:
            rec.log(entity, rr.SeriesLines(names=names, colors=colors), static=True)
            rec.send_columns(entity, indexes=[time_col],
                             columns=rr.Scalars.columns(scalars=np.stack(arrs, axis=-1)),
                             strict=True)
            entities.append(entity)
        if frames is not None and len(frames):
            entities += _send_scene(rec, frames, ts, exaggerate, force_scale_m_per_N, route)
        rec.flush()
        rec.disconnect()
        size = os.path.getsize(tmp)
    return RecordStats(path=str(final), n_series_samples=len(t),
                       n_frames=len(frames) if frames is not None else 0,
                       file_size_bytes=size, entities=entities)


def _changed_rows(*arrays: np.ndarray) -> np.ndarray:
    """Indices of the rows that differ from the row before (the first row always counts).

    The viewer shows an entity's latest row at any time, so a row equal to its predecessor
    adds nothing but bytes: a car waiting at a red light costs no frames.
    """
    n = len(arrays[0])
    diff = np.zeros(n, dtype=bool)
    diff[0] = True
    for a in arrays:
        a = a.reshape(n, -1)
        diff[1:] |= np.any(a[1:] != a[:-1], axis=1)
    return np.flatnonzero(diff)


def _send_scene(rec, fr: Frames, ts, exaggerate: float, force_scale: float,
                route=None) -> list[str]:
    import rerun as rr
    from rerun._baseclasses import ComponentColumn

    entities = []
    t_frames = np.asarray(fr.time_s, float)
    r_c = quat_to_matrix(fr.chassis_quat_wxyz)          # world <- chassis
    r_ct = np.swapaxes(r_c, -1, -2)                     # chassis <- world
    x_c = np.asarray(fr.chassis_pos_m, float)

    def to_chassis(p_world: np.ndarray) -> np.ndarray:
        """World points (n, k, 3) into the chassis frame."""
        # Row vectors: (R^T d)^T = d^T R. In blocks of frames that stay in cache: ten times
        # faster than one batched matmul over a whole cycle's 100k frames.
        out = np.empty(p_world.shape)
        for s in range(0, len(p_world), 4096):
            e = s + 4096
            np.matmul(p_world[s:e] - x_c[s:e, None, :], r_c[s:e], out=out[s:e])
        return out

    def send_transform(entity: str, translation: np.ndarray, quat_xyzw: np.ndarray) -> None:
        tr = translation.astype(np.float32)
        q = quat_xyzw.astype(np.float32)
        keep = _changed_rows(tr, q)
        rec.send_columns(entity, indexes=[rr.TimeColumn(TIMELINE, duration=t_frames[keep])],
                         columns=rr.Transform3D.columns(translation=tr[keep], quaternion=q[keep]),
                         strict=True)
        entities.append(entity)

    send_transform("world/chassis", x_c, matrix_to_quat_xyzw(r_c))

    # Wheels relative to the chassis, toe and camber exaggerated for the drawing.
    wp_c = to_chassis(np.asarray(fr.wheel_pos_m, float))
    r_cw = r_ct[:, None] @ quat_to_matrix(fr.wheel_quat_wxyz)
    r_draw = exaggerate_wheel_rotation(r_cw, np.asarray(fr.wheel_axis_local, float), exaggerate)
    q_draw = matrix_to_quat_xyzw(r_draw)
    for k, w in enumerate(WHEELS):
        ent = f"world/chassis/wheel_{w}"
        send_transform(ent, wp_c[:, k], q_draw[:, k])
        strips, colors = _tyre_wireframe(fr.wheel_radius_m, fr.wheel_width_m,
                                         np.asarray(fr.wheel_axis_local[k], float))
        rec.log(f"{ent}/tyre", rr.LineStrips3D(strips, colors=colors, radii=0.006), static=True)

    # Body: a wireframe box placed from the wheel centres of the first frame.
    x_front = float(np.mean(wp_c[0, :2, 0]))
    x_rear = float(np.mean(wp_c[0, 2:, 0]))
    z_ground = float(np.mean(wp_c[0, :, 2])) - fr.wheel_radius_m
    half_w = float(np.max(np.abs(wp_c[0, :, 1]))) + 0.15
    lo = np.array([x_rear - 1.0, -half_w, z_ground + 0.35])
    hi = np.array([x_front + 0.9, half_w, z_ground + 1.05])
    rec.log("world/chassis/body", rr.Boxes3D(centers=[(lo + hi) / 2], half_sizes=[(hi - lo) / 2],
                                             colors=[(90, 90, 110)], fill_mode="majorwireframe",
                                             radii=0.008), static=True)

    # Suspension strips in the chassis frame.
    if fr.site_pos_m is not None:
        strips = fr.suspension_strips()
        if strips:
            idx = np.concatenate([s[2] for s in strips])
            pts = _quantise(to_chassis(np.asarray(fr.site_pos_m, float)[:, idx]),
                            SCENE_QUANTUM_M).astype(np.float32)
            keep = _changed_rows(pts)
            lengths = [len(s[2]) for s in strips]
            col = ComponentColumn(rr.LineStrips3D.descriptor_strips(),
                                  rr.components.LineStrip3DBatch(_strip_array(pts[keep], lengths)),
                                  lengths=np.full(len(keep), len(strips)))
            ent = "world/chassis/suspension"
            rec.log(ent, rr.LineStrips3D.from_fields(
                colors=[PART_COLORS.get(s[1], (200, 200, 200)) for s in strips],
                radii=[0.01] * len(strips)), static=True)
            rec.send_columns(ent, indexes=[rr.TimeColumn(TIMELINE, duration=t_frames[keep])],
                             columns=[col], strict=True)
            entities.append(ent)

    # Tyre force arrows at the contact patches.
    n = len(fr)
    if fr.contact_point_m is not None:
        cp = np.asarray(fr.contact_point_m, float)
    else:
        cp = np.asarray(fr.wheel_pos_m, float) - np.array([0.0, 0.0, fr.wheel_radius_m])
    if fr.tyre_force_N is not None:
        f_world = np.asarray(fr.tyre_force_N, float)
    else:
        # From the time series: rolling resistance along the chassis' -x, load along +z.
        t_src = np.asarray(ts["time_s"], float)
        f_local = np.zeros((n, 4, 3))
        for k, w in enumerate(WHEELS):
            for comp, key, sign in ((0, f"rolling_resistance_{w}_N", -1.0), (2, f"fz_{w}_N", 1.0)):
                if key in ts:
                    f_local[:, k, comp] = sign * np.interp(t_frames, t_src,
                                                           np.asarray(ts[key], float))
        f_world = (f_local * np.array([1.0, 0.0, 0.0])) @ r_ct
        f_world[:, :, 2] += f_local[:, :, 2]
    cp_c = _quantise(to_chassis(cp), SCENE_QUANTUM_M).astype(np.float32)
    f_c = (_quantise(f_world @ r_c, FORCE_QUANTUM_N)
           * force_scale).astype(np.float32)
    keep = _changed_rows(cp_c, f_c)
    ent = "world/chassis/tyre_force"
    rec.log(ent, rr.Arrows3D.from_fields(colors=[WHEEL_COLORS[w] for w in WHEELS],
                                         radii=[0.015] * 4), static=True)
    rec.send_columns(ent, indexes=[rr.TimeColumn(TIMELINE, duration=t_frames[keep])],
                     strict=True,
                     columns=rr.Arrows3D.columns(
                         origins=cp_c[keep].reshape(-1, 3),
                         vectors=f_c[keep].reshape(-1, 3)).partition(np.full(len(keep), 4)))
    entities.append(ent)

    if route is not None:
        entities += _send_route(rec, route, x_c)
        return entities

    # Road: a 16 m piece of road (edges, centre dashes every 4 m) that jumps forward by one
    # dash period when the car has driven one; the dashes land where the previous ones
    # were, so the road looks fixed and endless, while the scene stays a car's size (the
    # viewer frames the camera on it) instead of the cycle's 10-17 km.
    z_road = float(np.mean(cp[0, :, 2]))
    period, half_len, edge = ROAD_DASH_PERIOD_M, ROAD_HALF_LENGTH_M, ROAD_HALF_WIDTH_M
    dashes = np.arange(-half_len, half_len, period)
    road = [np.array([[-half_len, s * edge, z_road], [half_len, s * edge, z_road]])
            for s in (-1.0, 1.0)]
    road += [np.array([[d, 0.0, z_road], [d + period / 2, 0.0, z_road]]) for d in dashes]
    rec.log("world/road", rr.LineStrips3D(road, colors=[(60, 60, 60)] * 2
                                          + [(200, 200, 60)] * len(dashes), radii=0.02),
            static=True)
    shift = np.floor(x_c[:, 0] / period) * period
    shift_xyz = np.stack([shift, np.zeros(n), np.zeros(n)], axis=-1).astype(np.float32)
    keep = _changed_rows(shift_xyz)
    rec.send_columns("world/road", indexes=[rr.TimeColumn(TIMELINE, duration=t_frames[keep])],
                     columns=rr.Transform3D.columns(translation=shift_xyz[keep]), strict=True)
    entities.append("world/road")
    return entities


#: Station spacing of a route's drawing, m, and the most points per strip.
ROUTE_DRAW_STEP_M = 2.0
ROUTE_DRAW_MAX_POINTS = 20000


def _send_route(rec, route, chassis_pos_m: np.ndarray) -> list[str]:
    """A route's road (edges and centre line, the smooth surface with its grade and bank)
    and the path the chassis drove, static, in the world frame (float32 keeps 0.5 mm at
    5 km from the origin)."""
    import rerun as rr

    step = max(ROUTE_DRAW_STEP_M, route.length_m / ROUTE_DRAW_MAX_POINTS)
    s = np.append(np.arange(0.0, route.length_m, step), route.length_m)
    strips = []
    for lat in (-ROAD_HALF_WIDTH_M, 0.0, ROAD_HALF_WIDTH_M):
        x, y = route.xy_at(s)
        th = route.heading_at(s)
        px, py = x - lat * np.sin(th), y + lat * np.cos(th)
        z = route.centre_z_at(s) + route.bank_at(s) * lat
        strips.append(np.column_stack((px, py, z)).astype(np.float32))
    rec.log("world/road", rr.LineStrips3D(strips, colors=[(60, 60, 60), (200, 200, 60),
                                                          (60, 60, 60)], radii=0.03),
            static=True)
    path = np.asarray(chassis_pos_m, float)
    k = max(1, len(path) // ROUTE_DRAW_MAX_POINTS)
    rec.log("world/path", rr.LineStrips3D([path[::k].astype(np.float32)],
                                          colors=[(31, 119, 180)], radii=0.02), static=True)
    return ["world/road", "world/path"]


def record_from_result(path: str | os.PathLike, result, *, frames: Frames | None = None,
                       rate_hz: float = DEFAULT_RATE_HZ, exaggerate: float = 1.0) -> RecordStats:
    """Record a finished run (:class:`mjroll.run.RunResult`: ``summary``, ``timeseries``,
    ``vehicle``).

    ``frames`` come from the multibody simulation's :class:`FrameSampler`; without them
    (the half-car and the conventional model) the schematic :func:`halfcar_frames` scene is
    drawn at ``rate_hz``. The conventional loss is the run's own ``loss_power_conv_W_W``.
    """
    ts = result.timeseries
    summary = dict(getattr(result, "summary", None) or {})
    if frames is None or len(frames) == 0:
        frames = halfcar_frames(ts, getattr(result, "vehicle", None), rate_hz)
    title = " ".join(str(summary[k]) for k in ("cycle", "model") if k in summary) or None
    return record_run(path, ts, frames=frames, exaggerate=exaggerate, title=title,
                      route=getattr(result, "route", None))


__all__ = [
    "DEFAULT_RATE_HZ",
    "TIMELINE",
    "WHEELS",
    "FrameSampler",
    "Frames",
    "RecordStats",
    "cumulative_energy_J",
    "default_blueprint",
    "exaggerate_wheel_rotation",
    "halfcar_frames",
    "matrix_to_quat_xyzw",
    "quat_to_matrix",
    "record_from_result",
    "record_run",
]
