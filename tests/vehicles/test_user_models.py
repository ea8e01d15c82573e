"""A user's own spacecraft model (docs/method.md, section 12): SDF or URDF by a path relative to
the scenario file or a package:// URL, the parts the scenario names, the base coordinates the
vehicle adds to a free-floating base, the arm's actuators, the overrides, and the cache.

The models are tests/vehicles/user_models.py's small probes (a spatial URDF and a planar SDF);
the rejections of each missing, misnamed or inconsistent part are in test_user_model_errors.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.geometry import SceneGraph
from pydrake.math import RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from mission.errors import ScenarioError
from mission.legs.check import TransferPlant
from mission.scenario.loading import load_scenario
from mission.scenario.types import Scenario
from mission.vehicles import model_inspection
from mission.vehicles.base_coordinates import CHAIN_JOINTS
from mission.vehicles.double_integrator import DoubleIntegrator
from mission.vehicles.model_inspection import inspect_model
from mission.vehicles.models import MODELS_DIR, add_model_file, configure_parser
from mission.vehicles.registry import make_vehicle
from mission.vehicles.spacecraft_model import ModelSpec
from tests.vehicles.user_models import (
    PROBE_MASS,
    PROBE_SDF,
    PROBE_URDF,
    planar_scenario,
    spatial_scenario,
    write_model,
    write_scenario,
)


@pytest.fixture
def spatial(tmp_path) -> Scenario:
    write_model(tmp_path, "probe.urdf", PROBE_URDF)
    return load_scenario(write_scenario(tmp_path, spatial_scenario()))


def random_base(rng) -> np.ndarray:
    return rng.uniform([-2, -2, -1, -1, -1, -3], [2, 2, 1, 1, 1, 3])


def test_a_free_floating_urdf_base_gets_the_six_coordinates(spatial):
    vehicle = make_vehicle(spatial)
    plant, context = vehicle.make_transfer_plant()
    assert plant.num_positions() == plant.num_velocities() == 6 + 2  # the chain and the arm
    index = vehicle.plant_indices(plant)
    by_name = {plant.GetJointByName(n).position_start(): n for n in CHAIN_JOINTS}
    assert [by_name[i] for i in index] == [
        "base_x",
        "base_y",
        "base_z",
        "base_roll",
        "base_pitch",
        "base_yaw",
    ]
    # q = [x, y, z, roll, pitch, yaw] places the hub at p_WB with R_WB = Rz Ry Rx
    rng = np.random.default_rng(1)
    hub = plant.GetBodyByName("hub")
    for _ in range(3):
        q = random_base(rng)
        positions = plant.GetPositions(context)
        positions[index] = q
        plant.SetPositions(context, positions)
        X_WB = hub.EvalPoseInWorld(context)
        np.testing.assert_allclose(X_WB.translation(), q[:3], atol=1e-12)
        R = RollPitchYaw(*q[3:]).ToRotationMatrix().matrix()
        np.testing.assert_allclose(X_WB.rotation().matrix(), R, atol=1e-12)
    # the chain's joints are unlimited (the grasp IK bounds every joint by its limits)
    assert np.all(np.isinf(plant.GetPositionLowerLimits()[index]))
    assert np.all(np.isinf(plant.GetPositionUpperLimits()[index]))
    # the composite rigid body is the model's, the arm locked at its stowed angles
    assert vehicle.mass == pytest.approx(PROBE_MASS, rel=1e-12)
    np.testing.assert_array_equal(vehicle.arm_indices(plant), [6, 7])
    np.testing.assert_allclose(vehicle.joint_torque_limits(plant), [0.2, 0.2])
    assert spatial.spacecraft.mount_offset == pytest.approx(0.15, abs=1e-12)  # from `mount`


def test_a_free_floating_planar_base_gets_a_planar_joint_and_the_scenario_mass(tmp_path):
    write_model(tmp_path, "probe.sdf", PROBE_SDF)
    scenario = load_scenario(write_scenario(tmp_path, planar_scenario()))
    vehicle = make_vehicle(scenario)
    plant, context = vehicle.make_transfer_plant()
    model = vehicle.transfer_model(plant, context)
    assert isinstance(model, DoubleIntegrator)
    # D = diag(m, m, Izz) with the scenario's composite, balanced on the planar joint's axis
    inverse_mass = np.diag(model.B[3:])
    np.testing.assert_allclose(inverse_mass, [1 / 7.0, 1 / 7.0, 1 / 0.06], rtol=1e-9)
    assert np.count_nonzero(model.B[3:] - np.diag(inverse_mass)) == 0
    assert plant.GetJointByName("planar_base").type_name() == "planar"
    np.testing.assert_array_equal(vehicle.plant_indices(plant), [0, 1, 2])
    np.testing.assert_allclose(vehicle.joint_torque_limits(plant), [0.04, 0.04])


def own_chain_copy(tmp_path, *, offset: str = "") -> str:
    """This project's spatial SDF with its base joints renamed (and its base offset from the
    chain's end by `offset`, an SDF pose)."""
    text = (MODELS_DIR / "spatial_spacecraft.sdf").read_text()
    for axis in ("x", "y", "z", "roll", "pitch", "yaw"):
        text = text.replace(f'"base_{axis}"', f'"slide_or_turn_{axis}"')
    if offset:
        text = text.replace(
            '<link name="base">', f'<link name="base">\n      <pose>{offset}</pose>'
        )
    write_model(tmp_path, "own_chain.sdf", text)
    return "own_chain.sdf"


def test_a_model_with_its_own_base_chain_keeps_it(tmp_path):
    model = own_chain_copy(tmp_path)
    data = spatial_scenario(
        model,
        base_body="base",
        arm_joints=["shoulder_yaw", "shoulder_pitch", "elbow_pitch"],
        tool_frame="tool",
        mount_frame=None,
        mount_offset=0.2,
        stowed_joints_deg=[0.0, -80.0, 170.0],
        body_radius=0.45,
    )
    scenario = load_scenario(write_scenario(tmp_path, data))
    vehicle, builtin = make_vehicle(scenario), make_vehicle(load_scenario("debris3d"))
    plant, _ = vehicle.make_transfer_plant()
    builtin_plant, _ = builtin.make_transfer_plant()
    assert plant.num_positions() == builtin_plant.num_positions()  # nothing added
    np.testing.assert_array_equal(
        vehicle.plant_indices(plant), builtin.plant_indices(builtin_plant)
    )
    assert [plant.get_joint(j).name() for j in plant.GetJointIndices()][:3] == [
        "slide_or_turn_x",
        "slide_or_turn_y",
        "slide_or_turn_z",
    ]
    q, v, a = (np.random.default_rng(2).uniform(-0.5, 0.5, (6, 4)) for _ in range(3))
    np.testing.assert_array_equal(
        vehicle.inverse_dynamics(q, v, a), builtin.inverse_dynamics(q, v, a)
    )


def test_package_urls_resolve_through_packages_relative_to_the_scenario(tmp_path, monkeypatch):
    write_model(tmp_path / "vendor" / "probe_pkg" / "urdf", "probe.urdf", PROBE_URDF)
    (tmp_path / "missions").mkdir()
    data = spatial_scenario(
        "package://probe_pkg/urdf/probe.urdf", packages={"probe_pkg": "../vendor/probe_pkg"}
    )
    scenario = load_scenario(write_scenario(tmp_path / "missions", data))
    craft = scenario.to_dict()["spacecraft"]
    assert craft["model"] == "package://probe_pkg/urdf/probe.urdf"
    assert craft["packages"] == {"probe_pkg": str((tmp_path / "vendor" / "probe_pkg").resolve())}
    # a report's scenario block stands alone: it loads from anywhere
    monkeypatch.chdir(tmp_path / "vendor")
    again = Scenario.from_dict(scenario.to_dict(), source="report")
    assert again.to_dict() == scenario.to_dict()
    assert make_vehicle(again).mass == pytest.approx(PROBE_MASS, rel=1e-12)


def test_a_relative_model_path_is_kept_absolute(spatial, tmp_path, monkeypatch):
    assert spatial.spacecraft.model == str((tmp_path / "probe.urdf").resolve())
    monkeypatch.chdir(tmp_path.parent)
    assert Scenario.from_dict(spatial.to_dict()).spacecraft.model == spatial.spacecraft.model


def test_the_leg_checks_plant_is_the_vehicles(spatial):
    """mission.legs.check rebuilds the plant from the scenario block alone (as a leg JSON has
    it): the same coordinates, the arm locked stowed, the same composite."""
    check = TransferPlant(spatial.to_dict())
    plant, context, base, index = check.plant, check.context, check.base, check.index
    vehicle = make_vehicle(spatial)
    transfer, _ = vehicle.make_transfer_plant()
    np.testing.assert_array_equal(index, vehicle.plant_indices(transfer))
    assert base.name() == "hub"
    arm = vehicle.arm_indices(plant)
    np.testing.assert_allclose(plant.GetPositions(context)[arm], np.radians([0.0, -90.0]))
    assert all(plant.GetJointByName(n).is_locked(context) for n in vehicle.arm_joints)
    assert plant.CalcTotalMass(context) == pytest.approx(PROBE_MASS, rel=1e-12)


def test_a_model_without_transmissions_takes_the_scenarios_torques_and_limits(tmp_path):
    text = PROBE_URDF[: PROBE_URDF.index("<transmission")] + "</robot>\n"
    write_model(tmp_path, "probe.urdf", text)
    data = spatial_scenario(joint_torques=[0.1, 0.15], joint_limits_deg=[[-90, 90], [-120, 30]])
    scenario = load_scenario(write_scenario(tmp_path, data))
    vehicle = make_vehicle(scenario)
    plant, _ = vehicle.make_transfer_plant()
    np.testing.assert_allclose(vehicle.joint_torque_limits(plant), [0.1, 0.15])  # in arm order
    pitch = plant.GetJointByName("pitch")
    np.testing.assert_allclose(pitch.position_lower_limits(), [math.radians(-120)])
    np.testing.assert_allclose(pitch.position_upper_limits(), [math.radians(30)])


def test_actuators_in_another_order_are_put_in_arm_order(tmp_path):
    yaw = PROBE_URDF.index('<transmission name="yaw_tr">')
    pitch = PROBE_URDF.index('<transmission name="pitch_tr">')
    end = PROBE_URDF.index("</robot>")
    swapped = PROBE_URDF[:yaw] + PROBE_URDF[pitch:end] + PROBE_URDF[yaw:pitch] + "</robot>\n"
    swapped = swapped.replace(
        '<limit lower="-2.8" upper="2.8" effort="0.2" velocity="1"/>\n  </joint>\n  <link name="tool"/>',
        '<limit lower="-2.8" upper="2.8" effort="0.3" velocity="1"/>\n  </joint>\n  <link name="tool"/>',
    )
    write_model(tmp_path, "probe.urdf", swapped)
    plant = MultibodyPlant(time_step=0.0)  # the raw file: pitch is actuated first
    configure_parser(Parser(plant)).AddModels(str(tmp_path / "probe.urdf"))
    raw = [plant.get_joint_actuator(i).joint().name() for i in plant.GetJointActuatorIndices()]
    assert raw == ["pitch", "yaw"]
    scenario = load_scenario(write_scenario(tmp_path, spatial_scenario()))
    vehicle = make_vehicle(scenario)
    transfer, _ = vehicle.make_transfer_plant()
    actuated = [
        transfer.get_joint_actuator(i).joint().name() for i in transfer.GetJointActuatorIndices()
    ]
    assert actuated == ["yaw", "pitch"]
    np.testing.assert_allclose(vehicle.joint_torque_limits(transfer), [0.2, 0.3])
    np.testing.assert_array_equal(
        transfer.MakeActuationMatrix()[vehicle.arm_indices(transfer)], np.eye(2)
    )


MESH_URDF = """<?xml version="1.0"?>
<robot name="meshy">
  <link name="hub">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual name="shell"><geometry><mesh filename="meshes/cube.obj"/></geometry></visual>
    <collision name="shell"><geometry><mesh filename="meshes/cube.obj"/></geometry></collision>
  </link>
</robot>
"""
CUBE_OBJ = "".join(
    f"v {x} {y} {z}\n" for x in (-0.1, 0.1) for y in (-0.1, 0.1) for z in (-0.1, 0.1)
)
CUBE_OBJ += "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n"


@pytest.mark.parametrize("collision", [True, False])
def test_models_keep_their_relative_mesh_paths_with_and_without_collision(tmp_path, collision):
    """Without collision the file is parsed from a string: its relative mesh paths must still
    find the meshes next to the file."""
    write_model(tmp_path / "models", "meshy.urdf", MESH_URDF)
    write_model(tmp_path / "models" / "meshes", "cube.obj", CUBE_OBJ)
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(time_step=0.0))
    plant.RegisterAsSourceForSceneGraph(builder.AddSystem(SceneGraph()))
    reference = str(tmp_path / "models" / "meshy.urdf")
    add_model_file(Parser(plant), reference, {}, collision=collision)
    hub = plant.GetBodyByName("hub")
    assert len(plant.GetVisualGeometriesForBody(hub)) == 1
    assert len(plant.GetCollisionGeometriesForBody(hub)) == (1 if collision else 0)


def test_inspection_is_cached_per_file_content(spatial, tmp_path):
    spec = ModelSpec.from_scenario(spatial)
    inspect_model(spec)
    before = model_inspection._inspect.cache_info()
    assert inspect_model(spec).joint_torques == (0.2, 0.2)
    after = model_inspection._inspect.cache_info()
    assert (after.hits, after.misses) == (before.hits + 1, before.misses)
    path = tmp_path / "probe.urdf"
    path.write_text(path.read_text().replace('effort="0.2"', 'effort="0.25"'))
    assert inspect_model(spec).joint_torques == (0.25, 0.25)  # parsed again
    assert model_inspection._inspect.cache_info().misses == before.misses + 1


def test_a_planar_mount_frame_may_sit_at_the_shoulders_height(tmp_path):
    """The planar capture geometry lives in the plane: a mount frame at the arm's shoulder, 8 cm
    above the deck (as the built-in model's shoulder is), gives the mount offset; one off the +x
    axis in the plane is still refused, the message saying the height is free."""
    frame = (
        '<frame name="shoulder_mount" attached_to="deck"><pose>0.1 {y} 0.08 0 0 0</pose></frame>'
    )
    for y, accepted in ((0.0, True), (0.02, False)):
        text = PROBE_SDF.replace("  </model>", f"    {frame.format(y=y)}\n  </model>")
        write_model(tmp_path, "probe.sdf", text)
        data = planar_scenario(mount_frame="shoulder_mount")
        del data["spacecraft"]["mount_offset"]
        path = write_scenario(tmp_path, data)
        if accepted:
            assert make_vehicle(load_scenario(path)).mount_offset == pytest.approx(0.1)
        else:
            with pytest.raises(ScenarioError, match=r"on the base's \+x axis \(at any height\)"):
                load_scenario(path)
