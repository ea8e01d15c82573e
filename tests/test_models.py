"""The planar spacecraft SDF as a MultibodyPlant: sizes, mass, frames, geometry, AutoDiff."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.planning import RobotDiagramBuilder

from mission.models import configure_parser, model_url
from mission.scenario import load_scenario
from mission.vehicle import make_vehicle

# docs/method.md, section 2: the air-bearing simulator's composite mass and inertia about the bearing axis.
METHOD_MASS = 12.731  # kg
METHOD_IZZ = 0.085  # kg m^2
ARM_LINKS = ("upper_arm", "forearm", "gripper")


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


def test_sizes_and_input_port(plant):
    assert plant.num_positions() == 3
    assert plant.num_velocities() == 3
    assert plant.get_applied_generalized_force_input_port().size() == 3
    assert plant.num_actuated_dofs() == 0


def test_total_mass_is_method_value(plant):
    context = plant.CreateDefaultContext()
    assert plant.CalcTotalMass(context) == pytest.approx(METHOD_MASS, abs=1e-12)


def test_mass_matrix_is_constant_diagonal_and_bias_is_zero(plant):
    context = plant.CreateDefaultContext()
    expected = np.diag([METHOD_MASS, METHOD_MASS, METHOD_IZZ])
    for q, v in random_states(6):
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        np.testing.assert_allclose(plant.CalcMassMatrix(context), expected, atol=1e-12)
        # A balanced composite (centre of mass on the bearing axis): no centripetal terms.
        np.testing.assert_allclose(plant.CalcBiasTerm(context), np.zeros(3), atol=1e-12)


def test_mount_and_gripper_tip_on_body_x_axis(plant):
    capture = load_scenario("table1")
    r_c, d_cap = capture.spacecraft.mount_offset, capture.capture.distance
    context = plant.CreateDefaultContext()
    body_frame = plant.GetFrameByName("body")
    for q, _ in random_states(3, seed=1):
        plant.SetPositions(context, q)
        X_BM = plant.GetFrameByName("upper_arm").CalcPose(context, body_frame)
        X_BT = plant.GetFrameByName("gripper_tip").CalcPose(context, body_frame)
        np.testing.assert_allclose(X_BM.translation(), [r_c, 0.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(X_BT.translation(), [r_c + d_cap, 0.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(X_BT.translation(), [0.25, 0.0, 0.0], atol=1e-12)


def test_generalized_forces_act_in_the_world_frame(plant):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, [0.5, -0.3, 2.0])  # rotated body: u must not be rotated with it
    u = np.array([0.4, -0.2, 0.03])
    plant.get_applied_generalized_force_input_port().FixValue(context, u)
    derivatives = plant.EvalTimeDerivatives(context).CopyToVector()
    np.testing.assert_allclose(derivatives[3:], u / [METHOD_MASS, METHOD_MASS, METHOD_IZZ])


def test_overridden_mass_properties_reach_the_plant():
    table1 = load_scenario("table1")
    spacecraft = dataclasses.replace(table1.spacecraft, mass=15.0, inertia=0.12)
    vehicle = make_vehicle(table1.replace(spacecraft=spacecraft))
    plant, context = vehicle.make_transfer_plant()
    assert plant.CalcTotalMass(context) == pytest.approx(15.0, abs=1e-12)
    for q, v in random_states(4, seed=2):
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        np.testing.assert_allclose(
            plant.CalcMassMatrix(context), np.diag([15.0, 15.0, 0.12]), atol=1e-12
        )
        np.testing.assert_allclose(plant.CalcBiasTerm(context), np.zeros(3), atol=1e-12)


def test_default_vehicle_transfer_plant_matches_method():
    plant, context = make_vehicle(load_scenario("table1")).make_transfer_plant()
    assert plant.CalcTotalMass(context) == pytest.approx(METHOD_MASS, abs=1e-12)
    expected = np.diag([METHOD_MASS, METHOD_MASS, METHOD_IZZ])
    np.testing.assert_allclose(plant.CalcMassMatrix(context), expected, atol=1e-12)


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
    x = np.array([0.2, -0.4, 1.0, 0.05, -0.02, 0.1])
    u = np.array([0.3, -0.1, 0.02])
    plant_ad.SetPositionsAndVelocities(context_ad, InitializeAutoDiff(x, 9, 0).ravel())
    plant_ad.get_applied_generalized_force_input_port().FixValue(
        context_ad, InitializeAutoDiff(u, 9, 6).ravel()
    )
    derivatives = plant_ad.AllocateTimeDerivatives()
    plant_ad.CalcTimeDerivatives(context_ad, derivatives)
    xdot = derivatives.CopyToVector()
    inverse_mass = 1 / np.array([14.0, 14.0, 0.1])
    np.testing.assert_allclose(ExtractValue(xdot).ravel(), [*x[3:], *(u * inverse_mass)])
    gradient = ExtractGradient(xdot)  # d xdot / d [q, v, u] = [[0, I, 0], [0, 0, D^-1]]
    expected = np.zeros((6, 9))
    expected[:3, 3:6] = np.eye(3)
    expected[3:, 6:] = np.diag(inverse_mass)
    np.testing.assert_allclose(gradient, expected, atol=1e-9)
