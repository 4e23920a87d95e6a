"""The MuJoCo multibody SUV: hardpoints, model loading with static alignment, kinematics,
tyre contact geometry.

Modules: ``hardpoints`` (the geometry and masses, one place), ``build`` (generates
``mjcf/suv.xml``), ``linkage`` (MuJoCo-free loop-closure solution, the reference),
``model`` (load with MjSpec, measure toe/camber), ``kinematics`` (parallel wheel travel),
``contact`` (flat-road contact point and vertical tyre spring).
"""
