<?xml version="1.0"?>
<!-- Test arm for tests/test_urdf.py: five movable joints (revolute, unaligned axis,
     continuous, negative axis, a range that excludes 0) with fixed joints interleaved, every
     collision geometry, package:// and relative mesh paths, and branches off the chain. -->
<robot name="testarm">
  <link name="world"/>
  <joint name="mount" type="fixed">
    <parent link="world"/>
    <child link="base"/>
    <origin xyz="0.1 -0.2 0.05" rpy="0 0 0.3"/>
  </joint>
  <link name="base">
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0.2"/>
      <geometry><box size="0.3 0.2 0.04"/></geometry>
    </collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="10" velocity="2.0"/>
  </joint>
  <link name="l1">
    <collision>
      <origin xyz="0 0 0.1" rpy="0.3 0 0"/>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="l1_fix" type="fixed">
    <parent link="l1"/>
    <child link="l1b"/>
    <origin xyz="0.02 0 0.2" rpy="0 0.5 0"/>
  </joint>
  <link name="l1b">
    <collision>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1b"/>
    <child link="l2"/>
    <origin xyz="0 0.03 0.05" rpy="-1.5708 0 0"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="1.5"/>
  </joint>
  <link name="l2">
    <collision>
      <origin xyz="0.05 0 0.1" rpy="0 0.1 0.2"/>
      <geometry><mesh filename="package://testpkg/meshes/ell.obj" scale="0.5 0.5 1.0"/></geometry>
    </collision>
  </link>
  <joint name="j3" type="continuous">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0.4"/>
    <axis xyz="0 -1 0"/>
    <limit effort="10" velocity="3.0"/>
  </joint>
  <link name="l3">
    <collision>
      <origin xyz="0.1 0 0"/>
      <geometry><box size="0.2 0.06 0.05"/></geometry>
    </collision>
  </link>
  <joint name="l3_fix" type="fixed">
    <parent link="l3"/>
    <child link="l3b"/>
    <origin xyz="0.2 0 0" rpy="1.0 0 0"/>
  </joint>
  <link name="l3b"/>
  <joint name="l3b_fix" type="fixed">
    <parent link="l3b"/>
    <child link="l3c"/>
    <origin xyz="0 0 0.05" rpy="0 0 -0.7"/>
  </joint>
  <link name="l3c">
    <collision>
      <origin rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="j4" type="revolute">
    <parent link="l3c"/>
    <child link="l4"/>
    <origin xyz="0.05 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="2.5" effort="10" velocity="0"/>
  </joint>
  <link name="l4">
    <collision>
      <geometry><mesh filename="meshes/drum.stl"/></geometry>
    </collision>
  </link>
  <joint name="j5" type="revolute">
    <parent link="l4"/>
    <child link="l5"/>
    <origin xyz="0.2 0.01 0" rpy="0.3 0.2 0.1"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0.5" upper="2.0" effort="10" velocity="1.0"/>
  </joint>
  <link name="l5">
    <collision>
      <origin xyz="0.02 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.02" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="tool_fix" type="fixed">
    <parent link="l5"/>
    <child link="tool"/>
    <origin xyz="0 0 0.12" rpy="0.1 0.2 0.3"/>
  </joint>
  <link name="tool">
    <collision>
      <origin xyz="0 0 -0.05"/>
      <geometry><box size="0.04 0.04 0.1"/></geometry>
    </collision>
  </link>

  <!-- Off the chain. A sensor fixed to l4 rides with it; the rest hang on other joints. -->
  <joint name="sensor_fix" type="fixed">
    <parent link="l4"/>
    <child link="sensor"/>
    <origin xyz="0 0.05 0"/>
  </joint>
  <link name="sensor">
    <collision>
      <origin xyz="0.01 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="side" type="revolute">
    <parent link="l2"/>
    <child link="side_link"/>
    <origin xyz="0 0.1 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="side_link">
    <collision>
      <geometry><sphere radius="0.5"/></geometry>
    </collision>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="l3"/>
    <child link="slider"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.1" effort="1" velocity="1"/>
  </joint>
  <link name="slider"/>
  <joint name="float" type="floating">
    <parent link="base"/>
    <child link="floater"/>
  </joint>
  <link name="floater"/>
  <joint name="plane" type="planar">
    <parent link="l1"/>
    <child link="planer"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="planer"/>
</robot>
