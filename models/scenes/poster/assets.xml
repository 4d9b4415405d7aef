<!-- The poster's textures (models/textures/, licences in its LICENSES.md): grey, so that the
     coloured dots printed on it keep the only saturated hues in view. Texture paths are
     relative to the main model file (scenes/poster/). -->
<mujoco>
  <asset>
    <texture name="poster_astronaut" type="2d" file="../../textures/poster_astronaut.png"/>
    <material name="poster_astronaut" texture="poster_astronaut" specular="0" shininess="0"/>
  </asset>
</mujoco>
