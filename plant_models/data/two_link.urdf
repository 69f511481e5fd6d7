<?xml version="1.0"?>
<!-- The planar two-link arm of Chen et al., Symmetry 2024, 16, 423, Section 4 (Table 1: m1 = 4 kg, m2 = 2 kg,
     l1 = 0.5 m, l2 = 0.25 m, lc1 = 0.25 m, lc2 = 0.15 m, I1 = 1 kg m^2, I2 = 0.8 kg m^2, g = 9.8 m/s^2; the
     figures of plant_models.two_link.TwoLinkParams), as a robot description for the rigid-body engine.
     The arm moves in the base's x-z plane, angles from the horizontal x axis: both joints turn about -y, so
     that a positive angle lifts the link toward +z, against gravity along -z.  I1 and I2 are the links'
     inertias about their centres of mass around the joint axis (iyy); ixx and izz only make the tensors
     physical (they do not enter the planar motion).  Effort limits: the paper's 300 and 200 N m. -->
<robot name="two_link">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit effort="300" lower="-3.14159" upper="3.14159" velocity="10"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="1.0" iyz="0" izz="1.0"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit effort="200" lower="-3.14159" upper="3.14159" velocity="10"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.8" iyz="0" izz="0.8"/>
    </inertial>
  </link>
  <joint name="tool" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
