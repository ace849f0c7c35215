<?xml version="1.0"?>
<robot name="every" version="1.0">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <link name="base">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.1 0.2 0.3"/></geometry><material name="grey"/></visual>
    <collision><geometry><cylinder radius="0.05" length="0.5"/></geometry></collision>
  </link>
  <link name="arm">
    <inertial><origin xyz="0 0 0.25" rpy="0.1 0.2 0.3"/><mass value="2"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.25"/><geometry><capsule radius="0.04" length="0.4"/></geometry></collision>
    <collision><geometry><sphere radius="0.06"/></geometry></collision>
    <visual><geometry><mesh filename="package://every/arm.stl" scale="1 1 1"/></geometry><material name="m"><texture filename="t.png"/></material></visual>
  </link>
  <link name="slider">
    <inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
    <dynamics damping="0.1" friction="0.05"/>
    <calibration rising="0.1"/>
    <safety_controller k_velocity="10" soft_lower_limit="-1.9" soft_upper_limit="1.9" k_position="15"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="arm"/><child link="slider"/>
    <origin xyz="0 0 0.5"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.3" effort="100" velocity="0.5"/>
    <mimic joint="shoulder" multiplier="0.5" offset="0"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="slider"/><child link="tool"/>
    <origin xyz="0 0 0.05" rpy="0 0 1.5707963267948966"/>
  </joint>
  <transmission name="t"><type>transmission_interface/SimpleTransmission</type></transmission>
  <gazebo reference="arm"/>
</robot>
