<!-- A 5 cm cube resting free on the station floor under the D'Claw: the claw turns it about the vertical to a goal
     orientation (specs/cube_reorient_npg.yaml). Written for dexspec's `object: {type: mjcf}`: the free joint `cube`
     is the task state (its pose: position and orientation quaternion), `top` a site on the cube's upper face. The
     frame's origin is on the floor below the claw's axis. -->
<mujoco model="cube">
  <compiler angle="radian"/>
  <worldbody>
    <body name="cube" pos="0 0 0.025">
      <freejoint name="cube"/>
      <geom name="cube" type="box" size="0.025 0.025 0.025" mass="0.04" condim="3" friction="0.9 0.01 0.0005"
            rgba="0.9 0.5 0.1 1"/>
      <geom name="face_x" type="box" size="0.001 0.015 0.015" pos="0.025 0 0" contype="0" conaffinity="0"
            mass="0.0001" rgba="0.1 0.1 0.9 1"/>
      <site name="top" pos="0 0 0.025" size="0.004" rgba="1 0 0 1"/>
    </body>
  </worldbody>
</mujoco>
