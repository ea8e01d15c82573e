"""The static scene of each vehicle: geometry names, shapes and poses; paths in Meshcat."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from diagrams.debris import DEBRIS_HALF_HEIGHT
from diagrams.scene import PATH_Z, PlanarScene, SpatialScene, make_scene
from mission.scenario.loading import load_scenario
from mission.vehicles.models import configure_parser
from mission.vehicles.registry import make_vehicle


def build(scenario):
    """Plant + SceneGraph with the vehicle and its scene; {geometry name: id}, plant, context."""
    names, inspector, plant, _, _ = build_with_debris(scenario)
    return names, inspector, plant, plant.CreateDefaultContext()


def build_with_debris(scenario):
    """`build`'s, the scene's DebrisPoses (registered, not wired) and the SceneGraph."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    parser = configure_parser(Parser(plant))
    make_vehicle(scenario).add_model(plant, parser)
    scene = make_scene(scenario)
    scene.add_geometry(plant)
    plant.Finalize()
    debris = scene.make_debris(plant, scene_graph)
    inspector = scene_graph.model_inspector()
    names = {inspector.GetName(g): g for g in inspector.GetAllGeometryIds()}
    return names, inspector, plant, debris, scene_graph


@pytest.fixture(scope="module")
def debris3d():
    return load_scenario("debris3d")


def test_the_scene_is_chosen_by_vehicle(debris3d):
    assert isinstance(make_scene(debris3d), SpatialScene)
    assert isinstance(make_scene(load_scenario("table1")), PlanarScene)


def test_spatial_obstacles_are_spheres_in_keep_out_shells_without_a_table(debris3d):
    names, inspector, _, _ = build(debris3d)
    assert "table" not in names
    for i, obstacle in enumerate(debris3d.obstacles):
        for name, radius in (
            (f"obstacle_{i}", obstacle.radius),
            (f"obstacle_{i}_keep_out", obstacle.radius + 0.45 + 0.05),
        ):
            shape = inspector.GetShape(names[name])
            assert type(shape).__name__ == "Sphere" and shape.radius() == pytest.approx(radius)
            X_WG = inspector.GetPoseInFrame(names[name])
            np.testing.assert_allclose(X_WG.translation(), obstacle.center)
    shell = inspector.GetIllustrationProperties(names["obstacle_0_keep_out"])
    assert shell.GetProperty("phong", "diffuse").a() < 0.5  # translucent


def debris_at_rest(plant, debris):
    """Each debris's X_WD with every carrier code 0 (the body poses do not matter then)."""
    body_poses = [RigidTransform()] * plant.num_bodies()
    return debris.poses(body_poses, np.zeros(debris.carrier_port.size()))


def test_spatial_debris_sits_at_the_3d_task_points(debris3d):
    _, inspector, plant, debris, _ = build_with_debris(debris3d)
    for task, frame, X_WD in zip(debris3d.tasks, debris.frame_ids, debris_at_rest(plant, debris)):
        assert inspector.GetName(frame) == f"debris_task_{task.id}"
        np.testing.assert_allclose(X_WD.translation(), task.position)
        assert not plant.HasModelInstanceNamed(f"debris_task_{task.id}")  # no longer welded
    assert make_scene(debris3d).tool_frame(plant).name() == "tool"


def test_spatial_hold_slots_are_on_the_cube_top_clear_of_the_stowed_arm(debris3d):
    _, _, plant, debris, _ = build_with_debris(debris3d)
    slots = np.array([X.translation() for X in debris._slots])
    assert len(slots) == len(debris3d.tasks)
    np.testing.assert_allclose(slots[:, 2], 0.20 + DEBRIS_HALF_HEIGHT)  # the 0.40 m hull's top
    assert np.abs(slots[:, :2]).max() < 0.2 - 0.03  # inside its footprint


def test_spatial_scene_holds_the_base_and_the_arm(debris3d):
    names, _, _, _ = build(debris3d)
    for part in ("hull", "shoulder_housing", "finger_left"):
        assert any(name.endswith(part) for name in names), part


def test_planar_scene_keeps_its_table_columns_and_rings():
    table1 = load_scenario("table1")
    names, inspector, plant, context = build(table1)
    assert type(inspector.GetShape(names["table"])).__name__ == "Box"
    for i in range(len(table1.obstacles)):
        assert type(inspector.GetShape(names[f"obstacle_{i}"])).__name__ == "Cylinder"
        assert type(inspector.GetShape(names[f"obstacle_{i}_keep_out"])).__name__ == "Cylinder"


def test_planar_debris_is_at_the_tool_height_and_its_hold_above_the_solar_panel():
    table1 = load_scenario("table1")
    _, _, plant, debris, _ = build_with_debris(table1)
    scene = make_scene(table1)
    # The tool's height with the arm stowed: where the gripper meets the debris. table1's
    # spacecraft has an arm, so its tool frame must be found (no fall-back to the table's z = 0).
    tool = scene.tool_frame(plant)
    assert tool is not None
    context = plant.CreateDefaultContext()
    scene.vehicle.prepare_context(plant, context)
    height = tool.CalcPoseInWorld(context).translation()[2]
    assert height > 0.0
    for task, X_WD in zip(table1.tasks, debris_at_rest(plant, debris)):
        np.testing.assert_allclose(X_WD.translation(), [*task.position, height], atol=1e-12)
    slots = np.array([X.translation() for X in debris._slots])
    # The solar panel's top (0.065 + 0.005 m) is the highest of the hull's boxes.
    assert slots[:, 2].min() == pytest.approx(0.07 + DEBRIS_HALF_HEIGHT)


def test_paths_are_3d_lines_for_the_spatial_vehicle_and_at_table_height_for_the_planar(debris3d):
    positions = np.array([[0.0, 0.0, 0.0], [1.0, -0.5, 0.7]])
    np.testing.assert_array_equal(make_scene(debris3d).path_vertices(positions), positions.T)
    planar = make_scene(load_scenario("table1")).path_vertices(positions[:, :2])
    np.testing.assert_array_equal(planar, [[0.0, 1.0], [0.0, -0.5], [PATH_Z, PATH_Z]])


def test_plan_and_view_in_meshcat(debris3d):
    class Plan:
        legs = [type("Leg", (), {"q": np.array([[0, 0, 0, 0, 0, 0], [1, 1, 0.5, 0, 0, 0]])})()]

    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    scene = make_scene(debris3d)
    scene.configure_view(meshcat)
    assert scene.draw_plan(meshcat, Plan()) == "/mission/planned_path"
    assert meshcat.HasPath("/mission/planned_path")


def test_a_base_drawn_without_boxes_gets_slots_inside_its_keep_out_radius(tmp_path):
    """A user's hull of meshes or spheres (no visual box on the base): the slots of the drawn
    debris sit in the square inside `body_radius`, at half of it; no traceback."""
    from tests.vehicles.user_models import PROBE_URDF, spatial_scenario, write_model, write_scenario

    box = '<visual name="hull"><geometry><box size="0.3 0.3 0.3"/></geometry></visual>'
    assert box in PROBE_URDF
    write_model(
        tmp_path,
        "probe.urdf",
        PROBE_URDF.replace(
            box, '<visual name="hull"><geometry><sphere radius="0.2"/></geometry></visual>'
        ),
    )
    scenario = load_scenario(write_scenario(tmp_path, spatial_scenario()))
    _, _, _, debris, _ = build_with_debris(scenario)
    slots = np.array([X.translation() for X in debris._slots])
    radius = scenario.spacecraft.body_radius
    assert len(slots) == len(scenario.tasks)
    np.testing.assert_allclose(slots[:, 2], radius / 2 + DEBRIS_HALF_HEIGHT)
    assert np.abs(slots[:, :2]).max() <= radius / np.sqrt(2.0)
