<!-- Flange tool of the marker test scene: the eye-in-hand rig. -->
<mujoco>
  <include file="../../../models/rigs/eye_in_hand.xml"/>
</mujoco>
