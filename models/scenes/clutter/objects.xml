<!-- What clutters the view around the poster (its centre at (0.59, -0.04) on the floor):
     textured boxes of several heights (scene depths from 0.1 to 0.28 m above the floor),
     a second, different poster (coffee) as a distractor for matching, and a tall
     cylinder. Fixed, visual only: nothing collides with the camera's path. -->
<mujoco>
  <body name="clutter" pos="0.59 -0.04 0">
    <geom name="box_brick_high" class="visual" type="box" size="0.06 0.05 0.14" pos="0.27 0.18 0.14" material="object_brick"/>
    <geom name="box_chelsea" class="visual" type="box" size="0.07 0.05 0.05" pos="-0.28 0.15 0.05" material="object_chelsea"/>
    <geom name="box_brick_low" class="visual" type="box" size="0.05 0.08 0.03" pos="-0.25 -0.22 0.03" material="object_brick"/>
    <geom name="distractor_poster" class="visual" type="box" size="0.12 0.08 0.0001" pos="0.26 -0.24 0.0001" euler="0 0 0.4" material="poster_coffee"/>
    <geom name="cylinder" class="visual" type="cylinder" size="0.035 0.1" pos="0.02 0.3 0.1" material="object_chelsea"/>
  </body>
</mujoco>
