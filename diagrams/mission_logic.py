"""The mission's rules: capture criteria, the planning-state projection and the transitions of a
`MissionProgress` (diagrams/mission_progress.py). Plain Python: the supervisor LeafSystem
(diagrams/supervisor.py) calls `MissionLogic.step` from its periodic update.

Everything is in the vehicle's coordinates (docs/method.md): x = [q, v] with n = 3 (planar) or
6 (spatial) coordinates, p_WB = vehicle.position(x); the capture geometry is `vehicle.sight`.
Every `simulation.supervisor_period` seconds `step` reads the true state x and
1. captures the active task when the conditions of docs/method.md section 2 hold within the
   scenario's tolerances: | ||r_ct|| - d_cap | <= capture_distance_tol, angle(v_c, r_ct) <= phi_max
   + capture_angle_tol_deg, ||v_WP|| <= capture_speed_tol with P the body's point at the target
   (the base's velocity and its turn: `Vehicle.point_speed`), and the body's rate ||omega|| <=
   capture_speed_tol / (mount offset + capture distance), which a roll about the line of sight
   would not show at P. The capture earns R exp(-alpha * (time
   since the leg began: the previous capture phase's end, or the start)). Within the tolerances a
   capture can come up to a second or two before the planned TOA (the final approach decelerates
   gently: its last centimetre at under 1 cm/s), so a calm closed-loop mission can earn a little
   more than the plan's fine reward.
   With `capture="arm"` the base's arrival starts the arm's capture phase instead (docs/method.md,
   section 11): station keeping until the base is at rest (`at_rest`, or `arm.release_timeout`),
   then the arm asked (`MissionProgress.capture_request`; the thrusters off, or holding the base
   with arm.base held: `thrusters_on`), until the capture
   sequencer reports the capture done; the leg's reward is the one earned at arrival, and the next
   leg's TOA clock starts when the arm is stowed again. An attempt the sequencer aborts (the
   floating base was pushed beyond the arm's corrections) undoes the capture and its reward and
   replans the remaining tasks, this one first, from the true state ("regrasp"). A capture phase
   longer than `capture_timeout` fails the mission.
   Then the plan's next leg starts from the true state: within xi of where it was planned to
   start it is flown as planned (the tracker's feedback closes the small gap, as it does any
   disturbance); beyond xi the planner replans the remaining tasks from the true state (tensor
   evolution in closed loop: `planner.replan` reuses every leg and tensor entry it can).
2. replans the remaining tasks (the active one included) from the true state when the tracking
   deviation ||p - p_ref|| exceeds xi during a leg (a disturbance can push it there);
3. fails the mission when the active task is not captured within its planned TOA plus
   `settle_timeout`, when a planned leg has no solution, or after `max_replans` replan attempts.
   A failed or completed mission holds its last pose; it never hangs.

A replan starts from the true state projected onto the leg problem's constraints
(`planning_state`: out of any keep-out circle or sphere, into the workspace and the state bounds;
docs/method.md sections 2 and 10): a disturbance can push the spacecraft a few centimetres into a
keep-out margin, from where no feasible leg starts. The tracker closes that gap. A replan that
fails is recorded and the current reference kept (the feedback brings the spacecraft back). Two
tracking-triggered replans are at least `replan_interval` seconds apart: a replan from a projected
state starts with a gap that the feedback needs a few seconds to close.

The planner is duck-typed: `replan(state, remaining) -> MissionPlan` (mission.planning).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from diagrams.mission_progress import ActiveLeg, CaptureRecord, MissionProgress, ReplanRecord
from mission.scenario.types import Scenario
from mission.scenario.validation import HELD, validate_capture
from mission.vehicles.registry import make_vehicle


def capture_timeout(scenario: Scenario) -> float:
    """The longest an arm's capture may take from the release [s]: the reach, its corrective
    reaches, the wait for the grasp and the stow (with the debris or, aborted, without), plus ten
    supervisor periods of slack; beyond it the sequencer has hung and the mission fails."""
    arm = scenario.arm
    return (
        arm.reach_time
        + arm.corrections * arm.correction_time
        + arm.grasp_timeout
        + arm.stow_time
        + 10 * scenario.simulation.supervisor_period
    )


def mission_horizon(scenario: Scenario, plan, capture: str = "pose") -> float:
    """An upper bound on the simulated time of a mission [s].

    Every leg ends in a capture or in failure by TOA + settle_timeout (checked once per supervisor
    period), there are at most (tasks + max_replans) legs, and none lasts longer than the duration
    bound; with arm captures each leg may be followed by a capture phase: station keeping for at
    most arm.release_timeout, the update that releases the base, then at most `capture_timeout`.
    """
    sim = scenario.simulation
    legs = len(plan.sequence) + sim.max_replans
    per_leg = scenario.bounds.duration[1] + sim.settle_timeout + sim.supervisor_period
    if capture == "arm":
        per_leg += scenario.arm.release_timeout + sim.supervisor_period + capture_timeout(scenario)
    return legs * per_leg


class MissionLogic:
    """The capture criteria and transitions of a scenario's mission (see the module).

    Every transition is a pure function of (progress, planner, state, time): it returns the
    progress unchanged (the same object) or a new one, and only `replan` asks the planner.
    """

    def __init__(self, scenario: Scenario, capture: str = "pose"):
        """
        Args:
            scenario: the mission; tolerances, xi, reward and timing from it.
            capture: "pose" (a capture is the base reaching the capture pose) or "arm" (then the
                arm captures: the arm's phase until the sequencer reports it done).
        """
        self.capture_mode = validate_capture(capture)
        sim, arm = scenario.simulation, scenario.arm
        self.vehicle = make_vehicle(scenario)
        self.num_coordinates = self.vehicle.num_positions
        self.keep_out = [
            (np.asarray(o.center, float), scenario.keep_out_radius(o)) for o in scenario.obstacles
        ]
        self.targets = {task.id: np.asarray(task.position, float) for task in scenario.tasks}
        self.xi = scenario.planner.xi
        self.reward_R, self.reward_alpha = scenario.reward.R, scenario.reward.alpha
        self.distance_tol = sim.capture_distance_tol
        self.max_angle = self.vehicle.capture_angle_limit(sim.capture_angle_tol_deg)
        self.speed_tol = sim.capture_speed_tol
        # The turn a capture allows: a point at the target's distance from the base's origin
        # would move at the speed tolerance (a roll about the line of sight moves no point on it).
        self.rate_tol = sim.capture_speed_tol / self.vehicle.capture_reach
        self.settle_timeout = sim.settle_timeout
        self.max_replans = sim.max_replans
        self.replan_interval = sim.replan_interval
        self.release_speed, self.release_rate = arm.release_speed, arm.release_rate
        self.release_timeout = arm.release_timeout
        self.base_held = arm.base == HELD  # the thrusters hold the pose while the arm moves
        self.capture_timeout = capture_timeout(scenario)

    # --- capture geometry ----------------------------------------------------------------------
    def capture_errors(self, state, task: int) -> tuple[float, float, float, float]:
        """(| ||r_ct|| - d_cap | [m], angle(v_c, r_ct) [rad], ||v_WP|| [m/s], ||omega|| [rad/s])
        of the vehicle state `state` (2 n) for the target of `task`: P the body's point at the
        target (`Vehicle.point_speed`: a body turning at capture sweeps its grasp past the
        target), omega the body's rate (`Vehicle.body_rate`)."""
        state = np.asarray(state, float)
        target = self.targets[task]
        distance, angle = self.vehicle.sight(state[: self.num_coordinates], target)
        distance_error = abs(distance - self.vehicle.capture_distance)
        speed = self.vehicle.point_speed(state, target)
        return distance_error, angle, speed, self.vehicle.body_rate(state)

    def is_captured(self, state, task: int) -> bool:
        """Every capture error of `state` for `task` within its tolerance; the body's rate within
        capture_speed_tol over the reach (mount offset + capture distance)."""
        distance_error, angle, speed, rate = self.capture_errors(state, task)
        return (
            distance_error <= self.distance_tol
            and angle <= self.max_angle
            and speed <= self.speed_tol
            and rate <= self.rate_tol
        )

    def at_rest(self, state) -> bool:
        """Translation speed within arm.release_speed and the body's rate (`Vehicle.body_rate`,
        about any axis) within arm.release_rate: the base may float free for the arm's capture."""
        state = np.asarray(state, float)
        n, dims = self.num_coordinates, self.vehicle.position_dims
        return bool(
            np.linalg.norm(state[n : n + dims]) <= self.release_speed
            and self.vehicle.body_rate(state) <= self.release_rate
        )

    def deviation(self, state, reference) -> float:
        """||p_WB - p_ref|| [m] of a state and a reference (or a planned state)."""
        return float(
            np.linalg.norm(self.vehicle.position(state) - self.vehicle.position(reference))
        )

    def planning_state(self, state, clearance: float = 1e-3) -> np.ndarray:
        """`state` moved onto the leg problem's constraints: out of every keep-out circle or sphere
        (radially, to `clearance` [m] beyond its edge), into the workspace, an angle whose bounds
        span a whole turn (the spatial yaw, within +-2 pi) turned by whole turns into them (the
        same orientation; clipping it would be another), the other angles and the speeds
        clipped to their bounds (the nearest state the leg problem admits)."""
        state = np.array(state, float)
        dims = self.vehicle.position_dims
        for center, radius in self.keep_out:
            offset = state[:dims] - center
            distance = float(np.linalg.norm(offset))
            if distance < radius + clearance:
                direction = offset / distance if distance > 0 else np.eye(dims)[0]
                state[:dims] = center + (radius + clearance) * direction
        lower, upper = self.vehicle.state_bounds()
        turn = 2 * math.pi
        for i in self.vehicle.attitude_indices:
            if upper[i] - lower[i] < turn:  # a tilt angle: clipped below
                continue
            if state[i] > upper[i]:
                state[i] -= turn * math.ceil((state[i] - upper[i]) / turn)
            elif state[i] < lower[i]:
                state[i] += turn * math.ceil((lower[i] - state[i]) / turn)
        return np.clip(state, lower, upper)

    # --- transitions ---------------------------------------------------------------------------
    def begin(self, plan, time: float) -> MissionProgress:
        """The progress at simulation `time` [s] when `plan`'s first leg starts."""
        if not hasattr(plan, "legs") or not hasattr(plan, "sequence"):
            raise TypeError(f"plan: expected a MissionPlan, got {type(plan).__name__}")
        n = self.num_coordinates
        hold = np.asarray(plan.legs[0].start_state, float) if plan.legs else np.zeros(2 * n)
        progress = MissionProgress(plan=plan, leg_index=0, active=None, hold=hold, leg_started=time)
        return self._activate(progress, plan, 0, time)

    def step(
        self, progress: MissionProgress, planner, state, time: float, arm_status=None
    ) -> MissionProgress:
        """The progress after one supervisor update.

        Args:
            progress: the progress before the update.
            planner: what replans (`replan(state, remaining)`); only called on a replan.
            state: the true vehicle state [q, v] (2 n).
            time: simulation time [s].
            arm_status: with arm captures, the sequencer's [captures completed, attempts
                aborted]; unused otherwise.
        """
        active = progress.active
        if active is None or time < active.start_time:  # the leg has not started yet
            return progress
        state = np.asarray(state, float)
        if not np.all(np.isfinite(state)):  # the simulation broke down: no rule applies
            return self.fail(progress, progress.hold, f"the vehicle state is not finite: {state}")
        if progress.capturing:
            return self.await_arm(progress, planner, state, time, arm_status)
        if self.is_captured(state, active.task):
            return self.capture(progress, planner, state, time)
        deviation = self.deviation(state, active.reference(time))
        if deviation > self.xi and time >= progress.replan_after:
            return self.replan(progress, planner, state, time, "tracking", deviation)
        if time - active.start_time > active.leg.toa + self.settle_timeout:
            return self.fail(
                progress,
                state,
                f"task {active.task} not captured within its TOA {active.leg.toa:.2f} s "
                f"+ settle_timeout {self.settle_timeout:.1f} s",
            )
        return progress

    def thrusters_on(self, progress) -> bool:
        """Whether the thrusters act: always, but while the arm captures with its base floating
        free (arm.base "floating")."""
        return self.base_held or not (progress.capturing and progress.released)

    def capture(self, progress, planner, state, time: float) -> MissionProgress:
        """The base has arrived: the leg's reward is earned (its TOA counts from the end of the
        previous capture phase). With arm captures the capture phase follows; the next leg
        starts when it is over."""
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
        if self.capture_mode == "arm":
            return dataclasses.replace(progress, capturing=task, capture_started=time)
        return self.next_leg(progress, planner, state, time)

    def await_arm(self, progress, planner, state, time: float, arm_status) -> MissionProgress:
        """Station keeping until the base is at rest, then the arm's phase (the thrusters off, or
        holding the pose the base has then with arm.base held) until the sequencer's
        `arm_status` ([captures completed, attempts aborted]) reports this capture done or
        aborted.

        The capture tolerance allows ||v_WP|| up to capture_speed_tol (1 cm/s): floating free at
        that speed for a 5 s reach would carry the tool centimetres past the target, so the
        thrusters first null the residual motion (its speed below arm.release_speed, the body's
        rate below arm.release_rate, or for at most arm.release_timeout) while holding the
        arrival pose."""
        completed, aborted = (int(round(x)) for x in np.asarray(arm_status, float)[:2])
        task = progress.capturing
        if not progress.released:
            # A disturbance can keep the base from ever meeting the rest tolerances: after
            # arm.release_timeout it floats free anyway (the reach's prediction takes its
            # residual motion, and corrective reaches or an abort take the rest).
            waited = time - progress.capture_started
            if self.at_rest(state) or waited >= self.release_timeout:
                released = dataclasses.replace(progress, released=True, capture_started=time)
                if self.base_held:  # held where the reach is planned from, not pulled back
                    released = dataclasses.replace(released, hold=self._rest(state))
                return released
            return progress
        if aborted > progress.arm_aborts:
            return self.regrasp(progress, planner, state, time, aborted)
        if completed >= len(progress.captures):
            progress = dataclasses.replace(
                progress, capturing=0, released=False, hold=self._rest(state)
            )
            return self.next_leg(progress, planner, state, time)
        if time - progress.capture_started > self.capture_timeout:
            # The capture never finished: not counted, and the thrusters hold the last pose.
            return self.fail(
                self._undo_capture(progress, state),
                state,
                f"the arm's capture of task {task} took longer than "
                f"{self.capture_timeout:.1f} s (reach, corrections, grasp_timeout and stow)",
            )
        return progress

    def regrasp(self, progress, planner, state, time: float, aborted: int) -> MissionProgress:
        """The arm gave the attempt up (the floating base was pushed off; `aborted` attempts so
        far): the capture is undone (its reward too: the task's TOA clock keeps running) and the
        remaining tasks, this one first, are replanned from the true state."""
        planned = np.asarray(progress.active.leg.arrival_state, float)
        progress = dataclasses.replace(self._undo_capture(progress, state), arm_aborts=aborted)
        # progress.remaining still starts with the task: the active leg is unchanged.
        return self.replan(
            progress, planner, state, time, "regrasp", self.deviation(state, planned)
        )

    def next_leg(self, progress, planner, state, time: float) -> MissionProgress:
        """After a capture: the plan's next leg from the true state, or a replan beyond xi."""
        remaining = progress.remaining[1:]
        progress = dataclasses.replace(progress, leg_started=time)
        if not remaining:
            return dataclasses.replace(progress, active=None)
        index = progress.leg_index + 1
        planned_start = np.asarray(progress.plan.legs[index].start_state, float)
        deviation = self.deviation(state, planned_start)
        if deviation > self.xi:
            return self.replan(progress, planner, state, time, "arrival", deviation, remaining)
        return self._activate(progress, progress.plan, index, time)

    def replan(self, progress, planner, state, time, reason, deviation, remaining=None):
        """Replans `remaining` (the active task and the rest by default) from the true state.

        On failure keeps the current plan: after a capture ("arrival", `remaining` given) it flies
        the plan's next leg; mid-leg ("tracking") it keeps the active leg. A tracking replan,
        failed or not, holds off the next one for `replan_interval` seconds.
        """
        arrival = remaining is not None
        remaining = progress.remaining if remaining is None else remaining
        if len(progress.replans) >= self.max_replans:
            return self.fail(
                progress, state, f"needed more than max_replans = {self.max_replans} replans"
            )
        plan, failure = None, ""
        try:
            plan = planner.replan(self.planning_state(state), list(remaining))
        except (RuntimeError, ValueError) as error:
            failure = f"{type(error).__name__}: {error}"
        if plan is None and not failure:  # a planner of one's own may answer nothing
            failure = "the planner returned no plan"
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

    def fail(self, progress, state, message: str) -> MissionProgress:
        """The mission over with `message`: no active leg, holding the pose of `state`."""
        return dataclasses.replace(progress, active=None, hold=self._rest(state), failure=message)

    def _activate(self, progress, plan, index: int, time: float) -> MissionProgress:
        """Flies `plan`'s leg `index` from `time`, or fails when it has none or no solution."""
        if index >= len(plan.legs):
            task = plan.sequence[index] if index < len(plan.sequence) else "(none named)"
            return self.fail(progress, progress.hold, f"plan has no leg for task {task}")
        task, leg = plan.sequence[index], plan.legs[index]
        if not leg.success:
            return self.fail(
                progress, progress.hold, f"the leg to task {task} has no solution ({leg.status})"
            )
        active = ActiveLeg.start(task, leg, time)
        return dataclasses.replace(progress, plan=plan, leg_index=index, active=active)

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

    def _rest(self, state) -> np.ndarray:
        """The state at rest at `state`'s configuration (2 n)."""
        n = self.num_coordinates
        return np.concatenate([np.asarray(state, float)[:n], np.zeros(n)])
