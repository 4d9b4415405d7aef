<mujoco model="markers_head">
  <!-- Test scene (markers generated once with a seeded random draw): small self-lit spheres at known positions on a black background, to
       check that projected sphere centres land on the centroids measured in rendered images. -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicit"/>
  <include file="../../../models/common/defaults.xml"/>
  <include file="../../../models/common/materials.xml"/>
  <statistic extent="2" center="0.6 0 0.3"/>
  <asset>
    <material name="marker" rgba="1 1 1 1" emission="1" specular="0"/>
  </asset>
  <visual>
    <headlight ambient="0 0 0" diffuse="0 0 0" specular="0 0 0"/>
  </visual>
  <worldbody>
    <geom name="floor" class="env" type="plane" size="3 3 0.1" material="black_floor"/>
    <geom name="marker_0" type="sphere" size="0.008" pos="0.6959 -0.1277 0.3696" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_1" type="sphere" size="0.008" pos="0.6533 -0.0510 0.3615" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_2" type="sphere" size="0.008" pos="0.5151 -0.1762 0.2794" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_3" type="sphere" size="0.008" pos="0.6633 -0.0290 0.3054" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_4" type="sphere" size="0.008" pos="0.6405 -0.0187 0.3019" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_5" type="sphere" size="0.008" pos="0.6907 0.0796 0.2886" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_6" type="sphere" size="0.008" pos="0.6379 0.0101 0.4400" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_7" type="sphere" size="0.008" pos="0.6751 -0.0848 0.4652" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_8" type="sphere" size="0.008" pos="0.5283 -0.0328 0.4117" material="marker" contype="0" conaffinity="0"/>
    <include file="../../../models/rigs/stereo_head.xml"/>
  </worldbody>
  <include file="../../../models/rigs/stereo_head_actuators.xml"/>
  <keyframe>
    <key name="home" qpos="0 0.55 0.09 0.09" ctrl="0 0.55 0.09 0.09"/>
  </keyframe>
</mujoco>
