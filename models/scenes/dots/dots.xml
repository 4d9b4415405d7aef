<!-- The six coloured discs of the planar target, in the body that includes them
     (dots/target.xml, poster/target.xml); the scenarios place the ones in use. -->
<mujoco>
  <geom name="dot_0" class="visual" type="cylinder" size="0.008 0.0005" pos="0.05 0.05 0.0005" material="dot_red"/>
  <geom name="dot_1" class="visual" type="cylinder" size="0.008 0.0005" pos="-0.05 0.05 0.0005" material="dot_yellow"/>
  <geom name="dot_2" class="visual" type="cylinder" size="0.008 0.0005" pos="-0.05 -0.05 0.0005" material="dot_green"/>
  <geom name="dot_3" class="visual" type="cylinder" size="0.008 0.0005" pos="0.05 -0.05 0.0005" material="dot_cyan"/>
  <geom name="dot_4" class="visual" type="cylinder" size="0.008 0.0005" pos="0 0 -1" material="dot_blue"/>
  <geom name="dot_5" class="visual" type="cylinder" size="0.008 0.0005" pos="0 0 -1" material="dot_magenta"/>
</mujoco>
