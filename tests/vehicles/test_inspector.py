"""The second spatial spacecraft, the inspector (sdf_models/inspector_spacecraft.urdf, scenario
inspector4; docs/method.md, section 12.4): its model as the scenario names it, and a two-task
mission (small mode) planned, re-checked against its own model by mission.legs.check, and flown
with arm captures, recorded.

Tolerances: the composite's mass is a sum of the URDF's numbers (1e-12), its centre of mass and
inertia are quoted to 1e-6 (docs/method.md, section 12.4); the stowed arm's farthest point is the
elbow housing's edge, |(0.28, 0.22)| + 0.02 m out in x-z and 0.02 m in y: 0.3766 m (1e-4 m,
the cylinders are sampled every 5 deg); the grasp errors were
0.7 mm where the grasp allows 20 mm, so 2 mm fails a reach planned on the wrong base.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from pydrake.geometry import Box, Cylinder, Sphere
from pydrake.planning import RobotDiagramBuilder

from diagrams import simulate_mission
from mission.legs.check import LegChecker, check_leg
from mission.scenario.loading import load_scenario
from mission.vehicles.base_coordinates import joints_between
from mission.vehicles.models import model_url
from mission.vehicles.registry import make_vehicle
from tests.meshcat_html import recorded_tracks

ARM = ("shoulder_yaw", "shoulder_pitch", "elbow_pitch", "wrist_pitch")
LINK_MASSES = {"hub": 24.0, "mount": 0.3, "shoulder": 0.2, "upper_arm": 0.6, "forearm": 0.45}
LINK_MASSES["hand"] = 0.25


@pytest.fixture(scope="module")
def inspector():
    return load_scenario("inspector4")


def test_the_scenario_names_the_models_parts(inspector):
    craft = inspector.spacecraft
    assert craft.model == model_url("inspector_spacecraft.urdf")
    assert (craft.base_body, tuple(craft.arm_joints), craft.tool_frame) == ("hub", ARM, "tool")
    assert craft.mount_frame == "mount" and craft.mount_offset == pytest.approx(0.28, abs=1e-12)
    assert craft.stowed_joints_deg == [0.0, -90.0, -90.0, 0.0]
    assert (craft.mass, craft.inertia, craft.body_radius) == (None, None, 0.40)
    assert len(inspector.tasks) == 5 and len(inspector.obstacles) == 3


def test_the_model_floats_free_and_the_vehicle_gives_it_six_coordinates(inspector):
    vehicle = make_vehicle(inspector)
    plant, _ = vehicle.make_transfer_plant()
    assert plant.num_positions() == 6 + 4
    np.testing.assert_array_equal(vehicle.plant_indices(plant), [0, 1, 2, 5, 4, 3])
    np.testing.assert_array_equal(vehicle.arm_indices(plant), [6, 7, 8, 9])
    np.testing.assert_allclose(vehicle.joint_torque_limits(plant), [0.3] * 4)
    for name in ARM:
        joint = plant.GetJointByName(name)
        assert joint.type_name() == "revolute"
        np.testing.assert_allclose(joint.position_upper_limits(), [math.radians(170.0)])
    rigid = vehicle.rigid_body  # the composite: hub and stowed arm
    assert rigid.mass == pytest.approx(sum(LINK_MASSES.values()), rel=1e-12)  # 25.8 kg
    np.testing.assert_allclose(rigid.com, [0.015097, 0.0, 0.008527], atol=1e-6)
    np.testing.assert_allclose(
        rigid.inertia,
        [[0.481094, 0.0, -0.034079], [0.0, 0.816234, 0.0], [-0.034079, 0.0, 0.853741]],
        atol=1e-6,
    )


def shape_points(shape) -> np.ndarray:
    """Points of a primitive's surface that include its farthest from any outside point."""
    if isinstance(shape, Box):
        half = np.array([shape.width(), shape.depth(), shape.height()]) / 2
        return np.array(list(itertools.product(*[(-h, h) for h in half])))
    if isinstance(shape, Cylinder):
        angles = np.linspace(0.0, 2 * math.pi, 73)
        ring = shape.radius() * np.column_stack([np.cos(angles), np.sin(angles)])
        ends = [np.column_stack([ring, np.full(len(ring), z)]) for z in (-1, 1)]
        return np.vstack(ends) * [1, 1, shape.length() / 2]
    if isinstance(shape, Sphere):
        return shape.radius() * np.vstack([np.eye(3), -np.eye(3)])
    raise AssertionError(f"unexpected shape {shape}")


def test_the_stowed_arm_stays_inside_the_bounding_radius(inspector):
    vehicle = make_vehicle(inspector)
    builder = RobotDiagramBuilder(time_step=0.0)
    vehicle.add_model(builder.plant(), builder.parser())
    plant, scene_graph = builder.plant(), builder.scene_graph()
    plant.Finalize()
    diagram = builder.Build()
    context = plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    vehicle.prepare_context(plant, context)
    inspector_ = scene_graph.model_inspector()
    hub = plant.GetBodyByName("hub")
    X_WB = hub.EvalPoseInWorld(context)
    farthest = 0.0
    for index in plant.GetBodyIndices(hub.model_instance()):
        body = plant.get_body(index)
        if joints_between(plant, body, hub) is None:
            continue  # the base chain's massless links
        geometries = plant.GetVisualGeometriesForBody(body)
        geometries += plant.GetCollisionGeometriesForBody(body)
        for geometry in geometries:
            X_BG = (
                X_WB.inverse() @ body.EvalPoseInWorld(context) @ inspector_.GetPoseInFrame(geometry)
            )
            points = X_BG @ shape_points(inspector_.GetShape(geometry)).T
            farthest = max(farthest, float(np.linalg.norm(points, axis=0).max()))
    assert farthest == pytest.approx(0.3766, abs=1e-4)
    assert farthest < inspector.spacecraft.body_radius


@pytest.fixture(scope="module")
def flown(inspector, tmp_path_factory):
    """Two tasks (order 1: few solves), planned by tensor evolution and flown with arm captures,
    recorded."""
    planner = dataclasses.replace(inspector.planner, order=1)
    scenario = inspector.replace(tasks=[inspector.task(1), inspector.task(2)], planner=planner)
    path = tmp_path_factory.mktemp("inspector") / "inspector.html"
    result = simulate_mission(scenario, record=path, progress=False)
    return scenario, result, path


def test_its_legs_pass_the_independent_check_against_its_own_model(flown):
    """Each planned leg, checked from the scenario's own start (then the previous leg's
    arrival) to the capture of the plan's next task: not from the leg's own first sample and
    target, which a leg flown from the wrong state or to the wrong task would also pass."""
    scenario, result, _ = flown
    data = scenario.to_dict()  # a leg JSON's scenario block: it names the model
    checker = LegChecker(data)
    assert len(result.plan.legs) == 2
    start = scenario.start
    state = make_vehicle(scenario).rest_state(start.position, start.attitude)
    for task, leg in zip(result.plan.sequence, result.plan.legs):
        assert leg.success, leg.status
        target = scenario.task(task).position
        failures = check_leg(data, leg.to_dict(), state, target, checker)
        assert failures == [], failures
        state = leg.arrival_state


def test_every_arm_capture_succeeds(flown):
    scenario, result, _ = flown
    assert result.complete, result.failure
    assert sorted(result.sequence) == [1, 2]
    assert len(result.arm_captures) == 2 and result.arm_aborts == [] and result.replans == []
    for arm in result.arm_captures:
        assert arm.grasp_error < 2e-3  # measured 0.7 mm; the grasp allows 20 mm
        assert arm.reaches == 1  # no corrective reach needed
        assert arm.axis_angle < math.radians(1.0)  # the wrist aligns the gripper
    # The logged torque is after the saturation: strictly inside the bounds, the law's own
    # torque never reached them (a saturated arm would not be computed torque any more).
    torques = np.abs(result.logs.arm_torque).max(axis=0)
    assert np.all(torques < result.torque_limits), (torques, result.torque_limits)
    assert torques.max() > 1e-3  # the arm did work


def test_the_recording_shows_the_inspectors_arm_moving(flown):
    _, _, path = flown
    tracks = recorded_tracks(path)
    prefix = "/drake/visualizer/inspector_spacecraft"
    for link in ("hub", "upper_arm", "forearm", "hand"):
        _, quaternion = tracks[f"{prefix}/{link}"][".quaternion"]
        assert np.ptp(quaternion, axis=0).max() > 0.1, link
