<?xml version="1.0"?>
<!-- A spatial-looking planar four-bar in the vertical x-z plane, cut open at the coupler-rocker
     pin: the two marker links (fixed joints) coincide there and close the loop by a revolute
     joint about y (the closure is not URDF: loopdyn.load_urdf takes it as closures=[...]). -->
<robot name="four_bar">
  <link name="base"/>
  <link name="crank">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.00035" iyz="0" izz="0.00035"/>
    </inertial>
  </link>
  <link name="coupler">
    <inertial>
      <origin xyz="0.17 0.01 -0.005" rpy="0.1 -0.2 0.3"/>
      <mass value="0.7"/>
      <inertia ixx="0.0004" ixy="0.00001" ixz="-0.00002" iyy="0.007" iyz="0.00003" izz="0.0072"/>
    </inertial>
  </link>
  <link name="rocker">
    <inertial>
      <origin xyz="0.12 0 0.01" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0026" iyz="0" izz="0.0026"/>
    </inertial>
  </link>
  <link name="coupler_end"/>
  <link name="rocker_end"/>
  <joint name="crank_joint" type="revolute">
    <parent link="base"/><child link="crank"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-10" upper="10" effort="100" velocity="100"/>
  </joint>
  <joint name="coupler_joint" type="revolute">
    <parent link="crank"/><child link="coupler"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-10" upper="10" effort="100" velocity="100"/>
  </joint>
  <joint name="rocker_joint" type="revolute">
    <parent link="base"/><child link="rocker"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-10" upper="10" effort="100" velocity="100"/>
  </joint>
  <joint name="coupler_end_joint" type="fixed">
    <parent link="coupler"/><child link="coupler_end"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="rocker_end_joint" type="fixed">
    <parent link="rocker"/><child link="rocker_end"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
</robot>
