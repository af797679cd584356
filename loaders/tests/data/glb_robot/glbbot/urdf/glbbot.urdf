<?xml version="1.0"?>
<!-- A two-link robot whose visuals are glTF meshes (tests/data/glb_robot/make_meshes.py). -->
<robot name="glbbot">
  <link name="base_link">
    <visual>
      <geometry><mesh filename="package://glbbot/meshes/parts.glb"/></geometry>
    </visual>
  </link>
  <link name="arm_link">
    <visual>
      <origin xyz="0 0 0.3"/>
      <geometry><mesh filename="package://glbbot/meshes/parts.gltf" scale="2 2 2"/></geometry>
    </visual>
  </link>
  <joint name="lift" type="prismatic">
    <parent link="base_link"/>
    <child link="arm_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.5" effort="1" velocity="1"/>
  </joint>
</robot>
