<!-- The free camera (free_camera/scene.xml) over a cluttered, textured scene: the poster with
     the dots among textured objects at several depths on a gravel floor (scenario
     clutter, mount free). -->
<mujoco model="clutter_free_camera">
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
    <!-- the mocap body's frame is the flange's: E is 0.06 m along its z (eye_in_hand.xml) -->
    <body name="free_camera" mocap="true" pos="0.59 -0.04 0.56" quat="0 1 0 0">
      <include file="../../rigs/eye_in_hand.xml"/>
      <camera name="free_camera_mono" pos="0 0 0.06" quat="0 1 0 0" fovy="45"/>
    </body>
  </worldbody>

  <keyframe>
    <key name="home" mpos="0.59 -0.04 0.56" mquat="0 1 0 0"/>
  </keyframe>
</mujoco>
