<!-- PA-10-style arm with the parallel-jaw gripper, on a floor. -->
<mujoco model="pa10_gripper">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicit"/>
  <include file="../../common/defaults.xml"/>
  <include file="../../common/materials.xml"/>
  <statistic extent="2" center="0.4 0 0.5"/>

  <worldbody>
    <light name="top" pos="0.5 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" class="env" type="plane" size="3 3 0.1" material="black_floor"/>
    <include file="../pa10_chain.xml"/>
  </worldbody>

  <include file="../pa10_actuators.xml"/>
  <include file="gripper_actuators.xml"/>

  <keyframe>
    <key name="home" qpos="0 0.3 0 1.6 0 1.2415927 0 0 0" ctrl="0 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
