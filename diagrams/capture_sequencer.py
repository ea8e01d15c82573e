"""The arm's capture phases: reach -> grasp -> stow, one task at a time (docs/method.md, section 11).

The mission supervisor asks for a capture (`capture_request` = the task id) once the base has
arrived at the task and its thrusters are off; this system then
1. reach: plans the grasp configuration by inverse kinematics (mission.vehicles.grasp.GraspPlanner: tool
   point on the target, gripper axis as close to the line of sight as the arm allows, joint
   limits, no collision with the base) at the base pose the arm's reaction will have carried the
   base to by the end of the reach (free-floating prediction), and outputs the minimum-jerk joint
   trajectory stowed -> grasp over `arm.reach_time` (zero velocity at both ends);
2. grasp: once the reach is over, grasps as soon as the true tool point is within
   `arm.grasp_distance` of the target (the debris then rides in the gripper: `carrier`). When the
   tool is farther (a disturbance pushed the floating base), up to `arm.corrections` corrective
   reaches of `arm.correction_time` are planned the same way from the true state; if the grasp
   still does not come within `arm.grasp_timeout` after the last, or no grasp configuration
   exists, the attempt is aborted: the arm stows without the debris and `arm_status` counts an
   abort, upon which the supervisor brings the base back to the capture pose and asks again;
3. stow: brings the arm back to its stowed angles over `arm.stow_time`, with the debris, and puts
   the debris in the next hold slot on the base; then reports the capture complete
   (`arm_status`), with its record: reach time, grasp error, how far the base moved and turned
   from the reach start to the grasp (the arm's reaction: momentum is conserved) and over the
   whole phase, and the base's speed at the release.

While idle it holds the stowed angles (during transfers the ArmController keeps the arm stowed
against the base's accelerations). State: one immutable `ArmProgress` in abstract state, changed by
a periodic unrestricted update every `simulation.supervisor_period` seconds.

Inputs: `plant_state` (the simulation plant's [q, v]), `capture_request` (1: task id, 0 none).
Outputs: `arm_reference` (3 na: q, v, a of the arm joints), `carrier` (a `Carrier` code per task,
diagrams/carrier.py), `arm_status` (2: [captures completed, attempts aborted]).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RotationMatrix
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from diagrams.carrier import Carrier, hold_slot_code
from mission.vehicles.grasp import GraspPlanner, JointMotion
from mission.vehicles.registry import make_vehicle


@dataclass(frozen=True)
class ArmCaptureRecord:
    """One capture's arm phases. Times are simulation times [s]."""

    task: int
    start_time: float  # the reach began (the base had arrived, thrusters off)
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
    """Where the capture phases stand. Immutable: updates make new values."""

    carrier: tuple[int, ...]  # a `Carrier` code per task, in the scenario's order
    hold: np.ndarray  # joint angles held when no motion is active [rad]
    phase: str = "idle"  # idle | reach | grasp | stow | abort (stowing without the debris)
    task: int = 0  # the task being captured (0 when idle)
    motion: JointMotion | None = None
    motion_start: float = 0.0  # simulation time of the motion's tau = 0 [s]
    phase_start: float = 0.0  # [s]
    reach_start: float = 0.0  # [s]
    base_start: tuple = ()  # (p_WB, R_WB as 3x3) when the reach began
    base_grasp: tuple = ()  # (p_WB, R_WB as 3x3) at the grasp
    release_speed: float = float("nan")  # the base's speed when the reach began [m/s]
    grasp_error: float = float("nan")
    grasp_time: float = float("nan")
    axis_angle: float = float("nan")
    predicted_tool_error: float = float("nan")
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
        """[q, v, a] of the arm joints at `time`."""
        if self.motion is None:
            zeros = np.zeros_like(self.hold)
            return np.concatenate([self.hold, zeros, zeros])
        return np.concatenate(self.motion.at(time - self.motion_start))


class ArmCaptureSequencer(LeafSystem):
    """See the module. `targets` maps task ids to 3-D target points in W (the tool's aim)."""

    def __init__(self, scenario, planner: GraspPlanner, targets: dict[int, np.ndarray]):
        super().__init__()
        arm, sim = scenario.arm, scenario.simulation
        self.planner = planner
        self.vehicle = make_vehicle(scenario)
        self.task_ids = [task.id for task in scenario.tasks]
        self.targets = {task: np.asarray(p, float).reshape(3) for task, p in targets.items()}
        if sorted(self.targets) != sorted(self.task_ids):
            raise ValueError("ArmCaptureSequencer: one target per task is needed")
        self.reach_time, self.stow_time = arm.reach_time, arm.stow_time
        self.grasp_distance, self.grasp_timeout = arm.grasp_distance, arm.grasp_timeout
        self.corrections, self.correction_time = arm.corrections, arm.correction_time
        plant = planner.plant
        self.num_positions = plant.num_positions()
        self.arm_indices = np.asarray(self.vehicle.arm_indices(plant), int)
        self.stowed = np.asarray(self.vehicle.stowed_joints, float)
        self.base_body = plant.GetBodyByName(self.vehicle.body_name)
        na = len(self.arm_indices)

        self.state_port = self.DeclareVectorInputPort(
            "plant_state", plant.num_positions() + plant.num_velocities()
        )
        self.request_port = self.DeclareVectorInputPort("capture_request", 1)
        initial = ArmProgress(
            carrier=(Carrier.AT_TASK,) * len(self.task_ids), hold=self.stowed.copy()
        )
        self._progress_index = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.arm_reference_port = self.DeclareVectorOutputPort(
            "arm_reference",
            BasicVector(3 * na),
            self._calc_arm_reference,
            prerequisites_of_calc={
                self.time_ticket(),
                self.abstract_state_ticket(self._progress_index),
            },
        )
        self.carrier_port = self.DeclareVectorOutputPort(
            "carrier",
            BasicVector(len(self.task_ids)),
            self._calc_carrier,
            prerequisites_of_calc={self.abstract_state_ticket(self._progress_index)},
        )
        self.arm_status_port = self.DeclareVectorOutputPort(
            "arm_status",
            BasicVector(2),
            self._calc_arm_status,
            prerequisites_of_calc={self.abstract_state_ticket(self._progress_index)},
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(sim.supervisor_period, 0.0, self._update)

    # --- reading the context -------------------------------------------------------------------
    def get_progress(self, context) -> ArmProgress:
        return context.get_abstract_state(self._progress_index).get_value()

    def base_pose(self, positions) -> tuple[np.ndarray, np.ndarray]:
        """(p_WB, R_WB) of the base at plant `positions`."""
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
        tool = self.planner.tool_pose(positions).translation()
        return float(np.linalg.norm(tool - self.targets[task]))

    # --- transitions (pure functions of progress, plant state and time) -------------------------
    def step(self, progress: ArmProgress, plant_state, request: int, time: float) -> ArmProgress:
        """The progress after one update at `time`."""
        plant_state = np.asarray(plant_state, float)
        positions = plant_state[: self.num_positions]
        velocities = plant_state[self.num_positions :]
        if progress.phase == "idle":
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
                return self._reach(progress, positions, velocities, self.reach_time, time)
            return progress
        elapsed = time - progress.phase_start
        if progress.phase == "reach" and elapsed >= progress.motion.duration:
            return self._reached(progress, positions, velocities, time)
        if progress.phase == "grasp":
            distance = self.tool_distance(positions, progress.task)
            if distance <= self.grasp_distance:
                return self._grasp(progress, positions, distance, time)
            if elapsed > self.grasp_timeout:
                return self._abort(
                    progress,
                    f"tool point {distance:.3f} m from the target after {progress.reaches} "
                    f"reaches and grasp_timeout {self.grasp_timeout:g} s "
                    f"(grasp_distance {self.grasp_distance:g} m)",
                    time,
                )
        if progress.phase == "stow" and elapsed >= progress.motion.duration:
            return self._stowed(progress, positions, time)
        if progress.phase == "abort" and elapsed >= progress.motion.duration:
            record = ArmAbortRecord(progress.task, time, progress.abort_reason)
            return ArmProgress(
                carrier=progress.carrier,
                hold=self.stowed.copy(),
                records=progress.records,
                aborts=(*progress.aborts, record),
                awaiting_clear=True,
            )
        return progress

    def _reach(self, progress, positions, velocities, duration: float, time: float):
        """Plans a reach from the true state (the base's residual motion included in the
        prediction, mission.vehicles.grasp) and starts it; aborts when there is no grasp configuration."""
        solution, motion = self.planner.plan_reach(
            positions, self.targets[progress.task], duration, velocities
        )
        if not solution.success:
            reason = f"no grasp configuration (inverse kinematics: {solution.status})"
            return self._abort(progress, reason, time)
        return dataclasses.replace(
            progress,
            phase="reach",
            motion=motion,
            motion_start=time,
            phase_start=time,
            reaches=progress.reaches + 1,
            axis_angle=float(solution.axis_angle),
            predicted_tool_error=float(solution.tool_error),
        )

    def _reached(self, progress, positions, velocities, time: float) -> ArmProgress:
        """The reach is over: grasp, correct from where the base floated to, or wait."""
        distance = self.tool_distance(positions, progress.task)
        if distance <= self.grasp_distance:
            return self._grasp(progress, positions, distance, time)
        if progress.reaches <= self.corrections:
            return self._reach(progress, positions, velocities, self.correction_time, time)
        return dataclasses.replace(progress, phase="grasp", phase_start=time)

    def _abort(self, progress, reason: str, time: float) -> ArmProgress:
        """Gives the attempt up: the arm stows from where its reference stands, no debris."""
        start = progress.hold if progress.motion is None else progress.motion.end
        return dataclasses.replace(
            progress,
            phase="abort",
            motion=JointMotion(start=start, end=self.stowed, duration=self.stow_time),
            motion_start=time,
            phase_start=time,
            abort_reason=f"task {progress.task}: {reason}",
        )

    def _grasp(self, progress, positions, distance: float, time: float) -> ArmProgress:
        carrier = list(progress.carrier)
        carrier[self.task_ids.index(progress.task)] = Carrier.IN_GRIPPER
        # Stow from where the reference stands (the reach's end, at rest): no step in it.
        grasp_joints = progress.motion.end
        stow = JointMotion(start=grasp_joints, end=self.stowed, duration=self.stow_time)
        return dataclasses.replace(
            progress,
            phase="stow",
            carrier=tuple(carrier),
            motion=stow,
            motion_start=time,
            phase_start=time,
            grasp_error=distance,
            grasp_time=time,
            base_grasp=self.base_pose(positions),
        )

    def _stowed(self, progress, positions, time: float) -> ArmProgress:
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

    # --- framework callbacks -------------------------------------------------------------------
    def _update(self, context, state):
        progress = self.get_progress(context)
        request = int(round(self.request_port.Eval(context)[0]))
        if progress.phase == "idle" and not request and not progress.awaiting_clear:
            return EventStatus.DidNothing()
        new = self.step(progress, self.state_port.Eval(context), request, context.get_time())
        if new is progress:
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._progress_index).set_value(new)
        return EventStatus.Succeeded()

    def _calc_arm_reference(self, context, output) -> None:
        output.SetFromVector(self.get_progress(context).reference(context.get_time()))

    def _calc_carrier(self, context, output) -> None:
        output.SetFromVector(np.asarray(self.get_progress(context).carrier, float))

    def _calc_arm_status(self, context, output) -> None:
        progress = self.get_progress(context)
        output.SetFromVector([float(progress.completed), float(len(progress.aborts))])


def base_displacement(start: tuple, end: tuple) -> tuple[float, float]:
    """(||p_end - p_start|| [m], angle of R_start^T R_end [rad]) of two (p_WB, R_WB) poses."""
    (p_start, R_start), (p_end, R_end) = start, end
    turn = RotationMatrix(R_start.T @ R_end).ToAngleAxis().angle()
    return float(np.linalg.norm(p_end - p_start)), float(turn)
