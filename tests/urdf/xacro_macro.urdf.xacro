<?xml version="1.0"?>
<!-- A xacro file: macros and expressions that only xacro expands. -->
<robot name="leg" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="thigh_mass" value="1.5"/>
  <link name="hip">
    <inertial>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <xacro:macro name="thigh" params="side">
    <link name="${side}_thigh"/>
  </xacro:macro>
</robot>
