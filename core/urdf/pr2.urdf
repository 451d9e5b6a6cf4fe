<?xml version="1.0"?>
<!-- PR2 with primitive shapes for lfd: kinematics, limits, damping, masses and centres of mass from
     pr2_description 1.13.1 as collected in shared/PR2_FACTS.md (sections 1.1-1.4, 1.6). Inertia tensors are
     those of the collision primitives with the URDF masses (the real tensors are not reproduced here).
     Used by both the controller model (core) and the ODE world (sim). -->
<robot name="pr2">
  <link name="base_footprint">
  </link>
  <link name="base_link">
    <inertial>
      <mass value="116.0"/>
      <origin xyz="-0.061 0 0.1465" rpy="0 0 0"/>
      <inertia ixx="4.59553" ixy="0" ixz="0" iyy="4.59553" iyz="0" izz="8.16833"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.064" rpy="0 0 0"/>
      <geometry><box size="0.65 0.65 0.23"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.064" rpy="0 0 0"/>
      <geometry><box size="0.65 0.65 0.23"/></geometry>
    </collision>
  </link>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.051" rpy="0 0 0"/>
  </joint>
  <link name="torso_lift_link">
    <inertial>
      <mass value="36.248046"/>
      <origin xyz="-0.1 0 -0.0885" rpy="0 0 0"/>
      <inertia ixx="1.43301" ixy="0" ixz="0" iyy="0.543721" iyz="0" izz="1.43301"/>
    </inertial>
    <visual>
      <origin xyz="-0.1 0 -0.1" rpy="0 0 0"/>
      <geometry><box size="0.3 0.62 0.3"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.1 0 -0.1" rpy="0 0 0"/>
      <geometry><box size="0.3 0.62 0.3"/></geometry>
    </collision>
  </link>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="torso_lift_link"/>
    <origin xyz="-0.05 0 0.739675" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.33" effort="10000" velocity="0.013"/>
    <dynamics damping="20000.0" friction="0.0"/>
  </joint>
  <link name="head_pan_link">
    <inertial>
      <mass value="6.339"/>
      <origin xyz="0.010907 0.031693 0.090507" rpy="0 0 0"/>
      <inertia ixx="0.0287368" ixy="0" ixz="0" iyy="0.0287368" iyz="0" izz="0.04226"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.12"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.12"/></geometry>
    </collision>
  </link>
  <joint name="head_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="head_pan_link"/>
    <origin xyz="-0.01707 0 0.38145" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.007" upper="3.007" effort="2.645" velocity="6"/>
    <dynamics damping="0.5" friction="0.0"/>
  </joint>
  <link name="head_tilt_link">
    <inertial>
      <mass value="4.479"/>
      <origin xyz="0.001716 -0.019556 0.055002" rpy="0 0 0"/>
      <inertia ixx="0.037325" ixy="0" ixz="0" iyy="0.007465" iyz="0" izz="0.037325"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.1 0.3 0.1"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.1 0.3 0.1"/></geometry>
    </collision>
  </link>
  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0.068 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.471238" upper="1.39626" effort="18" velocity="5"/>
    <dynamics damping="10.0" friction="0.0"/>
  </joint>
  <link name="head_plate_frame">
  </link>
  <joint name="head_plate_frame_joint" type="fixed">
    <parent link="head_tilt_link"/>
    <child link="head_plate_frame"/>
    <origin xyz="0.0232 0 0.0645" rpy="0 0 0"/>
  </joint>
  <link name="head_mount_link">
  </link>
  <joint name="head_mount_joint" type="fixed">
    <parent link="head_plate_frame"/>
    <child link="head_mount_link"/>
    <origin xyz="-0.138 0 0.091" rpy="0 0 0"/>
  </joint>
  <link name="head_mount_kinect_ir_link">
  </link>
  <joint name="head_mount_kinect_ir_joint" type="fixed">
    <parent link="head_mount_link"/>
    <child link="head_mount_kinect_ir_link"/>
    <origin xyz="-0.032267 0.0125 0.136453" rpy="0 0 0"/>
  </joint>
  <link name="head_mount_kinect_rgb_link">
  </link>
  <joint name="head_mount_kinect_rgb_joint" type="fixed">
    <parent link="head_mount_kinect_ir_link"/>
    <child link="head_mount_kinect_rgb_link"/>
    <origin xyz="0 -0.03 0" rpy="0 0 0"/>
  </joint>
  <link name="head_mount_kinect_rgb_optical_frame">
  </link>
  <joint name="head_mount_kinect_rgb_optical_frame_joint" type="fixed">
    <parent link="head_mount_kinect_rgb_link"/>
    <child link="head_mount_kinect_rgb_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="r_shoulder_pan_link">
    <inertial>
      <mass value="25.799322"/>
      <origin xyz="-0.001201 0.024513 -0.098231" rpy="0 0 0"/>
      <inertia ixx="0.408489" ixy="0" ixz="0" iyy="0.408489" iyz="0" izz="0.128997"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.4"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.4"/></geometry>
    </collision>
  </link>
  <joint name="r_shoulder_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="r_shoulder_pan_link"/>
    <origin xyz="0 -0.188 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2854" upper="0.7146" effort="30" velocity="2.088"/>
    <dynamics damping="10.0" friction="0.0"/>
  </joint>
  <link name="r_shoulder_lift_link">
    <inertial>
      <mass value="2.74988"/>
      <origin xyz="0.02195 -0.02664 -0.03127" rpy="0 0 0"/>
      <inertia ixx="0.00703969" ixy="0" ixz="0" iyy="0.00703969" iyz="0" izz="0.00703969"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>
  <joint name="r_shoulder_lift_joint" type="revolute">
    <parent link="r_shoulder_pan_link"/>
    <child link="r_shoulder_lift_link"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.3963" effort="30" velocity="2.082"/>
    <dynamics damping="10.0" friction="0.0"/>
  </joint>
  <link name="r_upper_arm_roll_link">
    <inertial>
      <mass value="0.1"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.6e-05" iyz="0" izz="1.6e-05"/>
    </inertial>
  </link>
  <joint name="r_upper_arm_roll_joint" type="revolute">
    <parent link="r_shoulder_lift_link"/>
    <child link="r_upper_arm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.9" upper="0.8" effort="30" velocity="3.27"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="r_upper_arm_link">
    <inertial>
      <mass value="6.01769"/>
      <origin xyz="0.21398 -0.01621 -0.0002" rpy="0 0 0"/>
      <inertia ixx="0.0108318" ixy="0" ixz="0" iyy="0.0505486" iyz="0" izz="0.0505486"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.3"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="r_upper_arm_joint" type="fixed">
    <parent link="r_upper_arm_roll_link"/>
    <child link="r_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_elbow_flex_link">
    <inertial>
      <mass value="1.90327"/>
      <origin xyz="0.01014 0.00032 -0.01211" rpy="0 0 0"/>
      <inertia ixx="0.00230296" ixy="0" ixz="0" iyy="0.00230296" iyz="0" izz="0.00230296"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
  </link>
  <joint name="r_elbow_flex_joint" type="revolute">
    <parent link="r_upper_arm_link"/>
    <child link="r_elbow_flex_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3213" upper="0.0" effort="30" velocity="3.3"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_forearm_roll_link">
    <inertial>
      <mass value="0.1"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.6e-05" iyz="0" izz="1.6e-05"/>
    </inertial>
  </link>
  <joint name="r_forearm_roll_joint" type="continuous">
    <parent link="r_elbow_flex_link"/>
    <child link="r_forearm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="30" velocity="3.6"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="r_forearm_link">
    <inertial>
      <mass value="2.57968"/>
      <origin xyz="0.18791 -0.00017 -0.00912" rpy="0 0 0"/>
      <inertia ixx="0.0032246" ixy="0" ixz="0" iyy="0.012017" iyz="0" izz="0.012017"/>
    </inertial>
    <visual>
      <origin xyz="0.17 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.22"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.17 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.22"/></geometry>
    </collision>
  </link>
  <joint name="r_forearm_joint" type="fixed">
    <parent link="r_forearm_roll_link"/>
    <child link="r_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_wrist_flex_link">
    <inertial>
      <mass value="0.61402"/>
      <origin xyz="-0.00157 0 -0.00075" rpy="0 0 0"/>
      <inertia ixx="0.000392973" ixy="0" ixz="0" iyy="0.000392973" iyz="0" izz="0.000392973"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <joint name="r_wrist_flex_joint" type="revolute">
    <parent link="r_forearm_link"/>
    <child link="r_wrist_flex_link"/>
    <origin xyz="0.321 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.18" upper="0.0" effort="10" velocity="3.078"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="r_wrist_roll_link">
    <inertial>
      <mass value="0.1"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.6e-05" iyz="0" izz="1.6e-05"/>
    </inertial>
  </link>
  <joint name="r_wrist_roll_joint" type="continuous">
    <parent link="r_wrist_flex_link"/>
    <child link="r_wrist_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="10" velocity="3.6"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="r_gripper_palm_link">
    <inertial>
      <mass value="0.58007"/>
      <origin xyz="0.06623 0.00053 -0.00119" rpy="0 0 0"/>
      <inertia ixx="0.000430219" ixy="0" ixz="0" iyy="0.000816932" iyz="0" izz="0.00100545"/>
    </inertial>
    <visual>
      <origin xyz="0.07 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.08 0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.07 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.08 0.05"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper_palm_joint" type="fixed">
    <parent link="r_wrist_roll_link"/>
    <child link="r_gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_gripper_l_finger_tip_link">
    <inertial>
      <mass value="0.1"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="4.16667e-06" ixy="0" ixz="0" iyy="1.08333e-05" iyz="0" izz="8.33333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.01 0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.01 0.02"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper_joint" type="prismatic">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_l_finger_tip_link"/>
    <origin xyz="0.168 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.09" effort="1000" velocity="0.2"/>
    <dynamics damping="10.0" friction="0.0"/>
  </joint>
  <link name="r_gripper_tool_frame">
  </link>
  <joint name="r_gripper_tool_joint" type="fixed">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_tool_frame"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_shoulder_pan_link">
    <inertial>
      <mass value="25.799322"/>
      <origin xyz="-0.001201 -0.024513 -0.098231" rpy="0 0 0"/>
      <inertia ixx="0.408489" ixy="0" ixz="0" iyy="0.408489" iyz="0" izz="0.128997"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.4"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.4"/></geometry>
    </collision>
  </link>
  <joint name="l_shoulder_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="l_shoulder_pan_link"/>
    <origin xyz="0 0.188 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7146" upper="2.2854" effort="30" velocity="2.088"/>
    <dynamics damping="10.0" friction="0.0"/>
  </joint>
  <link name="l_shoulder_lift_link">
    <inertial>
      <mass value="2.74988"/>
      <origin xyz="0.02195 0.02664 -0.03127" rpy="0 0 0"/>
      <inertia ixx="0.00703969" ixy="0" ixz="0" iyy="0.00703969" iyz="0" izz="0.00703969"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>
  <joint name="l_shoulder_lift_joint" type="revolute">
    <parent link="l_shoulder_pan_link"/>
    <child link="l_shoulder_lift_link"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.3963" effort="30" velocity="2.082"/>
    <dynamics damping="10.0" friction="0.0"/>
  </joint>
  <link name="l_upper_arm_roll_link">
    <inertial>
      <mass value="0.1"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.6e-05" iyz="0" izz="1.6e-05"/>
    </inertial>
  </link>
  <joint name="l_upper_arm_roll_joint" type="revolute">
    <parent link="l_shoulder_lift_link"/>
    <child link="l_upper_arm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="3.9" effort="30" velocity="3.27"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="l_upper_arm_link">
    <inertial>
      <mass value="6.01769"/>
      <origin xyz="0.21405 0.01658 -0.00057" rpy="0 0 0"/>
      <inertia ixx="0.0108318" ixy="0" ixz="0" iyy="0.0505486" iyz="0" izz="0.0505486"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.3"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="l_upper_arm_joint" type="fixed">
    <parent link="l_upper_arm_roll_link"/>
    <child link="l_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_elbow_flex_link">
    <inertial>
      <mass value="1.90327"/>
      <origin xyz="0.01014 0.00032 -0.01211" rpy="0 0 0"/>
      <inertia ixx="0.00230296" ixy="0" ixz="0" iyy="0.00230296" iyz="0" izz="0.00230296"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
  </link>
  <joint name="l_elbow_flex_joint" type="revolute">
    <parent link="l_upper_arm_link"/>
    <child link="l_elbow_flex_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3213" upper="0.0" effort="30" velocity="3.3"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_forearm_roll_link">
    <inertial>
      <mass value="0.1"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.6e-05" iyz="0" izz="1.6e-05"/>
    </inertial>
  </link>
  <joint name="l_forearm_roll_joint" type="continuous">
    <parent link="l_elbow_flex_link"/>
    <child link="l_forearm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="30" velocity="3.6"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="l_forearm_link">
    <inertial>
      <mass value="2.57968"/>
      <origin xyz="0.18791 -0.00017 -0.00912" rpy="0 0 0"/>
      <inertia ixx="0.0032246" ixy="0" ixz="0" iyy="0.012017" iyz="0" izz="0.012017"/>
    </inertial>
    <visual>
      <origin xyz="0.17 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.22"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.17 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.22"/></geometry>
    </collision>
  </link>
  <joint name="l_forearm_joint" type="fixed">
    <parent link="l_forearm_roll_link"/>
    <child link="l_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_wrist_flex_link">
    <inertial>
      <mass value="0.61402"/>
      <origin xyz="-0.00157 0 -0.00075" rpy="0 0 0"/>
      <inertia ixx="0.000392973" ixy="0" ixz="0" iyy="0.000392973" iyz="0" izz="0.000392973"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <joint name="l_wrist_flex_joint" type="revolute">
    <parent link="l_forearm_link"/>
    <child link="l_wrist_flex_link"/>
    <origin xyz="0.321 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.18" upper="0.0" effort="10" velocity="3.078"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="l_wrist_roll_link">
    <inertial>
      <mass value="0.1"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.6e-05" iyz="0" izz="1.6e-05"/>
    </inertial>
  </link>
  <joint name="l_wrist_roll_joint" type="continuous">
    <parent link="l_wrist_flex_link"/>
    <child link="l_wrist_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="10" velocity="3.6"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="l_gripper_palm_link">
    <inertial>
      <mass value="0.58007"/>
      <origin xyz="0.06623 0.00053 -0.00119" rpy="0 0 0"/>
      <inertia ixx="0.000430219" ixy="0" ixz="0" iyy="0.000816932" iyz="0" izz="0.00100545"/>
    </inertial>
    <visual>
      <origin xyz="0.07 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.08 0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.07 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.08 0.05"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_palm_joint" type="fixed">
    <parent link="l_wrist_roll_link"/>
    <child link="l_gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_l_finger_tip_link">
    <inertial>
      <mass value="0.1"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="4.16667e-06" ixy="0" ixz="0" iyy="1.08333e-05" iyz="0" izz="8.33333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.01 0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.01 0.02"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_joint" type="prismatic">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_l_finger_tip_link"/>
    <origin xyz="0.168 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.09" effort="1000" velocity="0.2"/>
    <dynamics damping="10.0" friction="0.0"/>
  </joint>
  <link name="l_gripper_tool_frame">
  </link>
  <joint name="l_gripper_tool_joint" type="fixed">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_tool_frame"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/>
  </joint>
</robot>
