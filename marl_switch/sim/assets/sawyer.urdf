<?xml version="1.0"?>
<!--
  Rethink Sawyer, primitive-geometry model for marl-switch.

  Kinematics (joint origins, axes, position / velocity / effort limits), link masses,
  centres of mass and inertias, and the head_camera / right_hand_camera / right_wrist /
  right_hand frames are taken verbatim from the Rethink Robotics description
  RethinkRobotics/sawyer_robot, sawyer_description/urdf/sawyer_base.urdf.xacro
  (package 5.3.0, commit d1ef3d0), Copyright (c) 2013-2018 Rethink Robotics Inc.,
  licensed under the Apache License 2.0. See shared reference "sawyer-facts.md"
  sections 1-4 for the numbers and their sources.

  What differs from the Rethink description, and why:
  * No meshes: every visual and collision shape is a primitive (cylinder, capsule,
    sphere, box) sized from the mesh bounding boxes (facts sheet section 3).
  * The collision-only links right_l1_2, right_l2_2, right_l4_2 are folded into their
    parent links as extra collision elements; the massless frames torso,
    right_torso_itb and right_arm_itb are left out (nothing attaches to them).
  * Frame links (cameras, wrist, flange, screen) carry a small inertial (1e-4 kg)
    instead of 1e-8 kg, which some physics engines handle poorly (facts sheet 12).
  * The head box is shortened at the front (x <= 0.015 in the head frame) so that
    the head camera (x = 0.0228) sits just in front of it rather than inside it.
  * right_j6 uses the non-Gazebo limits (+-4.7124).
-->
<robot name="sawyer">
  <material name="sawyer_red"><color rgba="0.62 0.08 0.08 1"/></material>
  <material name="sawyer_dark"><color rgba="0.18 0.18 0.2 1"/></material>
  <material name="sawyer_grey"><color rgba="0.55 0.55 0.58 1"/></material>
  <material name="screen_black"><color rgba="0.05 0.05 0.08 1"/></material>

  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>

  <!-- pedestal, controller box and feet: fixed to the base -->
  <joint name="pedestal_fixed" type="fixed">
    <parent link="base"/>
    <child link="pedestal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="pedestal">
    <inertial>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <mass value="60.86397744"/>
      <inertia ixx="5.0635929" ixy="0.00103417" ixz="0.80199628" iyy="6.08689388" iyz="0.00105311" izz="4.96191932"/>
    </inertial>
    <visual>
      <origin xyz="-0.02 0 -0.29" rpy="0 0 0"/>
      <geometry><cylinder radius="0.18" length="0.62"/></geometry>
      <material name="sawyer_dark"/>
    </visual>
    <collision>
      <origin xyz="-0.02 0 -0.29" rpy="0 0 0"/>
      <geometry><cylinder radius="0.18" length="0.62"/></geometry>
    </collision>
  </link>
  <joint name="controller_box_fixed" type="fixed">
    <parent link="base"/>
    <child link="controller_box"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="controller_box">
    <inertial>
      <origin xyz="-0.325 0 -0.38" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin xyz="-0.325 0 -0.38" rpy="0 0 0"/>
      <geometry><box size="0.22 0.4 0.53"/></geometry>
      <material name="sawyer_dark"/>
    </visual>
    <collision>
      <origin xyz="-0.325 0 -0.38" rpy="0 0 0"/>
      <geometry><box size="0.22 0.4 0.53"/></geometry>
    </collision>
  </link>
  <joint name="pedestal_feet_fixed" type="fixed">
    <parent link="base"/>
    <child link="pedestal_feet"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="pedestal_feet">
    <inertial>
      <origin xyz="-0.1225 0 -0.758" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin xyz="-0.1225 0 -0.758" rpy="0 0 0"/>
      <geometry><box size="0.77 0.7 0.31"/></geometry>
      <material name="sawyer_dark"/>
    </visual>
    <collision>
      <origin xyz="-0.1225 0 -0.758" rpy="0 0 0"/>
      <geometry><box size="0.77 0.7 0.31"/></geometry>
    </collision>
  </link>

  <joint name="right_arm_mount" type="fixed">
    <parent link="base"/>
    <child link="right_arm_base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_arm_base_link">
    <inertial>
      <origin xyz="-0.0006241 -2.8025e-05 0.065404" rpy="0 0 0"/>
      <mass value="2.0687"/>
      <inertia ixx="0.0067599" ixy="-4.2024e-05" ixz="-6.1904e-07" iyy="0.0067877" iyz="1.5888e-05" izz="0.0074031"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.105" length="0.08"/></geometry>
      <material name="sawyer_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.105" length="0.08"/></geometry>
    </collision>
  </link>

  <joint name="right_j0" type="revolute">
    <parent link="right_arm_base_link"/>
    <child link="right_l0"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0503" upper="3.0503" effort="80.0" velocity="1.74"/>
  </joint>
  <link name="right_l0">
    <inertial>
      <origin xyz="0.024366 0.010969 0.14363" rpy="0 0 0"/>
      <mass value="5.3213"/>
      <inertia ixx="0.053314" ixy="0.0047093" ixz="0.011734" iyy="0.057902" iyz="0.0080179" izz="0.023659"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.24"/></geometry>
      <material name="sawyer_red"/>
    </visual>
    <visual>
      <origin xyz="0.08 0 0.23" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="sawyer_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.24"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.08 0 0.23" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>

  <joint name="head_pan" type="revolute">
    <parent link="right_l0"/>
    <child link="head"/>
    <origin xyz="0 0 0.2965" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-5.0952" upper="0.9064" effort="8.0" velocity="1.8"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0.0053207 -2.6549e-05 0.1021" rpy="0 0 0"/>
      <mass value="1.5795"/>
      <inertia ixx="0.011833" ixy="-4.4669e-06" ixz="4.9425e-05" iyy="0.0082709" iyz="4.2124e-07" izz="0.0049661"/>
    </inertial>
    <visual>
      <origin xyz="-0.0125 0 0.13" rpy="0 0 0"/>
      <geometry><box size="0.055 0.24 0.22"/></geometry>
      <material name="sawyer_dark"/>
    </visual>
    <collision>
      <origin xyz="-0.0125 0 0.13" rpy="0 0 0"/>
      <geometry><box size="0.055 0.24 0.22"/></geometry>
    </collision>
  </link>
  <joint name="head_camera" type="fixed">
    <parent link="head"/>
    <child link="head_camera"/>
    <origin xyz="0.0228027 0 0.216572" rpy="-2.1293 0 -1.57079632679"/>
  </joint>
  <link name="head_camera">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <joint name="display_joint" type="fixed">
    <parent link="head"/>
    <child link="screen"/>
    <origin xyz="0.03 0 0.105" rpy="1.57079632679 0 1.57079632679"/>
  </joint>
  <link name="screen">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.24 0.14 0.002"/></geometry>
      <material name="screen_black"/>
    </visual>
  </link>

  <joint name="right_j1" type="revolute">
    <parent link="right_l0"/>
    <child link="right_l1"/>
    <origin xyz="0.081 0.05 0.237" rpy="-1.57079632679 1.57079632679 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.8095" upper="2.2736" effort="80.0" velocity="1.328"/>
  </joint>
  <link name="right_l1">
    <inertial>
      <origin xyz="-0.0030849 -0.026811 0.092521" rpy="0 0 0"/>
      <mass value="4.505"/>
      <inertia ixx="0.022398" ixy="-0.00023986" ixz="-0.00029362" iyy="0.014613" iyz="-0.0060875" izz="0.017295"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1225" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="sawyer_red"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.14"/></geometry>
      <material name="sawyer_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1225" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.14"/></geometry>
    </collision>
  </link>

  <joint name="right_j2" type="revolute">
    <parent link="right_l1"/>
    <child link="right_l2"/>
    <origin xyz="0 -0.14 0.1425" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0426" upper="3.0426" effort="40.0" velocity="1.957"/>
  </joint>
  <link name="right_l2">
    <inertial>
      <origin xyz="-0.00016044 -0.014967 0.13582" rpy="0 0 0"/>
      <mass value="1.745"/>
      <inertia ixx="0.025506" ixy="4.4101e-06" ixz="1.4955e-05" iyy="0.0253" iyz="-0.0033204" izz="0.0034179"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><capsule radius="0.053" length="0.204"/></geometry>
      <material name="sawyer_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><capsule radius="0.053" length="0.204"/></geometry>
    </collision>
  </link>

  <joint name="right_j3" type="revolute">
    <parent link="right_l2"/>
    <child link="right_l3"/>
    <origin xyz="0 -0.042 0.26" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0439" upper="3.0439" effort="40.0" velocity="1.957"/>
  </joint>
  <link name="right_l3">
    <inertial>
      <origin xyz="-0.0048135 -0.0281 -0.084154" rpy="0 0 0"/>
      <mass value="2.5097"/>
      <inertia ixx="0.01016" ixy="-9.7452e-06" ixz="0.00026624" iyy="0.0065685" iyz="0.0030316" izz="0.0069078"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.0345 -0.087" rpy="0 0 0"/>
      <geometry><box size="0.108 0.18 0.17"/></geometry>
      <material name="sawyer_red"/>
    </visual>
    <collision>
      <origin xyz="0 -0.0345 -0.087" rpy="0 0 0"/>
      <geometry><box size="0.108 0.18 0.17"/></geometry>
    </collision>
  </link>

  <joint name="right_j4" type="revolute">
    <parent link="right_l3"/>
    <child link="right_l4"/>
    <origin xyz="0 -0.125 -0.1265" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9761" upper="2.9761" effort="9.0" velocity="3.485"/>
  </joint>
  <link name="right_l4">
    <inertial>
      <origin xyz="-0.0018844 0.0069001 0.1341" rpy="0 0 0"/>
      <mass value="1.1136"/>
      <inertia ixx="0.013557" ixy="1.8109e-05" ixz="0.00013523" iyy="0.013555" iyz="0.0010561" izz="0.0013658"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.21"/></geometry>
      <material name="sawyer_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.21"/></geometry>
    </collision>
  </link>

  <joint name="right_j5" type="revolute">
    <parent link="right_l4"/>
    <child link="right_l5"/>
    <origin xyz="0 0.031 0.275" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9761" upper="2.9761" effort="9.0" velocity="3.485"/>
  </joint>
  <link name="right_l5">
    <inertial>
      <origin xyz="0.0061133 -0.023697 0.076416" rpy="0 0 0"/>
      <mass value="1.5625"/>
      <inertia ixx="0.0047328" ixy="0.00011526" ixz="4.6269e-05" iyy="0.0029676" iyz="-0.0011557" izz="0.0031762"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="sawyer_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <joint name="right_hand_camera" type="fixed">
    <parent link="right_l5"/>
    <child link="right_hand_camera"/>
    <origin xyz="0.039552 -0.033 0.0695" rpy="0 1.57079632679 0"/>
  </joint>
  <link name="right_hand_camera">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <joint name="right_wrist" type="fixed">
    <parent link="right_l5"/>
    <child link="right_wrist"/>
    <origin xyz="0 0 0.10541" rpy="1.57079632679 0 0"/>
  </joint>
  <link name="right_wrist">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>

  <joint name="right_j6" type="revolute">
    <parent link="right_l5"/>
    <child link="right_l6"/>
    <origin xyz="0 -0.11 0.1053" rpy="-1.57079632679 -0.17453 3.1416"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.7124" upper="4.7124" effort="9.0" velocity="4.545"/>
  </joint>
  <link name="right_l6">
    <inertial>
      <origin xyz="-8.0726e-06 0.0085838 -0.0049566" rpy="0 0 0"/>
      <mass value="0.3292"/>
      <inertia ixx="0.00031105" ixy="1.4771e-06" ixz="-3.7074e-07" iyy="0.00021549" iyz="-8.4533e-06" izz="0.00035976"/>
    </inertial>
    <visual>
      <origin xyz="0 0.015 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.05"/></geometry>
      <material name="sawyer_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0.015 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="right_hand" type="fixed">
    <parent link="right_l6"/>
    <child link="right_hand"/>
    <origin xyz="0 0 0.0245" rpy="0 0 1.570796"/>
  </joint>
  <link name="right_hand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.03"/></geometry>
      <material name="sawyer_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.03"/></geometry>
    </collision>
  </link>
</robot>
