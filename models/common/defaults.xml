<!-- Default classes shared by every servobench model (one top-level <default>, included once). -->
<mujoco>
  <default>
    <!-- visual geoms: rendered (group 2), never collide -->
    <default class="visual">
      <geom group="2" contype="0" conaffinity="0"/>
    </default>
    <!-- robot collision geoms: hidden (group 3); contype 2 / conaffinity 1 means robot links
         collide with the environment but never with each other -->
    <default class="collision">
      <geom group="3" contype="2" conaffinity="1" rgba="0.5 0.5 0.5 1"/>
    </default>
    <!-- environment geoms (floor, table, board, pegs): rendered and colliding with everything -->
    <default class="env">
      <geom group="0" contype="1" conaffinity="3"/>
    </default>
    <!-- PA-10 joints: reflected rotor inertia (armature) of harmonic-drive joints keeps the
         stiff velocity servos well conditioned at 2 ms -->
    <default class="pa10">
      <joint damping="0.5" armature="0.1"/>
      <velocity ctrllimited="true" forcelimited="true"/>
      <default class="pa10_shoulder">
        <joint armature="0.3"/>
        <velocity kv="400" forcerange="-250 250"/>
      </default>
      <default class="pa10_elbow">
        <joint armature="0.15"/>
        <velocity kv="200" forcerange="-120 120"/>
      </default>
      <default class="pa10_wrist">
        <joint armature="0.05"/>
        <velocity kv="50" forcerange="-30 30"/>
      </default>
    </default>
    <!-- stereo head: position-servoed pan, tilt and vergence; damping is integrated
         implicitly and doubles as the servo's derivative term -->
    <default class="head">
      <joint damping="20" armature="0.02"/>
      <position kp="400" ctrllimited="true" forcelimited="true" forcerange="-40 40"/>
    </default>
  </default>
</mujoco>
