<!-- External stereo head on its own pedestal (include it in a worldbody). The pedestal
     stands at x = 1.35 m facing -x (towards the arm's workspace). Head frame: x forward,
     y left, z up. Joints: head_pan (about z), head_tilt (about y; positive looks down),
     head_verge_left / head_verge_right (about each eye's z; positive turns inward).
     Baseline 0.16 m. Zoom changes the cameras' fovy at run time (40° at zoom 1).
     Each camera looks along its eye's +x; xyaxes makes MuJoCo's -z point there with y up. -->
<mujoco>
  <body name="head_base" pos="1.35 0 0" euler="0 0 3.14159265">
    <geom class="visual" type="cylinder" size="0.15 0.02" pos="0 0 0.02" material="pa10_dark"/>
    <geom class="visual" type="cylinder" size="0.03 0.36" pos="0 0 0.4" material="rig_grey"/>
    <geom class="env" type="cylinder" size="0.15 0.02" pos="0 0 0.02" material="pa10_dark"/>
    <body name="head_pan" pos="0 0 0.8" childclass="head">
      <inertial pos="0 0 0" mass="1.0" diaginertia="0.004 0.004 0.004"/>
      <joint name="head_pan" axis="0 0 1" range="-2.6 2.6"/>
      <geom class="visual" type="cylinder" size="0.04 0.03" pos="0 0 -0.03" material="pa10_dark"/>
      <body name="head_tilt" pos="0 0 0.03">
        <inertial pos="0 0 0" mass="1.2" diaginertia="0.006 0.002 0.006"/>
        <joint name="head_tilt" axis="0 1 0" range="-1.0 1.2"/>
        <geom class="visual" type="box" size="0.03 0.12 0.012" material="rig_grey"/>
        <body name="head_left_eye" pos="0 0.08 0.03">
          <inertial pos="0 0 0" mass="0.2" diaginertia="0.0001 0.0001 0.0001"/>
          <joint name="head_verge_left" axis="0 0 -1" range="-0.2 0.6"/>
          <geom class="visual" type="box" size="0.03 0.02 0.018" pos="-0.02 0 0"
                material="pa10_dark"/>
          <geom class="visual" type="cylinder" size="0.012 0.01" pos="0.015 0 0"
                euler="0 1.5707963 0" material="lens"/>
          <camera name="head_left" pos="0.026 0 0" xyaxes="0 -1 0 0 0 1" fovy="40"/>
        </body>
        <body name="head_right_eye" pos="0 -0.08 0.03">
          <inertial pos="0 0 0" mass="0.2" diaginertia="0.0001 0.0001 0.0001"/>
          <joint name="head_verge_right" axis="0 0 1" range="-0.2 0.6"/>
          <geom class="visual" type="box" size="0.03 0.02 0.018" pos="-0.02 0 0"
                material="pa10_dark"/>
          <geom class="visual" type="cylinder" size="0.012 0.01" pos="0.015 0 0"
                euler="0 1.5707963 0" material="lens"/>
          <camera name="head_right" pos="0.026 0 0" xyaxes="0 -1 0 0 0 1" fovy="40"/>
        </body>
      </body>
    </body>
  </body>
</mujoco>
