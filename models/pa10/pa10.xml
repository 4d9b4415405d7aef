<!-- PA-10-style 7-DOF arm alone, on a floor. -->
<mujoco model="pa10">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicit"/>
  <include file="../common/defaults.xml"/>
  <include file="../common/materials.xml"/>
  <statistic extent="2" center="0.4 0 0.5"/>

  <worldbody>
    <light name="top" pos="0.5 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" class="env" type="plane" size="3 3 0.1" material="black_floor"/>
    <include file="pa10_chain.xml"/>
  </worldbody>

  <include file="pa10_actuators.xml"/>

  <keyframe>
    <!-- flange pointing straight down (S2 + E1 + W1 = π), 0.52 m above the floor -->
    <key name="home" qpos="0 0.3 0 1.6 0 1.2415927 0" ctrl="0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
