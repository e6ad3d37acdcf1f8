<!-- The rover on a flat 40 m x 40 m floor: `mujoco-simulate rover_on_floor.xml`. -->
<mujoco model="rover_on_floor">
  <include file="rover.xml"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.55 0.45 0.35" rgb2="0.5 0.4 0.3"/>
    <material name="grid" texture="grid" texrepeat="20 20" reflectance="0"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 10" dir="-0.3 -0.2 -1"/>
    <geom name="floor" type="plane" size="20 20 0.1" material="grid"/>
  </worldbody>
</mujoco>
