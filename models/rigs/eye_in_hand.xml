<!-- Eye-in-hand stereo rig, mounted on the PA-10 flange (include it from a tool.xml).
     Two cameras with parallel optical axes, baseline 0.10 m (see README.md). The body
     stereo_rig is the end-effector frame E: midway between the optical centres, with
     the cameras' orientation in the OpenCV convention (x right, y down, z along the
     optical axes); it sits 0.06 m beyond the flange. MuJoCo cameras look along their -z
     with y up, hence quat="0 1 0 0" (a half turn about x) on each camera. -->
<mujoco>
  <body name="stereo_rig" pos="0 0 0.06">
    <inertial pos="0 0 -0.03" mass="0.35" diaginertia="0.0004 0.00008 0.0004"/>
    <site name="eye_in_hand_E" size="0.004" rgba="0 1 0 0" group="4"/>
    <geom class="visual" type="box" size="0.07 0.02 0.012" pos="0 0 -0.03" material="rig_grey"/>
    <geom class="visual" type="cylinder" size="0.015 0.02" pos="0 0 -0.05" material="rig_grey"/>
    <geom class="visual" type="cylinder" size="0.012 0.01" pos="-0.05 0 -0.012" material="lens"/>
    <geom class="visual" type="cylinder" size="0.012 0.01" pos="0.05 0 -0.012" material="lens"/>
    <geom class="collision" type="box" size="0.07 0.02 0.03" pos="0 0 -0.03"/>
    <camera name="eye_in_hand_left" pos="-0.05 0 0" quat="0 1 0 0" fovy="45"/>
    <camera name="eye_in_hand_right" pos="0.05 0 0" quat="0 1 0 0" fovy="45"/>
  </body>
</mujoco>
