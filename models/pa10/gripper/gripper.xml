<!-- Parallel-jaw gripper, mounted on the flange (z = approach direction, fingers open
     along y). One actuated linear finger joint, gripper_finger (±0.03 m about the nominal
     half-opening; positive opens); the opposite finger mirrors it through a joint
     equality (gripper_actuators.xml, which the top-level model includes). -->
<mujoco>
  <body name="gripper_palm">
    <inertial pos="0 0 0.025" mass="0.6" diaginertia="0.0006 0.0004 0.0005"/>
    <geom class="visual" type="cylinder" size="0.04 0.01" pos="0 0 0.01" material="pa10_dark"/>
    <geom class="visual" type="box" size="0.02 0.055 0.015" pos="0 0 0.035" material="rig_grey"/>
    <geom class="collision" type="box" size="0.02 0.055 0.025" pos="0 0 0.025"/>

    <!-- fingers: 0.06 m long, pads 0.01 m thick; inner faces 0.03 m off the axis at q = 0 -->
    <body name="finger_left" pos="0 0.035 0.07">
      <inertial pos="0 0 0" mass="0.05" diaginertia="1.6e-5 1.6e-5 2e-6"/>
      <joint name="gripper_finger" type="slide" axis="0 1 0" range="-0.03 0.03" damping="5"
             armature="0.01"/>
      <geom class="visual" type="box" size="0.01 0.005 0.03" material="steel"/>
      <geom name="finger_left_tip" class="visual" type="box" size="0.0102 0.0052 0.0061"
            pos="0 0 0.0241" material="finger_tip"/>
      <geom class="collision" type="box" size="0.01 0.005 0.03" friction="1.5 0.01 0.001"/>
    </body>
    <body name="finger_right" pos="0 -0.035 0.07">
      <inertial pos="0 0 0" mass="0.05" diaginertia="1.6e-5 1.6e-5 2e-6"/>
      <joint name="gripper_finger_mirror" type="slide" axis="0 -1 0" range="-0.03 0.03"
             damping="5" armature="0.01"/>
      <geom class="visual" type="box" size="0.01 0.005 0.03" material="steel"/>
      <geom name="finger_right_tip" class="visual" type="box" size="0.0102 0.0052 0.0061"
            pos="0 0 0.0241" material="finger_tip"/>
      <geom class="collision" type="box" size="0.01 0.005 0.03" friction="1.5 0.01 0.001"/>
    </body>
    <!-- tool centre point: midway between the finger tips -->
    <site name="tcp" pos="0 0 0.1" size="0.005" rgba="1 0 0 0" group="4"/>
  </body>
</mujoco>
