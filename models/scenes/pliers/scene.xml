<!-- Cervera et al.'s task: orange pliers on a black floor, seen by the eye-in-hand stereo
     rig on the PA-10. The pliers' two handles are separate elongated orange boxes (the
     pivot and jaws are steel-grey), so colour segmentation yields two oriented blobs. -->
<mujoco model="pliers">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicit"/>
  <include file="../../common/defaults.xml"/>
  <include file="../../common/materials.xml"/>
  <!-- extent sets the depth buffer's near/far planes (znear, zfar are fractions of it) -->
  <statistic extent="2" center="0.5 0 0.3"/>
  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
  </visual>

  <worldbody>
    <light name="top" pos="0.6 0 3" dir="0 0 -1" directional="true" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" class="env" type="plane" size="3 3 0.1" material="black_floor"/>

    <!-- pliers lying flat; body origin at the pivot, handles towards +y -->
    <body name="pliers" pos="0.59 -0.04 0">
      <geom name="pliers_pivot" class="env" type="cylinder" size="0.013 0.006" pos="0 0 0.006"
            material="steel"/>
      <geom name="pliers_jaw_a" class="env" type="box" size="0.006 0.025 0.004"
            pos="0.005 -0.03 0.004" euler="0 0 -0.08" material="steel"/>
      <geom name="pliers_jaw_b" class="env" type="box" size="0.006 0.025 0.004"
            pos="-0.005 -0.03 0.004" euler="0 0 0.08" material="steel"/>
      <!-- handles: 0.12 m long, 15° either side of the axis, starting 0.04 m from the pivot,
           which leaves a ~9 mm gap between them at the pivot end -->
      <geom name="pliers_handle_a" class="env" type="box" size="0.06 0.006 0.004"
            pos="0.02588 0.09659 0.004" euler="0 0 1.3089969" material="pliers_orange"/>
      <geom name="pliers_handle_b" class="env" type="box" size="0.06 0.006 0.004"
            pos="-0.02588 0.09659 0.004" euler="0 0 1.8325957" material="pliers_orange"/>
    </body>

    <include file="../../pa10/pa10_chain.xml"/>
  </worldbody>

  <include file="../../pa10/pa10_actuators.xml"/>

  <keyframe>
    <!-- rig 0.46 m above the floor, optical axes straight down over the pliers -->
    <key name="home" qpos="0 0.3 0 1.6 0 1.2415927 0" ctrl="0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
