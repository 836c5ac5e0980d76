<?xml version="1.0"?>
<!--
  The NOMINAL model of Yang & Sun (2022), Section 4: what the controller believes.
  It reproduces the printed nominal parameters theta_10..theta_50 = 0.9962, 0.1225, 0.245, 1.225, 0.35
  of eq. (33) exactly:
    l1 = 0.7 m, m1 = 1 kg, lc1 = 0.245 m, I1 = 0.127675 kg m^2,
    m2 = 1.4 kg, lc2 = 0.25 m, I2 = 0.035 kg m^2, no friction.
  These are not the true geometry with scaled masses (theta_3/theta_5 = l1 = 0.7, not 0.8): the model
  serves for dynamics only; the controller never uses its kinematics.
-->
<robot name="two_link_nominal">
  <link name="base_link"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.245 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.127675" iyz="0" izz="0.127675"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.035" iyz="0" izz="0.035"/>
    </inertial>
  </link>
  <link name="tool"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="500" velocity="20"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.7 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="500" velocity="20"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0.8 0 0" rpy="0 0 0"/>
  </joint>
</robot>
