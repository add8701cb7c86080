<?xml version="1.0"?>
<!-- An arm with a coupled wrist and a gripper whose fingers and finger tips follow one
     actuated finger through <mimic>: multipliers 1.06, -0.5, -1 (a mimic of a mimic) and 1,
     offsets 0.72 and 0; the wrist's mimic comes before its primary in the file and in the
     tree. 9 moving joints, 4 of them mimics: 5 DOFs when coupled. -->
<robot name="mimic_gripper">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="5.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.04"/>
    </inertial>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 0.15"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="upper_arm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0.12 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.015" iyz="0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <origin xyz="0 0 0.3" rpy="0 0 0.3"/>
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
  </joint>
  <link name="wrist">
    <inertial>
      <origin xyz="0.02 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <origin xyz="0.25 0 0" rpy="0.2 0 0"/>
    <parent link="forearm"/>
    <child link="wrist"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
    <mimic joint="wrist_roll" multiplier="1" offset="0.72"/>
  </joint>
  <link name="palm">
    <inertial>
      <origin xyz="0.04 0 0.01"/>
      <mass value="0.6"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0009" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="wrist_roll" type="revolute">
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <parent link="wrist"/>
    <child link="palm"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
  </joint>
  <link name="left_finger_link">
    <inertial>
      <origin xyz="0.02 0.01 0"/>
      <mass value="0.08"/>
      <inertia ixx="2e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="2e-05"/>
    </inertial>
  </link>
  <joint name="left_finger" type="prismatic">
    <origin xyz="0.08 0.02 0" rpy="0 0 0"/>
    <parent link="palm"/>
    <child link="left_finger_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
  </joint>
  <link name="right_finger_link">
    <inertial>
      <origin xyz="0.02 -0.01 0"/>
      <mass value="0.08"/>
      <inertia ixx="2e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="2e-05"/>
    </inertial>
  </link>
  <joint name="right_finger" type="prismatic">
    <origin xyz="0.08 -0.02 0" rpy="0 0 0"/>
    <parent link="palm"/>
    <child link="right_finger_link"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
    <mimic joint="left_finger" multiplier="1.06" offset="0.72"/>
  </joint>
  <link name="left_tip_link">
    <inertial>
      <origin xyz="0.015 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="3e-06" ixy="0" ixz="0" iyy="4e-06" iyz="0" izz="4e-06"/>
    </inertial>
  </link>
  <joint name="left_tip" type="revolute">
    <origin xyz="0.04 0 0" rpy="0 0 0"/>
    <parent link="left_finger_link"/>
    <child link="left_tip_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
    <mimic joint="left_finger" multiplier="-0.5" offset="0"/>
  </joint>
  <link name="right_tip_link">
    <inertial>
      <origin xyz="0.015 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="3e-06" ixy="0" ixz="0" iyy="4e-06" iyz="0" izz="4e-06"/>
    </inertial>
  </link>
  <joint name="right_tip" type="revolute">
    <origin xyz="0.04 0 0" rpy="0 0 0.1"/>
    <parent link="right_finger_link"/>
    <child link="right_tip_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
    <mimic joint="right_finger" multiplier="-1" offset="0"/>
  </joint>
  <link name="camera">
    <inertial>
      <origin xyz="0 0 0.01"/>
      <mass value="0.1"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
  </link>
  <joint name="camera_pan" type="continuous">
    <origin xyz="0.1 0 0.2" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="camera"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <origin xyz="0.1 0 0"/>
    <parent link="palm"/>
    <child link="tool"/>
  </joint>
</robot>
