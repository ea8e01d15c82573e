"""The mission supervisor: follows the plan leg by leg, detects captures, replans in closed loop.

State (declared abstract state, changed only by a periodic unrestricted update):
- `progress`: a `MissionProgress` value (the plan being followed, the active leg and when it
  started, the tasks done, the captures with their rewards, the replans, a failure message). It is
  immutable: each update that changes something stores a new one (so copying a context, which
  Drake does around every unrestricted update, costs nothing).
- `planner`: the `MissionPlanner` (tensors, Lambda, GA, solved legs), held through a `SharedHandle`:
  contexts cloned from one another share it. It is a cache that only learns (a leg or tensor entry,
  once solved, is reused), and copying its solver's MultibodyPlant and IPOPT at every update would
  cost more than the simulation.

Everything is in the vehicle's coordinates (docs/method.md): x = [q, v] with n = 3 (planar) or
6 (spatial) coordinates, p_WB = vehicle.position(x); the capture geometry is `vehicle.sight`.
Every `supervisor_period` seconds the update reads the true state x = [q, v] and
1. captures the active task when the conditions of docs/method.md section 2 hold within the scenario's
   tolerances: | ||r_ct|| - d_cap | <= capture_distance_tol, angle(v_c, r_ct) <= phi_max +
   capture_angle_tol_deg, ||p'|| <= capture_speed_tol. The capture earns
   R exp(-alpha * (time since the leg began: the previous capture phase's end, or the start)). Within the tolerances a
   capture can come up to a second or two before the planned TOA (the final approach decelerates
   gently: its last centimetre at under 1 cm/s), so a calm closed-loop mission can earn a little
   more than the plan's fine reward.
   With `capture="arm"` the base's arrival starts the arm's capture phases instead
   (docs/method.md, section 11): the `thrusters` output goes to 0 (the base floats free), the
   `capture_request` output names the task, and the supervisor waits until the capture sequencer
   (diagrams/capture_sequencer.py) reports it done on `arm_status`; the leg's reward is the one
   earned at arrival, and the next leg's TOA clock starts when the arm is stowed again. When the
   sequencer reports an attempt aborted (the floating base was pushed beyond the arm's
   corrections), the capture and its reward are undone and the remaining tasks, this one first,
   are replanned from the true state ("regrasp"): the base flies back and the capture starts over.
   Then the next leg of the plan starts from the true state (after the arm's phases, drifted by
   the arm's reaction; with pose captures, the arrival state): if the true position is
   within xi of where the plan's next leg starts (the fine-planned arrival), that leg is followed
   as planned (the tracker's feedback closes the small gap, as it does any disturbance); beyond xi
   the prediction is no longer valid and the planner replans the remaining tasks from the true
   state (tensor evolution in closed loop: `planner.replan` reuses every leg and tensor entry
   it can, and re-sequences with what it learns).
2. replans the remaining tasks (the active one included) from the true state when the tracking
   deviation ||p - p_ref|| exceeds xi during a leg (a disturbance can push it there);
3. marks the mission failed when the active task is not captured within its planned TOA plus
   `settle_timeout`, when a planned leg has no solution, or after `max_replans` replan attempts.
   A failed or completed mission holds its last pose; it never hangs.

A replan starts from the true state projected onto the leg problem's constraints (out of any
obstacle keep-out circle or sphere, into the workspace and the state bounds; docs/method.md sections 2 and 10): a disturbance
can push the spacecraft a few centimetres into a keep-out margin, from where no feasible leg starts.
The tracker closes that gap. A replan that still fails is recorded and the current reference is
kept (the feedback brings the spacecraft back). Two tracking-triggered replans are at least
`replan_interval` seconds apart: a replan from a projected state starts with a gap that the
feedback needs a few seconds to close, and must not trigger the next replan at once.

Outputs (arm captures add the input `arm_status` and the outputs `thrusters` and
`capture_request`): `reference` (3 n) = [q_ref, v_ref, u_ff], the active leg at the time since it started
(q a cubic Hermite through the knots' q and v, v its derivative, u_ff first-order hold; after the
leg's TOA it holds the arrival state with zero feed-forward); and `status` (`MissionStatus`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.containers import namedview
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem
from pydrake.trajectories import PiecewisePolynomial

from diagrams.thruster_switch import THRUSTERS_OFF, THRUSTERS_ON
from mission.scenario.types import Scenario
from mission.scenario.validation import validate_capture
from mission.vehicles.registry import make_vehicle

MissionStatus = namedview(
    "MissionStatus",
    [
        "task",  # id of the task being approached; 0 when none is (complete or failed)
        "tasks_done",  # captures so far
        "reward",  # sum of the captures' rewards so far
        "replans",  # successful replans so far (arrival and tracking triggers)
        "complete",  # 1 once every task is captured
        "failed",  # 1 once the mission has failed (see MissionProgress.failure)
        "tracking_error",  # ||p - p_ref|| [m]
        "leg_time",  # time since the active leg started [s]
        "solves",  # distinct legs the planner has solved so far
        "capturing",  # id of the task the arm is capturing (thrusters off); 0 when none is
    ],
)


@dataclass(frozen=True)
class CaptureRecord:
    task: int
    time: float  # simulation time of the capture (the base's arrival) [s]
    reward: float  # R exp(-alpha leg_time)
    leg_time: float  # the leg's time of arrival: since the previous capture phase ended [s]


@dataclass(frozen=True)
class ReplanRecord:
    time: float  # [s]
    # "arrival" (capture off the plan's next start) | "tracking" (deviation mid-leg) |
    # "regrasp" (the arm gave an attempt up: the base flies back to the capture pose)
    reason: str
    deviation: float  # the deviation that triggered it [m]
    sequence: tuple[int, ...]  # the new order of the remaining tasks (the old one if it failed)
    failure: str = ""  # why the replan failed; "" when it succeeded

    @property
    def succeeded(self) -> bool:
        return not self.failure


class SharedHandle:
    """Holds an object in abstract state by reference: copies of a context share the object."""

    def __init__(self, value):
        self.value = value

    def __deepcopy__(self, memo):
        return self


@dataclass(frozen=True)
class ActiveLeg:
    """A planned leg being flown: the task it captures, the leg, and its trajectories from t0."""

    task: int
    leg: object  # mission.legs.solver.LegResult
    start_time: float  # simulation time at which tau = 0 [s]
    q: PiecewisePolynomial  # cubic Hermite through (t, q, v)
    v: PiecewisePolynomial  # its derivative
    u: PiecewisePolynomial  # first-order hold through (t, u)

    @classmethod
    def start(cls, task: int, leg, start_time: float) -> ActiveLeg:
        t = np.asarray(leg.t, float)
        q_traj = PiecewisePolynomial.CubicHermite(t, np.asarray(leg.q).T, np.asarray(leg.v).T)
        u_traj = PiecewisePolynomial.FirstOrderHold(t, np.asarray(leg.u).T)
        return cls(task, leg, float(start_time), q_traj, q_traj.derivative(1), u_traj)

    def reference(self, time: float) -> np.ndarray:
        """[q_ref, v_ref, u_ff] (3 n) at simulation `time`; the arrival at rest after the TOA."""
        tau = time - self.start_time
        if tau >= self.leg.toa:
            q_arrival = np.asarray(self.leg.q[-1], float)
            return np.concatenate([q_arrival, np.zeros(2 * len(q_arrival))])
        tau = max(tau, 0.0)
        return np.concatenate(
            [self.q.value(tau).ravel(), self.v.value(tau).ravel(), self.u.value(tau).ravel()]
        )


@dataclass(frozen=True)
class MissionProgress:
    """Where the mission stands. Immutable: updates make new values with `dataclasses.replace`."""

    plan: object  # the MissionPlan being followed (its legs[0] started at the last (re)plan)
    leg_index: int  # index of the active leg in plan.legs / plan.sequence
    active: ActiveLeg | None  # None once complete or failed
    hold: np.ndarray  # (2 n) reference state [q, v = 0] while no leg is active
    done: tuple[int, ...] = ()
    captures: tuple[CaptureRecord, ...] = ()
    replans: tuple[ReplanRecord, ...] = ()  # attempts, failed ones included
    failure: str = ""  # why the mission failed; "" when it has not
    replan_after: float = -math.inf  # no tracking replan before this time [s]
    leg_started: float = 0.0  # when the approach to the active task began (its TOA clock) [s]
    capturing: int = 0  # the task the arm is capturing (arm captures); 0 if none
    capture_started: float = 0.0  # the base's arrival; from the release on, the release [s]
    released: bool = False  # the base, at rest, floats free (thrusters off) and the arm is asked
    arm_aborts: int = 0  # the sequencer's aborted attempts handled so far

    def __deepcopy__(self, memo):
        return self  # immutable

    @property
    def remaining(self) -> list[int]:
        """Tasks not captured yet, the active one first, in the plan's order."""
        if self.active is None:
            return []
        return list(self.plan.sequence[self.leg_index :])

    @property
    def complete(self) -> bool:
        return self.active is None and not self.failure

    @property
    def thrusters_on(self) -> bool:
        return not (self.capturing and self.released)

    @property
    def capture_request(self) -> int:
        """The task the arm should capture now (0: none)."""
        return self.capturing if self.released else 0

    @property
    def reward(self) -> float:
        return float(sum(capture.reward for capture in self.captures))

    @property
    def successful_replans(self) -> int:
        return sum(record.succeeded for record in self.replans)

    def reference(self, time: float) -> np.ndarray:
        if self.active is None or self.capturing:
            n = len(self.hold) // 2
            return np.concatenate([self.hold[:n], np.zeros(2 * n)])
        return self.active.reference(time)


class MissionSupervisor(LeafSystem):
    """Input `state` (2 n); outputs `reference` (3 n) and `status` (`MissionStatus`), for a vehicle
    with n coordinates. See the module."""

    def __init__(
        self, scenario: Scenario, plan, planner, *, start_time: float = 0.0, capture: str = "pose"
    ):
        """
        Args:
            scenario: the mission; tolerances, xi, reward and timing from it.
            plan: the MissionPlan to fly first; its legs[0] starts at `start_time`.
            planner: the MissionPlanner that made it (replan(state, done, remaining)).
            start_time: simulation time of the plan's start [s].
            capture: "pose" (a capture is the base reaching the capture pose) or "arm" (then the
                arm captures: thrusters off until the `arm_status` input reports it done).
        """
        super().__init__()
        self.capture = validate_capture(capture)
        sim = scenario.simulation
        self.vehicle = make_vehicle(scenario)
        self.keep_out = [
            (np.asarray(o.center, float), scenario.keep_out_radius(o)) for o in scenario.obstacles
        ]
        self.targets = {task.id: np.asarray(task.position, float) for task in scenario.tasks}
        self.xi = scenario.planner.xi
        self.reward_R, self.reward_alpha = scenario.reward.R, scenario.reward.alpha
        self.distance_tol = sim.capture_distance_tol
        self.max_angle = self.vehicle.cone_half_angle + math.radians(sim.capture_angle_tol_deg)
        self.speed_tol = sim.capture_speed_tol
        self.settle_timeout = sim.settle_timeout
        self.max_replans = sim.max_replans
        self.replan_interval = sim.replan_interval
        self.period = sim.supervisor_period
        self.start_time = float(start_time)
        arm = scenario.arm
        self.release_speed, self.release_rate = arm.release_speed, arm.release_rate
        self.release_timeout = arm.release_timeout
        # A capture phase is the reach, its corrections, the wait for the grasp and the stow
        # (with the debris or, aborted, without); beyond that (plus a few updates' slack) the
        # sequencer has hung and the mission fails instead.
        self.capture_timeout = (
            arm.reach_time
            + arm.corrections * arm.correction_time
            + arm.grasp_timeout
            + arm.stow_time
            + 10 * self.period
        )

        n = self.num_coordinates = self.vehicle.num_positions
        self.state_port = self.DeclareVectorInputPort("state", 2 * n)
        initial = self._begin(plan, self.start_time)
        self._progress_index = self.DeclareAbstractState(AbstractValue.Make(initial))
        self._planner_index = self.DeclareAbstractState(AbstractValue.Make(SharedHandle(planner)))
        self.reference_port = self.DeclareVectorOutputPort(
            "reference",
            BasicVector(3 * n),
            self._calc_reference,
            prerequisites_of_calc={
                self.time_ticket(),
                self.abstract_state_ticket(self._progress_index),
            },
        )
        self.status_port = self.DeclareVectorOutputPort(
            "status", BasicVector(len(MissionStatus.get_fields())), self._calc_status
        )
        self.arm_status_port = None
        if capture == "arm":
            self.arm_status_port = self.DeclareVectorInputPort("arm_status", 2)
            progress_only = {self.abstract_state_ticket(self._progress_index)}
            # The thruster switch's selector (diagrams/thruster_switch.py).
            self.thrusters_port = self.DeclareAbstractOutputPort(
                "thrusters",
                lambda: AbstractValue.Make(THRUSTERS_ON),
                lambda context, output: output.set_value(
                    THRUSTERS_ON if self.get_progress(context).thrusters_on else THRUSTERS_OFF
                ),
                prerequisites_of_calc=progress_only,
            )
            self.capture_request_port = self.DeclareVectorOutputPort(
                "capture_request",
                BasicVector(1),
                lambda context, output: output.SetFromVector(
                    [float(self.get_progress(context).capture_request)]
                ),
                prerequisites_of_calc=progress_only,
            )
        self.DeclarePeriodicUnrestrictedUpdateEvent(self.period, 0.0, self._update)

    # --- reading the context -------------------------------------------------------------------
    def get_progress(self, context) -> MissionProgress:
        return context.get_abstract_state(self._progress_index).get_value()

    def set_progress(self, context, progress: MissionProgress) -> None:
        context.get_mutable_abstract_state(self._progress_index).set_value(progress)

    def get_planner(self, context):
        return context.get_abstract_state(self._planner_index).get_value().value

    # --- capture geometry ----------------------------------------------------------------------
    def capture_errors(self, state, task: int) -> tuple[float, float, float]:
        """(| ||r_ct|| - d_cap | [m], angle(v_c, r_ct) [rad], ||p'|| [m/s]) for the target of `task`."""
        state = np.asarray(state, float)
        n, dims = self.num_coordinates, self.vehicle.position_dims
        distance, angle = self.vehicle.sight(state[:n], self.targets[task])
        distance_error = abs(distance - self.vehicle.capture_distance)
        return distance_error, angle, float(np.linalg.norm(state[n : n + dims]))

    def is_captured(self, state, task: int) -> bool:
        distance_error, angle, speed = self.capture_errors(state, task)
        return (
            distance_error <= self.distance_tol
            and angle <= self.max_angle
            and speed <= self.speed_tol
        )

    def planning_state(self, state, clearance: float = 1e-3) -> np.ndarray:
        """`state` moved onto the leg problem's constraints: out of every keep-out circle or sphere
        (radially, to `clearance` [m] beyond its edge), into the workspace, attitude and speeds
        clipped to their bounds."""
        state = np.array(state, float)
        dims = self.vehicle.position_dims
        for center, radius in self.keep_out:
            offset = state[:dims] - center
            distance = float(np.linalg.norm(offset))
            if distance < radius + clearance:
                direction = offset / distance if distance > 0 else np.eye(dims)[0]
                state[:dims] = center + (radius + clearance) * direction
        lower, upper = self.vehicle.state_bounds()
        return np.clip(state, lower, upper)

    # --- transitions (pure functions of progress, planner, state and time) ----------------------
    def step(
        self, progress: MissionProgress, planner, state, time: float, arm_status=None
    ) -> MissionProgress:
        """The progress after one supervisor update at `time` with true state `state` (and, with
        arm captures, the sequencer's [captures completed, failed])."""
        active = progress.active
        if active is None:
            return progress
        state = np.asarray(state, float)
        if progress.capturing:
            return self._await_arm(progress, planner, state, time, arm_status)
        if self.is_captured(state, active.task):
            return self._capture(progress, planner, state, time)
        deviation = self.deviation(state, active.reference(time))
        if deviation > self.xi and time >= progress.replan_after:
            return self._replan(progress, planner, state, time, "tracking", deviation)
        if time - active.start_time > active.leg.toa + self.settle_timeout:
            return self._fail(
                progress,
                state,
                f"task {active.task} not captured within its TOA {active.leg.toa:.2f} s "
                f"+ settle_timeout {self.settle_timeout:.1f} s",
            )
        return progress

    def at_rest(self, state) -> bool:
        """Translation speed within arm.release_speed and every attitude rate within
        arm.release_rate: the base may float free for the arm's capture."""
        state = np.asarray(state, float)
        n, dims = self.num_coordinates, self.vehicle.position_dims
        rates = state[n:][list(self.vehicle.attitude_indices)]
        return bool(
            np.linalg.norm(state[n : n + dims]) <= self.release_speed
            and np.all(np.abs(rates) <= self.release_rate)
        )

    def deviation(self, state, reference) -> float:
        """||p_WB - p_ref|| [m] of a state and a reference (or a planned state)."""
        return float(
            np.linalg.norm(self.vehicle.position(state) - self.vehicle.position(reference))
        )

    def _begin(self, plan, time: float) -> MissionProgress:
        n = self.num_coordinates
        hold = np.asarray(plan.legs[0].start_state, float) if plan.legs else np.zeros(2 * n)
        progress = MissionProgress(plan=plan, leg_index=0, active=None, hold=hold, leg_started=time)
        return self._activate(progress, plan, 0, time)

    def _activate(self, progress, plan, index: int, time: float) -> MissionProgress:
        if index >= len(plan.legs):
            return self._fail(
                progress, progress.hold, f"plan has no leg for task {plan.sequence[index]}"
            )
        task, leg = plan.sequence[index], plan.legs[index]
        if not leg.success:
            return self._fail(
                progress, progress.hold, f"the leg to task {task} has no solution ({leg.status})"
            )
        active = ActiveLeg.start(task, leg, time)
        return dataclasses.replace(progress, plan=plan, leg_index=index, active=active)

    def _capture(self, progress, planner, state, time: float) -> MissionProgress:
        """The base has arrived: the leg's reward is earned (its TOA counts from the end of the
        previous capture phase). With arm captures the thrusters go off and the arm's phases
        follow; the next leg starts when they are over."""
        task = progress.active.task
        leg_time = time - progress.leg_started
        reward = self.reward_R * math.exp(-self.reward_alpha * leg_time)
        record = CaptureRecord(task=task, time=time, reward=reward, leg_time=leg_time)
        progress = dataclasses.replace(
            progress,
            done=(*progress.done, task),
            captures=(*progress.captures, record),
            hold=self._rest(state),
        )
        if self.capture == "arm":
            return dataclasses.replace(progress, capturing=task, capture_started=time)
        return self._next_leg(progress, planner, state, time)

    def _await_arm(self, progress, planner, state, time: float, arm_status) -> MissionProgress:
        """Station-keeping until the base is at rest, then thrusters off until the sequencer
        reports this capture done (or failed).

        The capture tolerance allows ||p'|| up to capture_speed_tol (1 cm/s): floating free at
        that speed for a 5 s reach would carry the tool centimetres past the target, so the
        thrusters first null the residual motion (below arm.release_speed and
        arm.release_rate, or for at most arm.release_timeout) while holding the arrival pose."""
        completed, aborted = (int(round(x)) for x in np.asarray(arm_status, float)[:2])
        task = progress.capturing
        if not progress.released:
            # A disturbance can keep the base from ever meeting the rest tolerances: after
            # arm.release_timeout it floats free anyway (the reach's prediction takes its
            # residual motion, and corrective reaches or an abort take the rest).
            waited = time - progress.capture_started
            if self.at_rest(state) or waited >= self.release_timeout:
                return dataclasses.replace(progress, released=True, capture_started=time)
            return progress
        if aborted > progress.arm_aborts:
            return self._regrasp(progress, planner, state, time, aborted)
        if completed >= len(progress.captures):
            progress = dataclasses.replace(
                progress, capturing=0, released=False, hold=self._rest(state)
            )
            return self._next_leg(progress, planner, state, time)
        if time - progress.capture_started > self.capture_timeout:
            # The capture never finished: not counted, and the thrusters hold the last pose.
            return self._fail(
                self._undo_capture(progress, state),
                state,
                f"the arm's capture of task {task} took longer than "
                f"{self.capture_timeout:.1f} s (reach, corrections, grasp_timeout and stow)",
            )
        return progress

    def _regrasp(self, progress, planner, state, time: float, aborted: int) -> MissionProgress:
        """The arm gave the attempt up (the floating base was pushed off): the capture is undone
        (its reward too: the task's TOA clock keeps running) and the remaining tasks, this one
        first, are replanned from the true state; the base flies back to the capture pose."""
        planned = np.asarray(progress.active.leg.arrival_state, float)
        progress = dataclasses.replace(self._undo_capture(progress, state), arm_aborts=aborted)
        # progress.remaining still starts with the task: the active leg is unchanged.
        return self._replan(
            progress, planner, state, time, "regrasp", self.deviation(state, planned)
        )

    def _undo_capture(self, progress, state) -> MissionProgress:
        """The arm's capture in progress did not happen: the task is not done, its reward not
        earned, and the thrusters are back on holding the true pose."""
        return dataclasses.replace(
            progress,
            done=progress.done[:-1],
            captures=progress.captures[:-1],
            capturing=0,
            released=False,
            hold=self._rest(state),
        )

    def _next_leg(self, progress, planner, state, time: float) -> MissionProgress:
        """After a capture: the plan's next leg from the true state, or a replan beyond xi."""
        remaining = progress.remaining[1:]
        progress = dataclasses.replace(progress, leg_started=time)
        if not remaining:
            return dataclasses.replace(progress, active=None)
        index = progress.leg_index + 1
        planned_start = np.asarray(progress.plan.legs[index].start_state, float)
        deviation = self.deviation(state, planned_start)
        if deviation > self.xi:
            return self._replan(progress, planner, state, time, "arrival", deviation, remaining)
        return self._activate(progress, progress.plan, index, time)

    def _replan(self, progress, planner, state, time, reason, deviation, remaining=None):
        """Replans `remaining` (the active task and the rest by default) from the true state.

        On failure keeps the current plan: after a capture ("arrival") it flies the plan's next
        leg; mid-leg ("tracking") it keeps the active leg. A tracking replan, failed or not, holds
        off the next one for `replan_interval` seconds.
        """
        arrival = remaining is not None
        remaining = progress.remaining if remaining is None else remaining
        if len(progress.replans) >= self.max_replans:
            return self._fail(
                progress, state, f"needed more than max_replans = {self.max_replans} replans"
            )
        plan, failure = None, ""
        try:
            plan = planner.replan(self.planning_state(state), list(progress.done), list(remaining))
        except (RuntimeError, ValueError) as error:
            failure = f"{type(error).__name__}: {error}"
        if plan is not None and not all(leg.success for leg in plan.legs):
            statuses = sorted({leg.status for leg in plan.legs if not leg.success})
            failure = f"a leg has no solution ({', '.join(statuses)})"
        sequence = tuple(remaining) if failure else tuple(plan.sequence)
        record = ReplanRecord(time, reason, deviation, sequence, failure)
        progress = dataclasses.replace(progress, replans=(*progress.replans, record))
        if not arrival:
            progress = dataclasses.replace(progress, replan_after=time + self.replan_interval)
        if not failure:
            return self._activate(progress, plan, 0, time)
        if arrival:
            return self._activate(progress, progress.plan, progress.leg_index + 1, time)
        return progress

    def _fail(self, progress, state, message: str) -> MissionProgress:
        return dataclasses.replace(progress, active=None, hold=self._rest(state), failure=message)

    def _rest(self, state) -> np.ndarray:
        """The state at rest at `state`'s configuration (2 n)."""
        n = self.num_coordinates
        return np.concatenate([np.asarray(state, float)[:n], np.zeros(n)])

    # --- framework callbacks -------------------------------------------------------------------
    def _update(self, context, state):
        progress = self.get_progress(context)
        if progress.active is None:
            return EventStatus.DidNothing()
        arm_status = None if self.arm_status_port is None else self.arm_status_port.Eval(context)
        new = self.step(
            progress,
            self.get_planner(context),
            self.state_port.Eval(context),
            context.get_time(),
            arm_status,
        )
        if new is progress:
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._progress_index).set_value(new)
        return EventStatus.Succeeded()

    def _calc_reference(self, context, output) -> None:
        output.SetFromVector(self.get_progress(context).reference(context.get_time()))

    def _calc_status(self, context, output) -> None:
        progress = self.get_progress(context)
        time = context.get_time()
        state = self.state_port.Eval(context)
        status = MissionStatus(np.zeros(len(MissionStatus.get_fields())))
        status.task = progress.active.task if progress.active else 0
        status.tasks_done = len(progress.done)
        status.reward = progress.reward
        status.replans = progress.successful_replans
        status.complete = float(progress.complete)
        status.failed = float(bool(progress.failure))
        status.tracking_error = self.deviation(state, progress.reference(time))
        status.leg_time = time - progress.active.start_time if progress.active else 0.0
        status.solves = getattr(self.get_planner(context), "solves", 0)
        status.capturing = progress.capturing
        output.SetFromVector(status[:])
