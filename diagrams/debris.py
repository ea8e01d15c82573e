"""The debris as moving SceneGraph geometry: at its task point, in the gripper, or in the hold.

The debris used to be a model welded to the world at each task point; with arm captures it moves
(the gripper carries it, then it is stowed on the base), so it is a geometry source of its own:
`DebrisPoses` registers one SceneGraph frame per task (named `debris_task_<id>`, so a Meshcat
recording shows it under that name) carrying the debris shapes (`DEBRIS_SHAPES`, illustration
role: visual only, no mass, no contact), and outputs the frames' poses from the plant's body
poses and one carrier code per task (diagrams/carrier.py):

    Carrier.AT_TASK     at its task point p_WT (world-aligned)
    Carrier.IN_GRIPPER  held: the debris frame is the gripper's tool frame (the point the capture
                        aims at sits on the tool point; the debris turns with the gripper)
    hold_slot_code(k)   stowed in hold slot k: a fixed pose X_BS_k on the base body, moving with
                        the base

The debris frame's origin is the point the capture aims at. At the grasp it jumps onto the tool
point (by at most the grasp distance, 2 cm) and takes the tool's orientation: the system has no
state to remember the offset at the grasp, and the jump is below what a view shows.

Where the debris sits is the scene's business (diagrams/scene.py): the task points in 3-D (the
planar scene lifts them to the tool's height so the gripper meets them), the tool frame and base
body to follow, and the hold slots (`hold_slot_poses`, a grid on the base's top face).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    Box,
    Cylinder,
    FramePoseVector,
    GeometryFrame,
    GeometryInstance,
    MakePhongIllustrationProperties,
    SceneGraph,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from diagrams.carrier import Carrier, hold_slot_code

# The debris shapes in its frame D (origin: the point the capture aims at): a tumbling-looking
# cluster a few centimetres across. (name, X_DG, shape, rgba)
DEBRIS_SHAPES = (
    ("core", RigidTransform(), Box(0.05, 0.035, 0.04), (0.55, 0.55, 0.5, 1.0)),
    (
        "fragment",
        RigidTransform(RollPitchYaw(0.4, 0.3, 0.7), [0.015, 0.01, 0.02]),
        Box(0.03, 0.012, 0.02),
        (0.7, 0.45, 0.2, 1.0),
    ),
    (
        "antenna",
        RigidTransform(RollPitchYaw(0.8, 0.0, 0.3), [-0.02, -0.01, 0.01]),
        Cylinder(0.003, 0.06),
        (0.8, 0.8, 0.8, 1.0),
    ),
)
DEBRIS_HALF_HEIGHT = 0.02  # of the core box [m]: a stowed debris rests on the face below it
SLOT_PITCH = 0.07  # [m] between neighbouring hold slots (the cluster is about 6 cm across)


def debris_frame_name(task_id: int) -> str:
    return f"debris_task_{task_id}"


def hold_slot_poses(count: int, footprint, top: float, center=(0.0, 0.0)) -> list[RigidTransform]:
    """`count` hold slots X_BS on a face at height `top` of the base frame B: a grid at
    SLOT_PITCH centred on `center` inside the face's `footprint` (x, y extents [m]), filled
    row by row (+x first), a layer above when the face is full. The debris rests on the face."""
    columns = max(1, math.floor(footprint[0] / SLOT_PITCH))
    rows = max(1, math.floor(footprint[1] / SLOT_PITCH))
    slots = []
    for k in range(count):
        layer, cell = divmod(k, columns * rows)
        row, column = divmod(cell, columns)
        x = center[0] + (column - (columns - 1) / 2) * SLOT_PITCH
        y = center[1] + ((rows - 1) / 2 - row) * SLOT_PITCH
        z = top + DEBRIS_HALF_HEIGHT + layer * 2 * DEBRIS_HALF_HEIGHT
        slots.append(RigidTransform([x, y, z]))
    return slots


class DebrisPoses(LeafSystem):
    """Inputs `body_poses` (the plant's body poses, by body index) and `carrier` (M codes, one
    per task); output `geometry_pose` (FramePoseVector of the M debris frames) for SceneGraph."""

    def __init__(
        self,
        scene_graph: SceneGraph,
        plant: MultibodyPlant,
        task_points,
        *,
        names,
        tool_frame,
        base_body,
        hold_slots,
        source_name: str = "debris",
    ):
        """
        Args:
            scene_graph: where the debris geometry is registered (as source `source_name`).
            plant: the finalized plant whose body poses come in.
            task_points: (M, 3) the debris points p_WT in W [m], in carrier order.
            names: M frame names (e.g. `debris_frame_name(task.id)`), shown by visualizers.
            tool_frame: the plant frame a held debris follows (the gripper's tool frame); None
                when the model has none (then code 1 is an error).
            base_body: the plant body carrying the hold slots.
            hold_slots: poses X_BS of the hold slots in the base body's frame.
        """
        super().__init__()
        points = np.asarray(task_points, float)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"task_points must be (M, 3), got shape {points.shape}")
        names = list(names)
        if len(names) != len(points):
            raise ValueError(f"{len(points)} task points but {len(names)} names")
        self.task_points = points  # (M, 3) [m], in carrier order
        self._X_W_task = [RigidTransform(p) for p in points]
        self._slots = [RigidTransform(X) for X in hold_slots]
        if tool_frame is not None:
            self._tool_body = int(tool_frame.body().index())
            self._X_B_tool = tool_frame.GetFixedPoseInBodyFrame()
        else:
            self._tool_body = None
        self._base_body = int(base_body.index())
        self._num_bodies = plant.num_bodies()

        self.source_id = scene_graph.RegisterSource(source_name)
        self.frame_ids = []
        for name in names:
            frame_id = scene_graph.RegisterFrame(self.source_id, GeometryFrame(name))
            for shape_name, X_DG, shape, rgba in DEBRIS_SHAPES:
                instance = GeometryInstance(X_DG, shape, shape_name)
                instance.set_illustration_properties(MakePhongIllustrationProperties(rgba))
                scene_graph.RegisterGeometry(self.source_id, frame_id, instance)
            self.frame_ids.append(frame_id)

        self.body_poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        self.carrier_port = self.DeclareVectorInputPort("carrier", len(points))
        self.geometry_pose_port = self.DeclareAbstractOutputPort(
            "geometry_pose",
            lambda: AbstractValue.Make(FramePoseVector()),
            self._calc_geometry_pose,
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )

    def poses(self, body_poses, carrier) -> list[RigidTransform]:
        """X_WD of each debris for these body poses (by body index) and carrier codes."""
        carrier = np.asarray(carrier, float)
        if carrier.shape != (len(self._X_W_task),):
            raise ValueError(
                f"DebrisPoses: carrier has shape {carrier.shape}, expected "
                f"({len(self._X_W_task)},): one code per task"
            )
        if len(body_poses) != self._num_bodies:
            raise ValueError(
                f"DebrisPoses: {len(body_poses)} body poses, but the plant has "
                f"{self._num_bodies} bodies (its body_poses output, by body index)"
            )
        poses = []
        end = hold_slot_code(len(self._slots))  # one past the last hold slot's code
        for i, (code, X_W_task) in enumerate(zip(carrier, self._X_W_task)):
            slot = code - Carrier.HOLD_SLOT_0
            # (A NaN fails the range test.)
            if not Carrier.AT_TASK <= code < end or code != round(code):
                first = Carrier.HOLD_SLOT_0
                slots = {0: "no hold slots", 1: f"{first} the hold slot"}.get(
                    end - first, f"{first}..{end - 1} a hold slot"
                )
                raise ValueError(
                    f"DebrisPoses: carrier[{i}] = {code} is not a carrier code (0 at the task, "
                    f"1 in the gripper, {slots})"
                )
            if code == Carrier.AT_TASK:
                poses.append(X_W_task)
            elif code == Carrier.IN_GRIPPER:
                if self._tool_body is None:
                    raise ValueError(f"DebrisPoses: carrier[{i}] = 1, but there is no tool frame")
                poses.append(body_poses[self._tool_body] @ self._X_B_tool)
            else:
                poses.append(body_poses[self._base_body] @ self._slots[int(slot)])
        return poses

    def _calc_geometry_pose(self, context, output) -> None:
        poses = self.poses(self.body_poses_port.Eval(context), self.carrier_port.Eval(context))
        frame_poses = output.get_mutable_value()
        for frame_id, X_WD in zip(self.frame_ids, poses):
            frame_poses.set_value(frame_id, X_WD)
