<!-- Static bodies welded to the world, and bodies without joints welded to a moving body. -->
<mujoco model="welded">
  <worldbody>
    <geom type="box" size="1 1 0.1" pos="0 0 -0.1"/>
    <body name="pedestal" pos="0 0 0.5" euler="0 0 45">
      <geom type="cylinder" size="0.1 0.25"/>
      <body name="mount" pos="0 0 0.3" euler="0 20 0">
        <geom type="box" size="0.05 0.05 0.02"/>
        <body name="link1" pos="0 0 0.05">
          <joint name="j1" axis="0 0 1"/>
          <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
          <body name="plate" pos="0.3 0 0" euler="0 0 30">
            <geom type="box" size="0.05 0.04 0.01"/>
            <body name="bolt" pos="0.05 0 0"><geom type="sphere" size="0.02"/></body>
            <body name="link2" pos="0 0.1 0">
              <joint name="j2" axis="0 1 0"/>
              <inertial pos="0.1 0 0" mass="0.7" diaginertia="0.001 0.002 0.002"/>
              <geom type="box" size="0.05 0.05 0.05"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
