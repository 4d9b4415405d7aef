<mujoco model="markers_eye_in_hand">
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
    <geom name="marker_0" type="sphere" size="0.004" pos="0.5583 -0.0489 0.1502" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_1" type="sphere" size="0.004" pos="0.5130 0.0050 0.0931" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_2" type="sphere" size="0.004" pos="0.5104 0.0010 0.0275" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_3" type="sphere" size="0.004" pos="0.5781 -0.0602 0.0381" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_4" type="sphere" size="0.004" pos="0.5764 0.0458 0.0448" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_5" type="sphere" size="0.004" pos="0.5402 0.0178 0.2095" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_6" type="sphere" size="0.004" pos="0.6039 -0.0145 0.2153" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_7" type="sphere" size="0.004" pos="0.5084 0.0502 0.0779" material="marker" contype="0" conaffinity="0"/>
    <geom name="marker_8" type="sphere" size="0.004" pos="0.5260 -0.0535 0.0817" material="marker" contype="0" conaffinity="0"/>
    <include file="../../../models/pa10/pa10_chain.xml"/>
  </worldbody>
  <include file="../../../models/pa10/pa10_actuators.xml"/>
  <keyframe>
    <key name="home" qpos="0 0.3 0 1.6 0 1.2415927 0"/>
  </keyframe>
</mujoco>
