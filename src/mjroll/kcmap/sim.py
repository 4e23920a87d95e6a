"""``--model kcmap``: the K&C-map vehicle driven by the multibody loop.

:func:`simulate` is the model function :data:`mjroll.run.MODELS` registers as ``"kcmap"``:
:func:`mjroll.multibody.sim.simulate` with this vehicle as its ``plant``, so that
everything but the vehicle is the multibody run's own code: the options, the trace and its
checks, the settling, the route and the road under every wheel, the tyre force element and
its tyre model, the driver (speed and, inside the vehicle's compiled step, the steering
law), the thermal model, the energy audit, the validity checks, the time series and the
summary. :class:`KcPlant` builds the vehicle (:mod:`mjroll.kcmap.model`) from the maps of
the vehicle in effect (:func:`mjroll.kcmap.maps.vehicle_maps`, cached), and
:class:`KcStepper` steps it with :mod:`mjroll.kcmap.kernels`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from mjroll import compiled as _c
from mjroll.errors import InputError, SimulationError
from mjroll.kcmap import kernels as kk
from mjroll.kcmap import model as km
from mjroll.kcmap.maps import KcMaps, maps_cached, suspension_of, vehicle_maps
from mjroll.multibody import hardpoints as hp
from mjroll.multibody.stepper import Stepper
from mjroll.multibody.tyre_element import evaluate_python_model

#: the travel beyond the maps' range that stops a run (the maps' end tangents carry it on a
#: little: a wheel this far out is beyond what the rig measured), m
TRAVEL_MARGIN_M = 0.01

#: the summary's description of the integrator and solver
INTEGRATOR = "kcmap: MuJoCo's semi-implicit Euler on the 14 dofs (mjroll.kcmap.kernels)"
SOLVER = "kcmap: projected Gauss-Seidel on the spins' brake and lock constraints"


class KcPlant:
    """The K&C-map vehicle of ``maps`` for :func:`mjroll.multibody.sim.simulate`
    (its ``plant``): the model that holds its state, the tyre elements' frames, its
    stepper, the steering law taken into the step."""

    def __init__(self, maps: KcMaps):
        self.maps = maps
        self.coef, self.ucum = km.coefficients(maps)
        self.controller = None
        self.steer_rate_hz = None
        self.steering_ratio = hp.STEERING_RATIO
        self.alignment = None
        self._frames = None

    def load(self, alignment, suspension: str):
        if suspension != self.maps.suspension:
            raise InputError(f"the maps are of the {self.maps.suspension} suspension, the run "
                             f"asks for the {suspension} one", source="suspension")
        self.alignment = alignment
        return km.load(self.maps)

    def frames(self, model, data) -> dict:
        """The arrays the tyre elements read for the wheels (the kernels write them every
        step; the design state's until then)."""
        self._frames = {k: np.array(getattr(data, k)) for k in (
            "xanchor", "xaxis", "cvel", "xipos", "xmat", "subtree_com")}
        self._frames["xfrc_applied"] = np.zeros((model.nbody, 6))
        return self._frames

    def steer_with(self, controller, rate_hz: float, ratio: float | None = None) -> None:
        """The lateral controller taken into the step at ``rate_hz``, the steering wheel
        turning the rack at the overall ``ratio`` (default the SUV's)."""
        self.controller = controller
        self.steer_rate_hz = float(rate_hz)
        self.steering_ratio = float(ratio or hp.STEERING_RATIO)

    def stepper(self, model, data, tyres, **kw) -> "KcStepper":
        return KcStepper(self, model, data, tyres, **kw)


class KcStepper(Stepper):
    """Steps the K&C-map vehicle: the multibody :class:`mjroll.multibody.stepper.Stepper`
    (its loop arrays, the driver's and tyre elements' bindings, its entries for the speed
    and a Python driver's command) with the vehicle's own kernels in place of ``mj_step``:
    compiled (one call for a chunk of steps; with a tyre model in Python, the kernels'
    two phases around it), or interpreted (``MJROLL_PURE_PYTHON=1``)."""

    def __init__(self, plant: KcPlant, model, data, tyres, *, rows: int = 1, mode=None,
                 **kw):
        from mjroll.driver import LateralParams, steer_arrays
        from mjroll.multibody.linkage import shim_rotation
        from mjroll.multibody.model import corner_alignment
        from mjroll.multibody.sim import whole_steps
        from mjroll.multibody.steering import steering_gain_rad_per_m

        super().__init__(model, data, tyres, rows=rows,
                         mode="interpreted" if _c.INTERPRETED else "python", **kw)
        maps = plant.maps
        nv = model.nv
        if nv != kk.NV or model.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError("the K&C-map vehicle's tree: a free body and 4 x (slide, hinge)")
        # MuJoCo's springs and dampers of this tree are none: the loop's sums see the maps'
        # (written by the kernels), the springs explicit
        self.arrays = self.arrays._replace(dof_damping=np.zeros(nv), qfrc_spring=np.zeros(nv),
                                           dof_stiffness=np.zeros(nv), spring_implicit=0)
        F = plant._frames
        ch = int(tyres.chassis)
        jid = {(n, c): mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{n}_{c}")
               for n in ("travel", "spin") for c in hp.CORNERS}
        hub = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"hub_{c}") for c in hp.CORNERS]
        wheel = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"wheel_{c}")
                 for c in hp.CORNERS]
        # the masses as MuJoCo compiled them (the audit's mj_energyVel sees these)
        Rq = np.zeros(9)
        mujoco.mju_quat2Mat(Rq, model.body_iquat[ch])
        Rq = Rq.reshape(3, 3)
        I_c = Rq @ np.diag(model.body_inertia[ch]) @ Rq.T
        I_w = np.array([model.body_inertia[b] for b in wheel])
        if not np.allclose(I_w[:, 0], I_w[:, 2]) or any(
                np.any(model.body_iquat[b] != (1.0, 0.0, 0.0, 0.0)) for b in wheel):
            raise ValueError("the wheels' inertia must be symmetric about the spin axis")
        iv = lambda x: np.array(x, dtype=np.int64)  # noqa: E731
        z, r = maps.travel_m, maps.rack_m
        hz = float(z[1] - z[0])
        hr = float(r[1] - r[0]) if len(r) > 1 else 1.0
        k0 = int(np.argmin(np.abs(r)))
        al = plant.alignment
        shim = np.array([shim_rotation(c, *corner_alignment(al, c)).reshape(-1)
                         for c in hp.CORNERS])
        dt = float(model.opt.timestep)
        steer_on = plant.controller is not None
        if steer_on:
            S = plant.controller.arrays
            every = whole_steps(1.0 / plant.steer_rate_hz, dt, "steering_rate_hz")
        else:
            S = steer_arrays(LateralParams(wheelbase_m=hp.WHEELBASE_M))
            every = 1
        self.steer_rate_hz = plant.steer_rate_hz if steer_on else 0.0
        zq = [int(model.jnt_qposadr[jid[("travel", c)]]) for c in hp.CORNERS]
        cz = maps.compliance_travel_m
        wm = maps.windup_my_Nm
        self.K = K = kk.KcArrays(
            z0=float(z[0]), hz=hz, ihz=1.0 / hz, nz=len(z), r0=float(r[0]), hr=hr,
            ihr=1.0 / hr, nr=len(r), coef=plant.coef, ucum=plant.ucum,
            line0=iv([-1 if hp.axle_of(c) == "front" else k0 for c in hp.CORNERS]),
            wc0=np.array([model.body_pos[b] for b in hub], dtype=float),
            shim=shim, comp=np.ascontiguousarray(
                maps.compliance_by_travel.reshape(24 * len(cz), 10)),
            kbar=np.array(maps.anti_roll_Npm, dtype=float), m_c=float(model.body_mass[ch]),
            com_c=np.array(model.body_ipos[ch], dtype=float), I_c=I_c.reshape(-1).copy(),
            m_u=np.array([model.body_mass[h] + model.body_mass[w] for h, w in zip(hub, wheel)]),
            I_w=I_w, I_h=np.array([model.body_inertia[b] for b in hub], dtype=float),
            g_w=np.array(model.opt.gravity, dtype=float),
            qa=int(model.jnt_qposadr[0]), zq=iv(zq),
            zd=iv([model.jnt_dofadr[jid[("travel", c)]] for c in hp.CORNERS]),
            tq=iv([model.jnt_qposadr[jid[("spin", c)]] for c in hp.CORNERS]),
            td=iv([model.jnt_dofadr[jid[("spin", c)]] for c in hp.CORNERS]),
            tj=iv([jid[("spin", c)] for c in hp.CORNERS]), wb=iv(wheel), ch=ch,
            v_anchor=F["xanchor"], v_axis=F["xaxis"], v_cvel=F["cvel"], v_xipos=F["xipos"],
            v_xmat=F["xmat"], v_xfrc=F["xfrc_applied"], v_subtree=F["subtree_com"],
            rack=np.zeros(1), Rb=np.zeros(9), Cl=np.zeros((4, 3)), aB=np.zeros((4, 3)),
            dC=np.zeros((4, 3)), om=np.zeros((4, 3)), qs=np.zeros(4), cw=np.zeros(4),
            defl=np.zeros((4, 6)), load=np.zeros((4, 5)), lam=np.zeros(4),
            zrange=np.array([math.inf, -math.inf]), M=np.zeros((kk.NV, kk.NV)),
            rhs=np.zeros(kk.NV), X=np.zeros((5, kk.NV)), pgs=np.zeros((4, 4)),
            dof_solref=model.dof_solref, dof_solimp=model.dof_solimp,
            jnt_solref=model.jnt_solref, jnt_solimp=model.jnt_solimp,
            invweight=model.dof_invweight0, steer_on=iv([0]),
            steer_every=int(every),
            sw_gain=1.0 / (plant.steering_ratio * steering_gain_rad_per_m()),
            hand_work=np.zeros(1), rec=np.zeros((max(1, rows), len(kk.REC_COLUMNS))),
            rec_row=iv([0]), mval=np.zeros((4, kk.NQ)), mder=np.zeros((4, kk.NQ)),
            cz0=float(cz[0]), ihcz=1.0 / float(cz[1] - cz[0]), ncz=len(cz),
            wm0=float(wm[0]), ihwm=1.0 / float(wm[1] - wm[0]), nwm=len(wm),
            wrem=np.ascontiguousarray(maps.windup_remainder.reshape(2 * len(wm), 12)),
            cfa=contact_share(maps, tyres.params, dt), dfc=np.zeros((4, 6)),
            dvr=np.zeros((4, 6)), dvw=np.zeros((4, 6)), cwork=np.zeros(1))
        self.S = S
        self.steer = steer_on
        self.controller = plant.controller
        self.maps = maps
        if self.mode != "interpreted":
            self._kc_binding = _c.bind(K)
            self._s_binding = _c.bind(S)
            self._bind((self._kc_binding, self._s_binding))
        else:
            self._bind()
            self._kviews = _c.as_views(K)
            self._sviews = _c.as_views(S)

    # -- stepping ------------------------------------------------------------------------
    def advancer(self):
        """The loop's ``advance(k)``: with the tyre model in the kernels, the compiled entry
        itself (a chunk a call, no Python between)."""
        if self.mode == "python" and self.tyres.tyre_in_kernel:
            entry, addr, dt = kk._entry_advance, self.address, float(self.model.opt.timestep)
            return lambda k: entry(addr, k, dt)
        return self.advance

    def advance(self, k: int, dt: float | None = None) -> None:
        """``k`` steps of ``dt`` (the model's time step; 0: evaluate only, one call)."""
        dt = float(self.model.opt.timestep) if dt is None else dt
        tyres = self.tyres
        if self.mode == "python":
            addr = self.address
            if tyres.tyre_in_kernel:
                kk._entry_advance(addr, k, dt)
                return
            for _ in range(k):
                kk._entry_pre(addr, dt)
                evaluate_python_model(*self._glue, tyres.fast)
                kk._entry_post(addr, dt)
            return
        A, L, D, K, S = (tyres._kernel_arrays, self._views, self._dviews, self._kviews,
                         self._sviews)
        T = tyres._table
        for _ in range(k):
            if T is not None:
                kk.kc_step_table(A, T, L, D, K, S, dt)
            else:
                kk.kc_pre(A, L, D, K, S, dt)
                evaluate_python_model(*self._glue, tyres.fast)
                kk.kc_post(A, L, K, dt)

    def evaluate(self) -> None:
        """The state's derived quantities (MuJoCo's kinematics, centres of mass, mass
        matrix: what the audit and the Python events read) and the per-step work with
        ``dt = 0``."""
        mujoco.mj_fwdPosition(self.model, self.data)
        mujoco.mj_fwdVelocity(self.model, self.data)
        self.advance(1, 0.0)

    def start_driver(self) -> None:
        super().start_driver()
        if self.steer:
            if self.mode == "interpreted":
                kk.steer_start(self._kviews, self._sviews, self._views,
                               self.tyres._kernel_arrays)
            else:
                kk._entry_start(self.address)
            self.K.steer_on[0] = 1
            # a car that starts rolling on a curve: the steering wheel at the curve's steady
            # angle (as the multibody car's Steering.roll_in), the rack's spring work booked
            steady = getattr(self.controller, "steady_angle", None)
            v = self.speed()
            if steady is not None and v > 0.0:
                a = float(steady(v))
                u0 = self.stored_energy_J()
                self.S.angle[0] = a
                self.K.rack[0] = a * self.K.sw_gain
                self.K.hand_work[0] += self.stored_energy_J() - u0

    def reset_sums(self) -> None:
        super().reset_sums()
        self.K.hand_work[0] = 0.0

    # -- what the vehicle adds to the loop's audit and series ------------------------------
    def stored_energy_J(self) -> float:
        if self.mode == "interpreted":
            return float(kk.potential(self._kviews, self._views))
        return float(kk._entry_potential(self.address))

    def extra_works(self) -> dict:
        return {"steering_work_J": -float(self.K.hand_work[0])}

    def series(self, rows: int, t0_s: float, period_s: float) -> dict:
        rec = self.K.rec[:rows]
        out = {name: rec[:, k].copy() for k, name in enumerate(kk.REC_COLUMNS)}
        lo = float(self.maps.travel_m[0]) - TRAVEL_MARGIN_M
        hi = float(self.maps.travel_m[-1]) + TRAVEL_MARGIN_M
        if self.K.zrange[0] < lo or self.K.zrange[1] > hi:
            travel = rec[:, 2:6]
            bad = np.flatnonzero(np.any((travel < lo) | (travel > hi), axis=1))
            t = t0_s + (int(bad[0]) if bad.size else rows - 1) * period_s
            raise SimulationError(
                f"a wheel's travel ({self.K.zrange[0] * 1e3:.0f} to "
                f"{self.K.zrange[1] * 1e3:.0f} mm) leaves the maps' range "
                f"({lo * 1e3:.0f} to {hi * 1e3:.0f} mm, the K&C rig's sweep and a margin of "
                f"{TRAVEL_MARGIN_M * 1e3:.0f} mm)", time_s=t)
        return out


def check_vehicle(vehicle) -> None:
    """The multibody car's check (:func:`mjroll.multibody.sim.check_vehicle`): the maps are
    measured on its MJCF, built for the built-in SUV."""
    from mjroll.multibody.sim import check_vehicle as check

    check(vehicle)


def contact_share(maps, params, dt_s: float) -> np.ndarray:
    """Per wheel the share of the compliance's not yet passed on deflection that a step
    passes on to the tyre (:class:`mjroll.kcmap.kernels.KcArrays` ``cfa``): the implicit
    step of the tyre's contact spring, rate ``k`` and low-speed damper ``c``, in series
    with the suspension's compliance at the contact point ``C_p`` (a force at the design
    contact point, the wheel held), ``1 / (1 + C_p (k + c / dt))`` of the stiffer of the
    longitudinal (``k = C_kappa F_z / sigma_x``) and lateral (``C_alpha F_z / sigma_y``)
    directions at the design loads: with it a held wheel's tyre and the compliance
    settle in one step, and a rolling one (the low-speed damper off) in a few, without
    the overshoot an explicit step has where ``C_p k`` exceeds 1 (the rear's is 4.5).

    ``params``: :class:`mjroll.multibody.tyre_element.TyreElementParams`; ``dt_s`` the
    step, s."""
    out = np.zeros(4)
    for i, c in enumerate(hp.CORNERS):
        a, wi = (0 if hp.axle_of(c) == "front" else 1), i % 2
        r = maps.contact_offset_m[i]
        fz = float(maps.rig["design_pad_force_N"][c])
        worst = 0.0
        for e, k, damp in (
                (0, params.slip_stiffness_per_N * fz / params.relaxation_long_m,
                 params.low_speed_damping_long_Nspm),
                (1, params.cornering_stiffness_per_N * fz / params.relaxation_lat_m,
                 params.low_speed_damping_lat_Nspm)):
            f = np.zeros(3)
            f[e] = 1.0
            load = np.zeros(10)
            load[5 * wi:5 * wi + 2] = f[:2]
            load[5 * wi + 2:5 * wi + 5] = np.cross(r, f)
            dX = maps.compliance[a] @ load
            cp = dX[6 * wi + 3:6 * wi + 6] + np.cross(dX[6 * wi:6 * wi + 3], r)
            worst = max(worst, max(0.0, float(cp[e])) * (k + damp / dt_s))
        out[i] = 1.0 / (1.0 + worst)
    return out


def _mb_alignment(alignment):
    from mjroll.vehicle import Alignment

    return Alignment(toe_front_rad=alignment.toe_front_rad,
                     camber_front_rad=alignment.camber_front_rad,
                     toe_rear_rad=alignment.toe_rear_rad,
                     camber_rear_rad=alignment.camber_rear_rad)


#: wall seconds, on a 2-core machine, of what a first K&C-map run does once: compiling its
#: kernels on an empty cache (``python benchmarks/bench_compile.py --mode kcmap``), and
#: deriving the maps of a vehicle on the multibody car's rig
#: (``python benchmarks/bench_kcmap.py --fresh-maps``): the notices' estimates
COMPILE_ESTIMATE_S = 30.0
DERIVE_ESTIMATE_S = 20.0


def prepare(cycle, vehicle, tyre, alignment, options):
    """The inputs the multibody loop would refuse, refused before any work, then the
    vehicle's kernels compiled (or loaded from the disk cache) in a background thread
    (:class:`mjroll.compiled.Warmup`) while the run derives or loads its maps and computes
    its conventional reference; :func:`mjroll.multibody.sim.simulate` waits for it. On a
    first run the EBM table and then the maps are built by another process while this one
    compiles (:func:`_maps_in_a_process`)."""
    from mjroll.multibody import sim as mb

    _check_options(options)
    mb._check_inputs(cycle, vehicle, options)
    warm = kernel_warmup()
    if warm is not None and warm.compiling:
        mb._ebm_table_in_a_process(tyre)
        _maps_in_a_process(vehicle, _suspension(vehicle, options))
    return warm


def _suspension(vehicle, options) -> str:
    return suspension_of(vehicle, options.get("suspension"))[0]


def _check_options(options) -> None:
    if options.get("frame_sampler") is not None:
        raise InputError("the K&C-map vehicle has no linkage to draw in a Rerun recording; "
                         "record the multibody car (--model multibody)", source="--rerun")
    if options.get("step_mode") not in (None, "python", "interpreted"):
        raise InputError("the K&C-map vehicle steps itself (compiled or interpreted)",
                         source="step_mode")


def _maps_in_a_process(vehicle, suspension: str) -> None:
    """The maps of ``vehicle`` (not in the disk cache yet) derived by another process while
    this one compiles the kernels in a thread, and waited for: the rig's solves are Python
    between short MuJoCo calls, which beside the compile in a thread would take turns with
    it for the interpreter rather than run beside it. The run then loads them from the
    cache; should the other process fail, the run derives them itself (and reports what
    went wrong)."""
    import pickle
    import subprocess
    import sys

    from mjroll.resources import cache_root

    if cache_root() is None or maps_cached(vehicle, suspension):
        return
    try:
        payload = pickle.dumps((vehicle, suspension))
    except Exception:   # a vehicle that does not pickle: derived where it is needed
        return
    _c.announce("deriving the K&C maps of this vehicle on the multibody car's rig (once",
                DERIVE_ESTIMATE_S)
    subprocess.run([sys.executable, "-c", "import pickle, sys; "
                    "from mjroll.kcmap.maps import vehicle_maps; "
                    "vehicle_maps(*pickle.load(sys.stdin.buffer))"], input=payload,
                   capture_output=True, check=False)


def kernel_warmup():
    """Start compiling (or loading) the vehicle's kernels in the background
    (:class:`mjroll.compiled.Warmup`, with its notice when they are not in the disk cache
    yet); None when the kernels run interpreted."""
    if _c.INTERPRETED:
        return None
    return _c.Warmup("kcmap", kk.compile_kernels, "the K&C-map vehicle's kernels",
                     COMPILE_ESTIMATE_S)


def simulate(cycle, vehicle, tyre, alignment, options=None):
    """The K&C-map vehicle over ``cycle`` (the model function registered as ``"kcmap"``
    in :data:`mjroll.run.MODELS`): the options, outputs and checks of
    :func:`mjroll.multibody.sim.simulate`, with the maps of the vehicle in effect (its
    ``[suspension]``, or the ``suspension`` option) derived on first use and cached
    (:func:`mjroll.kcmap.maps.vehicle_maps`). Returns a :class:`mjroll.timeseries.ModelResult`
    whose summary names the maps (``kcmap_key``)."""
    from mjroll.multibody import sim as mb

    options = dict(options or {})
    _check_options(options)
    options.pop("step_mode", None)
    suspension = _suspension(vehicle, options)
    align = _mb_alignment(alignment)
    if not maps_cached(vehicle, suspension):
        _c.announce("deriving the K&C maps of this vehicle on the multibody car's rig "
                    "(once", DERIVE_ESTIMATE_S)
    maps = vehicle_maps(vehicle, suspension, align)
    res = mb.simulate(cycle, vehicle, tyre, alignment, options, plant=KcPlant(maps))
    s = res.summary
    s["integrator"] = INTEGRATOR
    s["solver"] = SOLVER
    s["step_mode"] = "interpreted" if _c.INTERPRETED else "compiled"
    if options.get("steering", True):
        s["steering_rate_hz"] = float(options.get("steering_rate_hz")
                                      or mb.DEFAULT_STEERING_RATE_HZ)
    s["kcmap_key"] = maps.key
    return res


simulate.prepare = prepare
