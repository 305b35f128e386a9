<!-- angle="radian", an extrinsic-and-intrinsic eulerseq, hinge ranges in radians, gravity from option. -->
<mujoco model="radian">
  <compiler angle="radian" eulerseq="ZyX"/>
  <option gravity="0.5 -1 -9"/>
  <worldbody>
    <body name="a" euler="0.4 -0.7 1.1">
      <joint name="h" type="hinge" axis="1 0 0" range="-1 1.2"/>
      <geom type="box" size="0.1 0.2 0.05" pos="0.2 0 0" euler="0.2 0.3 -0.5"/>
      <body name="b" pos="0.4 0 0" euler="1.2 0.3 -0.6">
        <joint name="s" type="slide" axis="0 1 1"/>
        <geom type="capsule" fromto="0 0 0 0.3 0.1 0" size="0.03"/>
        <body name="c" pos="0.3 0.1 0" axisangle="0 0 1 0.8">
          <joint name="h2" axis="0 1 0"/>
          <geom type="cylinder" size="0.03 0.1" euler="0.5 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
