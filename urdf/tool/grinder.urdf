<?xml version="1.0"?>
<!--
  F/T sensor and pneumatic grinding tool for drake_grind (Luo, Qiu, Huang 2025, Table 2:
  0.5 kW, 3.5 kg, 220 x 120 x 220 mm), primitive geometry, visual only.

  ft_sensor: a 6-axis F/T sensor, cylinder 80 mm x 35 mm, 0.25 kg. Its link frame is the
    mounting face that is welded to the robot flange; +z along the tool axis, away from the
    flange.
  ft_sensor_weld: the measuring joint. Its origin is the sensor's measuring face (z = 35 mm),
    and the tool link frame coincides with it, so the joint's child frame Jc is the sensor
    measuring frame S; Drake's reaction force of this joint (F_CJc_Jc) is the sensor reading.
  tool: 3.5 kg in all, including the bowl wheel. Frame S (above); the spindle is in line with
    +z; the wheel's end face (outer radius 37.5 mm, inner 22.5 mm; drawn as a solid disc) is at
    z = 0.22 m, where drake_grind.cell.robot_models puts the TCP frame. A side motor housing on +x and a
    smaller air inlet on -x put the centre of mass off the axis, at (23.8, 0, 86.8) mm in S;
    envelope 210 x 120 x 220 mm (x, y, z), wheel included. One uniform density over the
    tool's primitives (a hollow housing averaged with its wheel); the inertia is that of these
    solids about the centre of mass, in S axes. Written by a generator; tests/test_models.py
    recomputes it from the visual shapes.
-->
<robot name="grinder">
  <material name="sensor_silver"><color rgba="0.75 0.75 0.78 1"/></material>
  <material name="tool_grey"><color rgba="0.35 0.37 0.40 1"/></material>
  <material name="steel"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="abrasive"><color rgba="0.55 0.25 0.15 1"/></material>

  <!-- F/T sensor body: frame at the mounting face -->
  <link name="ft_sensor">
    <inertial>
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.000125520833333" ixy="0" ixz="0" iyy="0.000125520833333" iyz="0" izz="0.0002"/>
    </inertial>
    <visual name="ft_sensor_visual">
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.035"/></geometry>
      <material name="sensor_silver"/>
    </visual>
  </link>

  <!-- grinding tool: frame = sensor measuring frame S (the measuring joint's child frame) -->
  <link name="tool">
    <inertial>
      <origin xyz="0.0238041937788 0 0.0867767190031" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.0113538087581" ixy="0" ixz="-1.26911216526e-05" iyy="0.017244383297" iyz="0" izz="0.0109647231712"/>
    </inertial>
    <visual name="spindle_housing">
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.16"/></geometry>
      <material name="tool_grey"/>
    </visual>
    <visual name="motor_housing">
      <origin xyz="0.07 0 0.08" rpy="0 0 0"/>
      <geometry><box size="0.06 0.12 0.12"/></geometry>
      <material name="tool_grey"/>
    </visual>
    <visual name="air_inlet">
      <origin xyz="-0.075 0 0.055" rpy="0 0 0"/>
      <geometry><box size="0.07 0.05 0.05"/></geometry>
      <material name="tool_grey"/>
    </visual>
    <visual name="spindle_nose">
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.03"/></geometry>
      <material name="steel"/>
    </visual>
    <visual name="bowl_wheel">
      <origin xyz="0 0 0.205" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.03"/></geometry>
      <material name="abrasive"/>
    </visual>
  </link>

  <joint name="ft_sensor_weld" type="fixed">
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
    <parent link="ft_sensor"/>
    <child link="tool"/>
  </joint>
</robot>
