"""The static scene of each vehicle: geometry names, shapes and poses; paths in Meshcat."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from diagrams.scene import PATH_Z, PlanarScene, SpatialScene, make_scene
from mission.models import configure_parser
from mission.scenario import load_scenario
from mission.vehicle import make_vehicle


def build(scenario):
    """Plant + SceneGraph with the vehicle and its scene; {geometry name: id}, plant, context."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    parser = configure_parser(Parser(plant))
    make_vehicle(scenario).add_model(plant, parser)
    make_scene(scenario).add_geometry(plant, parser)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    names = {inspector.GetName(g): g for g in inspector.GetAllGeometryIds()}
    return names, inspector, plant, plant.CreateDefaultContext()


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


def test_spatial_debris_sits_at_the_3d_task_points(debris3d):
    _, _, plant, context = build(debris3d)
    for task in debris3d.tasks:
        frame = plant.GetFrameByName(
            "debris", plant.GetModelInstanceByName(f"debris_task_{task.id}")
        )
        X_WT = plant.CalcRelativeTransform(context, plant.world_frame(), frame)
        np.testing.assert_allclose(X_WT.translation(), task.position)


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
    task = table1.tasks[0]
    frame = plant.GetFrameByName("debris", plant.GetModelInstanceByName(f"debris_task_{task.id}"))
    X_WT = plant.CalcRelativeTransform(context, plant.world_frame(), frame)
    np.testing.assert_allclose(X_WT.translation(), [*task.position, 0.0])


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
