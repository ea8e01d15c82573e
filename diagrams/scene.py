"""The scene: obstacles with their keep-out zones, where the debris sits, the paths.

One scene builder per vehicle, chosen in one place (`make_scene`, by `scenario.vehicle`):

- `PlanarScene`: the air-bearing table (a thin box), each obstacle a column of its radius standing
  on it with a translucent keep-out ring, the debris at the task points at the height of the
  stowed arm's tool (so the gripper meets it), paths drawn just above the table;
- `SpatialScene`: free space (no table), each obstacle a sphere of its radius inside a translucent
  keep-out shell (radius + body radius + margin), the debris at the 3-D task points each in a
  small translucent marker sphere, paths as 3-D lines through the body positions.

Obstacles, the table and the task markers are SceneGraph geometry (illustration role) registered
on the plant's world body before Finalize, so any visualizer of the SceneGraph shows them. The
debris moves (the gripper carries it into the hold), so it is a geometry source of its own,
`DebrisPoses` (diagrams/debris.py), which `make_debris` configures for the vehicle after Finalize:
its points, the tool frame it follows and the hold slots on the base's top face. The planned and
flown paths are Meshcat lines. Meshcat recordings keep only transforms (Drake issue 20879): all of
this must be in the scene before a recording starts, except what is drawn after the run on purpose
(the flown path, a static line in the saved page).
"""

from __future__ import annotations

import abc

import numpy as np
from pydrake.geometry import Box, Cylinder, Meshcat, Rgba, SceneGraph, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant

from diagrams.debris import DebrisPoses, debris_frame_name, hold_slot_poses
from mission.scenario.types import Scenario
from mission.vehicles.registry import make_vehicle

OBSTACLE_HEIGHT = 0.3  # [m], a column standing on the table
OBSTACLE_COLOR = np.array([0.55, 0.15, 0.12, 1.0])
KEEP_OUT_COLOR = np.array([0.9, 0.3, 0.2, 0.25])  # translucent ring
KEEP_OUT_SHELL_COLOR = np.array([0.9, 0.3, 0.2, 0.15])  # translucent sphere (spatial)
TABLE_COLOR = np.array([0.22, 0.24, 0.28, 1.0])
TABLE_THICKNESS = 0.02  # [m]
TABLE_TOP_Z = -0.07  # [m], just below the spacecraft's hull
TASK_MARKER_COLOR = np.array([0.2, 0.8, 0.3, 0.35])  # translucent, around each debris (spatial)
TASK_MARKER_RADIUS = 0.08  # [m]
BACKGROUND_COLOR = (0.80, 0.82, 0.86)  # spatial: free space, no horizon
PLAN_COLOR = Rgba(0.15, 0.55, 0.95, 1.0)
FLOWN_COLOR = Rgba(0.95, 0.75, 0.1, 1.0)
PATH_Z = TABLE_TOP_Z + 0.005  # planar lines drawn just above the table [m]
MESHCAT_PREFIX = "/mission"


def obstacle_name(index: int) -> str:
    return f"obstacle_{index}"


def keep_out_name(index: int) -> str:
    return f"obstacle_{index}_keep_out"


def task_marker_name(task_id: int) -> str:
    return f"task_{task_id}_marker"


def _box_top(box: Box, X_BG: RigidTransform) -> float:
    """The highest z in B of a box at pose X_BG [m]."""
    half = np.array([box.width(), box.depth(), box.height()]) / 2
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    return float((X_BG @ corners.T)[2].max())


class Scene(abc.ABC):
    """What a vehicle's scene shares: the debris (where it sits, what it follows), Meshcat lines."""

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.vehicle = make_vehicle(scenario)

    # --- geometry (before Finalize) -------------------------------------------------------------
    def add_geometry(self, plant: MultibodyPlant) -> None:
        """Everything static; call before `plant.Finalize()`. (The debris is `make_debris`'s.)"""
        self.add_obstacles(plant)

    @abc.abstractmethod
    def add_obstacles(self, plant: MultibodyPlant) -> None:
        """Obstacles and their keep-out zones as world geometry."""

    @abc.abstractmethod
    def point(self, position) -> np.ndarray:
        """A scenario position (task, obstacle centre) as a 3-D point in W [m]."""

    # --- debris (after Finalize) ----------------------------------------------------------------
    def tool_frame(self, plant: MultibodyPlant):
        """The gripper's tool frame (the vehicle's `tool_frame_name`)."""
        return plant.GetFrameByName(self.vehicle.tool_frame_name)

    def debris_points(self, plant: MultibodyPlant) -> np.ndarray:
        """(M, 3) the debris points in W [m], in `scenario.tasks` order."""
        del plant
        return np.array([self.point(task.position) for task in self.scenario.tasks]).reshape(-1, 3)

    def hold_slots(self, plant: MultibodyPlant, scene_graph: SceneGraph) -> list[RigidTransform]:
        """One hold slot per task on the base's top face (`hold_slot_poses`): a grid inside the
        hull's footprint (the base's visual box whose name ends in "hull", else its largest
        box), resting on the highest of the base's boxes (the solar panel on the planar hull's
        top). A base drawn without boxes (a mesh hull) gets the square inside its keep-out
        radius, at half that radius above its origin: the slots only place the drawn debris."""
        inspector = scene_graph.model_inspector()
        base = plant.GetBodyByName(self.vehicle.body_name)
        top, boxes = -np.inf, []
        for geometry in plant.GetVisualGeometriesForBody(base):
            shape = inspector.GetShape(geometry)
            if not isinstance(shape, Box):
                continue
            X_BG = inspector.GetPoseInFrame(geometry)
            top = max(top, _box_top(shape, X_BG))
            named = inspector.GetName(geometry).endswith("hull")
            boxes.append((named, shape.width() * shape.depth(), shape, X_BG))
        if not boxes:
            radius = self.scenario.spacecraft.body_radius
            side = radius * np.sqrt(2.0)  # the square inscribed in the keep-out circle
            count = len(self.scenario.tasks)
            return hold_slot_poses(count, (side, side), radius / 2, center=np.zeros(2))
        _, _, shape, X_BH = max(boxes, key=lambda box: box[:2])
        return hold_slot_poses(
            len(self.scenario.tasks),
            (shape.width(), shape.depth()),
            top,
            center=X_BH.translation()[:2],
        )

    def make_debris(self, plant: MultibodyPlant, scene_graph: SceneGraph) -> DebrisPoses:
        """The debris geometry source of this scene (one frame per task, `debris_task_<id>`) for
        a finalized `plant`; add it to the builder and wire `body_poses` and `geometry_pose`."""
        return DebrisPoses(
            scene_graph,
            plant,
            self.debris_points(plant),
            names=[debris_frame_name(task.id) for task in self.scenario.tasks],
            tool_frame=self.tool_frame(plant),
            base_body=plant.GetBodyByName(self.vehicle.body_name),
            hold_slots=self.hold_slots(plant, scene_graph),
        )

    # --- Meshcat ---------------------------------------------------------------------------------
    @abc.abstractmethod
    def path_vertices(self, positions) -> np.ndarray:
        """(3, N) Meshcat vertices of body positions p_WB (N, position_dims)."""

    @abc.abstractmethod
    def configure_view(self, meshcat: Meshcat) -> None:
        """Camera on the whole workspace; no grid or axes."""

    def draw_path(
        self, meshcat: Meshcat, name: str, positions, rgba: Rgba, width: float = 3.0
    ) -> str:
        """Draws body positions (N, position_dims) as a Meshcat line at `/mission/<name>`."""
        path = f"{MESHCAT_PREFIX}/{name}"
        meshcat.SetLine(path, self.path_vertices(positions), line_width=width, rgba=rgba)
        return path

    def draw_plan(self, meshcat: Meshcat, plan, name: str = "planned_path") -> str:
        """The plan's legs (knot positions, in order) as one Meshcat line."""
        points = [self.vehicle.position(leg.q) for leg in plan.legs if len(leg.q)]
        dims = self.vehicle.position_dims
        positions = np.vstack(points) if points else np.zeros((0, dims))
        return self.draw_path(meshcat, name, positions, PLAN_COLOR)

    @staticmethod
    def _hide_grid_and_axes(meshcat: Meshcat) -> None:
        meshcat.SetProperty("/Grid", "visible", False)
        meshcat.SetProperty("/Axes", "visible", False)


class PlanarScene(Scene):
    """The air-bearing table with obstacle columns and keep-out rings; paths at table height."""

    def add_geometry(self, plant: MultibodyPlant) -> None:
        self.add_table(plant)
        super().add_geometry(plant)

    def point(self, position) -> np.ndarray:
        return np.array([position[0], position[1], 0.0])

    def debris_points(self, plant: MultibodyPlant) -> np.ndarray:
        """The task points at the height of the tool frame with the arm stowed (the planar arm
        may sit above the table's reference height): the gripper meets the debris there."""
        points = super().debris_points(plant)
        context = plant.CreateDefaultContext()
        self.vehicle.prepare_context(plant, context)
        points[:, 2] = self.tool_frame(plant).CalcPoseInWorld(context).translation()[2]
        return points

    def add_table(self, plant: MultibodyPlant) -> None:
        """The table (the workspace) as a thin box under the spacecraft."""
        (x_lo, x_hi), (y_lo, y_hi) = self.scenario.workspace.x, self.scenario.workspace.y
        center = [(x_lo + x_hi) / 2, (y_lo + y_hi) / 2, TABLE_TOP_Z - TABLE_THICKNESS / 2]
        plant.RegisterVisualGeometry(
            plant.world_body(),
            RigidTransform(center),
            Box(x_hi - x_lo, y_hi - y_lo, TABLE_THICKNESS),
            "table",
            TABLE_COLOR,
        )

    def add_obstacles(self, plant: MultibodyPlant) -> None:
        """Each obstacle as a column of its radius, ringed by a translucent disc of its keep-out."""
        world = plant.world_body()
        for index, obstacle in enumerate(self.scenario.obstacles):
            x, y = obstacle.center
            plant.RegisterVisualGeometry(
                world,
                RigidTransform([x, y, TABLE_TOP_Z + OBSTACLE_HEIGHT / 2]),
                Cylinder(obstacle.radius, OBSTACLE_HEIGHT),
                obstacle_name(index),
                OBSTACLE_COLOR,
            )
            plant.RegisterVisualGeometry(
                world,
                RigidTransform([x, y, TABLE_TOP_Z + 0.004]),
                Cylinder(self.scenario.keep_out_radius(obstacle), 0.004),
                keep_out_name(index),
                KEEP_OUT_COLOR,
            )

    def path_vertices(self, positions) -> np.ndarray:
        xy = np.asarray(positions, float).reshape(-1, 2)
        return np.vstack([xy.T, np.full(len(xy), PATH_Z)])

    def configure_view(self, meshcat: Meshcat) -> None:
        """An oblique view of the whole table from its -y side; no grid or axes."""
        (x_lo, x_hi), (y_lo, y_hi) = self.scenario.workspace.x, self.scenario.workspace.y
        center = np.array([(x_lo + x_hi) / 2, (y_lo + y_hi) / 2, TABLE_TOP_Z])
        width = max(x_hi - x_lo, y_hi - y_lo)
        meshcat.SetCameraPose(center + np.array([0.0, -0.4 * width, 0.45 * width]), center)
        self._hide_grid_and_axes(meshcat)


class SpatialScene(Scene):
    """Free space: obstacle spheres in translucent keep-out shells; 3-D paths."""

    def point(self, position) -> np.ndarray:
        return np.asarray(position, float).reshape(3)

    def add_obstacles(self, plant: MultibodyPlant) -> None:
        """Each obstacle as a sphere of its radius inside a translucent sphere of its keep-out
        radius (r_obs + r_body + margin: where the body centre may not go)."""
        world = plant.world_body()
        for index, obstacle in enumerate(self.scenario.obstacles):
            X_WO = RigidTransform(self.point(obstacle.center))
            plant.RegisterVisualGeometry(
                world, X_WO, Sphere(obstacle.radius), obstacle_name(index), OBSTACLE_COLOR
            )
            plant.RegisterVisualGeometry(
                world,
                X_WO,
                Sphere(self.scenario.keep_out_radius(obstacle)),
                keep_out_name(index),
                KEEP_OUT_SHELL_COLOR,
            )

    def path_vertices(self, positions) -> np.ndarray:
        return np.asarray(positions, float).reshape(-1, 3).T

    def add_geometry(self, plant: MultibodyPlant) -> None:
        super().add_geometry(plant)
        self.add_task_markers(plant)

    def add_task_markers(self, plant: MultibodyPlant) -> None:
        """A translucent sphere around each debris (a few centimetres across, hard to spot in
        a view of the whole workspace otherwise)."""
        for task in self.scenario.tasks:
            plant.RegisterVisualGeometry(
                plant.world_body(),
                RigidTransform(self.point(task.position)),
                Sphere(TASK_MARKER_RADIUS),
                task_marker_name(task.id),
                TASK_MARKER_COLOR,
            )

    def content_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners [m] of the start, the tasks and the keep-out spheres."""
        points = [self.point(self.scenario.start.position)]
        points += [self.point(task.position) for task in self.scenario.tasks]
        for obstacle in self.scenario.obstacles:
            radius = self.scenario.keep_out_radius(obstacle)
            points += [self.point(obstacle.center) + sign * radius for sign in (-1.0, 1.0)]
        points = np.array(points)
        return points.min(axis=0), points.max(axis=0)

    def configure_view(self, meshcat: Meshcat) -> None:
        """An oblique view from above the -y side (x to the right, z up) at the start, the tasks
        and the obstacles, all in frame; one background colour."""
        lower, upper = self.content_box()
        center = (lower + upper) / 2
        size = float(np.linalg.norm(upper - lower))
        direction = np.array([0.0, -0.6, 0.8])
        camera = center + 0.62 * size * direction / np.linalg.norm(direction)
        meshcat.SetCameraPose(camera, center)
        self._hide_grid_and_axes(meshcat)
        # One background colour: Meshcat's two-tone sky reads as a floor that is not there.
        for key in ("top_color", "bottom_color"):
            meshcat.SetProperty("/Background", key, list(BACKGROUND_COLOR))


SCENES = {"planar": PlanarScene, "spatial": SpatialScene}


def make_scene(scenario: Scenario) -> Scene:
    """The scene builder of `scenario.vehicle`."""
    try:
        return SCENES[scenario.vehicle](scenario)
    except KeyError:
        raise ValueError(f"vehicle: no scene for {scenario.vehicle!r}") from None
