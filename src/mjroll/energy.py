"""Energy audit of a multibody run: where the drive work went.

Balance over the audited interval (every term in J, integrals of the element powers that the
simulation loop accumulates at each step)::

    W_drive = dKE + dPE + W_tyre,vert + W_rr + W_slip,x + W_slip,y
              + W_susp,damp + W_brake + W_constraint + W_drag + W_steer + residual

* ``dKE``: change of kinetic energy, translation and rotation of every body (MuJoCo's
  ``mj_energyVel``); ``dPE``: change of potential energy of gravity and of the model's
  springs (``mj_energyPos``: joint and tendon springs). It is reported split:
  ``gravity_potential_change_J = -sum_b m_b g.(x_b1 - x_b0)`` (the grade: the car climbing or
  descending a route; zero on the flat, where the body only heaves) and
  ``spring_potential_change_J``, the rest (the springs' stored energy).
* ``W_tyre,vert = -int F_z n.v_P dt``: work into the tyres' radial springs and dampers
  (``v_P`` the velocity of the wheel's material point at the contact); it equals the change
  of the radial spring energy ``1/2 k_r delta^2`` plus the radial damper loss, both reported.
* ``W_rr = -int M_rr.omega dt``: rolling resistance (the moment about the spin axis).
* ``W_slip,x``, ``W_slip,y``: work of the longitudinal and lateral tyre forces on the slip
  velocities of the contact points (tyre slip losses; the lateral one includes the aligning
  moment); they hold the small elastic energy of the slip states as well.
* ``W_susp,damp = -int qfrc_damper.qvel dt``: suspension and joint damping.
* ``W_brake``: dry-friction work of the brakes (the constraint force at the spin hinges);
  ``W_constraint``: work of the other constraint forces (loop closures, joint limits),
  ideally zero, the soft constraints' own dissipation.
* ``W_drag``: aerodynamic drag (zero when it is off).
* ``W_steer``: the work the car does against the driver's hands through the steering
  (negative when the driver steers energy in): moving the reference of the rack's spring
  (the compliant model's held steering wheel) changes the spring's energy.
* ``W_int``, ``integrator_spring_loss_J``: the ``discrete`` integrator takes the model's
  springs at the end of each step (``f(q0) - h K v1``, implicit in position), which damps
  their fast modes numerically: the springs' stored energy falls by more than the work
  their forces do. The loop books that work (``spring_work_J``, the energy the springs took
  in as integrated); ``W_int = -(spring_work_J) - dPE_springs`` (the stored energy they did
  not keep) is the integrator's loss, a numerical error of the simulation reported as
  such (zero for an explicit spring; it grows with the speed of the spring motions, on a
  rough road the bushings' and the wheels' vertical ones).

Every work term is a force times the step's mean velocity ``(v0 + v1) / 2``, the force
being the one the integrator applied over the step (the constraint forces of the step's
own solve, the dampers' at the end velocity, the tyre forces at the step's start with the
start's Jacobian): the work the integrator's velocity update receives, so that on the flat
the balance closes to a few parts in a million.

``residual`` is what the integration leaves unexplained; ``residual_rel = residual /
W_drive``. The tyre model's rolling loss (``rolling_loss_J`` in the summary, the
integral of its ``loss_power_W``) is the loss the paper studies; in steady rolling it
equals ``W_rr + W_slip,y``'s steady part.
"""

from __future__ import annotations

import mujoco

BALANCE_TERMS = (
    "kinetic_energy_change_J", "potential_energy_change_J", "tyre_vertical_work_J",
    "rolling_resistance_work_J", "long_slip_work_J", "lat_slip_work_J",
    "suspension_damping_J", "brake_work_J", "constraint_work_J", "drag_work_J",
    "steering_work_J", "integrator_spring_loss_J",
)


def gravity_energy_J(model, data) -> float:
    """Potential energy of gravity, ``-sum_b m_b g . x_b`` (``x_b`` the bodies' centres of
    mass, ``data.xipos``), J: the part of ``mj_energyPos`` that a grade changes."""
    g = model.opt.gravity
    m = model.body_mass
    x = data.xipos
    return -float(sum(m[b] * (g[0] * x[b, 0] + g[1] * x[b, 1] + g[2] * x[b, 2])
                      for b in range(1, model.nbody)))


#: The energy by mechanism (:func:`mechanisms`): what the drive work paid for, in the order a
#: summary lists it; the terms sum to the drive work (``residual_J`` closes it).
MECHANISMS = (
    ("rolling_resistance_J", "rolling resistance (hysteresis): the tyre's rolling moment",
     ("rolling_resistance_work_J",)),
    ("longitudinal_slip_J", "longitudinal slip of the tyres (drive and brake force)",
     ("long_slip_work_J",)),
    ("lateral_slip_J", "lateral slip of the tyres: toe and camber scrub, cornering drag",
     ("lat_slip_work_J",)),
    ("tyre_vertical_J", "the tyres' radial motion: the work on their radial springs and "
     "dampers less what the springs hold (roughness feeds it)",
     ("tyre_vertical_work_J", "-tyre_spring_energy_change_J")),
    ("suspension_damping_J", "suspension dampers, bushings, anti-roll bars",
     ("suspension_damping_J",)),
    ("grade_J", "the grade: potential energy of the car's height", ("gravity_potential_change_J",)),
    ("aero_J", "aerodynamic drag", ("drag_work_J",)),
    ("brakes_J", "the brakes' friction", ("brake_work_J",)),
    ("kinetic_energy_change_J", "kinetic energy at the end less at the start",
     ("kinetic_energy_change_J",)),
    ("stored_elastic_J", "springs and tyres: stored at the end less at the start",
     ("spring_potential_change_J", "tyre_spring_energy_change_J")),
    ("integrator_J", "numerical: the discrete integrator's implicit springs",
     ("integrator_spring_loss_J",)),
    ("other_J", "constraint work of the soft joints, the driver's hands on the steering",
     ("constraint_work_J", "steering_work_J")),
    ("residual_J", "what the integration leaves unexplained", ("residual_J",)),
)


def mechanisms(audit: dict) -> dict:
    """The drive work split by mechanism (:data:`MECHANISMS`), J, from an audit of
    :meth:`EnergyAudit.finish`; the values sum to ``drive_work_J`` (a term written
    ``-name`` is subtracted)."""
    def value(k):
        return -audit.get(k[1:], 0.0) if k.startswith("-") else audit.get(k, 0.0)

    return {key: float(sum(value(k) for k in terms)) for key, _, terms in MECHANISMS}


def mechanical_energy_J(model, data) -> tuple[float, float]:
    """(kinetic, potential) energy of the model in the state of ``data``, J.

    Potential: gravity and the model's springs. Uses ``mj_energyPos``/``mj_energyVel``
    on the current positions and velocities (call after ``mj_step1`` or ``mj_forward``).
    """
    mujoco.mj_energyPos(model, data)
    mujoco.mj_energyVel(model, data)
    return float(data.energy[1]), float(data.energy[0])


def energy_balance(works: dict, d_kinetic_J: float, d_potential_J: float) -> dict:
    """Close the balance: ``residual = W_drive - sum of the other terms``.

    ``works`` holds ``drive_work_J`` and the work terms named in the module docstring.
    Returns a dict of all the terms, ``residual_J`` and ``residual_rel`` (residual over the
    drive work; 0 when there is no drive work).
    """
    out = dict(works)
    out["kinetic_energy_change_J"] = d_kinetic_J
    out["potential_energy_change_J"] = d_potential_J
    total = sum(out.get(k, 0.0) for k in BALANCE_TERMS)
    residual = out["drive_work_J"] - total
    out["residual_J"] = residual
    w = out["drive_work_J"]
    out["residual_rel"] = abs(residual) / w if w > 0 else 0.0
    return out


class EnergyAudit:
    """Energies at the start of the audited interval; :meth:`finish` closes the balance."""

    def __init__(self, model, data, tyres, spin_dofs, stored=None):
        self.model = model
        self.data = data
        self.tyres = tyres
        # a vehicle's springs outside MuJoCo's (mjroll.kcmap's maps): their energy is
        # potential energy beside mj_energyPos's
        self.stored = stored or (lambda: 0.0)
        self.ke0, self.pe0 = mechanical_energy_J(model, data)
        self.pe0 += self.stored()
        self.grav0 = gravity_energy_J(model, data)
        self.tyre0 = tyres.stored_energy_J()

    def finish(self, works: dict) -> dict:
        ke1, pe1 = mechanical_energy_J(self.model, self.data)
        pe1 += self.stored()
        out = energy_balance(works, ke1 - self.ke0, pe1 - self.pe0)
        grav = gravity_energy_J(self.model, self.data) - self.grav0
        out["gravity_potential_change_J"] = grav
        out["spring_potential_change_J"] = (pe1 - self.pe0) - grav
        if "spring_work_J" in works:
            # the stored energy the springs lost beyond the work their forces did, and the
            # balance without it
            loss = works["spring_work_J"] - out["spring_potential_change_J"]
            out["integrator_spring_loss_J"] = loss
            out["residual_J"] -= loss
            w = out["drive_work_J"]
            out["residual_rel"] = abs(out["residual_J"]) / w if w > 0 else 0.0
        d_tyre = self.tyres.stored_energy_J() - self.tyre0
        out["tyre_spring_energy_change_J"] = d_tyre
        out["tyre_vertical_other_J"] = (works["tyre_vertical_work_J"] - d_tyre
                                        - works["tyre_vertical_damping_J"])
        return out
