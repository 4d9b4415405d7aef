<!-- Pauli et al.'s task: a board with holes of four shapes (circle, square, rectangle and a
     cross as a distractor) on a table, a cylindrical and a cuboid peg beside it, the PA-10
     with the parallel-jaw gripper, and the external stereo head looking at board and pegs.
     Pegs: cylinder d = 30 mm in the 34 mm round hole (a 24-gon); cuboid 20 x 30 mm in the
     24 x 34 mm rectangular hole; 2 mm clearance a side. Neither fits the 26 mm square. -->
<mujoco model="peg_in_hole">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicit"/>
  <size njmax="4000" nconmax="1000"/>
  <include file="../../common/defaults.xml"/>
  <include file="../../common/materials.xml"/>
  <statistic extent="2" center="0.7 0 0.4"/>
  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
  </visual>

  <worldbody>
    <light name="top" pos="0.6 0 3" dir="0 0 -1" directional="true" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" class="env" type="plane" size="3 3 0.1" material="black_floor"/>
    <include file="../../pa10/pa10_chain.xml"/>
    <include file="../../rigs/stereo_head.xml"/>

    <geom name="table" class="env" type="box" size="0.25 0.4 0.1" pos="0.62 0 0.1"
          material="table"/>
    <include file="board.xml"/>

    <body name="peg_cylinder" pos="0.45 -0.1 0.23">
      <freejoint name="peg_cylinder"/>
      <geom name="peg_cylinder" class="env" type="cylinder" size="0.015 0.03" mass="0.08"
            material="peg_cylinder" friction="1 0.01 0.001"/>
      <site name="peg_cylinder_bottom" pos="0 0 -0.03" size="0.003" group="4"/>
    </body>
    <body name="peg_cuboid" pos="0.45 0.1 0.23">
      <freejoint name="peg_cuboid"/>
      <geom name="peg_cuboid" class="env" type="box" size="0.01 0.015 0.03" mass="0.1"
            material="peg_cuboid" friction="1 0.01 0.001"/>
      <site name="peg_cuboid_bottom" pos="0 0 -0.03" size="0.003" group="4"/>
    </body>
  </worldbody>

  <include file="../../pa10/pa10_actuators.xml"/>
  <include file="../../pa10/gripper/gripper_actuators.xml"/>
  <include file="../../rigs/stereo_head_actuators.xml"/>

  <!-- Grasps: off until an episode closes the fingers on a peg; the harness then sets the
       weld's relative pose to the one the peg has in the hand at that moment. A weld rather
       than friction alone so that the peg does not slip in the fingers under insertion
       contact; the fingers still squeeze it. Stiff (solref 4 ms, twice the time step): a peg
       held level stays within 0.001 degrees of its grasp (0.002 at MuJoCo's default
       20 ms; either is far below what the cameras can see). -->
  <equality>
    <weld name="grasp_peg_cylinder" body1="gripper_palm" body2="peg_cylinder" active="false"
          solref="0.004 1"/>
    <weld name="grasp_peg_cuboid" body1="gripper_palm" body2="peg_cuboid" active="false"
          solref="0.004 1"/>
  </equality>

  <keyframe>
    <!-- qpos: arm (7), fingers (2), head pan tilt verge_l verge_r (4), pegs (7 + 7).
         Head tilted 0.684 rad and verged 0.085 rad a side to fixate the board centre. -->
    <key name="home"
         qpos="0 0.3 0 1.6 0 1.2415927 0  0 0  0 0.684 0.085 0.085
               0.45 -0.1 0.23 1 0 0 0  0.45 0.1 0.23 1 0 0 0"
         ctrl="0 0 0 0 0 0 0  0  0 0.684 0.085 0.085"/>
  </keyframe>
</mujoco>
