"""The arm's capture phases as plain Python: reach -> grasp -> stow, one task at a time
(docs/method.md, section 11). The capture sequencer LeafSystem (diagrams/capture_sequencer.py)
calls `ArmCaptureLogic.step` from its periodic update.

Once the mission supervisor asks for a capture (the task id; the base has arrived and its
thrusters are off), the phases are
1. reach: the grasp configuration planned by inverse kinematics (mission.vehicles.grasp.GraspPlanner:
   tool point on the target, gripper axis as close to the line of sight as the arm allows, joint
   limits, no collision with the base) at the base pose the arm's reaction will have carried the
   base to by the end of the reach (free-floating prediction), and the minimum-jerk joint motion
   stowed -> grasp over `arm.reach_time` (zero velocity at both ends);
2. grasp: once the reach is over, as soon as the true tool point is within `arm.grasp_distance` of
   the target (the debris then rides in the gripper: `Carrier.IN_GRIPPER`). When the tool is
   farther (a disturbance pushed the floating base), up to `arm.corrections` corrective reaches of
   `arm.correction_time` are planned the same way from the true state; if the grasp still does
   not come within `arm.grasp_timeout` after the last, or no grasp configuration exists, the
   attempt is aborted: the arm stows without the debris and an abort is counted, upon which the
   supervisor brings the base back to the capture pose and asks again (once its request has
   dropped to 0);
3. stow: the arm back to its stowed angles over `arm.stow_time`, with the debris, which then goes
   to the next hold slot on the base; the capture is complete, with its `ArmCaptureRecord`: reach
   time, grasp error, how far the base moved and turned from the reach start to the grasp (the
   arm's reaction: momentum is conserved) and over the whole phase, the base's speed at the
   release.

While idle the arm holds its stowed angles. Plant states are the simulation plant's [q, v] (base
and arm joints, in the plant's order); poses are in the world frame W; times in s.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from enum import Enum

import numpy as np
from pydrake.math import RotationMatrix

from diagrams.carrier import Carrier, hold_slot_code
from diagrams.mission_progress import rest_reference
from mission.vehicles.grasp import GraspPlanner
from mission.vehicles.joint_motion import JointMotion
from mission.vehicles.registry import make_vehicle


class ArmPhase(str, Enum):
    IDLE = "idle"  # stowed, waiting for a request
    REACH = "reach"  # moving to the grasp configuration (the first reach or a correction)
    GRASP = "grasp"  # reached, waiting for the tool to come within grasp_distance
    STOW = "stow"  # stowing with the debris
    ABORT = "abort"  # stowing without the debris (the attempt given up)


@dataclass(frozen=True)
class ArmCaptureRecord:
    """One capture's arm phases. Times are simulation times [s]."""

    task: int
    start_time: float  # the reach began (the base had arrived and was released)
    reach_s: float  # reach start -> grasp [s]
    grasp_error: float  # tool point to target when the gripper closed [m]
    end_time: float  # the arm was stowed again with the debris
    # The arm's reaction: the base's displacement and rotation (angle of R_start^T R) from the
    # reach start to the grasp. Over the whole phase the stow retraces the reach, so the arm's
    # own share largely cancels (the centre of mass stays put) and what remains is the release's
    # residual motion times the phase's length, reported apart.
    drift_position: float  # [m], reach start -> grasp
    drift_attitude: float  # [rad], reach start -> grasp
    phase_drift_position: float  # [m], reach start -> stowed (where the next leg starts)
    phase_drift_attitude: float  # [rad], reach start -> stowed
    release_speed: float  # the base's speed when the reach began [m/s]
    axis_angle: float  # gripper axis vs line of sight at the planned grasp [rad]
    predicted_tool_error: float  # the plan's tool error at the predicted final base pose [m]
    reaches: int = 1  # the reach and its corrective reaches


@dataclass(frozen=True)
class ArmAbortRecord:
    """A capture attempt given up: the arm stowed without the debris."""

    task: int
    time: float  # when the arm was stowed again [s]
    reason: str


@dataclass(frozen=True)
class ArmProgress:
    """Where the capture phases stand. Immutable: transitions make new values."""

    carrier: tuple[int, ...]  # a `Carrier` code per task, in the scenario's order
    hold: np.ndarray  # joint angles held when no motion is active [rad]
    phase: ArmPhase = ArmPhase.IDLE
    task: int = 0  # the task being captured (0 when idle)
    motion: JointMotion | None = None
    motion_start: float = 0.0  # simulation time of the motion's tau = 0 [s]
    phase_start: float = 0.0  # [s]
    reach_start: float = 0.0  # [s]
    base_start: tuple = ()  # (p_WB, R_WB as 3x3) when the reach began
    base_grasp: tuple = ()  # (p_WB, R_WB as 3x3) at the grasp
    release_speed: float = float("nan")  # the base's speed when the reach began [m/s]
    grasp_error: float = float("nan")  # [m]
    grasp_time: float = float("nan")  # [s]
    axis_angle: float = float("nan")  # [rad]
    predicted_tool_error: float = float("nan")  # [m]
    records: tuple[ArmCaptureRecord, ...] = ()
    reaches: int = 0  # reaches so far in this attempt (the first and the corrective ones)
    aborts: tuple[ArmAbortRecord, ...] = ()
    abort_reason: str = ""  # why the attempt being stowed was given up
    awaiting_clear: bool = False  # after an abort: no new reach until the request drops to 0

    def __deepcopy__(self, memo):
        return self  # immutable

    @property
    def completed(self) -> int:
        return len(self.records)

    def reference(self, time: float) -> np.ndarray:
        """[q, v, a] of the arm joints at simulation `time` [s] ([rad, rad/s, rad/s^2])."""
        if self.motion is None:
            return self.hold_reference
        return np.concatenate(self.motion.at(time - self.motion_start))

    @functools.cached_property
    def hold_reference(self) -> np.ndarray:
        """The reference while no motion is active: the held angles at rest."""
        return rest_reference(self.hold)


def base_displacement(start: tuple, end: tuple) -> tuple[float, float]:
    """(||p_end - p_start|| [m], angle of R_start^T R_end [rad]) of two (p_WB, R_WB) poses."""
    (p_start, R_start), (p_end, R_end) = start, end
    turn = RotationMatrix(R_start.T @ R_end).ToAngleAxis().angle()
    return float(np.linalg.norm(p_end - p_start)), float(turn)


class ArmCaptureLogic:
    """The capture phases of a scenario's arm (see the module). Transitions are functions of
    (progress, plant state, request, time) that return the progress unchanged (the same object)
    or a new one; they read the plant through the GraspPlanner's own plant and context."""

    def __init__(self, scenario, planner: GraspPlanner, targets: dict[int, np.ndarray]):
        """
        Args:
            scenario: the mission; the arm's timing and distances from `scenario.arm`.
            planner: plans the reaches; its plant (same positions, same order as the
                simulation plant's) also gives the base pose and the tool point.
            targets: task id -> the 3-D point p_WT in W the tool aims at [m], one per task (for
                the planar vehicle at the stowed tool's height, as `diagrams.debris` gives
                them: the arm moves in its plane).
        """
        if not isinstance(planner, GraspPlanner):  # else an AttributeError at its plant
            raise TypeError(
                "planner: expected a GraspPlanner (mission.vehicles.grasp.grasp_planner_for), "
                f"got {type(planner).__name__}"
            )
        arm = scenario.arm
        self.planner = planner
        self.vehicle = make_vehicle(scenario)
        self.task_ids = [task.id for task in scenario.tasks]
        self.targets = {task: _point(task, p) for task, p in targets.items()}
        if sorted(self.targets) != sorted(self.task_ids):
            raise ValueError(
                f"one target per task is needed: targets for {sorted(self.targets)}, "
                f"tasks {sorted(self.task_ids)}"
            )
        self.reach_time, self.stow_time = arm.reach_time, arm.stow_time
        self.grasp_distance, self.grasp_timeout = arm.grasp_distance, arm.grasp_timeout
        self.corrections, self.correction_time = arm.corrections, arm.correction_time
        plant = planner.plant
        self.num_positions = plant.num_positions()
        self.arm_indices = np.asarray(self.vehicle.arm_indices(plant), int)
        self.stowed = np.asarray(self.vehicle.stowed_joints, float)
        self.base_body = plant.GetBodyByName(self.vehicle.body_name)

    def initial(self) -> ArmProgress:
        """Idle, the arm stowed, every debris at its task."""
        return ArmProgress(carrier=(Carrier.AT_TASK,) * len(self.task_ids), hold=self.stowed.copy())

    # --- the plant, through the planner's context ----------------------------------------------
    def base_pose(self, positions) -> tuple[np.ndarray, np.ndarray]:
        """(p_WB [m], R_WB) of the base at plant `positions`."""
        plant, context = self.planner.plant, self.planner.context
        plant.SetPositions(context, positions)
        X_WB = plant.EvalBodyPoseInWorld(context, self.base_body)
        return X_WB.translation().copy(), X_WB.rotation().matrix().copy()

    def base_speed(self, positions, velocities) -> float:
        """||v_WB|| of the base origin [m/s] at a plant state."""
        plant, context = self.planner.plant, self.planner.context
        plant.SetPositions(context, positions)
        plant.SetVelocities(context, velocities)
        V = plant.EvalBodySpatialVelocityInWorld(context, self.base_body)
        return float(np.linalg.norm(V.translational()))

    def tool_distance(self, positions, task: int) -> float:
        """||p_WTool - p_WT|| [m] of the tool point from `task`'s target at plant `positions`."""
        tool = self.planner.tool_pose(positions).translation()
        return float(np.linalg.norm(tool - self.targets[task]))

    # --- transitions ---------------------------------------------------------------------------
    def step(self, progress: ArmProgress, plant_state, request: int, time: float) -> ArmProgress:
        """The progress after one update at simulation `time` [s], with the plant's true state
        [q, v] and the supervisor's `request` (a task id, 0 none)."""
        plant_state = np.asarray(plant_state, float)
        positions = plant_state[: self.num_positions]
        velocities = plant_state[self.num_positions :]
        if progress.phase == ArmPhase.IDLE:
            return self.idle(progress, positions, velocities, request, time)
        elapsed = time - progress.phase_start
        if progress.phase == ArmPhase.REACH and elapsed >= progress.motion.duration:
            return self.reached(progress, positions, velocities, time)
        if progress.phase == ArmPhase.GRASP:
            distance = self.tool_distance(positions, progress.task)
            if distance <= self.grasp_distance:
                return self.grasp(progress, positions, distance, time)
            if elapsed > self.grasp_timeout:
                return self.abort(
                    progress,
                    f"tool point {distance:.3f} m from the target after {progress.reaches} "
                    f"reaches and grasp_timeout {self.grasp_timeout:g} s "
                    f"(grasp_distance {self.grasp_distance:g} m)",
                    time,
                )
        if progress.phase == ArmPhase.STOW and elapsed >= progress.motion.duration:
            return self.stowed_with_debris(progress, positions, time)
        if progress.phase == ArmPhase.ABORT and elapsed >= progress.motion.duration:
            record = ArmAbortRecord(progress.task, time, progress.abort_reason)
            return ArmProgress(
                carrier=progress.carrier,
                hold=self.stowed.copy(),
                records=progress.records,
                aborts=(*progress.aborts, record),
                awaiting_clear=True,
            )
        return progress

    def idle(self, progress, positions, velocities, request: int, time: float) -> ArmProgress:
        """Idle: a request for a task not captured yet starts its reach (after an abort, only
        once the request has dropped to 0 in between)."""
        if progress.awaiting_clear:
            if request:
                return progress
            progress = dataclasses.replace(progress, awaiting_clear=False)
        done = {record.task for record in progress.records}
        if request and request not in done:
            progress = dataclasses.replace(
                progress,
                task=request,
                reach_start=time,
                base_start=self.base_pose(positions),
                release_speed=self.base_speed(positions, velocities),
            )
            return self.reach(progress, positions, velocities, self.reach_time, time)
        return progress

    def reach(self, progress, positions, velocities, duration: float, time: float) -> ArmProgress:
        """Plans a reach of `duration` [s] from the true state (the base's residual motion
        included in the prediction, mission.vehicles.grasp) and starts it; aborts when there is
        no grasp configuration."""
        solution, motion = self.planner.plan_reach(
            positions, self.targets[progress.task], duration, velocities
        )
        if not solution.success:
            reason = f"no grasp configuration (inverse kinematics: {solution.status})"
            return self.abort(progress, reason, time)
        return dataclasses.replace(
            progress,
            phase=ArmPhase.REACH,
            motion=motion,
            motion_start=time,
            phase_start=time,
            reaches=progress.reaches + 1,
            axis_angle=float(solution.axis_angle),
            predicted_tool_error=float(solution.tool_error),
        )

    def reached(self, progress, positions, velocities, time: float) -> ArmProgress:
        """The reach is over: grasp, correct from where the base floated to, or wait."""
        distance = self.tool_distance(positions, progress.task)
        if distance <= self.grasp_distance:
            return self.grasp(progress, positions, distance, time)
        if progress.reaches <= self.corrections:
            return self.reach(progress, positions, velocities, self.correction_time, time)
        return dataclasses.replace(progress, phase=ArmPhase.GRASP, phase_start=time)

    def abort(self, progress, reason: str, time: float) -> ArmProgress:
        """Gives the attempt up: the arm stows from where its reference stands, no debris."""
        start = progress.hold if progress.motion is None else progress.motion.end
        return dataclasses.replace(
            progress,
            phase=ArmPhase.ABORT,
            motion=JointMotion(start=start, end=self.stowed, duration=self.stow_time),
            motion_start=time,
            phase_start=time,
            abort_reason=f"task {progress.task}: {reason}",
        )

    def grasp(self, progress, positions, distance: float, time: float) -> ArmProgress:
        """The gripper closes `distance` [m] from the target: the debris rides in it, the stow
        begins."""
        carrier = list(progress.carrier)
        carrier[self.task_ids.index(progress.task)] = Carrier.IN_GRIPPER
        # Stow from where the reference stands (the reach's end, at rest): no step in it.
        grasp_joints = progress.motion.end
        stow = JointMotion(start=grasp_joints, end=self.stowed, duration=self.stow_time)
        return dataclasses.replace(
            progress,
            phase=ArmPhase.STOW,
            carrier=tuple(carrier),
            motion=stow,
            motion_start=time,
            phase_start=time,
            grasp_error=distance,
            grasp_time=time,
            base_grasp=self.base_pose(positions),
        )

    def stowed_with_debris(self, progress, positions, time: float) -> ArmProgress:
        """The arm is stowed with the debris: into the next hold slot, the capture recorded."""
        carrier = list(progress.carrier)
        carrier[self.task_ids.index(progress.task)] = hold_slot_code(progress.completed)
        reaction = base_displacement(progress.base_start, progress.base_grasp)
        phase = base_displacement(progress.base_start, self.base_pose(positions))
        record = ArmCaptureRecord(
            task=progress.task,
            start_time=progress.reach_start,
            reach_s=progress.grasp_time - progress.reach_start,
            grasp_error=progress.grasp_error,
            end_time=time,
            drift_position=reaction[0],
            drift_attitude=reaction[1],
            phase_drift_position=phase[0],
            phase_drift_attitude=phase[1],
            release_speed=progress.release_speed,
            axis_angle=progress.axis_angle,
            predicted_tool_error=progress.predicted_tool_error,
            reaches=progress.reaches,
        )
        return ArmProgress(
            carrier=tuple(carrier),
            hold=self.stowed.copy(),
            records=(*progress.records, record),
            aborts=progress.aborts,
        )


def _point(task, value) -> np.ndarray:
    """targets[task] as a finite 3-D point [m]; ValueError naming it otherwise."""
    try:
        point = np.asarray(value, float)
    except (TypeError, ValueError):
        point = np.empty(0)
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise ValueError(f"targets[{task}]: must be a finite 3-D point [m], got {value!r}")
    return point
