<?xml version="1.0"?>
<!--
  UR10e-class 6R arm for drake_grind, written here from Universal Robots' published
  parameters (primitive geometry only, no meshes):
    Kinematics: "DH parameters for calculations of kinematics and dynamics", Universal
    Robots support article (universal-robots.com/articles/ur/application-installation/
    dh-parameters-for-calculations-of-kinematics-and-dynamics/), UR10e row, standard DH:
      d1 0.1807, a2 -0.6127, a3 -0.57155, d4 0.17415, d5 0.11985, d6 0.11655 m,
      alpha (pi/2, 0, 0, pi/2, -pi/2, 0).
    Inertial: the same article's masses 7.369, 13.051, 3.989, 2.1, 1.98, 0.615 kg and centres
      of mass (0.021, 0, 0.027), (0.38, 0, 0.158), (0.24, 0, 0.068), (0, 0.007, 0.018),
      (0, 0.007, 0.018), (0, 0, -0.026) m, each in the DH frame of its link (as the
      Robotics Toolbox's UR10e model reads them). The article gives no inertia tensors: each
      link's is an ESTIMATE, a uniform solid cylinder of the link's mass equal to its visual,
      about the published centre of mass.
    Limits: e-Series joint ranges +-360 deg, speeds 120 deg/s (base, shoulder) and 180 deg/s
      (elbow, wrists), torques 330, 330, 150, 56, 56, 56 N m (UR10e datasheet and
      ur_description's joint_limits.yaml).
  Frames: link frame i is DH frame i-1 turned by joint i (the joint rotates about its z), so
  joint i+1's origin is DH's fixed part Tz(d_i) Tx(a_i) Rx(alpha_i); "flange" (UR's tool0) is
  DH frame 6: origin on the flange face, +z out of it. tests/cell/test_ur10e.py checks the
  forward kinematics against the DH table. Base frame "base_link" = DH frame 0 (UR's "base").
-->
<robot name="ur10e">
  <material name="ur_grey"><color rgba="0.75 0.77 0.80 1"/></material>
  <material name="ur_blue"><color rgba="0.35 0.55 0.75 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.0081"/>
    </inertial>
    <visual name="base_link_visual">
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.08"/></geometry>
      <material name="ur_grey"/>
    </visual>
  </link>

  <link name="shoulder_link">
    <inertial>
      <origin xyz="0.021000000000000001 -0.027 0.1807" rpy="0 0 0"/>
      <mass value="7.369"/>
      <inertia ixx="0.030414006150833329" ixy="0" ixz="0" iyy="0.030414006150833329" iyz="0" izz="0.020725312499999995"/>
    </inertial>
    <visual name="shoulder_link_visual">
      <origin xyz="0 0 0.09035" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.1807"/></geometry>
      <material name="ur_grey"/>
    </visual>
  </link>

  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.23270000000000002 0 0.158" rpy="0 0 0"/>
      <mass value="13.051"/>
      <inertia ixx="0.0234918" ixy="0" ixz="0" iyy="0.42002608631583338" iyz="0" izz="0.42002608631583338"/>
    </inertial>
    <visual name="upper_arm_link_visual">
      <origin xyz="-0.30635000000000001 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.61270000000000002"/></geometry>
      <material name="ur_blue"/>
    </visual>
  </link>

  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.33155000000000001 0 0.068000000000000005" rpy="0 0 0"/>
      <mass value="3.989"/>
      <inertia ixx="0.0040388624999999996" ixy="0" ixz="0" iyy="0.11060978513104165" iyz="0" izz="0.11060978513104165"/>
    </inertial>
    <visual name="forearm_link_visual">
      <origin xyz="-0.285775 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.57155"/></geometry>
      <material name="ur_grey"/>
    </visual>
  </link>

  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 -0.017999999999999999 0.18115000000000001" rpy="0 0 0"/>
      <mass value="2.1"/>
      <inertia ixx="0.0063705639375000005" ixy="0" ixz="0" iyy="0.0063705639375000005" iyz="0" izz="0.0021262500000000001"/>
    </inertial>
    <visual name="wrist_1_link_visual">
      <origin xyz="0 0 0.087075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.17415"/></geometry>
      <material name="ur_blue"/>
    </visual>
  </link>

  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0.017999999999999999 0.11285000000000001" rpy="0 0 0"/>
      <mass value="1.98"/>
      <inertia ixx="0.0033724387125000001" ixy="0" ixz="0" iyy="0.0033724387125000001" iyz="0" izz="0.00200475"/>
    </inertial>
    <visual name="wrist_2_link_visual">
      <origin xyz="0 0 0.059924999999999999" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.11985"/></geometry>
      <material name="ur_grey"/>
    </visual>
  </link>

  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 0.090550000000000005" rpy="0 0 0"/>
      <mass value="0.615"/>
      <inertia ixx="0.0010075187531249999" ixy="0" ixz="0" iyy="0.0010075187531249999" iyz="0" izz="0.00062268749999999998"/>
    </inertial>
    <visual name="wrist_3_link_visual">
      <origin xyz="0 0 0.058275" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.11655"/></geometry>
      <material name="ur_blue"/>
    </visual>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="2.0943951023931953" effort="330.0"/>
  </joint>
  <transmission name="shoulder_pan_joint_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder_pan_joint"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="shoulder_pan_joint_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.1807" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="2.0943951023931953" effort="330.0"/>
  </joint>
  <transmission name="shoulder_lift_joint_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder_lift_joint"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="shoulder_lift_joint_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.61270000000000002 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="3.1415926535897931" effort="150.0"/>
  </joint>
  <transmission name="elbow_joint_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="elbow_joint"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="elbow_joint_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.57155 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="3.1415926535897931" effort="56.0"/>
  </joint>
  <transmission name="wrist_1_joint_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="wrist_1_joint"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="wrist_1_joint_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.17415" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="3.1415926535897931" effort="56.0"/>
  </joint>
  <transmission name="wrist_2_joint_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="wrist_2_joint"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="wrist_2_joint_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.11985" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="3.1415926535897931" effort="56.0"/>
  </joint>
  <transmission name="wrist_3_joint_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="wrist_3_joint"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="wrist_3_joint_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>

  <link name="flange"/>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0.11655" rpy="0 0 0"/>
  </joint>
</robot>
