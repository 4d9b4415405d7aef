<!-- Position servos of stereo_head.xml (ctrlrange = joint ranges). -->
<mujoco>
  <actuator>
    <position name="head_pan" joint="head_pan" class="head" ctrlrange="-2.6 2.6"/>
    <position name="head_tilt" joint="head_tilt" class="head" ctrlrange="-1.0 1.2"/>
    <position name="head_verge_left" joint="head_verge_left" class="head" ctrlrange="-0.2 0.6"/>
    <position name="head_verge_right" joint="head_verge_right" class="head"
              ctrlrange="-0.2 0.6"/>
  </actuator>
</mujoco>
