<?xml version="1.0"?>
<!-- A revolute joint without <limit>: rejected (continuous is the type for an unlimited joint). -->
<robot name="nolimit">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="l1"/>
  <joint name="elbow" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="l2"/>
</robot>
