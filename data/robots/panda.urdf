<?xml version="1.0"?>
<!--
  Franka Emika Panda, metrobot nominal model.

  Kinematics: manufacturer's published nominal parameters (Franka Emika
  documentation, modified/Craig DH):
      a      d      alpha   (a_{i-1}, alpha_{i-1})
    1 0      0.333  0
    2 0      0      -pi/2
    3 0      0.316  pi/2
    4 0.0825 0      pi/2
    5 -0.0825 0.384 -pi/2
    6 0      0      pi/2
    7 0.088  0      pi/2
    F 0      0.107  0        (flange, panda_link8)
  expressed in the franka_description joint layout (panda_link0..panda_link8,
  panda_joint1..panda_joint7 revolute about local z, panda_joint8 fixed).
  Joint limits, velocities and efforts: manufacturer's published values.

  The manufacturer's CAD meshes are replaced by primitives: each moving link
  (and the base) has simple cylinders used identically for <visual> and
  <collision>; inertials are plausible approximations (mass spread uniformly
  over those primitives), NOT identified dynamic parameters.
  panda_link8 is the flange frame (no geometry; tool/marker body attaches here).
-->
<robot name="panda">
  <material name="panda_white"><color rgba="0.9 0.9 0.9 1"/></material>
  <material name="panda_grey"><color rgba="0.35 0.35 0.38 1"/></material>

  <link name="panda_link0">
    <inertial>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <mass value="2.9"/>
      <inertia ixx="0.0106092" ixy="0" ixz="0" iyy="0.0106092" iyz="0" izz="0.011745"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.14"/></geometry>
      <material name="panda_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.14"/></geometry>
    </collision>
  </link>

  <link name="panda_link1">
    <inertial>
      <origin xyz="0 0 -0.1215" rpy="0 0 0"/>
      <mass value="3.9"/>
      <inertia ixx="0.0121449" ixy="0" ixz="0" iyy="0.0121449" iyz="0" izz="0.00702"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1215" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.163"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1215" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.163"/></geometry>
    </collision>
  </link>

  <link name="panda_link2">
    <inertial>
      <origin xyz="0 -0.0338 0" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.00978868" ixy="0" ixz="0" iyy="0.005832" iyz="0" izz="0.00935668"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="0 -0.065 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.065 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
    </collision>
  </link>

  <link name="panda_link3">
    <inertial>
      <origin xyz="0 0 -0.1175" rpy="0 0 0"/>
      <mass value="2.4"/>
      <inertia ixx="0.006365" ixy="0" ixz="0" iyy="0.006365" iyz="0" izz="0.00432"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.145"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.145"/></geometry>
    </collision>
  </link>

  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.035357 0.023571 0" rpy="0 0 0"/>
      <mass value="2.4"/>
      <inertia ixx="0.00627796" ixy="0.00266694" ixz="0" iyy="0.00873184" iyz="0" izz="0.00986694"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="-0.0825 0.055 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.09"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.0825 0.055 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.09"/></geometry>
    </collision>
  </link>

  <link name="panda_link5">
    <inertial>
      <origin xyz="0 0.020339 -0.214492" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.015932" ixy="0" ixz="0" iyy="0.0126557" iyz="-0.00491445" izz="0.0072096"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.245" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.11"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="0 0.08 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.15"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.245" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.11"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.08 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.15"/></geometry>
    </collision>
  </link>

  <link name="panda_link6">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.00462333" ixy="0" ixz="0" iyy="0.00462333" iyz="0" izz="0.00242"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.16"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.16"/></geometry>
    </collision>
  </link>

  <link name="panda_link7">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.00175" ixy="0" ixz="0" iyy="0.00175" iyz="0" izz="0.000875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.15"/></geometry>
      <material name="panda_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.15"/></geometry>
    </collision>
  </link>

  <!-- flange frame: panda_link7 + 0.107 m along z -->
  <link name="panda_link8"/>

  <joint name="panda_joint1" type="revolute">
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>

  <joint name="panda_joint2" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>

  <joint name="panda_joint3" type="revolute">
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>

  <joint name="panda_joint4" type="revolute">
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>

  <joint name="panda_joint5" type="revolute">
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>

  <joint name="panda_joint6" type="revolute">
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>

  <joint name="panda_joint7" type="revolute">
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>

  <joint name="panda_joint8" type="fixed">
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
  </joint>
</robot>
