<!-- Nested default classes, class= and childclass, armature/damping/frictionloss from defaults. -->
<mujoco model="defaults">
  <default>
    <joint type="hinge" axis="0 1 0" armature="0.01" damping="0.2"/>
    <geom type="capsule" size="0.04 0.1" density="500"/>
    <default class="leg">
      <joint axis="1 0 0" range="-30 30" frictionloss="0.3"/>
      <geom type="box" size="0.05 0.05 0.1"/>
      <default class="foot">
        <geom type="sphere" size="0.06" density="2000"/>
        <joint armature="0.05"/>
      </default>
    </default>
    <default class="slider">
      <joint type="slide" axis="0 0 1" armature="0"/>
    </default>
  </default>
  <worldbody>
    <body name="torso">
      <joint name="root_slide" class="slider"/>
      <geom pos="0 0 0.1"/>
      <body name="thigh" pos="0 0.1 0" childclass="leg">
        <joint name="hip"/>
        <geom pos="0 0 -0.1"/>
        <geom class="main" pos="0.05 0 -0.1"/>
        <body name="shin" pos="0 0 -0.2">
          <joint name="knee" axis="0 1 0"/>
          <geom/>
          <body name="foot" pos="0 0 -0.2" childclass="foot">
            <joint name="ankle"/>
            <geom pos="0.02 0 0"/>
          </body>
        </body>
      </body>
      <body name="arm" pos="0 -0.1 0">
        <joint name="shoulder" class="foot"/>
        <geom class="leg"/>
      </body>
    </body>
  </worldbody>
</mujoco>
