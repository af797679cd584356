<?xml version="1.0"?>
<!-- acego_bimanual: a small bimanual robot authored for the acego-view demo mixture.
     Primitive geometry only. Base frame: x forward, y left, z up. The head camera
     (head_camera_optical_link) uses OpenCV axes: z forward, x right, y down.
     Authored by the acego-view project; Apache-2.0. -->
<robot name="acego_bimanual">
  <material name="body_grey"><color rgba="0.55 0.57 0.6 1"/></material>
  <material name="joint_grey"><color rgba="0.3 0.3 0.33 1"/></material>
  <material name="arm_left"><color rgba="0.2 0.45 0.9 1"/></material>
  <material name="arm_right"><color rgba="0.9 0.4 0.2 1"/></material>
  <link name="base_link">
    <visual><origin xyz="0 0 0.05"/><geometry><box size="0.3 0.4 0.1"/></geometry><material name="body_grey"/></visual>
  </link>
  <link name="torso_link">
    <visual><origin xyz="0 0 0.3"/><geometry><box size="0.15 0.3 0.5"/></geometry><material name="body_grey"/></visual>
  </link>
  <link name="head_link">
    <visual><geometry><box size="0.1 0.12 0.08"/></geometry><material name="joint_grey"/></visual>
  </link>
  <link name="head_camera_optical_link"/>
  <joint name="torso_joint" type="fixed">
    <parent link="base_link"/><child link="torso_link"/><origin xyz="0 0 0.1"/>
  </joint>
  <joint name="head_joint" type="fixed">
    <parent link="torso_link"/><child link="head_link"/><origin xyz="0.05 0 0.7"/>
  </joint>
  <!-- Optical frame pitched 0.6 rad down from forward: z = forward/down, x = right, y = down. -->
  <joint name="head_camera_joint" type="fixed">
    <parent link="head_link"/><child link="head_camera_optical_link"/>
    <origin xyz="0.05 0 0" rpy="-2.1707963267948966 0 -1.5707963267948966"/>
  </joint>

  <!-- left arm: shoulder at y = 0.18 -->
  <link name="left_shoulder_link">
    <visual><geometry><sphere radius="0.05"/></geometry><material name="joint_grey"/></visual>
  </link>
  <link name="left_upper_arm_link">
    <visual><origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.035" length="0.3"/></geometry><material name="arm_left"/></visual>
  </link>
  <link name="left_forearm_link">
    <visual><origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.25"/></geometry><material name="arm_left"/></visual>
  </link>
  <link name="left_wrist_link">
    <visual><geometry><sphere radius="0.03"/></geometry><material name="joint_grey"/></visual>
  </link>
  <link name="left_hand_link">
    <visual><origin xyz="0.03 0 0"/><geometry><box size="0.06 0.08 0.03"/></geometry><material name="arm_left"/></visual>
  </link>
  <link name="left_finger_link">
    <visual><origin xyz="0.03 0 0"/><geometry><box size="0.05 0.01 0.02"/></geometry><material name="joint_grey"/></visual>
  </link>
  <joint name="left_shoulder_pan" type="revolute">
    <parent link="torso_link"/><child link="left_shoulder_link"/>
    <origin xyz="0.1 0.18 0.55" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.57" upper="1.57" effort="20" velocity="2"/>
  </joint>
  <joint name="left_shoulder_lift" type="revolute">
    <parent link="left_shoulder_link"/><child link="left_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.57" upper="1.57" effort="20" velocity="2"/>
  </joint>
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper_arm_link"/><child link="left_forearm_link"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="15" velocity="2"/>
  </joint>
  <joint name="left_wrist_pitch" type="revolute">
    <parent link="left_forearm_link"/><child link="left_wrist_link"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.57" upper="1.57" effort="5" velocity="3"/>
  </joint>
  <joint name="left_wrist_roll" type="continuous">
    <parent link="left_wrist_link"/><child link="left_hand_link"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
  </joint>
  <joint name="left_finger" type="prismatic">
    <parent link="left_hand_link"/><child link="left_finger_link"/>
    <origin xyz="0.06 0.02 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="5" velocity="0.1"/>
  </joint>

  <!-- right arm: shoulder at y = -0.18 -->
  <link name="right_shoulder_link">
    <visual><geometry><sphere radius="0.05"/></geometry><material name="joint_grey"/></visual>
  </link>
  <link name="right_upper_arm_link">
    <visual><origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.035" length="0.3"/></geometry><material name="arm_right"/></visual>
  </link>
  <link name="right_forearm_link">
    <visual><origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.25"/></geometry><material name="arm_right"/></visual>
  </link>
  <link name="right_wrist_link">
    <visual><geometry><sphere radius="0.03"/></geometry><material name="joint_grey"/></visual>
  </link>
  <link name="right_hand_link">
    <visual><origin xyz="0.03 0 0"/><geometry><box size="0.06 0.08 0.03"/></geometry><material name="arm_right"/></visual>
  </link>
  <link name="right_finger_link">
    <visual><origin xyz="0.03 0 0"/><geometry><box size="0.05 0.01 0.02"/></geometry><material name="joint_grey"/></visual>
  </link>
  <joint name="right_shoulder_pan" type="revolute">
    <parent link="torso_link"/><child link="right_shoulder_link"/>
    <origin xyz="0.1 -0.18 0.55" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.57" upper="1.57" effort="20" velocity="2"/>
  </joint>
  <joint name="right_shoulder_lift" type="revolute">
    <parent link="right_shoulder_link"/><child link="right_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.57" upper="1.57" effort="20" velocity="2"/>
  </joint>
  <joint name="right_elbow" type="revolute">
    <parent link="right_upper_arm_link"/><child link="right_forearm_link"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="15" velocity="2"/>
  </joint>
  <joint name="right_wrist_pitch" type="revolute">
    <parent link="right_forearm_link"/><child link="right_wrist_link"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.57" upper="1.57" effort="5" velocity="3"/>
  </joint>
  <joint name="right_wrist_roll" type="continuous">
    <parent link="right_wrist_link"/><child link="right_hand_link"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
  </joint>
  <joint name="right_finger" type="prismatic">
    <parent link="right_hand_link"/><child link="right_finger_link"/>
    <origin xyz="0.06 -0.02 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="5" velocity="0.1"/>
  </joint>
</robot>
