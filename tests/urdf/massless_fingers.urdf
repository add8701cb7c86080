<?xml version="1.0"?>
<!-- A hand whose finger links carry no mass (as exported for kinematics only), or a mass on
     the joint axis without rotational inertia: forward dynamics is singular along their
     DOFs. The wrist and the thumb base are real bodies. -->
<robot name="massless_fingers">
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="1.5"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="palm">
    <inertial>
      <origin xyz="0 0 0.04"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <joint name="wrist" type="revolute">
    <origin xyz="0 0 0.25"/>
    <parent link="forearm"/>
    <child link="palm"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="3"/>
  </joint>
  <!-- index finger: two massless links in a chain -->
  <link name="index_proximal"/>
  <link name="index_distal"/>
  <joint name="index_mcp" type="revolute">
    <origin xyz="0.02 0 0.09"/>
    <parent link="palm"/>
    <child link="index_proximal"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.5" effort="1" velocity="3"/>
  </joint>
  <joint name="index_pip" type="revolute">
    <origin xyz="0 0 0.04"/>
    <parent link="index_proximal"/>
    <child link="index_distal"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.5" effort="1" velocity="3"/>
  </joint>
  <!-- middle finger: a point mass on its joint axis -->
  <link name="middle">
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="middle_mcp" type="continuous">
    <origin xyz="0 0 0.09"/>
    <parent link="palm"/>
    <child link="middle"/>
    <axis xyz="1 0 0"/>
  </joint>
  <!-- a massless slider -->
  <link name="pointer"/>
  <joint name="pointer_slide" type="prismatic">
    <origin xyz="-0.02 0 0.09"/>
    <parent link="palm"/>
    <child link="pointer"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.02" effort="5" velocity="0.1"/>
  </joint>
  <!-- thumb: a real base with a massless tip -->
  <link name="thumb_base">
    <inertial>
      <origin xyz="0 0.02 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="5e-6" iyz="0" izz="1e-5"/>
    </inertial>
  </link>
  <link name="thumb_tip"/>
  <joint name="thumb_cmc" type="revolute">
    <origin xyz="0 0.03 0.02"/>
    <parent link="palm"/>
    <child link="thumb_base"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="2" velocity="3"/>
  </joint>
  <joint name="thumb_ip" type="revolute">
    <origin xyz="0 0.04 0"/>
    <parent link="thumb_base"/>
    <child link="thumb_tip"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1.2" effort="1" velocity="3"/>
  </joint>
</robot>
