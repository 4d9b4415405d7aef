<!-- The planar target of the classic laws (free_camera, dots): up to six coloured discs
     flat on the floor. The scenarios place the ones in use (a regular polygon, a square
     for four) and put the rest out of sight; these positions are only the defaults (a
     square of side 0.1 m). The target frame T of the scenarios is the body's frame
     turned to look down (z into the floor), as the pliers' is. -->
<mujoco>
  <body name="dots_target" pos="0.59 -0.04 0">
    <!-- include paths are relative to the main model file (every scene is in scenes/NAME/) -->
    <include file="../dots/dots.xml"/>
  </body>
</mujoco>
