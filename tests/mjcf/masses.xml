<!-- inertiafromgeom="true" over an <inertial>, boundmass and boundinertia, settotalmass. -->
<mujoco model="masses">
  <compiler inertiafromgeom="true" boundmass="0.05" boundinertia="0.001" settotalmass="7.5"/>
  <worldbody>
    <body name="a">
      <joint name="a" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="100" diaginertia="1 1 1"/>
      <geom type="box" size="0.1 0.2 0.3" pos="0.1 0 0"/>
      <body name="thin" pos="0.3 0 0">
        <joint name="b" axis="0 1 0"/>
        <geom type="cylinder" size="0.001 0.2" euler="0 90 0" density="10"/>
        <body name="empty" pos="0.2 0 0">
          <joint name="c" axis="1 0 0"/>
          <body name="tip" pos="0.1 0 0"><joint name="d" axis="0 0 1"/><geom type="sphere" size="0.05"/></body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
