<!-- <include> of a part file in a folder, which includes another part (found beside it). -->
<mujoco model="include">
  <include file="parts/defaults_part.xml"/>
  <worldbody>
    <body name="base">
      <joint name="j0" axis="0 0 1"/>
      <geom type="box" size="0.1 0.1 0.05"/>
      <include file="parts/arm.xml"/>
    </body>
  </worldbody>
</mujoco>
