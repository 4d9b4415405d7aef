<!-- Nothing mounted: the bare arm's flange (see pa10_chain.xml for why this file exists). -->
<mujoco>
  <site name="tcp" size="0.005" rgba="1 0 0 0" group="4"/>
</mujoco>
