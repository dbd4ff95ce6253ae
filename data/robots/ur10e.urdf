<?xml version="1.0"?>
<!--
  Universal Robots UR10e, metrobot nominal model.

  Kinematics: manufacturer's published nominal standard DH parameters
  (Universal Robots "DH parameters for calculations of kinematics and dynamics"):
      d1 = 0.1807, a2 = -0.6127, a3 = -0.57155, d4 = 0.17415, d5 = 0.11985,
      d6 = 0.11655, alpha = [pi/2, 0, 0, pi/2, -pi/2, 0]
  expressed in the ur_description frame layout (base_link -> base_link_inertia
  rotated pi about z = DH base frame, ..., wrist_3_link -> flange -> tool0).
  The -d5*cos(pi/2) / -d6*cos(pi/2) z terms of ur_description are written as 0.
  Joint limits, velocities and efforts: manufacturer's published values.

  The manufacturer's CAD meshes are replaced by primitives: each moving link
  (and the base) has simple cylinders used identically for <visual> and
  <collision>; masses are the published link masses, inertia tensors are
  approximations (mass spread uniformly over those primitives).
  Tool link: tool0 (tool/marker body attaches here).
-->
<robot name="ur10e">
  <material name="ur_blue"><color rgba="0.45 0.65 0.8 1"/></material>
  <material name="ur_grey"><color rgba="0.75 0.75 0.75 1"/></material>
  <material name="ur_dark"><color rgba="0.2 0.2 0.2 1"/></material>

  <link name="base_link"/>

  <link name="base_link_inertia">
    <inertial>
      <origin xyz="0 0 0.0425" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.0105083" ixy="0" ixz="0" iyy="0.0105083" iyz="0" izz="0.0162"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.085"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.085"/></geometry>
    </collision>
  </link>

  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0 -0.0125" rpy="0 0 0"/>
      <mass value="7.369"/>
      <inertia ixx="0.029169" ixy="0" ixz="0" iyy="0.029169" iyz="0" izz="0.0207253"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.175"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.175"/></geometry>
    </collision>
  </link>

  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.290789 0 0.171012" rpy="0 0 0"/>
      <mass value="13.051"/>
      <inertia ixx="0.0435931" ixy="0" ixz="0.0174846" iyy="0.685514" iyz="0" izz="0.678627"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.19"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.305 0 0.176" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.075" length="0.49"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.6127 0 0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.15"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.19"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.305 0 0.176" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.075" length="0.49"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.6127 0 0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.15"/></geometry>
    </collision>
  </link>

  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.276347 0 0.052785" rpy="0 0 0"/>
      <mass value="3.989"/>
      <inertia ixx="0.0122811" ixy="0" ixz="0.013479" iyy="0.170433" iyz="0" izz="0.164779"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.275 0 0.0393" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.45"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.57155 0 0.11" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.22"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.275 0 0.0393" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.45"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.57155 0 0.11" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.22"/></geometry>
    </collision>
  </link>

  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 -0.102425 0" rpy="0 0 0"/>
      <mass value="2.1"/>
      <inertia ixx="0.00379094" ixy="0" ixz="0" iyy="0.00212625" iyz="0" izz="0.00379094"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.102425 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12485"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 -0.102425 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12485"/></geometry>
    </collision>
  </link>

  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0.0275 0" rpy="0 0 0"/>
      <mass value="1.98"/>
      <inertia ixx="0.0044715" ixy="0" ixz="0" iyy="0.00200475" iyz="0" izz="0.0044715"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0275 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.145"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0.0275 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.145"/></geometry>
    </collision>
  </link>

  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <mass value="0.615"/>
      <inertia ixx="0.0002665" ixy="0" ixz="0" iyy="0.0002665" iyz="0" izz="0.000492"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.02"/></geometry>
      <material name="ur_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.02"/></geometry>
    </collision>
  </link>

  <link name="flange"/>
  <link name="tool0"/>

  <joint name="base_link-base_link_inertia" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
    <parent link="base_link"/>
    <child link="base_link_inertia"/>
  </joint>

  <joint name="shoulder_pan_joint" type="revolute">
    <origin xyz="0 0 0.1807" rpy="0 0 0"/>
    <parent link="base_link_inertia"/>
    <child link="shoulder_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330" velocity="2.0944"/>
  </joint>

  <joint name="shoulder_lift_joint" type="revolute">
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330" velocity="2.0944"/>
  </joint>

  <joint name="elbow_joint" type="revolute">
    <origin xyz="-0.6127 0 0" rpy="0 0 0"/>
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.1416"/>
  </joint>

  <joint name="wrist_1_joint" type="revolute">
    <origin xyz="-0.57155 0 0.17415" rpy="0 0 0"/>
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56" velocity="3.1416"/>
  </joint>

  <joint name="wrist_2_joint" type="revolute">
    <origin xyz="0 -0.11985 0" rpy="1.5707963267948966 0 0"/>
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56" velocity="3.1416"/>
  </joint>

  <joint name="wrist_3_joint" type="revolute">
    <origin xyz="0 0.11655 0" rpy="1.5707963267948966 3.141592653589793 3.141592653589793"/>
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56" velocity="3.1416"/>
  </joint>

  <joint name="wrist_3-flange" type="fixed">
    <origin xyz="0 0 0" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
    <parent link="wrist_3_link"/>
    <child link="flange"/>
  </joint>

  <joint name="flange-tool0" type="fixed">
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
    <parent link="flange"/>
    <child link="tool0"/>
  </joint>
</robot>
