<!-- Flange tool of the peg_in_hole scene: the parallel-jaw gripper. -->
<mujoco>
  <include file="../../pa10/gripper/gripper.xml"/>
</mujoco>
