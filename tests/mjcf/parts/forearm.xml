<mujoco>
  <body name="fore" pos="0 0 0.3">
    <joint name="j2"/>
    <geom fromto="0 0 0 0.2 0 0.2"/>
  </body>
</mujoco>
