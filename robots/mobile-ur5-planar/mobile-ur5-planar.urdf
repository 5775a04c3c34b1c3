<?xml version="1.0"?>
<!-- A UR5 on a mobile base, described as vendors describe mobile manipulators: the tree starts at the
     base body (here `mobile_base`, elsewhere `base_footprint`), with no joints for the base's motion. graspmap
     puts a virtual planar base (x, y, yaw) in front of it. Otherwise robots/mobile-ur5/mobile-ur5.urdf: the
     0.60 m x 0.50 m base box carries the arm base 0.45 m above the floor, 0.15 m ahead of the base centre. -->
<robot name="mobile_ur5">
  <link name="mobile_base">
    <collision>
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <geometry><box size="0.6 0.5 0.45"/></geometry>
    </collision>
  </link>
  <joint name="arm_mount_joint" type="fixed">
    <parent link="mobile_base"/>
    <child link="base_link"/>
    <origin xyz="0.15 0 0.45" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.043" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.086"/></geometry>
    </collision>
  </link>
  <link name="shoulder_link">
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.06"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.068 0.089159" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.06" length="0.136"/></geometry>
    </collision>
  </link>
  <link name="upper_arm_link">
    <collision>
      <origin xyz="-0.2125 0 0.136" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.055" length="0.425"/></geometry>
    </collision>
  </link>
  <link name="forearm_link">
    <collision>
      <origin xyz="-0.196125 0 0.016" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.045" length="0.39225"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.076" rpy="0 0 0"/>
      <geometry><capsule radius="0.055" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="wrist_1_link">
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><capsule radius="0.045" length="0.09"/></geometry>
    </collision>
  </link>
  <link name="wrist_2_link">
    <collision>
      <origin xyz="0 0 0.047" rpy="0 0 0"/>
      <geometry><capsule radius="0.045" length="0.07"/></geometry>
    </collision>
  </link>
  <link name="wrist_3_link">
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><capsule radius="0.04" length="0.03"/></geometry>
    </collision>
  </link>
  <link name="flange"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.089159" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.10915" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0.0823" rpy="0 0 0"/>
  </joint>
</robot>
