<!-- Flange tool of pa10_gripper.xml. -->
<mujoco>
  <include file="gripper.xml"/>
</mujoco>
