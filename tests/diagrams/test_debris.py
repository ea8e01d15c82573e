"""DebrisPoses: the debris frames at the task points, in the gripper, in the hold; bad codes."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from diagrams.carrier import Carrier, hold_slot_code
from diagrams.debris import (
    DEBRIS_HALF_HEIGHT,
    DEBRIS_SHAPES,
    SLOT_PITCH,
    DebrisPoses,
    hold_slot_poses,
)
from diagrams.scene import make_scene
from mission.scenario.loading import load_scenario
from mission.vehicles.models import configure_parser
from mission.vehicles.registry import make_vehicle
from mission.vehicles.spatial import ARM_JOINTS


@pytest.fixture(scope="module")
def debris3d():
    scenario = load_scenario("debris3d")
    return scenario.replace(tasks=[scenario.task(i) for i in (6, 1, 3)])


class Setup:
    """Plant + SceneGraph + DebrisPoses wired as in the mission Diagram, `carrier` exported."""

    def __init__(self, scenario):
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
        self.vehicle = make_vehicle(scenario)
        self.vehicle.add_model(plant, configure_parser(Parser(plant)))
        plant.Finalize()
        scene = make_scene(scenario)
        debris = builder.AddSystem(scene.make_debris(plant, scene_graph))
        builder.Connect(plant.get_body_poses_output_port(), debris.body_poses_port)
        builder.Connect(
            debris.geometry_pose_port, scene_graph.get_source_pose_port(debris.source_id)
        )
        builder.ExportInput(debris.carrier_port, "carrier")
        self.diagram = builder.Build()
        self.plant, self.scene_graph, self.debris = plant, scene_graph, debris
        self.tasks = scenario.tasks
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.vehicle.prepare_context(plant, self.plant_context)

    def poses(self, carrier) -> list[RigidTransform]:
        """X_WD of each debris as SceneGraph sees it (through the query object)."""
        self.diagram.get_input_port().FixValue(self.context, np.asarray(carrier, float))
        query = self.scene_graph.get_query_output_port().Eval(
            self.scene_graph.GetMyContextFromRoot(self.context)
        )
        # Copies: the query object returns views of its cache.
        return [RigidTransform(query.GetPoseInWorld(frame)) for frame in self.debris.frame_ids]

    def set_arm(self, angles) -> None:
        for name, angle in zip(ARM_JOINTS, angles):
            self.plant.GetJointByName(name).set_angle(self.plant_context, angle)

    def set_base(self, q) -> None:
        positions = self.plant.GetPositions(self.plant_context).copy()
        positions[self.vehicle.plant_indices(self.plant)] = q
        self.plant.SetPositions(self.plant_context, positions)

    def world_pose(self, frame) -> RigidTransform:
        return frame.CalcPoseInWorld(self.plant_context)


@pytest.fixture
def setup(debris3d):
    return Setup(debris3d)


def test_one_frame_of_debris_shapes_per_task(setup):
    inspector = setup.scene_graph.model_inspector()
    assert setup.debris.carrier_port.size() == 3
    assert setup.debris.get_output_port().get_name() == "geometry_pose"
    for task, frame in zip(setup.tasks, setup.debris.frame_ids):
        assert inspector.GetName(frame) == f"debris_task_{task.id}"
        geometries = inspector.GetGeometries(frame)
        names = sorted(inspector.GetName(g).split("::")[-1] for g in geometries)
        assert names == sorted(name for name, *_ in DEBRIS_SHAPES)
        for geometry in geometries:  # visual only: shown by MeshcatVisualizer, no contact
            assert inspector.GetIllustrationProperties(geometry) is not None
            assert inspector.GetProximityProperties(geometry) is None


AT_TASK, IN_GRIPPER = Carrier.AT_TASK, Carrier.IN_GRIPPER


def test_at_their_task_points(setup):
    setup.set_base([1.0, 2.0, 0.5, 0.1, 0.2, 0.3])  # wherever the spacecraft is
    for task, X_WD in zip(setup.tasks, setup.poses([AT_TASK, AT_TASK, AT_TASK])):
        np.testing.assert_allclose(X_WD.translation(), task.position)
        np.testing.assert_allclose(X_WD.rotation().matrix(), np.eye(3))


def test_follows_the_tool_frame_in_the_gripper(setup):
    tool = setup.plant.GetFrameByName("tool")
    setup.set_base([0.3, -0.2, 0.1, 0.0, 0.1, 0.5])
    held = setup.poses([AT_TASK, IN_GRIPPER, AT_TASK])[1]
    assert held.IsNearlyEqualTo(setup.world_pose(tool), 1e-12)
    before = held.translation()
    setup.set_arm([0.5, -0.4, 0.8])  # the arm moves: the held debris goes with it
    held = setup.poses([AT_TASK, IN_GRIPPER, AT_TASK])[1]
    assert held.IsNearlyEqualTo(setup.world_pose(tool), 1e-12)
    assert np.linalg.norm(held.translation() - before) > 0.1
    others = setup.poses([AT_TASK, IN_GRIPPER, AT_TASK])
    np.testing.assert_allclose(others[0].translation(), setup.tasks[0].position)


def test_in_its_hold_slot_moving_with_the_base(setup):
    base = setup.plant.GetBodyByName("base")
    for q in ([0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [1.0, -0.5, 0.3, 0.2, -0.3, 1.2]):
        setup.set_base(q)
        X_WB = setup.world_pose(base.body_frame())
        poses = setup.poses([hold_slot_code(0), hold_slot_code(2), AT_TASK])
        for X_WD, slot in ((poses[0], 0), (poses[1], 2)):
            X_BD = X_WB.inverse() @ X_WD
            # On the cube's top face (0.40 m hull: z = 0.20), inside its footprint.
            assert X_BD.translation()[2] == pytest.approx(0.20 + DEBRIS_HALF_HEIGHT)
            assert np.all(np.abs(X_BD.translation()[:2]) < 0.2 - 0.03)
            assert X_BD.IsNearlyEqualTo(setup.debris._slots[slot], 1e-12)
    # The slots do not overlap.
    p = np.array([X.translation() for X in setup.debris._slots])
    assert min(np.linalg.norm(a - b) for i, a in enumerate(p) for b in p[i + 1 :]) >= SLOT_PITCH


@pytest.mark.parametrize("code", [-1, 0.5, 5, np.nan])
def test_a_bad_carrier_code_is_a_clear_error(setup, code):
    with pytest.raises(ValueError, match=r"carrier\[2\] = .* is not a carrier code .* 2..4 a "):
        setup.poses([AT_TASK, AT_TASK, code])  # 3 tasks: slot codes 2, 3, 4


def test_held_without_a_tool_frame_is_an_error(setup):
    plant = setup.plant
    debris = DebrisPoses(
        setup.scene_graph,
        plant,
        [[0.0, 0.0, 0.0]],
        names=["lone"],
        tool_frame=None,
        base_body=plant.GetBodyByName("base"),
        hold_slots=[],
        source_name="lone_debris",
    )
    body_poses = [RigidTransform()] * plant.num_bodies()
    assert debris.poses(body_poses, [AT_TASK])[0].IsExactlyIdentity()
    with pytest.raises(ValueError, match="no tool frame"):
        debris.poses(body_poses, [IN_GRIPPER])
    with pytest.raises(ValueError, match=r"= 2.0 is not a carrier code .*, no hold slots\)"):
        debris.poses(body_poses, [2.0])
    with pytest.raises(ValueError, match=r"2 body poses, but the plant has \d+ bodies"):
        debris.poses(body_poses[:2], [AT_TASK])
    with pytest.raises(ValueError, match=r"carrier has shape \(2,\), expected \(1,\)"):
        debris.poses(body_poses, [AT_TASK, AT_TASK])
    with pytest.raises(ValueError, match="task_points"):
        DebrisPoses(
            setup.scene_graph,
            plant,
            [0.0, 0.0],
            names=["x"],
            tool_frame=None,
            base_body=plant.GetBodyByName("base"),
            hold_slots=[],
            source_name="bad",
        )


def test_hold_slots_fill_a_grid_then_a_layer_above():
    slots = hold_slot_poses(5, (0.15, 0.15), 0.1, center=(0.01, 0.0))  # a 2 x 2 grid + 1
    p = np.array([X.translation() for X in slots])
    np.testing.assert_allclose(p[:4, 2], 0.1 + DEBRIS_HALF_HEIGHT)
    np.testing.assert_allclose(p[:4, :2].mean(axis=0), [0.01, 0.0])
    assert p[4, 2] == pytest.approx(0.1 + 3 * DEBRIS_HALF_HEIGHT)
    np.testing.assert_allclose(p[4, :2], p[0, :2])
