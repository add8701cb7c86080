<?xml version="1.0"?>
<!-- A head modelled as a point mass: its tensor is zero but for one product of inertia of
     2.4e-35, rounding noise of the exporter. Principal moments -2.4e-35, 0, 2.4e-35. -->
<robot name="noise_head">
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.2"/>
      <mass value="12.0"/>
      <inertia ixx="0.3" ixy="0" ixz="0" iyy="0.25" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="head">
    <inertial>
      <origin xyz="0.02 0 0.08"/>
      <mass value="1.3"/>
      <inertia ixx="0" ixy="2.4e-35" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="neck" type="revolute">
    <origin xyz="0 0 0.45"/>
    <parent link="torso"/>
    <child link="head"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.6" effort="20" velocity="3"/>
  </joint>
</robot>
