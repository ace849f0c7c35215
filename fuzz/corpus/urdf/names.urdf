<?xml version="1.0" encoding="utf-8"?>
<!-- Untrusted names: quotes, spaces, ::, Rust keywords, non-ASCII. They must be kept verbatim. -->
<robot name="names &quot;r&quot;">
  <link name="base &quot;0&quot;"/>
  <link name="it's a link">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="crate::self::fn">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="Ünïcödé_リンク">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="fn" type="continuous">
    <parent link="base &quot;0&quot;"/>
    <child link="it's a link"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name='j "two" &lt;&amp;&gt;' type="continuous">
    <parent link="it's a link"/>
    <child link="crate::self::fn"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="関節 三" type="continuous">
    <parent link="crate::self::fn"/>
    <child link="Ünïcödé_リンク"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
