<?xml version="1.0"?>
<!-- Universal Robots UR5 from UR's published DH parameters (d1 0.089159, a2 -0.425, a3 -0.39225, d4 0.10915, d5 0.09465, d6 0.0823;
     alpha pi/2, 0, 0, pi/2, -pi/2, 0). Link i's frame is DH frame i-1 turned by q_i, so base_link is DH frame 0 and flange is
     DH frame 6: the chain's forward kinematics equals the DH product. Collision shapes are capsules (urdf-rs <capsule>) sized
     from UR's drawings: upper-arm tube offset 0.136 m and forearm tube 0.016 m along the shoulder/elbow axes. -->
<robot name="ur5">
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
