<?xml version="1.0"?>
<package format="2">
  <name>eqv_gripper</name>
  <version>0.1.0</version>
  <description>Flying parallel-jaw gripper for eqv_planner (own model; no drake_models needed).</description>
  <maintainer email="eqv-planner@example.com">eqv_planner</maintainer>
  <license>BSD-3-Clause</license>
</package>
