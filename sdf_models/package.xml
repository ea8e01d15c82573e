<?xml version="1.0"?>
<package format="2">
  <name>spacecraft_missions</name>
  <version>0.1.0</version>
  <description>SDF models for the multi-target spacecraft mission planner: the planar
    air-bearing spacecraft with its manipulator, debris targets.</description>
  <maintainer email="dev@example.invalid">spacecraft-missions developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
