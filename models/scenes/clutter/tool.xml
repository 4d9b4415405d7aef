<!-- The cluttered arm's tool: the dots scene's (the eye-in-hand rig on the flange). -->
<mujoco>
  <include file="../dots/tool.xml"/>
</mujoco>
