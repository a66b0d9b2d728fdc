<?xml version="1.0"?>
<!-- The planar three-link arm of the built-in three-link scenes (links 1.0, 0.7 and 0.5) in
     the z = 0 plane: every joint turns about z. Its links are segments (capsules of
     radius 0), as the planar arm's. -->
<robot name="planar3">
  <link name="base_link"/>
  <link name="link1">
    <collision><origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0" length="1.0"/></geometry></collision>
  </link>
  <link name="link2">
    <collision><origin xyz="0.35 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0" length="0.7"/></geometry></collision>
  </link>
  <link name="link3">
    <collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0" length="0.5"/></geometry></collision>
  </link>
  <link name="tool"/>
  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.7 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="0.5 0 0"/>
  </joint>
</robot>
