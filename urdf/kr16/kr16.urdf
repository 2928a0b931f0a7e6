<?xml version="1.0"?>
<!--
  KUKA KR 16-2 class 6-axis arm for drake_grind, primitive geometry only.

  Kinematics, joint axes, joint zero and position/velocity limits: ROS-Industrial
  kuka_experimental, kuka_kr16_support/urdf/kr16_2_macro.xacro (numbers only, no meshes):
    A1 at 0.675 m above the floor, A1-A2 offset 0.26 m, A2-A3 0.68 m, A3-A4 offset 0.035 m,
    A3-wrist 0.67 m, wrist centre-flange 0.158 m; axes A1 -z, A2 +y, A3 +y, A4 -x, A5 +y, A6 -x
    (the KUKA controller's sign conventions). At q = 0 the link arm and the arm are horizontal,
    pointing along base +x (the KUKA mechanical zero).
  Effort limits: not published by KUKA (the xacro has 0); estimates from the gravity and
    acceleration torques of a 235 kg arm with a 16 kg payload at full reach.
  Masses: sum 235 kg (the KR 16-2 datasheet weight). Each link is one uniform solid (box or
    cylinder) equal to its visual; the inertia is that solid's, about the link's centre of mass,
    in link axes. Written by a generator from these numbers; tests/test_models.py recomputes the
    inertias from the visual shapes.
  Frames: "flange" is KUKA's $FLANGE (ROS tool0): origin at the flange face centre, +z out of
    the flange along the A6 axis.
-->
<robot name="kr16">
  <material name="kuka_orange"><color rgba="0.96 0.47 0.0 1"/></material>
  <material name="kuka_black"><color rgba="0.15 0.15 0.15 1"/></material>

  <!-- base (fixed to the floor): frame on the floor, on the A1 axis -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <mass value="59"/>
      <inertia ixx="1.31619166667" ixy="0" ixz="0" iyy="1.31619166667" iyz="0" izz="1.4278"/>
    </inertial>
    <visual name="base_link_visual">
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.22" length="0.35"/></geometry>
      <material name="kuka_black"/>
    </visual>
  </link>

  <!-- rotating column (A1); frame at the height of A2 (0.675 m), on the A1 axis -->
  <link name="link_1">
    <inertial>
      <origin xyz="0.08 0 -0.1125" rpy="0 0 0"/>
      <mass value="70"/>
      <inertia ixx="1.98697916667" ixy="0" ixz="0" iyy="2.88297916667" iyz="0" izz="2.76266666667"/>
    </inertial>
    <visual name="link_1_visual">
      <origin xyz="0.08 0 -0.1125" rpy="0 0 0"/>
      <geometry><box size="0.56 0.4 0.425"/></geometry>
      <material name="kuka_orange"/>
    </visual>
  </link>

  <!-- link arm (A2); frame on the A2 axis; along +x to A3 (0.68 m) at q = 0 -->
  <link name="link_2">
    <inertial>
      <origin xyz="0.34 0 0" rpy="0 0 0"/>
      <mass value="45"/>
      <inertia ixx="0.303" ixy="0" ixz="0" iyy="3.0855" iyz="0" izz="3.0255"/>
    </inertial>
    <visual name="link_2_visual">
      <origin xyz="0.34 0 0" rpy="0 0 0"/>
      <geometry><box size="0.88 0.18 0.22"/></geometry>
      <material name="kuka_orange"/>
    </visual>
  </link>

  <!-- arm (A3) with the wrist drives; frame on the A3 axis -->
  <link name="link_3">
    <inertial>
      <origin xyz="0.035 0 -0.035" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="0.400333333333" ixy="0" ixz="0" iyy="0.664666666667" iyz="0" izz="0.648333333333"/>
    </inertial>
    <visual name="link_3_visual">
      <origin xyz="0.035 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.37 0.24 0.25"/></geometry>
      <material name="kuka_orange"/>
    </visual>
  </link>

  <!-- forearm tube (A4); frame at the wrist centre, the tube reaches back towards A3 -->
  <link name="link_4">
    <inertial>
      <origin xyz="-0.255 0 0" rpy="0 0 0"/>
      <mass value="14"/>
      <inertia ixx="0.0343" ixy="0" ixz="0" iyy="0.1946" iyz="0" izz="0.1946"/>
    </inertial>
    <visual name="link_4_visual">
      <origin xyz="-0.255 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.07" length="0.39"/></geometry>
      <material name="kuka_orange"/>
    </visual>
  </link>

  <!-- in-line wrist housing (A5); frame at the wrist centre -->
  <link name="link_5">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.0169" ixy="0" ixz="0" iyy="0.02465" iyz="0" izz="0.02465"/>
    </inertial>
    <visual name="link_5_visual">
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry><box size="0.18 0.13 0.13"/></geometry>
      <material name="kuka_orange"/>
    </visual>
  </link>

  <!-- mounting flange disc (A6); frame at the wrist centre -->
  <link name="link_6">
    <inertial>
      <origin xyz="0.139 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00125" ixy="0" ixz="0" iyy="0.000745333333333" iyz="0" izz="0.000745333333333"/>
    </inertial>
    <visual name="link_6_visual">
      <origin xyz="0.139 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.038"/></geometry>
      <material name="kuka_black"/>
    </visual>
  </link>

  <!-- KUKA $FLANGE (ROS tool0): flange face centre, +z along the A6 axis out of the flange. -->
  <link name="flange"/>

  <joint name="joint_a1" type="revolute">
    <origin xyz="0 0 0.675" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 0 -1"/>
    <!-- -185 to 185 deg, 156 deg/s -->
    <limit lower="-3.2288591161895095" upper="3.2288591161895095" velocity="2.722713633111154" effort="1500.0"/>
  </joint>
  <joint name="joint_a2" type="revolute">
    <origin xyz="0.26 0 0" rpy="0 0 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 1 0"/>
    <!-- -155 to 35 deg, 156 deg/s -->
    <limit lower="-2.705260340591211" upper="0.6108652381980153" velocity="2.722713633111154" effort="2000.0"/>
  </joint>
  <joint name="joint_a3" type="revolute">
    <origin xyz="0.68 0 0" rpy="0 0 0"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 1 0"/>
    <!-- -130 to 154 deg, 156 deg/s -->
    <limit lower="-2.2689280275926285" upper="2.6878070480712677" velocity="2.722713633111154" effort="900.0"/>
  </joint>
  <joint name="joint_a4" type="revolute">
    <origin xyz="0.67 0 -0.035" rpy="0 0 0"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="-1 0 0"/>
    <!-- -350 to 350 deg, 330 deg/s -->
    <limit lower="-6.1086523819801535" upper="6.1086523819801535" velocity="5.759586531581287" effort="250.0"/>
  </joint>
  <joint name="joint_a5" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0 1 0"/>
    <!-- -130 to 130 deg, 330 deg/s -->
    <limit lower="-2.2689280275926285" upper="2.2689280275926285" velocity="5.759586531581287" effort="250.0"/>
  </joint>
  <joint name="joint_a6" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="-1 0 0"/>
    <!-- -350 to 350 deg, 615 deg/s -->
    <limit lower="-6.1086523819801535" upper="6.1086523819801535" velocity="10.733774899765127" effort="120.0"/>
  </joint>
  <joint name="joint_a6_flange" type="fixed">
    <origin xyz="0.158 0 0" rpy="0 1.5707963267948966 0"/>
    <parent link="link_6"/>
    <child link="flange"/>
  </joint>

  <transmission name="transmission_a1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_a1">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="motor_a1">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="transmission_a2">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_a2">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="motor_a2">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="transmission_a3">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_a3">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="motor_a3">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="transmission_a4">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_a4">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="motor_a4">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="transmission_a5">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_a5">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="motor_a5">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="transmission_a6">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_a6">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="motor_a6">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
</robot>
