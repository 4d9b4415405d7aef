<!-- The cluttered scene's target: the poster with the dots (as scenes/poster/target.xml),
     smaller (0.25 m), in the dots' body so that the dots scenarios' frames hold. -->
<mujoco>
  <body name="dots_target" pos="0.59 -0.04 0">
    <geom name="poster" class="visual" type="box" size="0.125 0.125 0.0001" pos="0 0 0.0001" material="poster_astronaut"/>
    <include file="../dots/dots.xml"/>
  </body>
</mujoco>
