<?xml version="1.0"?>
<!-- Mitsubishi PA10-7CE reduced to 6 DOF (joint S3 locked), written by hand from
     seed 003 Table 7.2 (modified D-H, Craig convention; row 3 read as q3 + pi/2).
     Joint i origin = Tx(a_{i-1}) Rx(alpha_{i-1}) Tz(d_i) as xyz/rpy; the offset Rz(theta_i)
     goes in a fixed joint to the link frame. Inertial parameters are ASSUMED values
     (the seed omits the dynamic model), the same as forcectl_sim::dh::pa10_rows().
     Joint limits are nominal PA10 ranges; meshes are placeholders and are never opened. -->
<robot name="pa10_6dof">
  <link name="base_link">
    <visual><geometry><mesh filename="package://pa10_description/meshes/base.stl"/></geometry></visual>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.317" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="1.0"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0.01 -0.09" rpy="0 0 0"/>
      <mass value="9.78"/>
      <inertia ixx="0.15" ixy="0.0" ixz="0.0" iyy="0.15" iyz="0.002" izz="0.05"/>
    </inertial>
    <visual><geometry><mesh filename="package://pa10_description/meshes/link1.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://pa10_description/meshes/link1_collision.stl"/></geometry></collision>
  </link>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2_joint_side"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.76" upper="1.76" effort="100" velocity="1.0"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <link name="link2_joint_side"/>
  <joint name="j2_offset" type="fixed">
    <parent link="link2_joint_side"/><child link="link2"/>
    <origin xyz="0 0 0" rpy="0 0 -1.5707963267948966"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.2 0 0.03" rpy="0 0 0"/>
      <mass value="8,41"/>
      <inertia ixx="0.035" ixy="0.002" ixz="0.001" iyy="0.29" iyz="0.0" izz="0.28"/>
    </inertial>
    <visual><geometry><mesh filename="package://pa10_description/meshes/link2.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://pa10_description/meshes/link2_collision.stl"/></geometry></collision>
  </link>
  <joint name="j3" type="revolute">
    <parent link="link2"/><child link="link3_joint_side"/>
    <origin xyz="0.45 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.53" upper="2.53" effort="100" velocity="1.0"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <link name="link3_joint_side"/>
  <joint name="j3_offset" type="fixed">
    <parent link="link3_joint_side"/><child link="link3"/>
    <origin xyz="0 0 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 -0.18 0.02" rpy="0 0 0"/>
      <mass value="3.51"/>
      <inertia ixx="0.08" ixy="0.0" ixz="0.0" iyy="0.012" iyz="0.001" izz="0.08"/>
    </inertial>
    <visual><geometry><mesh filename="package://pa10_description/meshes/link3.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://pa10_description/meshes/link3_collision.stl"/></geometry></collision>
  </link>
  <joint name="j4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0 -0.48 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.71" upper="4.71" effort="100" velocity="1.0"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0.01 -0.12" rpy="0 0 0"/>
      <mass value="4.31"/>
      <inertia ixx="0.05" ixy="0.0" ixz="0.0" iyy="0.05" iyz="0.0" izz="0.01"/>
    </inertial>
    <visual><geometry><mesh filename="package://pa10_description/meshes/link4.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://pa10_description/meshes/link4_collision.stl"/></geometry></collision>
  </link>
  <joint name="j5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7" upper="2.7" effort="100" velocity="1.0"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 -0.03 0" rpy="0 0 0"/>
      <mass value="3.45"/>
      <inertia ixx="0.015" ixy="0.0" ixz="0.0" iyy="0.01" iyz="0.0" izz="0.015"/>
    </inertial>
    <visual><geometry><mesh filename="package://pa10_description/meshes/link5.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://pa10_description/meshes/link5_collision.stl"/></geometry></collision>
  </link>
  <joint name="j6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 -0.07 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28" upper="6.28" effort="100" velocity="1.0"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="1.46"/>
      <inertia ixx="0.003" ixy="0.0" ixz="0.0" iyy="0.003" iyz="0.0" izz="0.002"/>
    </inertial>
    <visual><geometry><mesh filename="package://pa10_description/meshes/link6.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://pa10_description/meshes/link6_collision.stl"/></geometry></collision>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link6"/><child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
