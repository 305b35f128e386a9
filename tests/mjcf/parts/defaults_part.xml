<mujoco>
  <default>
    <default class="link"><geom type="capsule" size="0.03" density="800"/><joint axis="0 1 0"/></default>
  </default>
</mujoco>
