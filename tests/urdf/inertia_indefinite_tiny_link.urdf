<?xml version="1.0"?>
<!-- A 1e-6 kg antenna whose hand-typed tensor is indefinite: principal moments
     (-3.5e-8, 3.5e-8, 9.1e-8), ixx = iyy = 0 with ixy = 3.5e-8. -->
<robot name="antenna_bot">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="4.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <link name="mast">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="mast_yaw" type="continuous">
    <origin xyz="0 0 0.1"/>
    <parent link="base"/>
    <child link="mast"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="antenna">
    <inertial>
      <origin xyz="0 0 0.01"/>
      <mass value="1e-6"/>
      <inertia ixx="0" ixy="3.5e-8" ixz="0" iyy="0" iyz="0" izz="9.1e-8"/>
    </inertial>
  </link>
  <joint name="antenna_tilt" type="revolute">
    <origin xyz="0 0 0.2"/>
    <parent link="mast"/>
    <child link="antenna"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
