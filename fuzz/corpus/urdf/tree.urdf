<?xml version="1.0"?>
<!-- A small tree for the URDF parser tests (hand-written, no real robot).
     Joints are declared out of name order; the expected q order is
     a_slide, b_aux, c_spin, d_elbow, z_side (depth-first, children by joint name). -->
<robot name="tree">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="3.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <collision>
      <geometry><box size="0.3 0.3 0.1"/></geometry>
    </collision>
  </link>
  <joint name="z_side" type="revolute">
    <origin xyz="0 0.2 0" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="side"/>
    <limit lower="-1" upper="1" effort="5" velocity="2"/>
  </joint>
  <link name="side">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="a_slide" type="prismatic">
    <origin xyz="0 0 0.1"/>
    <parent link="base"/>
    <child link="carriage"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.5" effort="100" velocity="0.3"/>
    <dynamics damping="4.5" friction="1.25"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0.01 0.02 0.03" rpy="0.3 -0.2 0.5"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.04"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="b_fixed" type="fixed">
    <origin xyz="0.2 0 0.05" rpy="0.1 0.2 1.5707963267948966"/>
    <parent link="carriage"/>
    <child link="bracket"/>
  </joint>
  <link name="bracket">
    <inertial>
      <origin xyz="0.05 -0.01 0.02" rpy="-0.4 0.25 0.1"/>
      <mass value="0.5"/>
      <inertia ixx="0.004" ixy="-0.0003" ixz="0.0002" iyy="0.005" iyz="0.0001" izz="0.006"/>
    </inertial>
    <collision>
      <origin xyz="0.1 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="b_aux" type="revolute">
    <origin xyz="0 -0.1 0"/>
    <parent link="carriage"/>
    <child link="aux"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" velocity="1"/>
    <mimic joint="d_elbow" multiplier="2" offset="0"/>
  </joint>
  <link name="aux">
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="c_spin" type="continuous">
    <origin xyz="0.1 0 0"/>
    <parent link="bracket"/>
    <child link="arm"/>
    <axis xyz="1 1 0"/>
  </joint>
  <link name="arm">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0.5235987755982988"/>
      <mass value="1.5"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/>
    </inertial>
    <collision>
      <geometry><capsule radius="0.02" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="d_elbow" type="revolute">
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <parent link="arm"/>
    <child link="forearm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2.5" effort="20" velocity="3"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0.1 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <collision>
      <geometry><mesh filename="package://tree/forearm.stl" scale="0.001 0.001 0.001"/></geometry>
    </collision>
  </link>
  <joint name="e_tool" type="fixed">
    <origin xyz="0.2 0 0" rpy="3.141592653589793 0 0"/>
    <parent link="forearm"/>
    <child link="tool"/>
  </joint>
  <link name="tool"/>
</robot>
