<!-- The poster: a textured square flat on the floor (its top 0.2 mm up) with the planar
     target's dots on it (0.8 mm above its face), in the dots' body, so that the dots
     scenarios' frames and placement hold unchanged: the target frame T is the body's
     frame turned to look down (z into the floor). The poster's size is set by the
     scenario (poster.side_m); this is its default, a square of side 0.4 m. -->
<mujoco>
  <body name="dots_target" pos="0.59 -0.04 0">
    <geom name="poster" class="visual" type="box" size="0.2 0.2 0.0001" pos="0 0 0.0001" material="poster_astronaut"/>
    <include file="../dots/dots.xml"/>
  </body>
</mujoco>
