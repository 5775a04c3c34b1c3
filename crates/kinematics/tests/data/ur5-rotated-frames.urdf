<?xml version="1.0"?>
<!-- The UR5 of robots/ur5/ur5.urdf with link frames that are not DH frames, for the tests of the closed-form
     inverse kinematics: every moving link frame is rotated against the DH one (non-zero origin rpy throughout),
     the zeros of shoulder_lift (-pi/2), wrist_1 (-pi/2) and wrist_3 (pi) are shifted and the elbow axis is
     flipped, as in descriptions written by hand. A configuration q of this file is the configuration
     q_dh = phi + s q of robots/ur5 (phi the shifts, s = -1 for the elbow), with the same base_link and flange
     frames; the limits are shifted with the zeros. The tests check that correspondence by forward kinematics. -->
<robot name="ur5">
  <link name="base_link">
    <collision>
      <origin xyz="0.0 0.0 0.043" rpy="0.0 -0.0 0.0" />
      <geometry><cylinder radius="0.075" length="0.086" /></geometry>
    </collision>
  </link>
  <link name="shoulder_link">
    <collision>
      <origin xyz="0.0 0.0 0.06" rpy="0.0 -0.0 -3.141592653589793" />
      <geometry><capsule radius="0.06" length="0.06" /></geometry>
    </collision>
    <collision>
      <origin xyz="-1e-17 0.068 0.089159" rpy="1.5707963267948966 -0.0 -3.141592653589793" />
      <geometry><capsule radius="0.06" length="0.136" /></geometry>
    </collision>
  </link>
  <link name="upper_arm_link">
    <collision>
      <origin xyz="-0.24868635577958956 -0.04251289744380415 0.0" rpy="1.5707963267948966 6e-17 1.1707963267948966" />
      <geometry><capsule radius="0.055" length="0.425" /></geometry>
    </collision>
  </link>
  <link name="forearm_link">
    <collision>
      <origin xyz="0.06530159227310388 0.1397255167879489 -0.12220269076390222" rpy="-0.00823170217726671 0.8193198529916759 -2.018457288281705" />
      <geometry><capsule radius="0.045" length="0.39225" /></geometry>
    </collision>
    <collision>
      <origin xyz="0.02245953570626181 0.04677379443042878 0.05553180539509894" rpy="-0.00769111929119059 -0.7514448179667185 -2.00719172568675" />
      <geometry><capsule radius="0.055" length="0.12" /></geometry>
    </collision>
  </link>
  <link name="wrist_1_link">
    <collision>
      <origin xyz="-0.06 0.0 0.0" rpy="0.0 -1.5707963267948966 -0.0" />
      <geometry><capsule radius="0.045" length="0.09" /></geometry>
    </collision>
  </link>
  <link name="wrist_2_link">
    <collision>
      <origin xyz="-0.00933745854736788 -0.0410517997335499 0.02089405672703841" rpy="0.9949099395671482 -0.6157723357880941 0.13514783566378696" />
      <geometry><capsule radius="0.045" length="0.07" /></geometry>
    </collision>
  </link>
  <link name="wrist_3_link">
    <collision>
      <origin xyz="0.03365883939231586 0.01293423517828869 -0.01731438971246187" rpy="2.9888430573021245 -1.1174690655529236 0.536477273022853" />
      <geometry><capsule radius="0.04" length="0.03" /></geometry>
    </collision>
  </link>
  <link name="flange" />
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link" />
    <child link="shoulder_link" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 3.141592653589793" />
    <axis xyz="0.0 0.0 1.0" />
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15" />
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link" />
    <child link="upper_arm_link" />
    <origin xyz="0.0 0.0 0.089159" rpy="1.5707963267948966 1.1707963267948966 -1.5707963267948966" />
    <axis xyz="-0.3894183423086505 -0.9210609940028851 6e-17" />
    <limit lower="-4.71238898038469" upper="7.853981633974483" effort="150" velocity="3.15" />
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link" />
    <child link="forearm_link" />
    <origin xyz="-0.39145092245122615 0.16550279548117647 -1e-17" rpy="-1.5839438798942291 -1.1291167828870556 -2.7782471078710254" />
    <axis xyz="-0.29552020666133955 -0.6154446635582734 -0.7306816499355124" />
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15" />
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link" />
    <child link="wrist_1_link" />
    <origin xyz="0.12114653793304489 0.259756804342033 -0.26778719432574083" rpy="1.5625646246176297 0.8193198529916759 -2.018457288281705" />
    <axis xyz="-1.0 0.0 6e-17" />
    <limit lower="-4.71238898038469" upper="7.853981633974483" effort="28" velocity="3.2" />
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link" />
    <child link="wrist_2_link" />
    <origin xyz="-0.10915 0.0 1e-17" rpy="0.1881753644942734 -0.9422513154840666 0.34467534399377614" />
    <axis xyz="-0.19866933079506122 -0.8734425475223383 0.44455439844762584" />
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2" />
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link" />
    <child link="wrist_3_link" />
    <origin xyz="-0.01880405215975254 -0.08267133712298932 0.04207707381306779" rpy="-2.758633338619348 -0.5597855952980803 3.1189267500676725" />
    <axis xyz="0.8414709848078965 0.32335587945721733 -0.43285974281154677" />
    <limit lower="-9.42477796076938" upper="3.141592653589793" effort="28" velocity="3.2" />
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link" />
    <child link="flange" />
    <origin xyz="0.06925306204968988 0.02661218887932899 -0.0356243568333903" rpy="2.9888430573021245 -1.1174690655529236 0.536477273022853" />
  </joint>
</robot>
