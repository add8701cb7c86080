<?xml version="1.0"?>
<!-- A principal moment of -1e-14 kg m^2 on a 2 kg link: indefinite only by the rounding of
     the exporter, far inside the tolerance (1e-10 m L^2 = 2e-11 kg m^2 at L = 0.3 m). -->
<robot name="flat_plate">
  <link name="base">
    <inertial>
      <mass value="5.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
  </link>
  <link name="plate">
    <inertial>
      <origin xyz="0 0.05 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="-1e-14"/>
    </inertial>
  </link>
  <joint name="hinge" type="revolute">
    <origin xyz="0.3 0 0"/>
    <parent link="base"/>
    <child link="plate"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
</robot>
