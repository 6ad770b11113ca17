<?xml version="1.0"?>
<!-- A cabinet (0.4 deep, 0.5 wide, 0.4 tall; front +x, origin at the footprint centre) with one
     drawer on a prismatic joint and a bar handle (two posts + bar). Test model for
     eqv_planner.objects.external: welds its root to the world (the loader replaces that weld)
     and has a welded child link (carcass_top) that belongs to the carcass part. -->
<robot name="drawer_cabinet">
  <link name="world"/>
  <joint name="world_to_carcass" type="fixed">
    <parent link="world"/>
    <child link="carcass"/>
    <origin xyz="0.3 0 0.5" rpy="0 0 0.4"/>
  </joint>

  <link name="carcass">
    <inertial>
      <origin xyz="0 0 0.2"/>
      <mass value="5"/>
      <inertia ixx="0.17" ixy="0" ixz="0" iyy="0.13" iyz="0" izz="0.17"/>
    </inertial>
    <visual><origin xyz="-0.19 0 0.2"/><geometry><box size="0.02 0.5 0.4"/></geometry></visual>
    <collision name="back"><origin xyz="-0.19 0 0.2"/><geometry><box size="0.02 0.5 0.4"/></geometry></collision>
    <visual><origin xyz="0 -0.24 0.2"/><geometry><box size="0.4 0.02 0.4"/></geometry></visual>
    <collision name="side_l"><origin xyz="0 -0.24 0.2"/><geometry><box size="0.4 0.02 0.4"/></geometry></collision>
    <visual><origin xyz="0 0.24 0.2"/><geometry><box size="0.4 0.02 0.4"/></geometry></visual>
    <collision name="side_r"><origin xyz="0 0.24 0.2"/><geometry><box size="0.4 0.02 0.4"/></geometry></collision>
    <visual><origin xyz="0 0 0.01"/><geometry><box size="0.4 0.46 0.02"/></geometry></visual>
    <collision name="bottom"><origin xyz="0 0 0.01"/><geometry><box size="0.4 0.46 0.02"/></geometry></collision>
  </link>

  <link name="carcass_top">
    <inertial><mass value="0.5"/><inertia ixx="0.009" ixy="0" ixz="0" iyy="0.007" iyz="0" izz="0.015"/></inertial>
    <visual><geometry><box size="0.4 0.46 0.02"/></geometry></visual>
    <collision name="top"><geometry><box size="0.4 0.46 0.02"/></geometry></collision>
  </link>
  <joint name="top_weld" type="fixed">
    <parent link="carcass"/>
    <child link="carcass_top"/>
    <origin xyz="0 0 0.39"/>
  </joint>

  <!-- Drawer frame: at the carcass's front plane, mid-height; +x pulls it out. -->
  <link name="drawer">
    <inertial>
      <origin xyz="-0.15 0 -0.05"/>
      <mass value="1"/>
      <inertia ixx="0.026" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.027"/>
    </inertial>
    <visual><origin xyz="-0.01 0 0"/><geometry><box size="0.02 0.44 0.34"/></geometry></visual>
    <collision name="front"><origin xyz="-0.01 0 0"/><geometry><box size="0.02 0.44 0.34"/></geometry></collision>
    <visual><origin xyz="-0.19 0 -0.15"/><geometry><box size="0.34 0.42 0.01"/></geometry></visual>
    <collision name="tray_bottom"><origin xyz="-0.19 0 -0.15"/><geometry><box size="0.34 0.42 0.01"/></geometry></collision>
    <visual><origin xyz="-0.355 0 -0.1"/><geometry><box size="0.01 0.42 0.1"/></geometry></visual>
    <collision name="tray_back"><origin xyz="-0.355 0 -0.1"/><geometry><box size="0.01 0.42 0.1"/></geometry></collision>
    <visual><origin xyz="0.015 -0.1 0"/><geometry><box size="0.03 0.01 0.01"/></geometry></visual>
    <collision name="handle_post0"><origin xyz="0.015 -0.1 0"/><geometry><box size="0.03 0.01 0.01"/></geometry></collision>
    <visual><origin xyz="0.015 0.1 0"/><geometry><box size="0.03 0.01 0.01"/></geometry></visual>
    <collision name="handle_post1"><origin xyz="0.015 0.1 0"/><geometry><box size="0.03 0.01 0.01"/></geometry></collision>
    <visual><origin xyz="0.037 0 0"/><geometry><box size="0.014 0.24 0.014"/></geometry></visual>
    <collision name="handle_bar"><origin xyz="0.037 0 0"/><geometry><box size="0.014 0.24 0.014"/></geometry></collision>
  </link>
  <joint name="drawer_joint" type="prismatic">
    <parent link="carcass"/>
    <child link="drawer"/>
    <origin xyz="0.2 0 0.2"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.3" effort="100" velocity="1"/>
    <dynamics damping="2"/>
  </joint>
</robot>
