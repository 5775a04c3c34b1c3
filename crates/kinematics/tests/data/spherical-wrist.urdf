<?xml version="1.0"?>
<!-- A six-joint arm with a spherical wrist (axes 4, 5 and 6 meet in one point) and parallel axes 2 and 3, the
     geometry of most industrial arms, for the tests of the closed-form inverse kinematics. Its link frames are
     not DH frames: joint 4's frame is pitched by a quarter turn and joint 6's rolled by 0.4 rad, so its axis is
     not along any base axis at q = 0. No collision shapes. -->
<robot name="spherical_wrist">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>
  <link name="link5"/>
  <link name="link6"/>
  <link name="tool"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0.33" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="1" velocity="1"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.9" upper="1.9" effort="1" velocity="1"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.56" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.2 0 0.11" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="1" velocity="1"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.42" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.1" upper="2.1" effort="1" velocity="1"/>
  </joint>
  <joint name="joint6" type="continuous">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0" rpy="0.4 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link6"/><child link="tool"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
  </joint>
</robot>
