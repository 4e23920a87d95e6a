"""The K&C-map vehicle: a rigid body on four wheels whose suspension is the multibody car's,
measured on its virtual K&C rig.

* :mod:`mjroll.kcmap.maps`: the maps (per corner: wheel-centre position, wheel orientation,
  spring force and damping against wheel travel and rack; the compliance of each axle under
  the forces and moments at the wheels; the anti-roll bars; the masses), derived from the
  vehicle in effect with the rig of :mod:`mjroll.multibody.kc`, cached by content on disk,
  written for other tools (``mjroll kc --maps FILE``);
* :mod:`mjroll.kcmap.kernels`: the vehicle's own compiled 14-dof integrator and the
  per-step kinematics of the maps (compiled like the multibody's kernels, one source);
* :mod:`mjroll.kcmap.sim`: the model function ``simulate`` (``--model kcmap``), which runs
  the multibody loop of :mod:`mjroll.multibody.sim` (tyre element, road, driver, thermal
  model, energy audit: the same code) on this vehicle.

docs/kcmap.md describes the model, its derivation and its validation against the multibody
car.
"""
