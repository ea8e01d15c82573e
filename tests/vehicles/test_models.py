"""The planar spacecraft SDF as a MultibodyPlant: sizes, mass, frames, geometry, AutoDiff.

The raw plant (`plant` fixture) has the planar joint's x, y, theta and the three arm angles; the
SDF's body inertial is the stowed composite's, so with the arm at its stowed angles the base block
of the mass matrix is the method's D.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.planning import RobotDiagramBuilder

from mission.legs.transcriptions.hermite_simpson import dynamics_strategy
from mission.scenario.loading import load_scenario
from mission.vehicles.models import configure_parser, model_url
from mission.vehicles.registry import make_vehicle

# docs/method.md, section 2: the air-bearing simulator's composite mass and inertia about the bearing axis.
METHOD_MASS = 12.731  # kg
METHOD_IZZ = 0.085  # kg m^2
ARM_LINKS = ("upper_arm", "forearm", "gripper")
STOWED = np.radians([160.0, -160.0, 160.0])  # table1's spacecraft.stowed_joints_deg


def parse_planar_plant() -> MultibodyPlant:
    plant = MultibodyPlant(time_step=0.0)
    configure_parser(Parser(plant)).AddModels(url=model_url("planar_spacecraft.sdf"))
    plant.Finalize()
    return plant


@pytest.fixture(scope="module")
def plant() -> MultibodyPlant:
    return parse_planar_plant()


def random_states(count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q = rng.uniform([-3.0, -1.5, -np.pi], [3.0, 1.5, np.pi])
        v = rng.uniform(-1.0, 1.0, 3)
        yield q, v


def stowed_context(plant, q=(0.0, 0.0, 0.0), v=(0.0, 0.0, 0.0)):
    """The raw plant's context at base state (q, v) with the arm stowed and at rest."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.concatenate([q, STOWED]))
    plant.SetVelocities(context, np.concatenate([v, np.zeros(3)]))
    return context


def test_sizes_and_input_port(plant):
    assert plant.num_positions() == 6  # planar joint x, y, theta, then shoulder, elbow, wrist
    assert plant.num_velocities() == 6
    assert plant.GetJointByName("planar_base").position_start() == 0
    assert plant.get_applied_generalized_force_input_port().size() == 6
    assert plant.num_actuated_dofs() == 3


def test_arm_joints_are_actuated_revolutes_with_limits():
    vehicle = make_vehicle(load_scenario("table1"))
    plant, _ = vehicle.make_transfer_plant()
    assert vehicle.arm_joints == ("shoulder", "elbow", "wrist")
    np.testing.assert_array_equal(vehicle.arm_indices(plant), [3, 4, 5])
    np.testing.assert_array_equal(vehicle.plant_indices(plant), [0, 1, 2])
    np.testing.assert_allclose(vehicle.joint_torque_limits(plant), [0.05] * 3)
    for name in vehicle.arm_joints:
        joint = plant.GetJointByName(name)
        assert joint.type_name() == "revolute"
        np.testing.assert_allclose(joint.revolute_axis(), [0.0, 0.0, 1.0])
        np.testing.assert_allclose(joint.position_upper_limits(), [np.radians(170.0)])
        np.testing.assert_allclose(joint.position_lower_limits(), [-np.radians(170.0)])


def test_stowed_arm_is_inside_the_body_radius_and_capture_inside_the_reach(plant):
    r_body, r_c, d_cap = 0.15, 0.10, 0.15
    context = stowed_context(plant)
    points = []
    for name in ARM_LINKS:  # link frame origins and the far corners of their boxes
        X_WL = plant.GetFrameByName(name).CalcPoseInWorld(context)
        for corner in ([0.0, 0.02, 0.0], [0.0, -0.02, 0.0], [0.09, 0.02, 0.0], [0.09, -0.02, 0.0]):
            points.append(X_WL @ np.array(corner))
    reach = sum(  # shoulder -> elbow -> wrist -> tool at full stretch
        np.linalg.norm(
            plant.GetFrameByName(b).CalcPose(context, plant.GetFrameByName(a)).translation()[:2]
        )
        for a, b in (("upper_arm", "forearm"), ("forearm", "gripper"), ("gripper", "tool"))
    )
    tool = plant.GetFrameByName("tool").CalcPoseInWorld(context).translation()
    assert max(np.hypot(p[0], p[1]) for p in [*points, tool]) < r_body - 0.02
    assert reach == pytest.approx(0.21)
    assert 0.6 * reach < d_cap < 0.8 * reach  # well inside the reach, not at full stretch
    assert np.hypot(
        *plant.GetFrameByName("upper_arm").CalcPoseInWorld(context).translation()[:2]
    ) == pytest.approx(r_c)


def test_total_mass_is_method_value(plant):
    context = plant.CreateDefaultContext()
    assert plant.CalcTotalMass(context) == pytest.approx(METHOD_MASS, abs=1e-12)


def test_stowed_base_mass_matrix_is_constant_diagonal_and_bias_is_zero(plant):
    expected = np.diag([METHOD_MASS, METHOD_MASS, METHOD_IZZ])
    for q, v in random_states(6):
        context = stowed_context(plant, q, v)
        np.testing.assert_allclose(plant.CalcMassMatrix(context)[:3, :3], expected, atol=1e-12)
        # A balanced composite (centre of mass on the bearing axis): no centripetal terms.
        np.testing.assert_allclose(plant.CalcBiasTerm(context)[:3], np.zeros(3), atol=1e-12)


def test_mount_on_body_x_axis(plant):
    r_c = load_scenario("table1").spacecraft.mount_offset
    body_frame = plant.GetFrameByName("body")
    for q, _ in random_states(3, seed=1):
        X_BM = plant.GetFrameByName("upper_arm").CalcPose(stowed_context(plant, q), body_frame)
        np.testing.assert_allclose(X_BM.translation()[:2], [r_c, 0.0], atol=1e-12)


def test_generalized_forces_act_in_the_world_frame():
    plant, context = make_vehicle(load_scenario("table1")).make_transfer_plant()
    plant.SetPositions(context, [0.5, -0.3, 2.0, *STOWED])  # rotated body: u must not rotate
    u = np.array([0.4, -0.2, 0.03])
    plant.get_applied_generalized_force_input_port().FixValue(context, [*u, 0.0, 0.0, 0.0])
    derivatives = plant.EvalTimeDerivatives(context).CopyToVector()
    np.testing.assert_allclose(derivatives[6:9], u / [METHOD_MASS, METHOD_MASS, METHOD_IZZ])
    np.testing.assert_array_equal(derivatives[9:], np.zeros(3))  # the locked arm stays


def test_overridden_mass_properties_reach_the_plant():
    table1 = load_scenario("table1")
    spacecraft = dataclasses.replace(table1.spacecraft, mass=15.0, inertia=0.12)
    vehicle = make_vehicle(table1.replace(spacecraft=spacecraft))
    plant, context = vehicle.make_transfer_plant()
    assert plant.CalcTotalMass(context) == pytest.approx(15.0, abs=1e-12)
    for q, v in random_states(4, seed=2):
        plant.SetPositions(context, [*q, *STOWED])
        plant.SetVelocities(context, [*v, 0.0, 0.0, 0.0])
        np.testing.assert_allclose(
            plant.CalcMassMatrix(context)[:3, :3], np.diag([15.0, 15.0, 0.12]), atol=1e-12
        )
        np.testing.assert_allclose(plant.CalcBiasTerm(context)[:3], np.zeros(3), atol=1e-12)


def test_default_vehicle_transfer_plant_matches_method():
    vehicle = make_vehicle(load_scenario("table1"))
    plant, context = vehicle.make_transfer_plant()
    assert plant.CalcTotalMass(context) == pytest.approx(METHOD_MASS, abs=1e-12)
    np.testing.assert_allclose(plant.GetPositions(context)[3:], STOWED, atol=1e-15)
    assert all(plant.GetJointByName(name).is_locked(context) for name in vehicle.arm_joints)
    expected = np.diag([METHOD_MASS, METHOD_MASS, METHOD_IZZ])
    np.testing.assert_allclose(plant.CalcMassMatrix(context)[:3, :3], expected, atol=1e-12)
    dynamics = dynamics_strategy(
        vehicle.transfer_model(plant, context)
    )  # the 3 base coordinates only
    np.testing.assert_allclose(dynamics.B[3:], np.diag(1 / np.diag(expected)), rtol=1e-14)


def test_unlocked_arm_is_free_and_keeps_the_stowed_composite():
    vehicle = make_vehicle(load_scenario("table1"))
    plant = MultibodyPlant(time_step=0.0)
    vehicle.add_model(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    vehicle.prepare_context(plant, context, lock_arm=False)
    assert not any(plant.GetJointByName(name).is_locked(context) for name in vehicle.arm_joints)
    assert plant.CalcTotalMass(context) == pytest.approx(METHOD_MASS, abs=1e-12)
    np.testing.assert_allclose(plant.CalcMassMatrix(context)[2, 2], METHOD_IZZ, atol=1e-12)
    plant.get_actuation_input_port().FixValue(context, [0.01, 0.0, 0.0])
    assert plant.EvalTimeDerivatives(context).CopyToVector()[9] > 0  # the shoulder accelerates


def test_scene_graph_has_visual_geometry_for_body_and_arm():
    builder = RobotDiagramBuilder(time_step=0.0)
    vehicle = make_vehicle(load_scenario("table1"))
    vehicle.add_model(builder.plant(), builder.parser())
    builder.plant().Finalize()
    diagram = builder.Build()
    plant, scene_graph = diagram.plant(), diagram.scene_graph()
    inspector = scene_graph.model_inspector()
    for name in ("body", *ARM_LINKS):
        geometries = plant.GetVisualGeometriesForBody(plant.GetBodyByName(name))
        assert geometries, f"{name} has no visual geometry"
        for geometry_id in geometries:
            assert inspector.GetFrameId(geometry_id) == plant.GetBodyFrameIdOrThrow(
                plant.GetBodyByName(name).index()
            )
    diagram.CreateDefaultContext()  # the diagram is complete enough to allocate


def test_plant_converts_to_autodiff_and_evaluates_derivatives():
    table1 = load_scenario("table1")
    spacecraft = dataclasses.replace(table1.spacecraft, mass=14.0, inertia=0.1)
    plant, context = make_vehicle(table1.replace(spacecraft=spacecraft)).make_transfer_plant()
    plant_ad = plant.ToAutoDiffXd()
    context_ad = plant_ad.CreateDefaultContext()
    context_ad.SetTimeStateAndParametersFrom(context)  # carries the overridden mass properties
    x = np.array([0.2, -0.4, 1.0, 0.05, -0.02, 0.1])  # the base state; the arm stowed, locked
    u = np.array([0.3, -0.1, 0.02])
    base_x = InitializeAutoDiff(x, 9, 0).ravel()
    plant_ad.SetPositionsAndVelocities(
        context_ad, np.concatenate([base_x[:3], STOWED, base_x[3:], np.zeros(3)])
    )
    plant_ad.get_applied_generalized_force_input_port().FixValue(
        context_ad, np.concatenate([InitializeAutoDiff(u, 9, 6).ravel(), np.zeros(3)])
    )
    derivatives = plant_ad.AllocateTimeDerivatives()
    plant_ad.CalcTimeDerivatives(context_ad, derivatives)
    xdot = derivatives.CopyToVector()[[0, 1, 2, 6, 7, 8]]
    inverse_mass = 1 / np.array([14.0, 14.0, 0.1])
    np.testing.assert_allclose(ExtractValue(xdot).ravel(), [*x[3:], *(u * inverse_mass)])
    gradient = ExtractGradient(xdot)  # d xdot / d [q, v, u] = [[0, I, 0], [0, 0, D^-1]]
    expected = np.zeros((6, 9))
    expected[:3, 3:6] = np.eye(3)
    expected[3:, 6:] = np.diag(inverse_mass)
    np.testing.assert_allclose(gradient, expected, atol=1e-9)
