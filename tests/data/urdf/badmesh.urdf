<?xml version="1.0"?>
<!-- Collision meshes that cannot be used: a missing file, an unreadable file, an unknown
     package. Each test picks the chain through one of them. -->
<robot name="badmesh">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="missing"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="missing">
    <collision><geometry><mesh filename="meshes/nowhere.stl"/></geometry></collision>
  </link>
  <joint name="j2" type="revolute">
    <parent link="base"/><child link="broken"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="broken">
    <collision><geometry><mesh filename="meshes/broken.stl"/></geometry></collision>
  </link>
  <joint name="j3" type="revolute">
    <parent link="base"/><child link="nopkg"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="nopkg">
    <collision><geometry><mesh filename="package://nopkg/meshes/x.stl"/></geometry></collision>
  </link>
</robot>
