<?xml version="1.0"?>
<!-- The article's 4-DOF double spherical pendulum (Fig. 6, Sections 7.3-7.4), Table I
     parameters: l1 = l2 = 1.2 m, m1 = m2 = 0.25 kg at the link ends.
     Each spherical joint is two revolute joints: an azimuth phi about the z axis of the
     parent frame (vertical for the first), then a polar angle theta about the new x axis.
     q = (phi1, theta1, phi2, theta2); q = 0 hangs straight down along -z.
     Regularized: solid-sphere bobs of radius 0.05 m, I = 2/5 m r^2 = 2.5e-4 kg m^2, so that M(q) stays positive definite where a polar angle is 0. -->
<robot name="spherical_4dof_regularized">
  <link name="base"/>
  <joint name="phi1" type="continuous">
    <parent link="base"/>
    <child link="gimbal1"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="gimbal1"/>
  <joint name="theta1" type="continuous">
    <parent link="gimbal1"/>
    <child link="link1"/>
    <axis xyz="1 0 0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 -1.2" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.00025" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.00025"/>
    </inertial>
  </link>
  <joint name="phi2" type="continuous">
    <parent link="link1"/>
    <child link="gimbal2"/>
    <origin xyz="0 0 -1.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="gimbal2"/>
  <joint name="theta2" type="continuous">
    <parent link="gimbal2"/>
    <child link="link2"/>
    <axis xyz="1 0 0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 -1.2" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.00025" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.00025"/>
    </inertial>
  </link>
</robot>
