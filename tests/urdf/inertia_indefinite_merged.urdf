<?xml version="1.0"?>
<!-- An indefinite tensor (principal moments -0.0005, 0.0015, 0.002: ixx = iyy = 0.0005,
     ixy = 0.001) on a camera bracket that a fixed joint merges into the forearm. -->
<robot name="bracket_arm">
  <link name="base_link">
    <inertial>
      <mass value="3.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.009" iyz="0" izz="0.009"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <origin xyz="0 0 0.3"/>
    <parent link="base_link"/>
    <child link="forearm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="40" velocity="2"/>
  </joint>
  <link name="camera_bracket">
    <inertial>
      <origin xyz="0.01 0 0.02"/>
      <mass value="0.2"/>
      <inertia ixx="0.0005" ixy="0.001" ixz="0" iyy="0.0005" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="bracket_mount" type="fixed">
    <origin xyz="0.3 0 0.02" rpy="0 0 0.3"/>
    <parent link="forearm"/>
    <child link="camera_bracket"/>
  </joint>
</robot>
