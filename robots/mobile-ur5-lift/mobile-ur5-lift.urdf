<?xml version="1.0"?>
<!-- robots/mobile-ur5-planar with a torso lift, as vendors build it (TIAGo, Fetch, PR2): the UR5's base
     rides a carriage up a mast at the back of the 0.60 m x 0.50 m base box. The prismatic
     `torso_lift_joint` (0 to 0.40 m, vertical) lifts the arm base from 0.50 m to 0.90 m above the
     floor (the shoulder clear of the base box at the bottom), 0.15 m ahead of the base centre. The mast (0.10 m x 0.20 m, 0.45 m to 1.00 m above the
     floor, its front face 0.20 m behind the arm's axis) stands still on the base: a body the arm
     can hit, which the table does not sweep. -->
<robot name="mobile_ur5">
  <link name="mobile_base">
    <collision>
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <geometry><box size="0.6 0.5 0.45"/></geometry>
    </collision>
  </link>
  <joint name="mast_joint" type="fixed">
    <parent link="mobile_base"/>
    <child link="mast"/>
    <origin xyz="-0.10 0 0.45" rpy="0 0 0"/>
  </joint>
  <link name="mast">
    <collision>
      <origin xyz="0 0 0.275" rpy="0 0 0"/>
      <geometry><box size="0.1 0.2 0.55"/></geometry>
    </collision>
  </link>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="mobile_base"/>
    <child link="torso_lift_link"/>
    <origin xyz="0.15 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.4" effort="1000" velocity="0.1"/>
  </joint>
  <link name="torso_lift_link"/>
  <joint name="arm_mount_joint" type="fixed">
    <parent link="torso_lift_link"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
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
