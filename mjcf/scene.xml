<!-- The mjroll SUV on a flat road, for MuJoCo's stock viewer:
       python -m mujoco.viewer --mjcf mjcf/scene.xml
     The road is for looks: collision is off, tyre forces come from mjroll (contact.py), so
     in the plain viewer the car falls through it. Static alignment is applied by
     mjroll.multibody.model when mjroll loads the model, not here (the file shows zero
     toe and camber). -->
<mujoco model="mjroll_suv_scene">
  <include file="suv.xml"/>
  <statistic center="0 0 0.5" extent="3.5"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="150" elevation="-20"/>
  </visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="road" builtin="checker" mark="edge" rgb1="0.25 0.26 0.27"
             rgb2="0.2 0.21 0.22" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="road" texture="road" texuniform="true" texrepeat="2 2" reflectance="0.1"/>
  </asset>
  <worldbody>
    <light pos="0 0 6" dir="0 0 -1" directional="true"/>
    <geom name="road" type="plane" size="0 0 0.05" material="road" contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
