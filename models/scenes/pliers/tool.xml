<!-- Flange tool of the pliers scene: the eye-in-hand stereo rig. -->
<mujoco>
  <include file="../../rigs/eye_in_hand.xml"/>
</mujoco>
