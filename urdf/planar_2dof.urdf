<?xml version="1.0"?>
<!-- The article's planar 2-DOF arm (Fig. 2, Table I): l1 = l2 = 1.2 m, m1 = m2 = 0.25 kg,
     point masses at the link ends.  Both joints turn about the world x axis (horizontal);
     gravity is -z, in the y-z plane of motion.  q = 0 hangs straight down.
     Joint angles are relative: the article's absolute angles are
     theta1 = q1, theta2 = q1 + q2 (docs/robots.md). -->
<robot name="planar_2dof">
  <link name="base"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 -1.2" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 -1.2" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 -1.2" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
