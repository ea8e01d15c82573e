"""Static scene: debris at the task points, obstacles with their keep-out zones, the table, paths.

Debris, obstacles and the table are SceneGraph geometry (illustration role) registered on the
plant's world body before Finalize, so any visualizer of the SceneGraph shows them. The planned and
flown paths are Meshcat lines. Meshcat recordings keep only transforms (Drake issue 20879): all of
this must be in the scene before a recording starts, except what is drawn after the run on purpose
(the flown path, a static line in the saved page).
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Box, Cylinder, Meshcat, Rgba
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from mission.models import DEBRIS_URL, configure_parser
from mission.scenario import Scenario

OBSTACLE_HEIGHT = 0.3  # [m], a column standing on the table
OBSTACLE_COLOR = np.array([0.55, 0.15, 0.12, 1.0])
KEEP_OUT_COLOR = np.array([0.9, 0.3, 0.2, 0.25])  # translucent ring
TABLE_COLOR = np.array([0.22, 0.24, 0.28, 1.0])
TABLE_THICKNESS = 0.02  # [m]
TABLE_TOP_Z = -0.07  # [m], just below the spacecraft's hull
PLAN_COLOR = Rgba(0.15, 0.55, 0.95, 1.0)
FLOWN_COLOR = Rgba(0.95, 0.75, 0.1, 1.0)
PATH_Z = TABLE_TOP_Z + 0.005  # lines drawn just above the table [m]
MESHCAT_PREFIX = "/mission"


def debris_model_name(task_id: int) -> str:
    return f"debris_task_{task_id}"


def add_debris(plant: MultibodyPlant, parser: Parser, scenario: Scenario) -> dict[int, object]:
    """Welds one debris model at each task point (before Finalize); returns {task id: instance}."""
    parser = configure_parser(parser)
    instances = {}
    for task in scenario.tasks:
        (instance,) = parser.AddModels(url=DEBRIS_URL)
        plant.RenameModelInstance(instance, debris_model_name(task.id))
        frame = plant.GetFrameByName("debris", instance)
        X_WT = RigidTransform([task.position[0], task.position[1], 0.0])
        plant.WeldFrames(plant.world_frame(), frame, X_WT)
        instances[task.id] = instance
    return instances


def add_obstacles(plant: MultibodyPlant, scenario: Scenario) -> None:
    """Each obstacle as a cylinder of its radius, ringed by a translucent disc of its keep-out."""
    world = plant.world_body()
    for index, obstacle in enumerate(scenario.obstacles):
        x, y = obstacle.center
        column_z = TABLE_TOP_Z + OBSTACLE_HEIGHT / 2
        plant.RegisterVisualGeometry(
            world,
            RigidTransform([x, y, column_z]),
            Cylinder(obstacle.radius, OBSTACLE_HEIGHT),
            f"obstacle_{index}",
            OBSTACLE_COLOR,
        )
        plant.RegisterVisualGeometry(
            world,
            RigidTransform([x, y, TABLE_TOP_Z + 0.004]),
            Cylinder(scenario.keep_out_radius(obstacle), 0.004),
            f"obstacle_{index}_keep_out",
            KEEP_OUT_COLOR,
        )


def add_table(plant: MultibodyPlant, scenario: Scenario) -> None:
    """The air-bearing table (the workspace) as a thin box under the spacecraft."""
    (x_lo, x_hi), (y_lo, y_hi) = scenario.workspace.x, scenario.workspace.y
    center = [(x_lo + x_hi) / 2, (y_lo + y_hi) / 2, TABLE_TOP_Z - TABLE_THICKNESS / 2]
    plant.RegisterVisualGeometry(
        plant.world_body(),
        RigidTransform(center),
        Box(x_hi - x_lo, y_hi - y_lo, TABLE_THICKNESS),
        "table",
        TABLE_COLOR,
    )


def add_scene_geometry(plant: MultibodyPlant, parser: Parser, scenario: Scenario) -> None:
    """Table, obstacles and debris; call before `plant.Finalize()`."""
    add_table(plant, scenario)
    add_obstacles(plant, scenario)
    add_debris(plant, parser, scenario)


def path_vertices(legs) -> np.ndarray:
    """(3, N) points of the legs' knot positions, one polyline, at PATH_Z."""
    points = [np.asarray(leg.q, float)[:, :2] for leg in legs if len(leg.q)]
    if not points:
        return np.zeros((3, 0))
    xy = np.vstack(points)
    return np.vstack([xy.T, np.full(len(xy), PATH_Z)])


def draw_path(meshcat: Meshcat, name: str, xy: np.ndarray, rgba: Rgba, width: float = 3.0) -> str:
    """Draws the (N, 2) path `xy` as a Meshcat line at `/mission/<name>`; returns the path."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    vertices = np.vstack([xy.T, np.full(len(xy), PATH_Z)])
    path = f"{MESHCAT_PREFIX}/{name}"
    meshcat.SetLine(path, vertices, line_width=width, rgba=rgba)
    return path


def configure_view(meshcat: Meshcat, scenario: Scenario) -> None:
    """An oblique view of the whole table from its -y side; no grid or axes."""
    (x_lo, x_hi), (y_lo, y_hi) = scenario.workspace.x, scenario.workspace.y
    center = np.array([(x_lo + x_hi) / 2, (y_lo + y_hi) / 2, TABLE_TOP_Z])
    width = max(x_hi - x_lo, y_hi - y_lo)
    meshcat.SetCameraPose(center + np.array([0.0, -0.4 * width, 0.45 * width]), center)
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)


def draw_plan(meshcat: Meshcat, plan, name: str = "planned_path") -> str:
    """The plan's legs (knot positions, in order) as one Meshcat line."""
    vertices = path_vertices(plan.legs)
    return draw_path(meshcat, name, vertices[:2].T, PLAN_COLOR)
