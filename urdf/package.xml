<?xml version="1.0"?>
<package format="2">
  <name>drake_grind</name>
  <version>0.1.0</version>
  <description>
    Robot, tool and fixture models of the drake_grind grinding cell: a KUKA KR 16-2 class arm,
    a 6-axis F/T sensor with the pneumatic bowl-wheel grinder of Luo, Qiu, Huang (Actuators
    2025, 14, 487), and workpiece fixtures. Primitive geometry only; load as
    package://drake_grind/...
  </description>
  <maintainer email="drake_grind@example.invalid">drake_grind</maintainer>
  <license>BSD-3-Clause</license>
</package>
