<?xml version="1.0"?>
<!--
  The two-link arm of Yang & Sun (2022), Section 4: the TRUE plant.
  m1 = 2 kg, m2 = 1.4 kg, l1 = l2 = 0.8 m, lc1 = lc2 = 0.4 m, I1 = 0.5, I2 = 0.1 kg m^2 (about the COM),
  friction F = diag(0.3, 0.3) N m s/rad as joint damping.
  Links lie along x, joints turn about -y, gravity is along -z: q is measured from the horizontal
  and positive q lifts the arm, so G(q) has cos(q1), cos(q1 + q2) as in eq. (33).
  The arm moves in the x-z plane. Inertia tensors are those of slender links (Iyy = Izz = I_i,
  Ixx small), which satisfy the triangle inequality.
-->
<robot name="two_link">
  <link name="base_link"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="0.5"/>
    </inertial>
    <visual>
      <origin xyz="0.4 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.8"/></geometry>
      <material name="link1_blue"><color rgba="0.25 0.45 0.8 1"/></material>
    </visual>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <visual>
      <origin xyz="0.4 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.8"/></geometry>
      <material name="link2_orange"><color rgba="0.9 0.55 0.2 1"/></material>
    </visual>
  </link>
  <link name="tool">
    <visual>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="tool_grey"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="500" velocity="20"/>
    <dynamics damping="0.3" friction="0"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.8 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="500" velocity="20"/>
    <dynamics damping="0.3" friction="0"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0.8 0 0" rpy="0 0 0"/>
  </joint>
</robot>
