<?xml version="1.0"?>
<robot name="human28">
  <link name="torso">
    <inertial><mass value="30.0"/><origin xyz="0 0 0"/><inertia ixx="0.3" iyy="0.3" izz="0.3" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.26" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.11 0.165 0.32"/></geometry></visual>
    <collision><origin xyz="0 0 0.26" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.11 0.165 0.32"/></geometry></collision>
  </link>
  <link name="head">
    <inertial><mass value="5.0"/><origin xyz="0 0 0"/><inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.015 0 0.12" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.1 0.08 0.12"/></geometry></visual>
    <collision><origin xyz="0.015 0 0.12" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.1 0.08 0.12"/></geometry></collision>
  </link>
  <joint name="neck" type="fixed"><parent link="torso"/><child link="head"/><origin xyz="0 0 0.57" rpy="0 0 0"/></joint>
  <link name="left_upper_arm">
    <inertial><mass value="2.0"/><origin xyz="0 0 0"/><inertia ixx="0.02" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.145" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.05 0.05 0.165"/></geometry></visual>
    <collision><origin xyz="0 0 -0.145" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.05 0.05 0.165"/></geometry></collision>
  </link>
  <link name="left_forearm">
    <inertial><mass value="1.5"/><origin xyz="0 0 0"/><inertia ixx="0.015" iyy="0.015" izz="0.015" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.125" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.04 0.04 0.145"/></geometry></visual>
    <collision><origin xyz="0 0 -0.125" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.04 0.04 0.145"/></geometry></collision>
  </link>
  <link name="left_hand">
    <inertial><mass value="0.5"/><origin xyz="0 0 0"/><inertia ixx="0.005" iyy="0.005" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.08" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.045 0.02 0.085"/></geometry></visual>
    <collision><origin xyz="0 0 -0.08" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.045 0.02 0.085"/></geometry></collision>
  </link>
  <link name="left_thigh">
    <inertial><mass value="8.0"/><origin xyz="0 0 0"/><inertia ixx="0.08" iyy="0.08" izz="0.08" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.21" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.075 0.075 0.24"/></geometry></visual>
    <collision><origin xyz="0 0 -0.21" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.075 0.075 0.24"/></geometry></collision>
  </link>
  <link name="left_calf">
    <inertial><mass value="4.0"/><origin xyz="0 0 0"/><inertia ixx="0.04" iyy="0.04" izz="0.04" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.215" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.055 0.055 0.24"/></geometry></visual>
    <collision><origin xyz="0 0 -0.215" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.055 0.055 0.24"/></geometry></collision>
  </link>
  <link name="left_shoulder_link1">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="left_shoulder_flexion" type="revolute">
    <parent link="torso"/><child link="left_shoulder_link1"/>
    <origin xyz="0 0.19 0.50" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.0" upper="3.0" effort="100" velocity="10"/>
  </joint>
  <link name="left_shoulder_link2">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="left_shoulder_abduction" type="revolute">
    <parent link="left_shoulder_link1"/><child link="left_shoulder_link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="2.8" effort="100" velocity="10"/>
  </joint>
  <joint name="left_shoulder_rotation" type="revolute">
    <parent link="left_shoulder_link2"/><child link="left_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" effort="100" velocity="10"/>
  </joint>
  <link name="left_elbow_link1">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="left_elbow_flexion" type="revolute">
    <parent link="left_upper_arm"/><child link="left_elbow_link1"/>
    <origin xyz="0 0 -0.29" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="2.6" effort="100" velocity="10"/>
  </joint>
  <joint name="left_elbow_pronation" type="revolute">
    <parent link="left_elbow_link1"/><child link="left_forearm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="10"/>
  </joint>
  <link name="left_wrist_link1">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="left_wrist_flexion" type="revolute">
    <parent link="left_forearm"/><child link="left_wrist_link1"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/><axis xyz="-1 0 0"/>
    <limit lower="-1.2" upper="1.2" effort="100" velocity="10"/>
  </joint>
  <joint name="left_wrist_deviation" type="revolute">
    <parent link="left_wrist_link1"/><child link="left_hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="100" velocity="10"/>
  </joint>
  <link name="left_hip_link1">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="left_hip_flexion" type="revolute">
    <parent link="torso"/><child link="left_hip_link1"/>
    <origin xyz="0 0.09 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.5" upper="2.0" effort="100" velocity="10"/>
  </joint>
  <link name="left_hip_link2">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="left_hip_abduction" type="revolute">
    <parent link="left_hip_link1"/><child link="left_hip_link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.8" effort="100" velocity="10"/>
  </joint>
  <joint name="left_hip_rotation" type="revolute">
    <parent link="left_hip_link2"/><child link="left_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="100" velocity="10"/>
  </joint>
  <joint name="left_knee_flexion" type="revolute">
    <parent link="left_thigh"/><child link="left_calf"/>
    <origin xyz="0 0 -0.42" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.4" effort="100" velocity="10"/>
  </joint>
  <link name="right_upper_arm">
    <inertial><mass value="2.0"/><origin xyz="0 0 0"/><inertia ixx="0.02" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.145" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.05 0.05 0.165"/></geometry></visual>
    <collision><origin xyz="0 0 -0.145" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.05 0.05 0.165"/></geometry></collision>
  </link>
  <link name="right_forearm">
    <inertial><mass value="1.5"/><origin xyz="0 0 0"/><inertia ixx="0.015" iyy="0.015" izz="0.015" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.125" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.04 0.04 0.145"/></geometry></visual>
    <collision><origin xyz="0 0 -0.125" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.04 0.04 0.145"/></geometry></collision>
  </link>
  <link name="right_hand">
    <inertial><mass value="0.5"/><origin xyz="0 0 0"/><inertia ixx="0.005" iyy="0.005" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.08" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.045 0.02 0.085"/></geometry></visual>
    <collision><origin xyz="0 0 -0.08" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.045 0.02 0.085"/></geometry></collision>
  </link>
  <link name="right_thigh">
    <inertial><mass value="8.0"/><origin xyz="0 0 0"/><inertia ixx="0.08" iyy="0.08" izz="0.08" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.21" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.075 0.075 0.24"/></geometry></visual>
    <collision><origin xyz="0 0 -0.21" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.075 0.075 0.24"/></geometry></collision>
  </link>
  <link name="right_calf">
    <inertial><mass value="4.0"/><origin xyz="0 0 0"/><inertia ixx="0.04" iyy="0.04" izz="0.04" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.215" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.055 0.055 0.24"/></geometry></visual>
    <collision><origin xyz="0 0 -0.215" rpy="0 0 0"/><geometry><mesh filename="meshes/unit_sphere.obj" scale="0.055 0.055 0.24"/></geometry></collision>
  </link>
  <link name="right_shoulder_link1">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="right_shoulder_flexion" type="revolute">
    <parent link="torso"/><child link="right_shoulder_link1"/>
    <origin xyz="0 -0.19 0.50" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.0" upper="3.0" effort="100" velocity="10"/>
  </joint>
  <link name="right_shoulder_link2">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="right_shoulder_abduction" type="revolute">
    <parent link="right_shoulder_link1"/><child link="right_shoulder_link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="-1 0 0"/>
    <limit lower="-0.6" upper="2.8" effort="100" velocity="10"/>
  </joint>
  <joint name="right_shoulder_rotation" type="revolute">
    <parent link="right_shoulder_link2"/><child link="right_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 -1"/>
    <limit lower="-1.6" upper="1.6" effort="100" velocity="10"/>
  </joint>
  <link name="right_elbow_link1">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="right_elbow_flexion" type="revolute">
    <parent link="right_upper_arm"/><child link="right_elbow_link1"/>
    <origin xyz="0 0 -0.29" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="2.6" effort="100" velocity="10"/>
  </joint>
  <joint name="right_elbow_pronation" type="revolute">
    <parent link="right_elbow_link1"/><child link="right_forearm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 -1"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="10"/>
  </joint>
  <link name="right_wrist_link1">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="right_wrist_flexion" type="revolute">
    <parent link="right_forearm"/><child link="right_wrist_link1"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1.2" upper="1.2" effort="100" velocity="10"/>
  </joint>
  <joint name="right_wrist_deviation" type="revolute">
    <parent link="right_wrist_link1"/><child link="right_hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="100" velocity="10"/>
  </joint>
  <link name="right_hip_link1">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="right_hip_flexion" type="revolute">
    <parent link="torso"/><child link="right_hip_link1"/>
    <origin xyz="0 -0.09 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.5" upper="2.0" effort="100" velocity="10"/>
  </joint>
  <link name="right_hip_link2">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="right_hip_abduction" type="revolute">
    <parent link="right_hip_link1"/><child link="right_hip_link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="-1 0 0"/>
    <limit lower="-0.5" upper="0.8" effort="100" velocity="10"/>
  </joint>
  <joint name="right_hip_rotation" type="revolute">
    <parent link="right_hip_link2"/><child link="right_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 -1"/>
    <limit lower="-0.7" upper="0.7" effort="100" velocity="10"/>
  </joint>
  <joint name="right_knee_flexion" type="revolute">
    <parent link="right_thigh"/><child link="right_calf"/>
    <origin xyz="0 0 -0.42" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.4" effort="100" velocity="10"/>
  </joint>
</robot>
