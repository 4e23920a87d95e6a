"""Energy audit of a multibody run: where the drive work went.

Balance over the audited interval (every term in J, integrals of the element powers that the
simulation loop accumulates at each step)::

    W_drive = dKE + dPE + W_tyre,vert + W_rr + W_slip,x + W_slip,y
              + W_susp,damp + W_brake + W_constraint + W_drag + W_steer + residual

* ``dKE``: change of kinetic energy, translation and rotation of every body (MuJoCo's
  ``mj_energyVel``); ``dPE``: change of potential energy of gravity and of the model's
  springs (``mj_energyPos``: joint and tendon springs).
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
    "steering_work_J",
)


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

    def __init__(self, model, data, tyres, spin_dofs):
        self.model = model
        self.data = data
        self.tyres = tyres
        self.ke0, self.pe0 = mechanical_energy_J(model, data)
        self.tyre0 = tyres.stored_energy_J()

    def finish(self, works: dict) -> dict:
        ke1, pe1 = mechanical_energy_J(self.model, self.data)
        out = energy_balance(works, ke1 - self.ke0, pe1 - self.pe0)
        d_tyre = self.tyres.stored_energy_J() - self.tyre0
        out["tyre_spring_energy_change_J"] = d_tyre
        out["tyre_vertical_other_J"] = (works["tyre_vertical_work_J"] - d_tyre
                                        - works["tyre_vertical_damping_J"])
        return out
