"""The multibody cycle simulation: MuJoCo steps with the tyre forces and the driver in the loop.

Per time step ``dt`` (:mod:`mjroll.multibody.stepper`, compiled)::

    mj_step1            positions, velocities, constraint rows, passive forces
    per-step kernels    the driver every control period (a whole number of steps,
                        checked: the exact state in, drive torque and brake torque as
                        ``dof_frictionloss`` of every spin hinge out), drive torque ->
                        driven wheels (reacted by the chassis), tyre elements ->
                        xfrc_applied, drag, energy sums, a row at the samples
    mj_step2            accelerations, constraint solve, integration

With the EBM tyre the kernels are MuJoCo's control callback (``mjcb_control``, called at
the end of ``mj_step1``) and the loop advances in chunks of ``mj_step(model, data, k)``;
Python runs only between chunks, at the events:

    output samples      a row is recorded by the kernels at the sample's step; Python
                        checks the health and the loop closure
    Rerun frames        at the recording's rate
    a caller's driver   (``simulate_cycle(driver=...)``) every control period

A tyre model that is a Python callable (MF6.1, J2452, constant, a user's) runs the same
kernels step by step from Python, the model called between the element's two phases
(``mode="python"``); ``MJROLL_PURE_PYTHON=1`` runs everything interpreted. The brakes are
MuJoCo's dry joint friction (``dof_frictionloss``, solved as a constraint): a braked wheel
sticks at standstill with no chatter and no creep, which an explicit Coulomb torque cannot
do at this time step.

Health checks: a non-finite state (at the samples; MuJoCo's own bad-state warnings at
every sample), a tyre-model input that is not finite (every step), an exploding state
(chassis speed off the trace by more than ``max_speed_error_mps`` at a driver update, a
joint speed beyond ``max_joint_speed``), and a loop-closure gap beyond
``loop_closure_bound_m`` stop the run with :class:`mjroll.errors.SimulationError` naming
the simulated time and the cause; a wheel off the road (zero load) or a pitch beyond
``max_pitch_rad`` (physical validity, ``check_validity``) with
:class:`mjroll.errors.InfeasibleError`.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from mjroll.driver import Driver, DriverParams, Trace
from mjroll.energy import EnergyAudit
from mjroll.errors import InfeasibleError, InputError, SimulationError
from mjroll.feasibility import MAX_PITCH_DEG
from mjroll.multibody.tyre_element import CORNERS, TyreElementParams, TyreSet

INTEGRATORS = {"Euler": mujoco.mjtIntegrator.mjINT_EULER,
               "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
               "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
               "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE}
SOLVERS = {"PGS": mujoco.mjtSolver.mjSOL_PGS, "CG": mujoco.mjtSolver.mjSOL_CG,
           "NEWTON": mujoco.mjtSolver.mjSOL_NEWTON}   # names in any case


@dataclass(frozen=True)
class SimOptions:
    """Loop settings (SI).

    timestep_s : None keeps the model's ``opt.timestep``.
    integrator : ``"Euler"``, ``"implicit"``, ``"implicitfast"`` or ``"discrete"``; None
        keeps the model's (RK4 is refused: it calls the control callback at every stage).
    disable_collision : switch off MuJoCo's collision detection (and its island
        discovery) for the run: the tyre elements are the only contact.
    output_rate_hz : rate of the recorded time series.
    control_rate_hz : rate at which the driver updates its torques; its period must be a
        whole number of time steps.
    settle_s : time the car stands braked before the cycle starts (static equilibrium).
    loop_closure_bound_m : largest allowed loop-closure gap.
    max_speed_error_mps : a larger tracking error is an exploding state.
    max_joint_speed : largest allowed |qvel| (rad/s or m/s).
    t_start_s, t_end_s : the part of the trace to drive (None: all of it).
    road_z_m : height of the flat road (None: the model's plane geom, else 0).
    drag_coeff_Ns2pm2 : rho cd A / 2 of the aerodynamic drag (0 = off), N s^2/m^2.
    tyre_eval_every : evaluate the tyre model's fast path every k steps per wheel
        (staggered, outputs held per unit load in between); 1 = every step.
    step_mode : None (the fastest available), ``"callback"``, ``"python"`` or
        ``"interpreted"`` (see :mod:`mjroll.multibody.stepper`).
    steering_rate_hz : rate of the lateral controller (a whole number of steps; a driver's
        steering bandwidth is a few Hz, so 50 Hz resolves it; every update is a chunk
        boundary of the compiled loop unless it falls on another one).
    check_validity : stop with InfeasibleError when a wheel leaves the road or the body
        pitches beyond ``max_pitch_rad`` (False: run on; the caller flags the samples).
    max_pitch_rad : bound of the body's pitch (mjroll.feasibility.MAX_PITCH_DEG), rad.
    solver_tolerance : the constraint solver's tolerance for the run (None keeps the
        model's). The CG solver stops when its cost improves by less than this; at the
        MJCF's 1e-10 it may stop with a few newtons of constraint force unresolved, which
        do work the audit cannot see: steady cornering at 2.4 m/s^2 leaves 0.04 % of the
        drive work unexplained at 1e-10 and 0.001 % at 1e-11, at no measurable cost
        (docs/roads.md, "Energy by mechanism"). :func:`simulate` sets
        :data:`ROUTE_SOLVER_TOLERANCE` for a route and keeps the model's on the flat road
        (whose results stay those of earlier releases).
    solver : MuJoCo's constraint solver for the run, ``"CG"``, ``"NEWTON"`` or ``"PGS"`` in
        any case (None keeps the model's, ``build.SOLVER``, CG). :func:`simulate` takes :data:`ROUTE_SOLVER` on a route: on a
        rough road CG needs twice its flat-road iterations (19.5 against 9.7 per step on
        class C), Newton one (``benchmarks/bench_route.py``, docs/roads.md).
    """

    timestep_s: float | None = None
    integrator: str | None = None
    solver: str | None = None
    disable_collision: bool = True
    output_rate_hz: float = 10.0
    control_rate_hz: float = 100.0
    settle_s: float = 1.5
    loop_closure_bound_m: float = 1e-4   # the model's closure bound (0.1 mm)
    max_speed_error_mps: float = 3.0
    max_joint_speed: float = 500.0
    t_start_s: float | None = None
    t_end_s: float | None = None
    road_z_m: float | None = None
    drag_coeff_Ns2pm2: float = 0.0
    tyre_eval_every: int = 1
    step_mode: str | None = None
    steering_rate_hz: float = 50.0   # DEFAULT_STEERING_RATE_HZ
    check_validity: bool = True
    max_pitch_rad: float = math.radians(MAX_PITCH_DEG)
    solver_tolerance: float | None = None

    def __post_init__(self):
        for name in ("output_rate_hz", "control_rate_hz", "loop_closure_bound_m",
                     "max_speed_error_mps", "max_joint_speed", "steering_rate_hz"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"must be a positive number, got {v!r}", source=name)
        if self.timestep_s is not None and not (0 < self.timestep_s <= 0.02):
            raise InputError(f"must be in (0, 0.02] s, got {self.timestep_s!r}",
                             source="timestep_s")
        if not (self.settle_s >= 0):
            raise InputError(f"must be >= 0, got {self.settle_s!r}", source="settle_s")
        if self.integrator is not None and self.integrator not in INTEGRATORS:
            raise InputError(f"must be one of {', '.join(INTEGRATORS)}, got "
                             f"{self.integrator!r}", source="integrator")
        if self.solver is not None and str(self.solver).upper() not in SOLVERS:
            raise InputError(f"must be one of {', '.join(SOLVERS)}, got {self.solver!r}",
                             source="solver")


def whole_steps(period_s: float, dt: float, source: str) -> int:
    """``period_s`` in time steps of ``dt``; an :class:`InputError` naming ``source`` if it
    is not a whole number of them (to 1e-9 relative)."""
    k = round(period_s / dt)
    if k < 1 or abs(k * dt - period_s) > 1e-9 * period_s:
        raise InputError(f"the period {period_s * 1000:.6g} ms is not a whole number of time "
                         f"steps of {dt * 1000:.6g} ms", source=source)
    return int(k)


@dataclass
class MultibodyRun:
    """Result of :func:`simulate_cycle`: the decimated time series and the summary."""

    series: dict            # column name -> numpy array (SI)
    summary: dict           # scalar figures (SI), see docs/multibody_sim.md
    energy: dict            # energy audit terms, J (see mjroll.energy)
    corners: list = field(default_factory=list)


# --------------------------------------------------------------------------------------------
def find_vehicle_parts(model):
    """Find the chassis and the wheels of a vehicle model by name.

    Chassis: the body named ``chassis`` (else the body of the first free joint). Wheels: for
    each corner ``FL, FR, RL, RR`` the body whose name contains ``wheel`` and ends with the
    corner (``wheel_FL``, ``FL_wheel``...); its spin joint is its hinge joint.
    Returns ``(chassis_body_id, [(corner, wheel_body_id, spin_joint_id), ...])``.
    """
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or ""
             for b in range(model.nbody)]
    chassis = names.index("chassis") if "chassis" in names else -1
    if chassis < 0:
        for j in range(model.njnt):
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
                chassis = int(model.jnt_bodyid[j])
                break
    if chassis < 0:
        raise InputError("no body named 'chassis' and no free joint", source="MJCF")
    wheels = []
    for corner in CORNERS:
        cands = [b for b, n in enumerate(names)
                 if "wheel" in n.lower() and (n.endswith(corner) or n.startswith(corner))]
        if len(cands) != 1:
            raise InputError(f"expected one wheel body for corner {corner} "
                             f"(name containing 'wheel' and '{corner}'), found {len(cands)}",
                             source="MJCF")
        b = cands[0]
        hinges = [j for j in range(model.njnt) if model.jnt_bodyid[j] == b
                  and model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
        if len(hinges) != 1:
            raise InputError(f"wheel body {names[b]!r} needs exactly one hinge (spin) joint",
                             source="MJCF")
        wheels.append((corner, b, hinges[0]))
    return chassis, wheels


def _road_height(model) -> float:
    for g in range(model.ngeom):
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE and model.geom_bodyid[g] == 0:
            return float(model.geom_pos[g][2])
    return 0.0


def _eq_rows(model, data):
    """Groups of constraint rows of the position-type equality constraints (loop closures)."""
    groups = {}
    ne = int(data.ne)
    for r in range(ne):
        eq = int(data.efc_id[r])
        typ = int(model.eq_type[eq])
        groups.setdefault((eq, typ), []).append(r)
    out = []
    for (eq, typ), rows in groups.items():
        if typ == mujoco.mjtEq.mjEQ_CONNECT:
            out.append(rows)
        elif typ == mujoco.mjtEq.mjEQ_WELD:
            out.append(rows[:3])
    return out


def loop_closure_gap_m(model, data) -> float:
    """Largest loop-closure gap (distance between the two anchors of a connect or weld
    constraint) in the current state, m; 0 for a tree without loops."""
    worst = 0.0
    pos = data.efc_pos
    for rows in _eq_rows(model, data):
        g = math.sqrt(sum(float(pos[r]) ** 2 for r in rows))
        if g > worst:
            worst = g
    return worst


class _ClosureGap:
    """:func:`loop_closure_gap_m` for repeated calls: the row groups are found once (the
    equality rows lead the constraint rows, in the order of the constraints, as long as
    their number ``data.ne`` stays the same); the gap is a compiled kernel."""

    def __init__(self, model, data):
        from mjroll.multibody.stepper import max_gap

        self.model = model
        self.data = data
        self.ne = -1
        self.rows = np.zeros((0, 3), dtype=np.int64)
        self._gap = max_gap

    def __call__(self) -> float:
        data = self.data
        ne = int(data.ne)
        if ne != self.ne:
            self.rows = np.array([rows for rows in _eq_rows(self.model, data)
                                  if len(rows) == 3], dtype=np.int64).reshape(-1, 3)
            self.ne = ne
        return float(self._gap(data.efc_pos, self.rows)) if len(self.rows) else 0.0


# --------------------------------------------------------------------------------------------
def simulate_cycle(model, data, cycle, tyre_fast, *, driver_params: DriverParams,
                   tyre_params: TyreElementParams | None = None,
                   options: SimOptions | None = None, progress=None,
                   frame_sampler=None, tyre_table=None, driver=None,
                   thermal=None, steering=None, road=None,
                   road_start_s_m: float = 0.0, plant=None) -> MultibodyRun:
    """Drive ``model`` through ``cycle`` (anything with ``time_s``/``speed_mps``, or a
    :class:`mjroll.driver.Trace`) with the tyre fast path ``tyre_fast`` at every wheel
    (the EBM's ``fast()`` carries its table: the element then evaluates it compiled;
    ``tyre_table``: an :class:`mjroll.tyre.fast.EBMTable` to use with another callable
    that gives its numbers).

    ``data`` must hold the initial (design) state; ``mj_forward`` is called here. The car
    first stands braked for ``settle_s`` (it sinks onto its tyres and springs), then the
    energy audit starts and the trace is driven. ``driver``: an object with
    ``command(t_s, v_mps, dt_s) -> (drive_Nm, brake_Nm)`` and the attributes
    ``last_target_mps`` and ``holding`` (default: :class:`mjroll.driver.Driver` with
    ``driver_params``), called from Python every control period with the exact state of
    that time; it may also change ``model``/``data`` inputs there (a steering rack's
    equality, for example). ``progress(fraction)`` is called about every 1 % of the run.
    ``frame_sampler`` (a :class:`mjroll.record.FrameSampler`, bound to ``model``) is handed
    the state at its own rate, for a Rerun recording of the 3D scene. ``thermal`` (a
    :class:`mjroll.tyre.thermal.WheelThermal` of the four wheels) runs the tyre temperatures
    at its slow rate and scales the tyres' rolling resistance (``rr_scale``). The model's time
    step, integrator, solver and flags are set for the run and restored after it. ``steering``
    is a :class:`Steering`: every ``steering_rate_hz`` (an option) its lateral
    controller turns the car's pose into a steering-wheel angle and its rack hook moves the
    rack (None: the rack stays where it is). ``road`` is a
    :class:`mjroll.road.lookup.RoadLookup`: the car is placed on the route at
    ``road_start_s_m`` (its chassis origin over the centre line, on the route's heading,
    its design pose turned onto the road's grade and bank there) before it settles, and the
    tyre elements take the road under each wheel from the route at every step (grade, bank
    and the enveloped roughness); the driver's feedforward carries the grade under the car.
    ``plant``: another vehicle on ``model`` and ``data`` (the K&C-map vehicle,
    :mod:`mjroll.kcmap`) with ``frames(model, data)`` (the arrays its tyre elements read in
    place of ``data``'s, or None) and ``stepper(model, data, tyres, **kw)`` (a
    :class:`mjroll.multibody.stepper.Stepper` that steps it); None: ``model`` is the
    multibody car and MuJoCo steps it. Returns a :class:`MultibodyRun`.
    """
    opt = options or SimOptions()
    saved_opt = (float(model.opt.timestep), int(model.opt.integrator),
                 int(model.opt.disableflags), float(model.opt.tolerance), int(model.opt.solver))
    try:
        if opt.timestep_s is not None:
            model.opt.timestep = opt.timestep_s
        if opt.solver_tolerance is not None:
            model.opt.tolerance = opt.solver_tolerance
        if opt.integrator is not None:
            model.opt.integrator = INTEGRATORS[opt.integrator]
        if opt.solver is not None:
            model.opt.solver = SOLVERS[opt.solver.upper()]
        if model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4:
            raise InputError("RK4 calls the control callback at each of its stages; use "
                             "Euler, implicit, implicitfast or discrete", source="integrator")
        if opt.disable_collision:
            model.opt.disableflags |= (mujoco.mjtDisableBit.mjDSBL_CONTACT
                                       | mujoco.mjtDisableBit.mjDSBL_ISLAND)
        return _simulate(model, data, cycle, tyre_fast, driver_params, tyre_params, opt,
                         progress, frame_sampler, tyre_table, driver, thermal, steering,
                         road, road_start_s_m, plant)
    finally:
        (model.opt.timestep, model.opt.integrator, model.opt.disableflags,
         model.opt.tolerance, model.opt.solver) = saved_opt


def _simulate(model, data, cycle, tyre_fast, driver_params, tyre_params, opt, progress,
              frame_sampler, tyre_table, driver, thermal=None, steering=None, road_lookup=None,
              road_start_s_m=0.0, plant=None):
    from mjroll.multibody.stepper import CAR_COLUMNS, NCAR, NWHEEL, WHEEL_COLUMNS, Stepper

    dt = float(model.opt.timestep)
    trace = cycle if isinstance(cycle, Trace) else Trace(cycle.time_s, cycle.speed_mps)
    t0 = trace.t_start_s if opt.t_start_s is None else float(opt.t_start_s)
    t1 = trace.t_end_s if opt.t_end_s is None else float(opt.t_end_s)
    if not t1 > t0:
        raise InputError(f"empty time window {t0}..{t1} s", source="t_end_s")
    ctl_every = whole_steps(1.0 / opt.control_rate_hz, dt, "control_rate_hz")
    ctl_dt = ctl_every * dt

    chassis, wheels = find_vehicle_parts(model)
    mujoco.mj_forward(model, data)
    road = _road_height(model) if opt.road_z_m is None else float(opt.road_z_m)
    if road_lookup is not None:
        # the car on the route's start, settled there (below)
        place_on_road(model, data, chassis, road_lookup, road_start_s_m, road)
        road_lookup.reset(road_start_s_m)
    tyres = TyreSet(model, data, wheels, chassis, tyre_fast, tyre_params, road_z_m=road,
                    eval_every=opt.tyre_eval_every, tyre_table=tyre_table, road=road_lookup,
                    frames=plant.frames(model, data) if plant is not None else None)
    if driver is None:
        driver = Driver(trace, driver_params)
    drive_share = driver_params.drive_shares()
    brake_share = driver_params.brake_shares()

    spin_dof = tyres.spin_dof
    n_w = len(spin_dof)
    frictionloss = model.dof_frictionloss
    chassis_qadr = None
    for j in range(model.njnt):
        if model.jnt_bodyid[j] == chassis and model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            chassis_qadr = (int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j]))
    if chassis_qadr is None:
        raise InputError("the chassis needs a free joint", source="MJCF")
    qa, da = chassis_qadr

    n_steps = int(round((t1 - t0) / dt))
    out_every = max(1, int(round(1.0 / (opt.output_rate_hz * dt))))
    n_out = n_steps // out_every + 1
    stepper = (Stepper if plant is None else plant.stepper)(
                      model, data, tyres, drive_share=drive_share[:n_w],
                      brake_share=brake_share[:n_w], chassis=chassis, chassis_dof=da,
                      chassis_qadr=qa, drag_coeff_Ns2pm2=float(opt.drag_coeff_Ns2pm2),
                      rows=n_out, mode=opt.step_mode, driver=driver, t0_s=t0,
                      ctl_every=ctl_every)
    L = stepper.arrays
    L.route_s[0] = road_start_s_m
    ctl = L.ctl
    fault = memoryview(tyres.arrays.fault)

    def set_brakes(total_Nm):
        ctl[1] = total_Nm
        for i in range(n_w):
            frictionloss[spin_dof[i]] = total_Nm * brake_share[i]

    # ---- settle: braked, standing --------------------------------------------------------
    saved = {name: getattr(model, name).copy() for name in (
        "dof_frictionloss", "dof_solimp", "dof_solref", "jnt_limited", "jnt_solimp",
        "jnt_solref", "jnt_range")}
    saved_applied = data.qfrc_applied.copy()
    # The brake is MuJoCo's dry friction at the spin hinge. Its soft-constraint default
    # (solimp 0.9, solref 0.02 s) lets a braked wheel creep under load (14 mm/s on a 3 %
    # grade, measured); a near-hard impedance and a short time constant (>= 2 dt, as the
    # MuJoCo guide asks) bring it to 3 um/s.
    for k in spin_dof:
        model.dof_solimp[k][0] = model.dof_solimp[k][1] = 0.9999
        model.dof_solref[k][0] = max(0.004, 2.0 * dt)
        model.dof_solref[k][1] = 1.0
    # the parking lock (a joint limit, below) as stiff as the time step allows
    for j in tyres.spin_joint:
        model.jnt_solimp[j][0] = model.jnt_solimp[j][1] = 0.9999
        model.jnt_solref[j][0] = max(0.004, 2.0 * dt)
        model.jnt_solref[j][1] = 1.0
    try:
        with stepper:
            ctl[0] = 0.0
            set_brakes(driver_params.hold_brake_Nm)
            if road_lookup is not None:
                # on a route the car settles onto a road that is not its design plane (a
                # grade, a bank, the wheels at the roughness's heights): the tyres' static
                # longitudinal forces can exceed the hold brake's torque, and a dry-friction
                # brake at its limit chatters with the wheel's spin mode; the parking lock
                # (a position limit) holds it, as it does a stopped car
                stepper.lock_wheels()
            n_settle = int(round(opt.settle_s / dt))
            if n_settle:
                stepper.advance(n_settle)
            _check_finite(data, t0)
            v_start = trace.speed(t0)
            if v_start > 0.0:
                # a trace that starts moving: the settled car set rolling at its speed
                set_brakes(0.0)
                start_rolling(model, data, stepper, tyres, chassis, (qa, da), v_start,
                              road_lookup)
                _check_finite(data, t0)
            stepper.evaluate()           # this state's tyre outputs: the audit start
            audit = EnergyAudit(model, data, tyres, spin_dof, stored=stepper.stored_energy_J)
            stepper.reset_sums()
            L.heave_z0[0] = _heave_reference(data, chassis, road_lookup, L)
            com_height = _com_height(model, data, chassis, road_lookup, road, L)
            L.step[0] = 0
            stepper.start_driver()
            if steering is not None:   # the line to keep is the car's pose now
                steering.bind(data)
                steering.start(*_pose(data.qpos, qa))
                if v_start > 0.0:
                    steering.roll_in(v_start)
            th_hook = None
            if thermal is not None:
                # tyre temperatures at a slow rate (mjroll.tyre.thermal), between chunks
                from mjroll.tyre.thermal import MultibodyThermal

                th_hook = MultibodyThermal(thermal, dt, ctl_every)
                th_hook.start(tyres)
            run = _drive(model, data, stepper, tyres, driver, opt, progress, frame_sampler, t0,
                         dt, n_steps, out_every, ctl_every, ctl_dt, fault, th_hook, steering,
                         qa)
            wall = run["wall_s"]
            works = _works(tyres, L)
            # the work the car does against the driver's hands on the wheel
            works["steering_work_J"] = -steering.hand_work_J if steering is not None else 0.0
            works.update(stepper.extra_works())
            energy = audit.finish(works)
    finally:
        for name, value in saved.items():
            getattr(model, name)[:] = value
        data.qfrc_applied[:] = saved_applied
        if steering is not None:
            steering.reset()
        tyres.clear()

    rows = int(L.rec_row[0])
    rec = L.rec[:rows]
    time_s = t0 + np.arange(rows) * (out_every * dt)
    out_trace = Trace(trace._t, trace._v)   # own cursor for the output samples
    series = {"time_s": time_s,
              "speed_mps": rec[:, 0].copy(),
              "target_speed_mps": np.array([out_trace.speed(float(t)) for t in time_s])}
    for k, name in enumerate(CAR_COLUMNS[1:], start=1):
        if name.startswith("route_") and road_lookup is None:
            continue
        series[name] = rec[:, k].copy()
    lateral = np.array(run["lateral"][:rows], dtype=float).reshape(-1, 2)
    series["steering_wheel_angle_rad"] = lateral[:, 1]
    for i, c in enumerate(tyres.corners):
        for k, col in enumerate(WHEEL_COLUMNS):
            if col == "road_z_m" and road_lookup is None:
                continue
            q, unit = col.rsplit("_", 1)
            series[f"{q}_{c}_{unit}"] = rec[:, NCAR + NWHEEL * i + k].copy()
    series.update(stepper.series(rows, t0, out_every * dt))
    if road_lookup is not None:
        series.update(route_columns(road_lookup.route, series))
    sampled = np.abs(series["speed_mps"] - series["target_speed_mps"])
    trk_max = max(run["trk_max"], float(sampled.max()) if rows else 0.0)
    trk_n = run["trk_n"]
    track = {"tracking_max_abs_kmh": trk_max * 3.6,
             "tracking_rms_kmh": math.sqrt(run["trk_sq"] / trk_n) * 3.6 if trk_n else 0.0}
    sim_s = t1 - t0
    distance = float(np.trapezoid(series["speed_mps"], time_s)) if rows > 1 else 0.0
    loss_by_wheel = tyres.loss_energy_J.tolist()
    summary = {
        "model": "multibody",
        "timestep_s": dt,
        "integrator": mujoco.mjtIntegrator(model.opt.integrator).name,
        "solver": mujoco.mjtSolver(model.opt.solver).name,
        "control_rate_hz": 1.0 / ctl_dt,
        "steering_rate_hz": opt.steering_rate_hz if steering is not None else 0.0,
        "output_rate_hz": opt.output_rate_hz,
        "step_mode": stepper.mode,
        "duration_s": sim_s,
        "distance_m": distance,
        "rolling_loss_J": sum(loss_by_wheel),
        "rolling_loss_by_wheel_J": dict(zip(tyres.corners, loss_by_wheel)),
        "loop_closure_max_m": run["closure_max"],
        "energy_balance_residual_rel": energy["residual_rel"],
        "wall_time_s": wall,
        "cpu_time_s": run["cpu_s"],
        "real_time_factor": sim_s / wall if wall > 0 else float("inf"),
        **track,
    }
    if road_lookup is not None:
        summary["com_height_m"] = com_height
    if th_hook is not None:
        series.update({k: x[:rows] for k, x in th_hook.columns(tyres.corners).items()})
        summary["thermal_heat_balance_J"] = th_hook.heat_balance()
    return MultibodyRun(series=series, summary=summary, energy=energy,
                        corners=list(tyres.corners))


def _works(tyres, L) -> dict:
    """The work terms of the energy audit (mjroll.energy) from the run's sums."""
    def total(a):
        return sum(a.tolist())

    return {
        "drive_work_J": total(tyres.work_drive_J),
        "brake_work_J": -float(L.work_brake_J[0]),
        "rolling_resistance_work_J": -total(tyres.work_rr_J),
        "long_slip_work_J": -total(tyres.work_slip_x_J),
        "lat_slip_work_J": -total(tyres.work_slip_y_J),
        "tyre_vertical_work_J": -total(tyres.work_vert_J),
        "tyre_vertical_damping_J": -total(tyres.work_vdamp_J),
        "suspension_damping_J": -float(L.work_damper_J[0]),
        "constraint_work_J": -float(L.work_constraint_J[0]),
        "drag_work_J": float(L.work_drag_J[0]),
        "spring_work_J": -float(L.work_spring_J[0]),
    }


_BAD_STATE = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL,
              mujoco.mjtWarning.mjWARN_BADQPOS)


def _drive(model, data, stepper, tyres, driver, opt, progress, frame_sampler, t0, dt, n_steps,
           out_every, ctl_every, ctl_dt, fault, th_hook=None, steering=None, qa=0):
    """The driven part of the run: chunks of steps between the events (the driver if it
    is not the built-in one, samples, frames), the checks after each chunk."""
    L = stepper.arrays
    rec_row = memoryview(L.rec_row)
    record_next = memoryview(L.record_next)
    health = L.health
    trk = memoryview(L.trk)
    warnings = [data.warning[w] for w in _BAD_STATE]
    closure = _ClosureGap(model, data)
    closure_max = closure()
    max_err, max_q, bound = opt.max_speed_error_mps, opt.max_joint_speed, opt.loop_closure_bound_m
    prog_every = max(1, n_steps // 100)
    next_prog = prog_every
    never = n_steps + 1

    def frame_step(step):
        if frame_sampler is None:
            return never
        s = math.ceil((frame_sampler.next_time_s - t0) / dt - 1e-9)
        return max(s, step)

    python_driver = not stepper.builtin_driver
    next_ctl = 0 if python_driver else never
    next_out = 0
    next_frame = frame_step(0)
    next_thermal = never if th_hook is None else th_hook.next_step
    steer_every = whole_steps(1.0 / opt.steering_rate_hz, dt, "steering_rate_hz")
    next_steer = never if steering is None else 0
    qpos = data.qpos
    lateral = []    # (y_m, steering-wheel angle) at each recorded row
    rows_checked = 0
    advance = stepper.advancer()
    step = 0
    wall0 = _time.perf_counter()
    cpu0 = _time.process_time()
    while True:
        t = t0 + step * dt
        if step == next_ctl:
            # a driver of the caller's, in Python: the exact state in, its command applied
            # by the kernels' apply_command (as the built-in driver's is in the kernels)
            next_ctl += ctl_every
            v = stepper.speed()
            drive_cmd, brake_cmd = driver.command(t, v, ctl_dt)
            stepper.command(drive_cmd, brake_cmd, driver.holding, v, driver.last_target_mps, t)
        if step == next_out:
            next_out += out_every
            record_next[0] = 1          # the kernels record this state's row
            lateral.append((float(qpos[qa + 1]),
                            steering.angle_rad if steering is not None else 0.0))
            if th_hook is not None:
                th_hook.sample()        # the tyre temperatures of this row
            if step:
                # loop closure and MuJoCo's warnings (of the last step's state)
                gap = closure()
                if gap > closure_max:
                    closure_max = gap
                    if gap > bound:
                        raise SimulationError(f"loop-closure gap {gap * 1000:.3f} mm exceeds "
                                              f"the bound {bound * 1000:.3f} mm", time_s=t)
                for w in warnings:
                    if w.number > 0:
                        raise SimulationError("MuJoCo reports an unstable (bad) state",
                                              time_s=t)
        if step == next_steer:
            next_steer += steer_every
            x, y, hx, hy = _pose(qpos, qa)
            steering.update(x, y, hx, hy, stepper.speed(), steer_every * dt)
        if step == next_thermal:
            th_hook.update(step, tyres, stepper.speed())
            next_thermal = th_hook.next_step
        if step == next_frame:
            mujoco.mj_kinematics(model, data)   # positions of this state for the frame
            frame_sampler.sample(data, t)
            next_frame = max(frame_step(step), step + 1)
        if step >= n_steps:
            break
        k = min(next_ctl, next_out, next_frame, next_thermal, next_steer, n_steps) - step
        advance(k)
        step += k
        if fault[0]:
            tyres.raise_fault(t0 + int(fault[2]) * dt if fault[2] >= 0 else t0 + step * dt)
        if trk[1] > max_err:
            raise SimulationError(f"the car left the speed trace (v = {trk[3]:.2f} m/s, target "
                                  f"{trk[4]:.2f} m/s): exploding or stuck state", time_s=trk[5])
        if rec_row[0] > rows_checked:
            rows_checked = int(rec_row[0])
            t_row = t0 + (rows_checked - 1) * out_every * dt
            _check_health(health, t_row, max_q)
            if opt.check_validity:
                _validity(t_row, opt, L.rec[rows_checked - 1], tyres.corners)
        if progress is not None and step >= next_prog:
            next_prog += prog_every
            progress(step / n_steps)
    stepper.evaluate()          # the final state: tyre outputs (for the audit), its row
    if int(rec_row[0]) > len(lateral):
        lateral.append((float(qpos[qa + 1]),
                        steering.angle_rad if steering is not None else 0.0))
    if th_hook is not None:
        th_hook.finish(n_steps, tyres, stepper.speed())   # the heat after the last update
        if len(th_hook.samples) < int(rec_row[0]):
            th_hook.sample()
    wall = _time.perf_counter() - wall0
    cpu = _time.process_time() - cpu0
    if rec_row[0] > rows_checked:
        _check_health(health, t0 + n_steps * dt, max_q)
        if opt.check_validity:
            _validity(t0 + n_steps * dt, opt, L.rec[int(rec_row[0]) - 1], tyres.corners)
    for w in warnings:
        if w.number > 0:
            raise SimulationError("MuJoCo reports an unstable (bad) state", time_s=t0 + step * dt)
    if progress is not None:
        progress(1.0)
    return {"wall_s": wall, "cpu_s": cpu, "trk_sq": trk[0], "trk_max": trk[1],
            "trk_n": int(trk[2]), "closure_max": closure_max, "lateral": lateral}


def _pose(qpos, qa):
    """Position (x, y) and heading (the body x axis' horizontal components) of the chassis
    from its free joint's ``qpos`` (position, then the quaternion w, x, y, z)."""
    x, y, _, w, qx, qy, qz = qpos[qa:qa + 7].tolist()
    return x, y, 1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy + w * qz)


def _check_health(health, t, max_q):
    if not math.isfinite(health[0]):
        raise SimulationError("NaN or infinite state", time_s=t)
    if health[1] > max_q:
        raise SimulationError(f"exploding state: a joint moves at {health[1]:.3g} (rad|m)/s",
                              time_s=t)


def _check_finite(data, t):
    if not (np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()):
        raise SimulationError("NaN or infinite state", time_s=t)


# the recorded row's columns _validity reads (stepper.CAR_COLUMNS, WHEEL_COLUMNS): the first
# wheel load, the stride between wheels, the pitch (found once: the stepper imports numba)
_VALIDITY_COLUMNS: tuple = ()


def _validity(t, opt, row, corners):
    """Physical validity of a recorded row (``stepper.CAR_COLUMNS`` then
    ``WHEEL_COLUMNS`` per wheel): every wheel on the road, pitch within its bound."""
    global _VALIDITY_COLUMNS
    if not _VALIDITY_COLUMNS:
        from mjroll.multibody.stepper import CAR_COLUMNS, WHEEL_COLUMNS

        _VALIDITY_COLUMNS = (len(CAR_COLUMNS) + WHEEL_COLUMNS.index("fz_N"),
                             len(WHEEL_COLUMNS), CAR_COLUMNS.index("pitch_rad"))
    k0, nw, kp = _VALIDITY_COLUMNS
    fz = [float(row[k0 + nw * i]) for i in range(len(corners))]
    if min(fz) <= 0.0:
        corner = corners[fz.index(min(fz))]
        raise InfeasibleError(
            f"wheel {corner} left the road (zero load): a car driving a cycle on a flat "
            "road keeps its wheels on it, so this is an unstable element, an input beyond "
            "the vehicle or a road too rough for its speed (--allow-infeasible runs on and "
            "flags such samples)",
            time_s=t)
    pitch = float(row[kp])   # positive nose-down (ISO 8855)
    if abs(pitch) > opt.max_pitch_rad:
        raise InfeasibleError(
            f"the body pitches {math.degrees(pitch):.3g} deg, beyond the bound "
            f"{math.degrees(opt.max_pitch_rad):g} deg (more than the suspension travel "
            "allows) (--allow-infeasible runs on and flags such samples)", time_s=t)


def road_frame(lookup, s_m: float) -> np.ndarray:
    """The smooth route's frame at distance ``s_m`` (columns: along the road in its plane,
    to its left, its normal; world frame) and the centre-line point, as a (3, 4) array."""
    from mjroll.road.lookup import road_query

    x0, y0, th, _ = lookup.frame(s_m)
    z0, nx, ny, nz, _, _, _, _ = road_query(lookup.G, [(0.0,) * 8], x0, y0, s_m)
    n = np.array([nx, ny, nz])
    t = np.array([math.cos(th), math.sin(th), 0.0])
    t -= (t @ n) * n
    t /= np.linalg.norm(t)
    return np.column_stack((t, np.cross(n, t), n, [x0, y0, z0]))


def place_on_road(model, data, chassis: int, lookup, s_m: float, design_road_z_m: float) -> None:
    """Put the car (the tree of ``chassis``' free joint) on the route at distance ``s_m``:
    its design pose (on the flat road at ``design_road_z_m``, heading +x) moved rigidly so
    that the road point under the chassis origin goes to the centre line at ``s_m`` and the
    design road plane to the route's (smooth) road plane there: heading, grade and bank.
    The velocities are zeroed; ``mj_forward`` updates the derived quantities."""
    qa = None
    for j in range(model.njnt):
        if model.jnt_bodyid[j] == chassis and model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            qa = int(model.jnt_qposadr[j])
    if qa is None:
        raise InputError("the chassis needs a free joint", source="MJCF")
    F = road_frame(lookup, s_m)
    R, Q = F[:, :3], F[:, 3]
    p = data.qpos[qa:qa + 3].copy()
    c = np.array([p[0], p[1], design_road_z_m])
    q_road = np.zeros(4)
    mujoco.mju_mat2Quat(q_road, R.reshape(-1))
    q = np.zeros(4)
    mujoco.mju_mulQuat(q, q_road, data.qpos[qa + 3:qa + 7].copy())
    data.qpos[qa:qa + 3] = Q + R @ (p - c)
    data.qpos[qa + 3:qa + 7] = q / np.linalg.norm(q)
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)


def start_rolling(model, data, stepper, tyres, chassis: int, chassis_adr, v_mps: float,
                  lookup=None) -> None:
    """Set the car (settled, standing) rolling at ``v_mps`` in steady state: the parking
    lock off; every body of the car moving with the chassis at ``v_mps`` along the road
    (the chassis' heading in the road plane; on a route's curve of curvature ``kappa`` also
    turning at the yaw rate ``v kappa`` about the road's normal); each wheel spinning at
    ``V_x / h`` (its centre's speed along its heading over its loaded radius: no slip); the
    tyres' slip states zero (they relax in ``sigma / V``, 10 ms at 50 km/h). The springs
    keep the static deflections of the settle, which steady rolling changes only by the
    rolling resistance's and the drag's pitch moment (measured in tests/test_mbsim_cycles.py).
    ``mj_forward`` updates the derived quantities; the brakes are the caller's."""
    qa, da = chassis_adr
    L = stepper.arrays
    for i in range(len(L.spin_jnt)):          # the parking lock off
        L.jnt_limited[int(L.spin_jnt[i])] = 0
        L.locked[i] = 0
    mujoco.mj_forward(model, data)
    R = data.xmat[chassis].reshape(3, 3)
    kappa = 0.0
    if lookup is None:
        n = np.array([0.0, 0.0, 1.0])
    else:
        F = road_frame(lookup, float(L.route_s[0]))
        n = F[:, 2]
        kappa = float(lookup.frame(float(L.route_s[0]))[3])
    x = R[:, 0] - (R[:, 0] @ n) * n
    x /= np.linalg.norm(x)
    data.qvel[:] = 0.0
    data.qvel[da:da + 3] = v_mps * x                        # world frame
    data.qvel[da + 3:da + 6] = R.T @ (v_mps * kappa * n)    # body frame
    A = tyres.arrays
    A.ux_m[:] = 0.0
    A.uy_m[:] = 0.0
    mujoco.mj_forward(model, data)
    stepper.evaluate()            # the wheel centres' speeds and loaded radii, not spinning
    for i, dof in enumerate(tyres.spin_dof):
        h = float(A.R0) - float(A.deflection_m[i])
        spin = float(A.speed_mps[i]) / h
        data.qvel[dof] = -spin if int(A.flip[i]) != 0 else spin
    A.ux_m[:] = 0.0
    A.uy_m[:] = 0.0
    mujoco.mj_forward(model, data)


def _heave_reference(data, chassis, lookup, L) -> float:
    """The heave's zero: the CoM height (flat road), or its height above the route under
    the chassis origin along the road normal, as the kernels record it."""
    if lookup is None:
        return float(data.xipos[chassis][2])
    from mjroll.road.lookup import road_query

    xo, yo = float(data.xpos[chassis][0]), float(data.xpos[chassis][1])
    z, nx, ny, nz, s, _, _, _ = road_query(lookup.G, [(0.0,) * 8], xo, yo, float(L.route_s[0]))
    L.route_s[0] = s
    c = data.xipos[chassis]
    return (float(c[0]) - xo) * nx + (float(c[1]) - yo) * ny + (float(c[2]) - z) * nz


def _com_height(model, data, chassis, lookup, road_z_m, L) -> float:
    """The whole car's centre of mass above the road (along the smooth route's normal under
    the chassis origin on a route), m: the lever arm of the load transfers."""
    c = data.subtree_com[int(model.body_rootid[chassis])]
    if lookup is None:
        return float(c[2]) - road_z_m
    from mjroll.road.lookup import road_query

    xo, yo = float(data.xpos[chassis][0]), float(data.xpos[chassis][1])
    z, nx, ny, nz, _, _, _, _ = road_query(lookup.G, [(0.0,) * 8], xo, yo, float(L.route_s[0]))
    return (float(c[0]) - xo) * nx + (float(c[1]) - yo) * ny + (float(c[2]) - z) * nz


def route_columns(route, series) -> dict:
    """The route's figures at the car's recorded route distance: heading error (the chassis
    yaw against the route's heading, wrapped to +-pi), curvature, grade and bank there."""
    s = series["route_s_m"]
    err = np.angle(np.exp(1j * (series["yaw_rad"] - route.heading_at(s))))
    return {"heading_error_rad": err, "route_curvature_1pm": route.curvature_at(s),
            "route_grade": route.grade_at(s), "route_bank": route.bank_at(s)}


class Steering:
    """The driver's steering: a :class:`mjroll.driver.LateralController` and a
    :class:`mjroll.multibody.steering.RackSteering` hook. ``start`` sets the line to keep
    (the car's pose when the cycle starts), ``update`` runs at the steering rate
    (``SimOptions.steering_rate_hz``), ``reset`` returns the rack to straight-ahead."""

    def __init__(self, controller, rack):
        self.controller = controller
        self.rack = rack
        self.angle_rad = 0.0
        # the driver's work on the car through the steering wheel [J]: moving the rack
        # spring's reference by dr at rack position q changes its energy 1/2 k (q - r)^2 by
        # -k (q - r_mid) dr (compliant model; the rigid one books it as constraint work)
        self.hand_work_J = 0.0
        m = rack.model
        self._k = float(m.jnt_stiffness[rack.info.rack_joint])
        self._qpos = rack.info.rack_qpos_adr
        self._qpos_arr = None

    def start(self, x_m, y_m, hx, hy, data=None) -> None:
        """The controller's start from the car's pose (a straight-line keeper takes the
        line through it, a path follower finds the car on its route)."""
        self.controller.start(x_m, y_m, math.atan2(hy, hx))
        self.hand_work_J = 0.0

    def roll_in(self, v_mps: float) -> None:
        """A car that starts rolling at ``v_mps`` (after :meth:`start`) on a curve: the
        steering wheel at the curve's steady angle (the controller's ``steady_angle``, if it
        has one; a straight-line keeper's is zero)."""
        steady = getattr(self.controller, "steady_angle", None)
        if steady is not None:
            a = steady(v_mps)
            self.rack.set(a)
            self.angle_rad = a
            self.controller.arrays.angle[0] = a   # the law's state (mjroll.driver.SteerArrays)

    def bind(self, data) -> None:
        self._qpos_arr = data.qpos

    def update(self, x_m, y_m, hx, hy, v_mps, dt_s) -> None:
        a = self.controller.command(x_m, y_m, hx, hy, v_mps, dt_s)
        if a != self.angle_rad:
            r0 = self.rack.rack_m(self.angle_rad)
            r1 = self.rack.rack_m(a)
            if self._k > 0.0 and self._qpos_arr is not None:
                q = float(self._qpos_arr[self._qpos])
                self.hand_work_J -= self._k * (q - 0.5 * (r0 + r1)) * (r1 - r0)
            self.rack.set(a)
            self.angle_rad = a

    def reset(self) -> None:
        self.rack.set(0.0)
        self.angle_rad = 0.0


# Run settings of the SUV, chosen by measurement on whole cycles (docs/multibody_sim.md, "Time
# step, integrator and solver", with the commands; benchmarks/bench_multibody.py).
#
# Integrator: "discrete" is the only one of MuJoCo's under which the bushings, the arms'
# torsional rates and the anti-roll bars (joint and tendon stiffness) are stable: Euler and
# implicitfast integrate joint stiffness explicitly and the compliant car diverges under
# them. Step: 5 ms, from the step-halving check of benchmarks/bench_multibody.py --halving
# (figures in docs/multibody_sim.md); the driver's 100 Hz period is 2 steps.
DEFAULT_INTEGRATOR = "discrete"
DEFAULT_TIMESTEP_S = 0.005
# Constraint solver: None keeps the model file's (build.SOLVER, CG); SimOptions.solver and
# the bench's --solver try the others.
DEFAULT_SOLVER = None
# The tyre model's fast path every 4th step per wheel, staggered (docs/multibody_sim.md).
DEFAULT_TYRE_EVAL_EVERY = 4
# The lateral controller's rate: a driver's steering bandwidth is a few Hz, 50 Hz resolves
# it; every update is a chunk boundary of the compiled loop.
DEFAULT_STEERING_RATE_HZ = 50.0


#: wall seconds of compiling the kernels of a run on an empty cache, per step mode, on a
#: 2-core machine (``python benchmarks/bench_readme.py``, "compile"): the notice's estimate
COMPILE_ESTIMATE_S = {"callback": 12.0, "python": 12.0}


def step_mode_of(tyre, options) -> str:
    """The step mode a run of ``tyre`` with ``options`` takes unless the run finds the
    callback impossible (mjroll.multibody.stepper): the EBM's table in the callback,
    any other tyre model from Python."""
    return options.get("step_mode") or ("callback" if hasattr(tyre, "table") else "python")


def prepare(cycle, vehicle, tyre, alignment, options):
    """What a multibody run checks and starts before :func:`mjroll.run.run_cycle` computes
    its conventional reference: the inputs it would refuse (the output rate, the vehicle
    must be the MJCF's) are refused here, then the compiled kernels of the run are
    compiled, or loaded from the disk cache, in a background thread
    (:class:`mjroll.compiled.Warmup`: a first run's compile overlaps the EBM table and the
    reference); :func:`simulate` waits for it. Returns the warm-up (None when the kernels
    run interpreted)."""
    _check_inputs(cycle, vehicle, options)
    warm = kernel_warmup(step_mode_of(tyre, options), route=options.get("route") is not None)
    if warm is not None and warm.compiling:
        _ebm_table_in_a_process(tyre)
    return warm


def _ebm_table_in_a_process(tyre) -> None:
    """On a first run, the EBM table of ``tyre`` (not in the disk cache yet) built by
    another process while this one compiles the kernels, and waited for: its numpy work
    takes the GIL between operations so often that beside the compile in a thread the two
    took as long as one after the other (measured: the table 4.5 s alone, 9.7 s beside the
    compile). The run then loads the table from the cache; should the other process fail,
    the run builds it itself."""
    import pickle
    import subprocess
    import sys

    if not hasattr(tyre, "table") or getattr(tyre, "_table", None) is not None:
        return
    try:
        from mjroll.tyre import fast

        path = fast._cache_file((repr(tyre.params), tyre.eta_ref, fast.TableGrid()))
        payload = pickle.dumps(tyre)
    except Exception:   # another tyre class, or no disk cache: built where it is needed
        return
    if path is None or path.is_file():
        return
    subprocess.run([sys.executable, "-c", "import pickle, sys; "
                    "pickle.load(sys.stdin.buffer).table()"], input=payload,
                   capture_output=True, check=False)


def kernel_warmup(mode: str = "callback", route: bool = False):
    """Start compiling (or loading) the kernels of a run in step ``mode`` on the flat road
    or a ``route`` in the background (:class:`mjroll.compiled.Warmup`, with its notice when
    they are not in the disk cache yet); None when the kernels run interpreted."""
    from mjroll import compiled
    from mjroll.multibody.stepper import compile_kernels

    if compiled.INTERPRETED:
        return None
    return compiled.Warmup(f"multibody-{mode}{'-route' if route else ''}",
                           lambda: compile_kernels(mode, route),
                           "the multibody kernels", COMPILE_ESTIMATE_S.get(mode, 12.0))


def _check_inputs(cycle, vehicle, options) -> None:
    timestep = float(options.get("timestep_s") or DEFAULT_TIMESTEP_S)
    rate = float(options.get("rate_hz") or 10.0)
    if rate > 1.0 / timestep * (1 + 1e-9):
        raise InputError(f"{rate:g} Hz is above the multibody model's step rate "
                         f"({1.0 / timestep:g} Hz, a {timestep * 1e3:g} ms step): at most "
                         f"one sample per step", source="--rate")
    _check_vehicle_matches_mjcf(vehicle)


def simulate(cycle, vehicle, tyre, alignment, options=None, plant=None):
    """Multibody run of ``cycle`` (the model function registered as ``"multibody"`` in
    :data:`mjroll.run.MODELS`).

    The MJCF SUV (``mjcf/suv.xml``, :func:`mjroll.multibody.model.load_model`) with the
    static ``alignment``, the tyre ``tyre``'s fast path at every wheel and the driver of
    :mod:`mjroll.driver` (driven axle, brake balance, wheel inertia and drag from
    ``vehicle``) and the lateral controller on the rack. The suspension is the vehicle's
    ``[suspension]`` (default compliant, its overrides applied) unless the ``suspension``
    option says ``"compliant"`` or ``"rigid"``. Options: ``rate_hz`` (output rate, default
    10 Hz), ``progress`` (callback, fraction 0..1), ``timestep_s`` (default
    :data:`DEFAULT_TIMESTEP_S`), ``integrator`` (default :data:`DEFAULT_INTEGRATOR`),
    ``settle_s``, ``loop_closure_bound_m``, ``tyre_eval_every``, ``step_mode``,
    ``steering_rate_hz`` (default 50),
    ``suspension``, ``steering`` (False: the rack held straight, no lateral controller),
    ``route`` (a :class:`mjroll.road.Route`, with its surface if any: the car
    drives it from ``route_start_s_m``, default 0, its tyres on the route's road, the path
    follower steering along its centre line; ``envelope``: the roughness's enveloping filter,
    default ``"tandem"``). ``plant``: another vehicle driven by the same loop (the K&C-map
    vehicle, :func:`mjroll.kcmap.sim.simulate`): its ``load(alignment, suspension)`` gives
    the MuJoCo model that holds its state, ``steer_with(controller, rate_hz)`` takes the
    lateral controller into its own step (see :func:`simulate_cycle`). Returns a
    :class:`mjroll.timeseries.ModelResult`.
    """
    import pandas as pd

    from mjroll.multibody import hardpoints as hp
    from mjroll.multibody.model import Alignment as MbAlignment
    from mjroll.multibody.model import load_model
    from mjroll.timeseries import ModelResult, wheel_columns

    options = dict(options or {})
    allow = bool(options.get("allow_infeasible"))
    _check_inputs(cycle, vehicle, options)
    timestep = float(options.get("timestep_s") or DEFAULT_TIMESTEP_S)
    rate = float(options.get("rate_hz") or 10.0)
    align = MbAlignment(toe_front_rad=alignment.toe_front_rad,
                        camber_front_rad=alignment.camber_front_rad,
                        toe_rear_rad=alignment.toe_rear_rad,
                        camber_rear_rad=alignment.camber_rear_rad)
    spec = getattr(vehicle, "suspension", None)
    suspension = options.get("suspension") or (spec.model if spec is not None else "compliant")
    if plant is None:
        model, info = load_model(align, suspension=suspension,
                                 overrides=spec.overrides() if spec is not None else None)
    else:
        model, info = plant.load(align, suspension)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # the road lies one static loaded radius below the wheel centres of the design pose
    j = info.spin_joint["FL"]
    road_z = float(data.xanchor[j][2]) - hp.ride_height_wheel_centre_m("FL")

    r0 = float(vehicle.tyre.unloaded_radius_m)
    fz_static = vehicle.static_wheel_loads_N()
    radius = r0 - fz_static["FL"] / hp.TYRE_VERTICAL_STIFFNESS_NPM
    drag = 0.0
    if vehicle.aero.enabled:
        drag = 0.5 * vehicle.aero.air_density_kgpm3 * vehicle.aero.cda_m2
    rrc = float(getattr(tyre, "rrc_iso", 0.009) or 0.009)
    dp = DriverParams(mass_kg=vehicle.mass_kg, wheel_radius_m=radius,
                      wheel_inertia_kgm2=vehicle.wheel_spin_inertia_kgm2, rrc=rrc,
                      drag_coeff_Ns2pm2=drag, driven=vehicle.driven_axle,
                      brake_front_share=vehicle.brake_front_share,
                      max_drive_Nm=vehicle.powertrain.max_wheel_torque_Nm)
    tp = TyreElementParams(unloaded_radius_m=r0,
                           radial_stiffness_Npm=hp.TYRE_VERTICAL_STIFFNESS_NPM,
                           radial_damping_Nspm=hp.TYRE_VERTICAL_DAMPING_NSPM)
    fast = tyre.fast()
    every = options.get("tyre_eval_every", DEFAULT_TYRE_EVAL_EVERY)
    so = SimOptions(timestep_s=timestep, output_rate_hz=rate, check_validity=not allow,
                    integrator=options.get("integrator") or DEFAULT_INTEGRATOR,
                    solver=options.get("solver") or (ROUTE_SOLVER if options.get("route")
                                                     is not None else DEFAULT_SOLVER),
                    step_mode=options.get("step_mode"),
                    settle_s=float(options.get("settle_s", 1.5)),
                    loop_closure_bound_m=float(options.get("loop_closure_bound_m", 1e-4)),
                    road_z_m=road_z, drag_coeff_Ns2pm2=drag,
                    steering_rate_hz=float(options.get("steering_rate_hz")
                                           or DEFAULT_STEERING_RATE_HZ),
                    solver_tolerance=(ROUTE_SOLVER_TOLERANCE if options.get("route") is not None
                                      else None),
                    tyre_eval_every=int(every))
    sampler = options.get("frame_sampler")
    if sampler is not None:
        sampler.bind(model, wheel_radius_m=r0)
    conditions = options.get("thermal")
    wheel_thermal = None
    if conditions is not None and conditions.enabled:
        from mjroll.tyre import thermal as tm

        wheel_thermal = tm.WheelThermal(4, conditions, tm.iso_heat_W(tyre),
                                        tyre.pressure_exponent,
                                        options.get("thermal_params"))
    route = options.get("route")
    lookup = None
    if route is not None:
        from mjroll.road.lookup import RoadLookup

        contact = static_contact_length_m(tyre, vehicle)
        lookup = RoadLookup(route, contact_length_m=contact,
                            envelope=options.get("envelope") or "tandem")
    steering = None
    if options.get("steering", True):
        from mjroll.driver import LateralController, LateralParams, PathFollower, PathParams
        from mjroll.multibody.steering import RackSteering

        # the vehicle's [suspension] steering_ratio (the controller's and the rack's alike)
        ratio = getattr(spec, "steering_ratio", None) or hp.STEERING_RATIO
        lat = LateralParams(wheelbase_m=hp.WHEELBASE_M, steering_ratio=ratio)
        if lookup is None:
            controller = LateralController(lat)
        else:
            controller = PathFollower(PathParams(
                lat, rear_axle_m=hp.LR_M,
                understeer_gradient_rad_per_mps2=UNDERSTEER_GRADIENT_RAD_PER_MPS2), lookup)
        if plant is None:
            steering = Steering(controller, RackSteering(model, info, ratio=ratio))
        else:
            plant.steer_with(controller, so.steering_rate_hz, ratio)
    elif lookup is not None and abs(route.curvature_1pm).max() > 0.0:
        raise InputError("a route with curves needs the steering", source="steering")
    warmup = options.get("prepared")
    if warmup is not None:
        warmup.wait()
    run = simulate_cycle(model, data, cycle, fast, driver_params=dp, tyre_params=tp,
                         options=so, progress=options.get("progress"), frame_sampler=sampler,
                         thermal=wheel_thermal, steering=steering, road=lookup,
                         road_start_s_m=float(options.get("route_start_s_m", 0.0)),
                         plant=plant)
    s = run.series
    t = s["time_s"]
    v = s["speed_mps"]
    accel = np.gradient(v, t) if t.size > 1 else np.zeros_like(v)
    cols = {"time_s": t, "speed_target_mps": s["target_speed_mps"], "speed_mps": v,
            "accel_mps2": accel, "pitch_rad": s["pitch_rad"], "heave_m": s["heave_m"],
            "fz_front_N": s["fz_FL_N"] + s["fz_FR_N"], "fz_rear_N": s["fz_RL_N"] + s["fz_RR_N"],
            "drive_torque_Nm": s["drive_torque_Nm"], "brake_torque_Nm": s["brake_torque_Nm"],
            "y_m": s["y_m"], "steering_wheel_angle_deg": np.degrees(s["steering_wheel_angle_rad"])}
    for c in run.corners:
        cols.update(wheel_columns(
            c, fz_N=s[f"fz_{c}_N"], rolling_resistance_N=s[f"frr_{c}_N"],
            loss_power_W=s[f"loss_{c}_W"], toe_deg=np.degrees(s[f"toe_{c}_rad"]),
            camber_deg=np.degrees(s[f"camber_{c}_rad"]),
            slip_angle_deg=np.degrees(s[f"slip_angle_{c}_rad"])))
        cols[f"lateral_force_{c}_N"] = s[f"fy_{c}_N"]
        cols[f"longitudinal_force_{c}_N"] = s[f"fx_{c}_N"]
    cols.update({k: s[k] for k in s if k.startswith(("tread_temp_", "gas_temp_", "wheel_temp_",
                                                      "inflation_pressure_", "rr_"))})
    if lookup is not None:
        cols.update(route_series(s, run.corners))
    # with allow_infeasible the run went on: flag the samples the checks would have stopped
    lift = np.zeros(t.size, dtype=bool)
    for c in run.corners:
        lift |= s[f"fz_{c}_N"] <= 0.0
    cols["infeasible_lift_off"] = lift
    cols["infeasible_pitch"] = np.abs(s["pitch_rad"]) > so.max_pitch_rad
    summ = run.summary
    summ["suspension"] = suspension
    extra = {k: summ[k] for k in ("suspension", "timestep_s", "integrator", "solver",
                                  "control_rate_hz", "steering_rate_hz", "cpu_time_s",
                                  "step_mode", "loop_closure_max_m",
                                  "energy_balance_residual_rel", "tracking_max_abs_kmh",
                                  "tracking_rms_kmh", "real_time_factor")}
    extra["sample_rate_hz"] = so.output_rate_hz
    if "com_height_m" in summ:
        extra["com_height_m"] = summ["com_height_m"]
    if "thermal_heat_balance_J" in summ:
        extra["thermal_heat_balance_J"] = summ["thermal_heat_balance_J"]
    extra["energy_audit_J"] = {k: float(v) for k, v in run.energy.items()
                               if k.endswith("_J")}
    from mjroll.energy import mechanisms

    extra["energy_by_mechanism_J"] = mechanisms(run.energy)
    if lookup is not None:
        extra.update(route_summary(route, lookup, s))
    return ModelResult(pd.DataFrame(cols), dict(summ["rolling_loss_by_wheel_J"]), extra)


#: The constraint solver's tolerance on a route (SimOptions.solver_tolerance): the flat road
#: keeps the MJCF's 1e-10, whose results earlier releases reported.
ROUTE_SOLVER_TOLERANCE = 1e-11
#: The constraint solver on a route (SimOptions.solver): Newton converges in one iteration
#: per step where CG needs 12 (smooth route) to 20 (ISO class C); the flat road keeps CG.
ROUTE_SOLVER = "NEWTON"

#: The driver's understeer gradient (PathFollower's feedforward), rad/(m/s^2): the SUV's,
#: measured on steady circles as (delta - L/R) / a_y: 0.00182 at R = 60 m, 12 m/s and 0.00196
#: at R = 150 m, 20 m/s (0.10-0.11 deg of road-wheel steer per m/s^2, 1.0-1.1 deg/g; Gillespie,
#: Fundamentals of Vehicle Dynamics, 1992, ch. 6, gives 1-4 deg/g for passenger cars);
#: tests/test_route_run.py checks it. With a feedforward of this kind the largest lateral
#: offset through a 150 m curve at 20 m/s halved (0.72 -> 0.35 m, measured with the earlier
#: car's 0.0024); the integral removes what is left.
UNDERSTEER_GRADIENT_RAD_PER_MPS2 = 0.0019


def static_contact_length_m(tyre, vehicle) -> float:
    """The tyre's static contact length 2a [m] for the road's enveloping filter: the tyre
    model's own at the mean static wheel load (the EBM's), else the chord of the loaded
    radius ``2 sqrt(2 R0 delta)`` with ``delta = F_z / k_r``."""
    from mjroll.multibody import hardpoints as hp

    loads = vehicle.static_wheel_loads_N()
    fz = 0.5 * (loads["FL"] + loads["RL"])
    try:
        r = tyre.evaluate(np.array([fz]), np.array([15.0]), 0.0, 0.0)
        half = getattr(r, "contact_half_length_m", None)
        if half is not None and np.all(np.isfinite(half)) and float(np.ravel(half)[0]) > 0:
            return 2.0 * float(np.ravel(half)[0])
    except Exception:  # noqa: BLE001 - a model without the figure: the geometric chord
        pass
    r0 = float(vehicle.tyre.unloaded_radius_m)
    return 2.0 * math.sqrt(2.0 * r0 * fz / hp.TYRE_VERTICAL_STIFFNESS_NPM)


def route_series(s, corners) -> dict:
    """The route's time-series columns of a multibody run (people's units in the names)."""
    out = {"route_s_m": s["route_s_m"], "lateral_offset_m": s["route_l_m"],
           "heading_error_deg": np.degrees(s["heading_error_rad"]),
           "route_curvature_1pm": s["route_curvature_1pm"],
           "route_grade_pct": 100.0 * s["route_grade"], "route_bank_pct": 100.0 * s["route_bank"],
           "x_m": s["x_m"], "yaw_deg": np.degrees(s["yaw_rad"])}
    for c in corners:
        out[f"road_z_{c}_m"] = s[f"road_z_{c}_m"]
    return out


def route_summary(route, lookup, s) -> dict:
    """The route's figures in a run's summary: the road, how well the driver kept to it."""
    moving = s["speed_mps"] > 1.0
    lat = np.abs(s["route_l_m"][moving]) if moving.any() else np.zeros(1)
    head = np.abs(s["heading_error_rad"][moving]) if moving.any() else np.zeros(1)
    st = route.stats()
    srf = route.surface
    out = {"route": route.name, "route_source": route.source, "route_length_m": route.length_m,
           "route_min_radius_m": st.min_radius_m if math.isfinite(st.min_radius_m) else None,
           "route_climb_m": abs(st.elevation_gain_m), "route_descent_m": abs(st.elevation_loss_m),
           "route_surface": srf.source if srf is not None else "smooth",
           "route_envelope": lookup.envelope, "route_contact_length_m": lookup.contact_length_m,
           "route_s_end_m": float(s["route_s_m"][-1]),
           "lateral_offset_max_m": float(lat.max()),
           "lateral_offset_rms_m": float(np.sqrt(np.mean(lat ** 2))),
           "heading_error_max_deg": math.degrees(float(head.max()))}
    return out


# Vehicle-file fields the MJCF is built from (mjroll.multibody.hardpoints): a run with other
# values would silently simulate the built-in SUV, so it is refused instead.
_MJCF_FIELDS = ("mass_kg", "ixx_kgm2", "iyy_kgm2", "izz_kgm2", "cg_height_m", "lf_m", "lr_m",
                "wheel_spin_inertia_kgm2")
_MJCF_AXLE_FIELDS = ("stiffness_N_per_m", "damping_Ns_per_m", "unsprung_mass_kg", "track_m")


def check_vehicle(vehicle) -> None:
    """An :class:`~mjroll.errors.InputError` for a vehicle the MJCF model does not stand
    for (:data:`_MJCF_FIELDS`): checked before any work by whoever builds many vehicles."""
    _check_vehicle_matches_mjcf(vehicle)


def _check_vehicle_matches_mjcf(vehicle) -> None:
    from mjroll.vehicle import default_vehicle

    ref = default_vehicle()
    bad = [f for f in _MJCF_FIELDS
           if not math.isclose(getattr(vehicle, f), getattr(ref, f), rel_tol=1e-9)]
    for axle in ("front", "rear"):
        a, b = getattr(vehicle, axle), getattr(ref, axle)
        bad += [f"{axle}.{f}" for f in _MJCF_AXLE_FIELDS
                if not math.isclose(getattr(a, f), getattr(b, f), rel_tol=1e-9)]
    if not math.isclose(vehicle.tyre.unloaded_radius_m, ref.tyre.unloaded_radius_m,
                        rel_tol=1e-9):
        bad.append("wheel.unloaded_radius_m")
    if bad:
        raise InputError("the multibody model is mjcf/suv.xml, built for the built-in SUV; "
                         f"this vehicle differs in {', '.join(bad)} (use --model halfcar, or "
                         "regenerate the MJCF from mjroll.multibody.hardpoints)",
                         source=getattr(vehicle, "source", "vehicle"))


simulate.prepare = prepare
