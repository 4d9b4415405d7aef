<!-- Finger coupling and the finger position servo of gripper.xml. -->
<mujoco>
  <equality>
    <joint name="finger_mirror" joint1="gripper_finger_mirror" joint2="gripper_finger"
           polycoef="0 1 0 0 0"/>
  </equality>
  <actuator>
    <position name="gripper_finger" joint="gripper_finger" kp="300" ctrlrange="-0.03 0.03"
              forcelimited="true" forcerange="-40 40"/>
  </actuator>
</mujoco>
