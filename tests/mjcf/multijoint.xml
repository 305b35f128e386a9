<!-- A free body (<freejoint>), a ball joint, several joints in one body (anchors at pos), unnamed joints. -->
<mujoco model="multijoint">
  <worldbody>
    <geom type="plane" size="5 5 0.1"/>
    <body name="floor_marker" pos="1 0 0"><geom type="box" size="0.1 0.1 0.1"/></body>
    <body name="trunk" pos="0.3 0.1 1.0" euler="5 10 -20">
      <freejoint name="root"/>
      <geom type="box" size="0.2 0.1 0.05"/>
      <geom type="sphere" size="0.05" pos="0.2 0 0"/>
      <body name="shoulder" pos="0.2 0 0" euler="0 30 0">
        <joint name="ball" type="ball" pos="0.02 0 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03"/>
        <body name="elbow" pos="0 0 -0.3">
          <joint name="e1" axis="1 0 0" pos="0 0.01 0.02"/>
          <joint axis="0 1 0" pos="0.03 0 -0.05"/>
          <joint name="e3" type="slide" axis="0 0 1" pos="0 0 -0.1"/>
          <geom type="capsule" fromto="0 0 0 0.1 0 -0.25" size="0.025"/>
          <body name="hand" pos="0.1 0 -0.25"><geom type="box" size="0.02 0.03 0.04"/></body>
        </body>
      </body>
      <body name="tail" pos="-0.2 0 0" euler="0 0 180">
        <joint type="hinge" axis="0 0 1"/>
        <geom type="cylinder" size="0.02 0.1" pos="0.1 0 0" euler="0 90 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
