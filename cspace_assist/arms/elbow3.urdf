<?xml version="1.0"?>
<!-- A simple spatial arm of three joints: a base turning about z (continuous), a shoulder
     and an elbow pitching about y (limited to +-2.6 rad), an upper arm of 0.4 m and a forearm
     of 0.3 m, the shoulder 0.3 m above the base. Collision geometry: capsules along the
     links and the column, which stops 6 cm below the shoulder. -->
<robot name="elbow3">
  <link name="base_link">
    <collision><origin xyz="0 0 0.12"/><geometry><capsule radius="0.05" length="0.14"/></geometry></collision>
  </link>
  <link name="turret"/>
  <link name="upper_arm">
    <collision><origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.03" length="0.4"/></geometry></collision>
  </link>
  <link name="forearm">
    <collision><origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.025" length="0.3"/></geometry></collision>
  </link>
  <link name="tool"/>
  <joint name="base" type="continuous">
    <parent link="base_link"/><child link="turret"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/><child link="upper_arm"/>
    <axis xyz="0 1 0"/><limit lower="-2.6" upper="2.6" effort="10" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-2.6" upper="2.6" effort="10" velocity="1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="forearm"/><child link="tool"/><origin xyz="0.3 0 0"/>
  </joint>
</robot>
