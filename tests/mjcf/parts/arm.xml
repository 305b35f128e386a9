<mujoco>
  <body name="upper" pos="0 0 0.05" childclass="link">
    <joint name="j1"/>
    <geom fromto="0 0 0 0 0 0.3"/>
    <include file="forearm.xml"/>
  </body>
</mujoco>
