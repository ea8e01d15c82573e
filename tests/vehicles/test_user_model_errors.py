"""Every missing, misnamed or inconsistent part of a user's model is refused when the scenario
loads, with one line naming the scenario file, the field and (for a part of the model) the model
file, never a Drake traceback (docs/method.md, section 12.3).

Each case breaks the probe of tests/vehicles/user_models.py in one place: `modify(folder, data)`
writes the model files it needs and returns the scenario data.
"""

from __future__ import annotations

import re

import pytest

from mission.errors import ScenarioError
from mission.scenario.loading import load_scenario
from mission.vehicles.models import MODELS_DIR
from tests.cli_helpers import run_mission
from tests.vehicles.user_models import (
    PROBE_SDF,
    PROBE_URDF,
    planar_scenario,
    spatial_scenario,
    write_model,
    write_scenario,
)

WORLD_WELD = '<joint name="bolted" type="fixed"><parent link="world"/><child link="hub"/></joint>'
SPIN = (
    '<joint name="spin" type="continuous"><parent link="world"/><child link="hub"/>'
    '<axis xyz="0 0 1"/></joint>'
)
ANTENNA = """<link name="antenna"><inertial><mass value="0.1"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="antenna_slide" type="prismatic"><parent link="hub"/><child link="antenna"/><axis xyz="0 0 1"/><limit lower="0" upper="0.2" effort="1" velocity="1"/></joint>
"""


def probe(text: str = PROBE_URDF, name: str = "probe.urdf", **spacecraft):
    """A case's `modify`: the probe (or `text`) as `name`, the scenario with `spacecraft`."""

    def modify(folder):
        write_model(folder, name, text)
        return spatial_scenario(name, **spacecraft)

    return modify


def edited(old: str, new: str, **spacecraft):
    assert old in PROBE_URDF
    return probe(PROBE_URDF.replace(old, new, 1), **spacecraft)


def with_tail(tail: str, **spacecraft):
    return edited("</robot>", tail + "\n</robot>", **spacecraft)


def without(key: str):
    def modify(folder):
        write_model(folder, "probe.urdf", PROBE_URDF)
        data = spatial_scenario()
        del data["spacecraft"][key]
        return data

    return modify


def spatial_chain_offset(folder):
    """This project's spatial SDF with the base 5 cm off the end of its own chain."""
    text = (MODELS_DIR / "spatial_spacecraft.sdf").read_text()
    text = text.replace(
        '<link name="base">', '<link name="base">\n      <pose>0.05 0 0 0 0 0</pose>'
    )
    write_model(folder, "offset.sdf", text)
    return spatial_scenario(
        "offset.sdf",
        base_body="base",
        arm_joints=["shoulder_yaw", "shoulder_pitch", "elbow_pitch"],
        mount_frame=None,
        mount_offset=0.2,
        stowed_joints_deg=[0.0, -80.0, 170.0],
    )


def planar_revolute_base(folder):
    text = PROBE_SDF.replace(
        '<link name="link_a">',
        '<joint name="pivot" type="revolute"><parent>world</parent><child>deck</child>'
        '<axis><xyz>0 0 1</xyz></axis></joint>\n    <link name="link_a">',
    )
    write_model(folder, "probe.sdf", text)
    return planar_scenario()


def planar_probe(**spacecraft):
    """A case's `modify`: the planar probe, the scenario with `spacecraft`."""

    def modify(folder):
        write_model(folder, "probe.sdf", PROBE_SDF)
        return planar_scenario(**spacecraft)

    return modify


def planar_arm_out_of_the_plane(folder):
    joint_b = "<parent>link_a</parent><child>link_b</child>\n      <axis><xyz>0 0 1</xyz>"
    assert joint_b in PROBE_SDF
    write_model(folder, "probe.sdf", PROBE_SDF.replace(joint_b, joint_b.replace("0 0 1", "0 1 0")))
    return planar_scenario()


def two_models(folder):
    body = PROBE_SDF.split('<sdf version="1.9">')[1].split("</sdf>")[0]
    world = f'<?xml version="1.0"?><sdf version="1.9"><world name="w">{body}{body.replace("planar_probe", "second")}</world></sdf>'
    write_model(folder, "probe.sdf", world)
    return planar_scenario()


# case: (modify, field, a fragment of the message, whether it names the model file)
CASES = {
    "model file missing": (
        lambda folder: spatial_scenario("no_such_probe.urdf"),
        "spacecraft.model",
        "no such file",
        True,
    ),
    "model neither SDF nor URDF": (
        probe(name="probe.xml"),
        "spacecraft.model",
        "neither an SDF",
        True,
    ),
    "model does not parse": (
        probe('<robot name="x"><link name="hub"><inertial></link></robot>'),
        "spacecraft.model",
        "probe.urdf does not parse",
        True,
    ),
    "unknown package": (
        lambda folder: spatial_scenario("package://nowhere/probe.urdf"),
        "spacecraft.model",
        "names the package 'nowhere'",
        False,
    ),
    "planar arm joint out of the plane": (
        planar_arm_out_of_the_plane,
        "spacecraft.arm_joints[1]",
        "in the world; the planar vehicle's arm joints must turn about z",
        True,
    ),
    # the planar composite's mass and Izz less the stowed arm's (0.2 kg) leave the base nothing
    "planar composite lighter than its arm": (
        planar_probe(mass=0.15),
        "spacecraft.mass",
        "0.15 kg is not above the 0.2 kg that the base of probe.sdf carries (its arm, and any "
        "body welded to it)",
        True,
    ),
    "planar composite Izz below its arm's": (
        planar_probe(inertia=1e-4),
        "spacecraft.inertia",
        "0.0001 kg m^2 is not above the 0.002183 kg m^2 that the base of probe.sdf carries",
        True,
    ),
    "a second root link": (
        with_tail(
            '<link name="stray"><inertial><mass value="0.1"/><inertia ixx="1e-5" iyy="1e-5" '
            'izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        ),
        "spacecraft.model",
        "the link 'stray' of probe.urdf floats free beside the base 'hub' (a second root link",
        True,
    ),  # fmt: skip
    "mesh file missing": (
        edited(
            '<visual name="hull"><geometry><box size="0.3 0.3 0.3"/></geometry></visual>',
            '<visual name="hull"><geometry><mesh filename="meshes/hull.obj"/></geometry></visual>',
        ),
        "spacecraft.model",
        "probe.urdf refers to meshes/hull.obj, and there is no",
        True,
    ),
    "mesh in an unknown package": (
        edited(
            '<visual name="hull"><geometry><box size="0.3 0.3 0.3"/></geometry></visual>',
            '<visual name="hull"><geometry><mesh filename="package://nopkg/h.obj"/></geometry>'
            "</visual>",
        ),
        "spacecraft.model",
        "refers to package://nopkg/h.obj, a package that spacecraft.packages does not give",
        True,
    ),
    "collision mesh Drake takes no hull of": (
        lambda folder: (
            (folder / "hull.stl").write_text("solid hull\nendsolid hull\n")
            and edited(
                '<collision name="hull"><geometry><box size="0.3 0.3 0.3"/></geometry></collision>',
                '<collision name="hull"><geometry><mesh filename="hull.stl"/></geometry></collision>',
            )(folder)
        ),
        "spacecraft.model",
        "probe.urdf: the collision mesh hull.stl is not one of .obj, .vtk, .gltf",
        True,
    ),
    "a link's mass not > 0": (
        edited('<mass value="10.0"/>', '<mass value="-10.0"/>'),
        "spacecraft.model",
        "probe.urdf (line 4): a link's mass or inertia cannot be physical, and Drake would fly a "
        "default in its place (While re-expressing as central inertia: condition 'mass > 0' "
        "failed.)",
        True,
    ),
    "a link's inertia not physical": (
        edited('ixx="0.15" iyy="0.15" izz="0.15"', 'ixx="0.15" iyy="0.15" izz="0.5"'),
        "spacecraft.model",
        "probe.urdf (line 4): a link's mass or inertia cannot be physical",
        True,
    ),
    "an arm link without inertia": (
        edited(
            '<inertial><origin xyz="0.1 0 0"/><mass value="0.3"/><inertia ixx="1e-6" '
            'iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>',
            "",
        ),
        "spacecraft.model",
        "probe.urdf: its mass matrix is singular (a joint moves no mass or inertia; give every "
        "link it carries an <inertial>): the joint 'pitch' moves none",
        True,
    ),
    "model a folder": (
        lambda folder: (folder / "probe.urdf").mkdir() or spatial_scenario("probe.urdf"),
        "spacecraft.model",
        "is a folder, not an SDF or URDF file",
        True,
    ),
    "package folder missing": (
        probe(packages={"vendor": "no_such_folder"}),
        "spacecraft.packages.vendor",
        "no such folder",
        False,
    ),
    "the model's own package folder missing": (  # not "no such file .../probe.urdf"
        lambda folder: spatial_scenario(
            "package://vendor/probe.urdf", packages={"vendor": "no_such_folder"}
        ),
        "spacecraft.packages.vendor",
        "no such folder",
        False,
    ),
    "model empty": (
        lambda folder: spatial_scenario(""),
        "spacecraft.model",
        "empty; name an SDF or URDF file",  # not "<the scenario's folder> is neither ..."
        False,
    ),
    "model not UTF-8": (  # latin-1 bytes, no declaration of it: said as for a scenario file
        lambda folder: (
            (folder / "probe.urdf").write_bytes(
                PROBE_URDF.replace("<robot", "<!-- r\u00e9sum\u00e9 --><robot", 1).encode("latin-1")
            )
            and spatial_scenario("probe.urdf")
        ),
        "spacecraft.model",
        "probe.urdf: not UTF-8 (nor declared another encoding); save it as UTF-8",
        True,
    ),
    "package folder a file": (
        probe(packages={"vendor": "probe.urdf"}),
        "spacecraft.packages.vendor",
        "probe.urdf is a file, not a folder",
        True,
    ),
    "no such base body": (probe(base_body="core"), "spacecraft.base_body", "no body 'core'", True),
    "base welded to the world": (
        with_tail(WORLD_WELD),
        "spacecraft.base_body",
        "welded to the world",
        True,
    ),
    "base on one revolute joint": (
        with_tail(SPIN),
        "spacecraft.base_body",
        "'spin' (revolute) from 'world'",
        True,
    ),
    "base hangs from another body": (
        probe(base_body="lower", mount_frame=None, mount_offset=0.1),
        "spacecraft.base_body",
        "hangs from 'hub'",
        True,
    ),
    "base chain misplaced": (spatial_chain_offset, "spacecraft.base_body", "do not place", True),
    "planar base on a revolute joint": (
        planar_revolute_base,
        "spacecraft.base_body",
        "'pivot' (revolute)",
        True,
    ),
    "two models in one file": (two_models, "spacecraft.model", "holds 2 models", True),
    "no such arm joint": (
        probe(arm_joints=["yaw", "elbow"]),
        "spacecraft.arm_joints[1]",
        "no joint 'elbow'",
        True,
    ),
    "arm joint not revolute": (
        edited('name="pitch" type="revolute"', 'name="pitch" type="prismatic"'),
        "spacecraft.arm_joints[1]",
        "'pitch' is a prismatic joint",
        True,
    ),
    "arm joint named twice": (
        probe(arm_joints=["yaw", "yaw"]),
        "spacecraft.arm_joints[1]",
        "named twice",
        False,
    ),
    "arm joints distal first": (
        probe(arm_joints=["pitch", "yaw"]),
        "spacecraft.arm_joints",
        "proximal first",
        True,
    ),
    "arm joint left out": (
        probe(arm_joints=["yaw"], stowed_joints_deg=[0.0]),
        "spacecraft.arm_joints",
        "'pitch' between the base and the tool frame",
        True,
    ),
    "arm joint off the tool's chain": (
        probe(tool_frame="upper"),
        "spacecraft.arm_joints[1]",
        "not between the base 'hub' and the tool frame 'upper'",
        True,
    ),
    "a joint neither base nor arm": (
        with_tail(ANTENNA),
        "spacecraft.arm_joints",
        "'antenna_slide' of probe.urdf is neither a base nor an arm joint",
        True,
    ),
    "no such tool frame": (
        probe(tool_frame="gripper"),
        "spacecraft.tool_frame",
        "no frame 'gripper'",
        True,
    ),
    "no such mount frame": (
        probe(mount_frame="shoulder"),
        "spacecraft.mount_frame",
        "no frame 'shoulder'",
        True,
    ),
    "mount frame off the +x axis": (
        edited('<origin xyz="0.15 0 0"/>', '<origin xyz="0.15 0.05 0"/>'),
        "spacecraft.mount_frame",
        "must lie on the base's +x axis",
        True,
    ),
    "mount frame on the arm": (
        probe(mount_frame="lower"),
        "spacecraft.mount_frame",
        "not fixed to the base 'hub'",
        True,
    ),
    "mount offset against the mount frame": (
        probe(mount_offset=0.2),
        "spacecraft.mount_offset",
        "the mount frame 'mount' of probe.urdf is 0.15 m",
        True,
    ),
    "stowed angles of the wrong count": (
        probe(stowed_joints_deg=[0.0]),
        "spacecraft.stowed_joints_deg",
        "expected 2 angles",
        False,
    ),
    "stowed beyond the model's limit": (
        probe(stowed_joints_deg=[0.0, 165.0]),
        "spacecraft.stowed_joints_deg[1]",
        "beyond the limits of 'pitch' in probe.urdf [-160.428, 160.428] deg",
        True,
    ),
    "stowed beyond an overridden limit": (
        probe(joint_limits_deg=[[-90, 90], [-80, 80]]),
        "spacecraft.stowed_joints_deg[1]",
        "-90.0 deg is beyond the limits of 'pitch'",
        True,
    ),
    "stowed arm beyond the keep-out radius": (
        probe(stowed_joints_deg=[0.0, 0.0]),
        "spacecraft.body_radius",
        "0.5 m, but the stowed arm's frame 'tool' of probe.urdf lies 0.550 m from the base's "
        "origin",
        True,
    ),
    "a collision shape beyond the keep-out radius": (  # an antenna's far rim at 0.510 m
        with_tail(
            '<link name="antenna"><collision name="antenna"><origin xyz="0 0.48 0"/>'
            '<geometry><cylinder radius="0.02" length="0.2"/></geometry></collision></link>\n'
            '<joint name="antenna_mount" type="fixed"><parent link="hub"/>'
            '<child link="antenna"/></joint>'
        ),
        "spacecraft.body_radius",
        "0.5 m, but the collision geometry 'antenna' of probe.urdf (arm stowed) reaches 0.510 m",
        True,
    ),
    "limits of the wrong count": (
        probe(joint_limits_deg=[[-90, 90]]),
        "spacecraft.joint_limits_deg",
        "expected 2 [lower, upper]",
        False,
    ),
    "no torque bound": (
        probe(PROBE_URDF[: PROBE_URDF.index("<transmission")] + "</robot>"),
        "spacecraft.joint_torques",
        "no effort limit in probe.urdf (a URDF joint's effort counts only through a <transmission>",
        True,
    ),
    "a torque bound not positive": (
        probe(joint_torques=[0.2, 0.0]),
        "spacecraft.joint_torques[1]",
        "must be > 0",
        False,
    ),
    "own model without its base body": (
        without("base_body"),
        "spacecraft.base_body",
        "required with a model of your own",
        True,
    ),
    "own model without a mount": (
        without("mount_frame"),
        "spacecraft.mount_offset",
        "required with a model of your own",
        True,
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_bad_part_is_one_line_naming_the_field_and_the_model(tmp_path, case):
    modify, field, fragment, names_model = CASES[case]
    path = write_scenario(tmp_path, modify(tmp_path))
    with pytest.raises(ScenarioError) as raised:
        load_scenario(path)
    message = str(raised.value)
    assert "\n" not in message, message
    assert message.startswith(f"{path.name}: {field}: "), message
    assert fragment in message, message
    if names_model:
        assert re.search(r"(probe|offset)\.(urdf|sdf|xml)", message), message


def test_a_file_url_names_the_models_path(tmp_path):
    path = write_model(tmp_path, "probe.urdf", PROBE_URDF)
    url = path.as_uri()
    scenario = load_scenario(write_scenario(tmp_path, spatial_scenario(url)))
    assert scenario.spacecraft.model == str(path)


def test_a_planar_base_without_inertial_flies_the_scenarios_mass(tmp_path):
    """The planar vehicle gives the base the scenario's composite mass and Izz, so a base link
    without <inertial> is no singular mass matrix."""
    start = PROBE_SDF.index("      <inertial><mass>6.0")
    end = PROBE_SDF.index('      <visual name="hull">')
    write_model(tmp_path, "probe.sdf", PROBE_SDF[:start] + PROBE_SDF[end:])
    scenario = load_scenario(write_scenario(tmp_path, planar_scenario()))
    assert scenario.spacecraft.mass == 7.0


def test_references_drake_resolves_itself_are_left_to_it(tmp_path):
    """A plugin's library and a package of Drake's own map are no meshes this check resolves."""
    text = PROBE_URDF.replace(
        "</robot>",
        '<gazebo><plugin name="p" filename="libnowhere.so"/></gazebo>\n'
        '<link name="badge"><visual><geometry>'
        '<mesh filename="package://drake_models/no/such.obj"/></geometry></visual></link>\n'
        '<joint name="badge_fix" type="fixed"><parent link="hub"/><child link="badge"/></joint>\n'
        "</robot>",
    )
    write_model(tmp_path, "probe.urdf", text)
    scenario = load_scenario(write_scenario(tmp_path, spatial_scenario()))  # no error
    assert scenario.spacecraft.model == str(tmp_path / "probe.urdf")


def test_drake_prints_no_warning_of_its_own_for_a_mass_it_would_replace(tmp_path):
    write_model(
        tmp_path, "probe.urdf", PROBE_URDF.replace('<mass value="10.0"/>', '<mass value="0"/>')
    )
    write_scenario(tmp_path, spatial_scenario(), "bad.yaml")
    completed = run_mission(
        "leg", "--scenario", "bad.yaml", "--no-store", "--chain", "1", cwd=tmp_path
    )
    assert completed.returncode == 2, completed.stderr
    [line] = completed.stderr.splitlines()
    assert line.startswith("mission: error: bad.yaml: spacecraft.model: probe.urdf (line 4): ")


def test_a_mass_drake_would_replace_is_refused_though_its_log_is_quieted(tmp_path):
    """A notebook's `logging.getLogger("drake").setLevel(ERROR)` hides Drake's warning, not the
    refusal; the level is the user's again afterwards."""
    import logging

    import pydrake.multibody.parsing  # noqa: F401  (its import sets the logger's level)

    text = PROBE_URDF.replace('<mass value="10.0"/>', '<mass value="-1"/>')
    write_model(tmp_path, "probe.urdf", text)
    logger = logging.getLogger("drake")
    before = logger.level
    logger.setLevel(logging.ERROR)
    try:
        with pytest.raises(ScenarioError, match="mass or inertia cannot be physical"):
            load_scenario(write_scenario(tmp_path, spatial_scenario()))
        assert logger.level == logging.ERROR
    finally:
        logger.setLevel(before)


def test_the_command_line_prints_one_line_and_exits_2(tmp_path):
    text = PROBE_URDF.replace('name="yaw" type="revolute"', 'name="yaw" type="fixed"')
    write_model(tmp_path, "probe.urdf", text)
    write_scenario(tmp_path, spatial_scenario(), "bad.yaml")
    completed = run_mission(
        "leg", "--scenario", "bad.yaml", "--no-store", "--chain", "1", cwd=tmp_path
    )
    assert completed.returncode == 2, completed.stderr
    # Drake's own parser warnings (here: the yaw transmission skipped) may come first
    lines = [x for x in completed.stderr.splitlines() if not x.startswith("WARNING:drake:")]
    assert lines == [
        "mission: error: bad.yaml: spacecraft.arm_joints[0]: 'yaw' is a weld joint in "
        "probe.urdf; the arm's joints must be revolute"
    ]
    assert completed.stdout == ""


def test_a_parser_warning_prints_once_though_the_command_parses_the_model_three_times(tmp_path):
    text = PROBE_URDF.replace(
        '<axis xyz="0 0 1"/>', '<axis xyz="0 0 1"/><calibration rising="0"/>', 1
    )
    write_model(tmp_path, "probe.urdf", text)
    write_scenario(tmp_path, spatial_scenario(), "calibrated.yaml")
    completed = run_mission(
        "leg", "--scenario", "calibrated.yaml", "--no-store", "--chain", "1", cwd=tmp_path
    )
    assert completed.returncode == 0, completed.stderr
    warnings = [x for x in completed.stderr.splitlines() if x.startswith("WARNING:drake:")]
    assert warnings == [
        "WARNING:drake:probe.urdf:16: warning: The tag 'calibration' found as a child of 'joint' "
        "is currently unsupported and will be ignored."
    ]


def test_a_long_drake_reason_keeps_what_is_wrong(tmp_path):
    """Drake's inertia message prints the whole matrix (which the model's line holds) before
    what is wrong with it: the reason leaves the matrix out and keeps why, whole."""
    modify = CASES["a link's inertia not physical"][0]
    path = write_scenario(tmp_path, modify(tmp_path))
    with pytest.raises(ScenarioError) as raised:
        load_scenario(path)
    message = str(raised.value)
    reason = message.partition("would fly a default in its place (")[2]
    assert "[" not in reason and len(reason) <= 241, message
    assert "The rotational inertia did not pass the test CouldBePhysicallyValid()" in reason
    assert "principal moments of inertia: 0.15 0.15 0.5 do not satisfy the triangle" in reason
