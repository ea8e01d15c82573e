"""Small user models for the tests of mission/vehicles/spacecraft_model.py and its checks: a
spatial URDF and a planar SDF whose bases float free (no base joints), with a two-joint arm, a
mount frame and a tool frame, and the scenario files that name them (paths relative to the
scenario file). Tests break them one part at a time."""

from __future__ import annotations

from pathlib import Path

import yaml

# Hub 10 kg (a 0.3 m cube); mount 0.15 m out on +x (welded link `mount`); arm: `yaw` (z) and
# `pitch` (y), links 0.2 m (0.5 kg, 0.3 kg), effort 0.2 N m; tool 0.2 m past the pitch joint.
PROBE_URDF = """<?xml version="1.0"?>
<robot name="probe">
  <link name="hub">
    <inertial><mass value="10.0"/><inertia ixx="0.15" iyy="0.15" izz="0.15" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual name="hull"><geometry><box size="0.3 0.3 0.3"/></geometry></visual>
    <collision name="hull"><geometry><box size="0.3 0.3 0.3"/></geometry></collision>
  </link>
  <link name="mount"/>
  <joint name="mount_weld" type="fixed">
    <parent link="hub"/><child link="mount"/><origin xyz="0.15 0 0"/>
  </joint>
  <link name="upper">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.5"/><inertia ixx="1e-6" iyy="0.0017" izz="0.0017" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="yaw" type="revolute">
    <parent link="mount"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="0.2" velocity="1"/>
  </joint>
  <link name="lower">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.3"/><inertia ixx="1e-6" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="pitch" type="revolute">
    <parent link="upper"/><child link="lower"/><origin xyz="0.2 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="0.2" velocity="1"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_weld" type="fixed">
    <parent link="lower"/><child link="tool"/><origin xyz="0.2 0 0"/>
  </joint>
  <transmission name="yaw_tr"><type>transmission_interface/SimpleTransmission</type>
    <joint name="yaw"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="yaw_motor"><mechanicalReduction>1</mechanicalReduction></actuator></transmission>
  <transmission name="pitch_tr"><type>transmission_interface/SimpleTransmission</type>
    <joint name="pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="pitch_motor"><mechanicalReduction>1</mechanicalReduction></actuator></transmission>
</robot>
"""
PROBE_MASS = 10.8  # [kg] hub and arm

# Planar: a 6 kg body floating free (the vehicle adds the planar joint), arm about z.
PROBE_SDF = """<?xml version="1.0"?>
<sdf version="1.9">
  <model name="planar_probe">
    <link name="deck">
      <inertial><mass>6.0</mass><inertia><ixx>0.02</ixx><iyy>0.02</iyy><izz>0.04</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
      <visual name="hull"><geometry><box><size>0.2 0.2 0.1</size></box></geometry></visual>
    </link>
    <link name="link_a">
      <pose>0.1 0 0.08 0 0 0</pose>
      <inertial><pose>0.05 0 0 0 0 0</pose><mass>0.1</mass><inertia><ixx>1e-6</ixx><iyy>1e-4</iyy><izz>1e-4</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
    </link>
    <joint name="a" type="revolute">
      <parent>deck</parent><child>link_a</child>
      <axis><xyz>0 0 1</xyz><limit><lower>-2.5</lower><upper>2.5</upper><effort>0.04</effort></limit></axis>
    </joint>
    <link name="link_b">
      <pose relative_to="link_a">0.1 0 0 0 0 0</pose>
      <inertial><pose>0.05 0 0 0 0 0</pose><mass>0.1</mass><inertia><ixx>1e-6</ixx><iyy>1e-4</iyy><izz>1e-4</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
    </link>
    <joint name="b" type="revolute">
      <parent>link_a</parent><child>link_b</child>
      <axis><xyz>0 0 1</xyz><limit><lower>-2.5</lower><upper>2.5</upper><effort>0.04</effort></limit></axis>
    </joint>
    <frame name="grip" attached_to="link_b"><pose>0.1 0 0 0 0 0</pose></frame>
  </model>
</sdf>
"""


def spatial_scenario(model: str = "probe.urdf", **spacecraft) -> dict:
    craft = {
        "model": model,
        "base_body": "hub",
        "arm_joints": ["yaw", "pitch"],
        "tool_frame": "tool",
        "mount_frame": "mount",
        "stowed_joints_deg": [0.0, -90.0],
        "body_radius": 0.5,
    }
    return {
        "name": "probe",
        "vehicle": "spatial",
        "spacecraft": {**craft, **spacecraft},
        "start": {"position": [0.0, 0.0, 0.0], "attitude": [0.0, 0.0, 0.0]},
        "tasks": [{"id": 1, "position": [1.5, 0.5, 0.2]}, {"id": 2, "position": [-1.0, 1.5, 0.0]}],
    }


def planar_scenario(model: str = "probe.sdf", **spacecraft) -> dict:
    craft = {
        "model": model,
        "base_body": "deck",
        "arm_joints": ["a", "b"],
        "tool_frame": "grip",
        "mount_offset": 0.1,
        "stowed_joints_deg": [130.0, -130.0],
        "body_radius": 0.17,  # the stowed grip lies 0.156 m out
        "mass": 7.0,
        "inertia": 0.06,
    }
    return {
        "name": "planar_probe",
        "vehicle": "planar",
        "spacecraft": {**craft, **spacecraft},
        "start": {"position": [-1.0, 0.0], "attitude": 0.0},
        "tasks": [{"id": 1, "position": [1.0, 0.5]}, {"id": 2, "position": [0.0, -0.8]}],
    }


def write_model(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def write_scenario(folder: Path, data: dict, name: str = "scenario.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
