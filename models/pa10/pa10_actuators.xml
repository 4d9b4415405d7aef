<!-- Joint velocity servos of the PA-10 arm. ctrlrange = the joint speed limits in rad/s
     (1, 1, 2, 2, 2, 2π, 2π). Gravity is compensated by the harness (qfrc_applied =
     qfrc_bias between mj_step1 and mj_step2), so the servos only track velocity. -->
<mujoco>
  <actuator>
    <velocity name="S1" joint="S1" class="pa10_shoulder" ctrlrange="-1 1"/>
    <velocity name="S2" joint="S2" class="pa10_shoulder" ctrlrange="-1 1"/>
    <velocity name="S3" joint="S3" class="pa10_shoulder" ctrlrange="-2 2"/>
    <velocity name="E1" joint="E1" class="pa10_elbow" ctrlrange="-2 2"/>
    <velocity name="E2" joint="E2" class="pa10_elbow" ctrlrange="-2 2"/>
    <velocity name="W1" joint="W1" class="pa10_wrist" ctrlrange="-6.2832 6.2832"/>
    <velocity name="W2" joint="W2" class="pa10_wrist" ctrlrange="-6.2832 6.2832"/>
  </actuator>
</mujoco>
