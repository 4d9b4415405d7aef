<!-- The cluttered scene's textures (models/textures/, licences in its LICENSES.md), all
     grey so that the target's coloured dots keep the only saturated hues in view. Paths
     are relative to the main model file (scenes/clutter/). -->
<mujoco>
  <asset>
    <texture name="poster_astronaut" type="2d" file="../../textures/poster_astronaut.png"/>
    <material name="poster_astronaut" texture="poster_astronaut" specular="0" shininess="0"/>
    <texture name="floor_gravel" type="2d" file="../../textures/floor_gravel.png"/>
    <material name="floor_gravel" texture="floor_gravel" texrepeat="8 8" specular="0" shininess="0"/>
    <texture name="object_brick" type="2d" file="../../textures/object_brick.png"/>
    <material name="object_brick" texture="object_brick" specular="0" shininess="0"/>
    <texture name="object_chelsea" type="2d" file="../../textures/object_chelsea.png"/>
    <material name="object_chelsea" texture="object_chelsea" specular="0" shininess="0"/>
    <texture name="poster_coffee" type="2d" file="../../textures/poster_coffee.png"/>
    <material name="poster_coffee" texture="poster_coffee" specular="0" shininess="0"/>
  </asset>
</mujoco>
