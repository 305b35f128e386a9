<!-- Body, joint and geom frames in every MJCF form (angle="degree", MuJoCo's default; eulerseq xyz). -->
<mujoco model="frames">
  <worldbody>
    <body name="base" pos="0.1 -0.2 0.3" euler="10 -20 35">
      <joint name="j_euler" type="hinge" axis="0.3 1 -0.2" pos="0.05 0 0.02" range="-60 45"/>
      <geom type="capsule" size="0.05 0.2" pos="0 0 0.1" euler="30 0 10"/>
      <geom type="box" size="0.1 0.05 0.02" pos="0.1 0.05 0" quat="0.9 0.1 -0.3 0.2"/>
      <body name="quat" pos="0 0.3 0" quat="0.7 0.2 -0.4 0.5">
        <joint name="j_quat" type="slide" axis="1 0.2 0" range="-0.1 0.2"/>
        <geom type="cylinder" fromto="0 0 0 0.2 0.1 -0.3" size="0.04"/>
        <geom type="ellipsoid" size="0.05 0.08 0.12" axisangle="1 1 0 40" pos="0.02 0 0"/>
        <body name="axisangle" pos="0.2 0 -0.1" axisangle="0.2 -1 0.4 75">
          <joint name="j_axisangle" axis="0 1 0"/>
          <geom type="box" fromto="0 0 0 0.1 -0.2 0.15" size="0.03 0.05 1"/>
          <geom type="sphere" size="0.07" pos="0.1 0 0" mass="0.3"/>
          <body name="xyaxes" pos="0.1 0.1 0" xyaxes="0 1 0.2 -1 0.1 0.3">
            <joint name="j_xyaxes" axis="1 0 0" pos="0 0.02 -0.01"/>
            <inertial pos="0.02 0.03 -0.01" mass="0.8" fullinertia="0.02 0.03 0.025 0.004 -0.002 0.003"/>
            <body name="zaxis" pos="0 0 0.15" zaxis="0.3 -0.5 0.8">
              <joint name="j_zaxis" axis="0 0 1"/>
              <inertial pos="0.01 0 0.05" quat="0.8 0.3 0.1 -0.4" mass="0.5" diaginertia="0.01 0.02 0.015"/>
              <geom type="ellipsoid" fromto="0 0 0 0.05 0.1 -0.12" size="0.02 0.03 1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
