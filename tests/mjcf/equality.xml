<!-- Linear joint couplings as mimic: q1 = c0 + c1 q2 (polycoef); a chain of two; autolimits. -->
<mujoco model="equality">
  <worldbody>
    <body name="a">
      <joint name="lead" axis="0 0 1" range="-90 90"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
      <body name="b" pos="0.3 0 0">
        <joint name="follow" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
        <body name="c" pos="0.3 0 0">
          <joint name="slide" type="slide" axis="1 0 0"/>
          <geom type="box" size="0.05 0.05 0.05"/>
          <body name="d" pos="0.1 0 0">
            <joint name="follow2" axis="0 1 0"/>
            <geom type="sphere" size="0.04" pos="0.05 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="follow" joint2="lead" polycoef="0.1 -0.5 0 0 0"/>
    <joint joint1="follow2" joint2="follow" polycoef="-0.2 2 0 0 0"/>
  </equality>
</mujoco>
