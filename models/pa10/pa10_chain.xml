<!-- PA-10-style 7-DOF arm: the kinematic chain, base fixed at the including body's origin.
     Zero configuration points the arm straight up (+z). Joint axes alternate roll/pitch
     (z y z y z y z). Standard-DH lengths: 0.317 base to shoulder (S2), 0.450 upper arm
     (S2 to E1), 0.480 forearm (E1 to W1), 0.070 wrist (W1) to flange.
     The flange body ends in <include file="tool.xml"/>: MuJoCo 2.2.2 resolves every
     include against the folder of the top-level model file, so each top-level model sits
     in its own folder beside the tool.xml that says what is mounted on the flange.
     Numbers and their sources: README.md in this folder. -->
<mujoco>
  <body name="pa10_base" childclass="pa10">
    <geom class="visual" type="cylinder" size="0.11 0.05" pos="0 0 0.05" material="pa10_dark"/>
    <geom class="collision" type="cylinder" size="0.11 0.05" pos="0 0 0.05"/>

    <body name="link1" pos="0 0 0.1">
      <inertial pos="0 0 0.11" mass="9.78" diaginertia="0.07506 0.07506 0.0313"/>
      <joint name="S1" class="pa10_shoulder" axis="0 0 1" range="-3.0892 3.0892"/>
      <geom class="visual" type="cylinder" size="0.08 0.1" pos="0 0 0.1" material="pa10_white"/>
      <geom class="collision" type="cylinder" size="0.08 0.1" pos="0 0 0.1"/>

      <!-- shoulder pitch axis at 0.317 m above the base plate's underside -->
      <body name="link2" pos="0 0 0.217">
        <inertial pos="0 0 0.1" mass="8.41" diaginertia="0.03834 0.03834 0.0206"/>
        <joint name="S2" class="pa10_shoulder" axis="0 1 0" range="-1.6406 1.6406"/>
        <geom class="visual" type="cylinder" size="0.075 0.075" quat="0.7071068 0.7071068 0 0"
              material="pa10_blue"/>
        <geom class="visual" type="capsule" size="0.06" fromto="0 0 0.08 0 0 0.2"
              material="pa10_white"/>
        <geom class="collision" type="capsule" size="0.075" fromto="0 -0.06 0 0 0.06 0"/>
        <geom class="collision" type="capsule" size="0.06" fromto="0 0 0.08 0 0 0.2"/>

        <body name="link3" pos="0 0 0.2">
          <inertial pos="0 0 0.125" mass="3.52" diaginertia="0.0215 0.0215 0.006336"/>
          <joint name="S3" class="pa10_shoulder" axis="0 0 1" range="-3.0369 3.0369"/>
          <geom class="visual" type="capsule" size="0.055" fromto="0 0 0.0 0 0 0.19"
                material="pa10_white"/>
          <geom class="collision" type="capsule" size="0.055" fromto="0 0 0.0 0 0 0.19"/>

          <!-- elbow pitch axis 0.450 m from the shoulder pitch axis -->
          <body name="link4" pos="0 0 0.25">
            <inertial pos="0 0 0.1" mass="4.31" diaginertia="0.01763 0.01763 0.006519"/>
            <joint name="E1" class="pa10_elbow" axis="0 1 0" range="-2.3911 2.3911"/>
            <geom class="visual" type="cylinder" size="0.06 0.06" quat="0.7071068 0.7071068 0 0"
                  material="pa10_blue"/>
            <geom class="visual" type="capsule" size="0.05" fromto="0 0 0.07 0 0 0.2"
                  material="pa10_white"/>
            <geom class="collision" type="capsule" size="0.06" fromto="0 -0.05 0 0 0.05 0"/>
            <geom class="collision" type="capsule" size="0.05" fromto="0 0 0.07 0 0 0.2"/>

            <body name="link5" pos="0 0 0.2">
              <inertial pos="0 0 0.14" mass="3.45" diaginertia="0.0247 0.0247 0.004313"/>
              <joint name="E2" class="pa10_elbow" axis="0 0 1" range="-4.4506 4.4506"/>
              <geom class="visual" type="capsule" size="0.045" fromto="0 0 0 0 0 0.22"
                    material="pa10_white"/>
              <geom class="collision" type="capsule" size="0.045" fromto="0 0 0 0 0 0.22"/>

              <!-- wrist pitch axis 0.480 m from the elbow pitch axis -->
              <body name="link6" pos="0 0 0.28">
                <inertial pos="0 0 0" mass="1.46" diaginertia="0.0008486 0.0008486 0.001478"/>
                <joint name="W1" class="pa10_wrist" axis="0 1 0" range="-2.8798 2.8798"/>
                <geom class="visual" type="cylinder" size="0.045 0.045"
                      quat="0.7071068 0.7071068 0 0" material="pa10_blue"/>
                <geom class="collision" type="capsule" size="0.045" fromto="0 -0.035 0 0 0.035 0"/>

                <body name="link7" pos="0 0 0.03">
                  <inertial pos="0 0 0.02" mass="0.24" diaginertia="0.000128 0.000128 0.000192"/>
                  <joint name="W2" class="pa10_wrist" axis="0 0 1" range="-4.4506 4.4506"/>
                  <geom class="visual" type="cylinder" size="0.04 0.02" pos="0 0 0.02"
                        material="pa10_dark"/>
                  <geom class="collision" type="cylinder" size="0.04 0.02" pos="0 0 0.02"/>

                  <!-- flange: 0.070 m beyond the wrist pitch axis; z is the tool direction -->
                  <body name="flange" pos="0 0 0.04">
                    <site name="flange" size="0.005" rgba="1 0 0 0" group="4"/>
                    <include file="tool.xml"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
</mujoco>
