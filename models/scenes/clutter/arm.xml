<!-- The PA-10 with the eye-in-hand rig (dots/scene.xml) over the cluttered, textured scene
     (scenario clutter, mount arm). -->
<mujoco model="clutter_arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicit"/>
  <include file="../../common/defaults.xml"/>
  <include file="../../common/materials.xml"/>
  <include file="assets.xml"/>
  <statistic extent="2" center="0.5 0 0.3"/>
  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
  </visual>

  <worldbody>
    <light name="top" pos="0.6 0 3" dir="0 0 -1" directional="true" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" class="env" type="plane" size="3 3 0.1" material="floor_gravel"/>
    <include file="target.xml"/>
    <include file="objects.xml"/>
    <include file="../../pa10/pa10_chain.xml"/>
  </worldbody>

  <include file="../../pa10/pa10_actuators.xml"/>

  <keyframe>
    <key name="home" qpos="0 0.3 0 1.6 0 1.2415927 0" ctrl="0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
