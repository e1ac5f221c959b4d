<?xml version="1.0"?>
<!--
  Rethink electric gripper with standard narrow fingers (open), on the Sawyer flange.

  A fragment that marl_switch.sim.sawyer appends to sawyer.urdf (as Rethink's
  sawyer.urdf.xacro includes rethink_electric_gripper.xacro); it is not loaded alone.
  Lengths along the flange axis follow the facts sheet section 5: right_gripper_tip =
  right_hand + 0.13562 m (connector plate 0.0151 + gripper base 0.04552 + standard narrow
  finger 0.075; the -0.005 / +0.005 offsets of the xacros cancel). The base's 0.3 kg is
  the xacro's; the base's 0.1 m width and 0.029 m radius follow its collision cylinder.
  Other sizes and masses are primitive estimates (intera_common a298fec carries meshes only).
  Sources: RethinkRobotics/intera_common intera_tools_description (Apache-2.0).
-->
<robot name="electric_gripper">
  <material name="gripper_black"><color rgba="0.12 0.12 0.13 1"/></material>
  <material name="gripper_silver"><color rgba="0.7 0.7 0.72 1"/></material>
  <joint name="right_connector_plate_base" type="fixed">
    <parent link="right_hand"/>
    <child link="right_connector_plate_base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_connector_plate_base">
    <inertial>
      <origin xyz="0 0 0.00755" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="2e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="4e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.00755" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.0151"/></geometry>
      <material name="gripper_silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.00755" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.0151"/></geometry>
    </collision>
  </link>
  <joint name="right_gripper_base" type="fixed">
    <parent link="right_connector_plate_base"/>
    <child link="right_gripper_base"/>
    <origin xyz="0 0 0.0151" rpy="0 0 0"/>
  </joint>
  <link name="right_gripper_base">
    <inertial>
      <origin xyz="0 0 0.02276" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="3e-04" ixy="0" ixz="0" iyy="1e-04" iyz="0" izz="3e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02276" rpy="0 0 0"/>
      <geometry><box size="0.058 0.1 0.04552"/></geometry>
      <material name="gripper_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02276" rpy="0 0 0"/>
      <geometry><box size="0.058 0.1 0.04552"/></geometry>
    </collision>
  </link>
  <joint name="right_gripper_l_finger_joint" type="fixed">
    <parent link="right_gripper_base"/>
    <child link="right_gripper_l_finger"/>
    <origin xyz="0 0.032 0.04552" rpy="0 0 0"/>
  </joint>
  <link name="right_gripper_l_finger">
    <inertial>
      <origin xyz="0 0 0.0375" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.075"/></geometry>
      <material name="gripper_silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.075"/></geometry>
    </collision>
  </link>
  <joint name="right_gripper_r_finger_joint" type="fixed">
    <parent link="right_gripper_base"/>
    <child link="right_gripper_r_finger"/>
    <origin xyz="0 -0.032 0.04552" rpy="0 0 0"/>
  </joint>
  <link name="right_gripper_r_finger">
    <inertial>
      <origin xyz="0 0 0.0375" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.075"/></geometry>
      <material name="gripper_silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.075"/></geometry>
    </collision>
  </link>
  <joint name="right_gripper_tip" type="fixed">
    <parent link="right_gripper_base"/>
    <child link="right_gripper_tip"/>
    <origin xyz="0 0 0.12052" rpy="0 0 0"/>
  </joint>
  <link name="right_gripper_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
</robot>
