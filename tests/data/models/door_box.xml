<!-- A box (0.3 deep, 0.4 wide, 0.4 tall; front +x, origin at the footprint centre) with a door
     hinged on its -y edge and a vertical bar handle, all geometry from STL meshes. Test model for
     eqv_planner.objects.external: the test writes meshes/unit_box.stl (a 1 m cube centred at its
     origin) next to a copy of this file; each asset scales it. The top-level body has no
     <freejoint>, so Drake welds it to the world (the loader replaces that weld). -->
<mujoco model="door_box">
  <compiler angle="degree" meshdir="meshes"/>
  <default>
    <default class="post"><mesh scale="0.03 0.01 0.01"/></default>
  </default>
  <asset>
    <mesh name="back" file="unit_box.stl" scale="0.02 0.4 0.4"/>
    <mesh name="side" file="unit_box.stl" scale="0.3 0.02 0.4"/>
    <mesh name="cover" file="unit_box.stl" scale="0.3 0.36 0.02"/>
    <mesh name="door_panel" file="unit_box.stl" scale="0.02 0.4 0.4"/>
    <mesh name="post" class="post" file="unit_box.stl"/>
    <mesh name="bar" file="unit_box.stl" scale="0.014 0.014 0.2"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <body name="carcass">
      <inertial pos="0 0 0.2" mass="4" diaginertia="0.11 0.09 0.09"/>
      <geom name="back" type="mesh" mesh="back" pos="-0.14 0 0.2"/>
      <geom name="side_l" type="mesh" mesh="side" pos="0 -0.19 0.2"/>
      <geom name="side_r" type="mesh" mesh="side" pos="0 0.19 0.2"/>
      <geom name="bottom" type="mesh" mesh="cover" pos="0 0 0.01"/>
      <geom name="top" type="mesh" mesh="cover" pos="0 0 0.39"/>
      <!-- Door frame on the hinge line: the front plane's -y edge, mid-height. -->
      <body name="door" pos="0.16 -0.2 0.2">
        <joint name="door_hinge" type="hinge" axis="0 0 -1" range="0 100" damping="0.5"/>
        <inertial pos="0 0.2 0" mass="1.5" diaginertia="0.04 0.02 0.02"/>
        <geom name="panel" type="mesh" mesh="door_panel" pos="0 0.2 0"/>
        <geom name="handle_post0" type="mesh" mesh="post" pos="0.025 0.36 -0.08"/>
        <geom name="handle_post1" type="mesh" mesh="post" pos="0.025 0.36 0.08"/>
        <geom name="handle_bar" type="mesh" mesh="bar" pos="0.047 0.36 0"/>
        <!-- A child body without a joint: welded to the door, part of the door part. -->
        <body name="door_trim" pos="0 0.02 0">
          <inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
          <geom name="trim" type="box" size="0.012 0.01 0.19"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
