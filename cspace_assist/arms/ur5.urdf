<?xml version="1.0"?>
<!-- A six-joint arm with the UR5's published dimensions (d1 0.089159, a2 0.425, a3 0.39225,
     d4 0.10915, d5 0.09465, d6 0.0823 m; the joints' frames of the classic ROS description,
     whose base_link is the Denavit-Hartenberg base turned half a turn about z) and capsule
     collision geometry along its links (radii 0.04 to 0.06 m; the base a ball of 0.075 m on the
     floor), not the vendor's meshes. -->
<robot name="ur5">
  <link name="base_link">
    <collision><origin xyz="0 0 0.075"/><geometry><sphere radius="0.075"/></geometry></collision>
  </link>
  <link name="shoulder_link">
    <collision><origin xyz="0 0.068 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.06" length="0.136"/></geometry></collision>
  </link>
  <link name="upper_arm_link">
    <collision><origin xyz="0 0 0.2125"/><geometry><capsule radius="0.054" length="0.425"/></geometry></collision>
  </link>
  <link name="forearm_link">
    <collision><origin xyz="0 0 0.196125"/><geometry><capsule radius="0.045" length="0.39225"/></geometry></collision>
  </link>
  <link name="wrist_1_link">
    <collision><origin xyz="0 0.0465 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.04" length="0.093"/></geometry></collision>
  </link>
  <link name="wrist_2_link">
    <collision><origin xyz="0 0 0.047325"/><geometry><capsule radius="0.04" length="0.09465"/></geometry></collision>
  </link>
  <link name="wrist_3_link">
    <collision><origin xyz="0 0.04115 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.04" length="0.0823"/></geometry></collision>
  </link>
  <link name="ee_link"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.089159"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425"/><axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.15"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0.093 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <joint name="ee_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="ee_link"/>
    <origin xyz="0 0.0823 0" rpy="0 0 1.5707963267948966"/>
  </joint>
</robot>
