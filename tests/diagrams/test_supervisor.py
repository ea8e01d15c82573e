"""MissionSupervisor: reference evaluation, capture detection, leg advance, replans, failure.

A fake planner returns hand-made legs (rest-to-rest cubics along a straight line, for which the
supervisor's cubic Hermite and first-order hold are exact), so these tests are fast and exact.
"""

import math
from dataclasses import dataclass, field

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from diagrams.supervisor import MissionProgress, MissionStatus, MissionSupervisor
from diagrams.thruster_switch import THRUSTERS_OFF, THRUSTERS_ON
from mission.errors import ScenarioError
from mission.legs.result import LegResult
from mission.scenario.loading import load_scenario
from mission.vehicles.registry import make_vehicle
from tests.fake_legs import FakePlanner as FakeSpatialPlanner

TASKS = (5, 3)


@pytest.fixture(scope="module")
def scenario():
    table1 = load_scenario("table1")
    return table1.replace(tasks=[table1.task(i) for i in TASKS])


def cubic_leg(scenario, x0, task_id, duration, knots=11) -> LegResult:
    """Rest-to-rest leg from x0 to the capture pose of the task, along s = 3 tau^2 - 2 tau^3."""
    vehicle = make_vehicle(scenario)
    p_WT = np.asarray(scenario.task(task_id).position, float)
    x0 = np.asarray(x0, float)
    heading = math.atan2(*(p_WT - x0[:2])[::-1])
    dq = vehicle.capture_pose(p_WT, heading) - x0[:3]
    tau = np.linspace(0.0, 1.0, knots)
    s, ds, dds = (
        3 * tau**2 - 2 * tau**3,
        (6 * tau - 6 * tau**2) / duration,
        (6 - 12 * tau) / duration**2,
    )
    inertia = np.array([vehicle.mass, vehicle.mass, vehicle.inertia])
    R, alpha = scenario.reward.R, scenario.reward.alpha
    return LegResult(
        success=True,
        status="fake",
        iterations=0,
        toa=duration,
        cost=0.0,
        reward=R * math.exp(-alpha * duration),
        t=tau * duration,
        q=x0[:3] + np.outer(s, dq),
        v=np.outer(ds, dq),
        u=np.outer(dds, dq) * inertia,
        wall_s=0.0,
        attempts=1,
        target=p_WT,
    )


@dataclass
class FakePlan:
    sequence: list
    legs: list
    predicted_states: list
    method: str = "fake"


@dataclass
class FakePlanner:
    """Chains cubic legs in the given order; `offset` shifts the planned start of leg 2 (and on)."""

    scenario: object
    duration: float = 10.0
    offset: np.ndarray = field(default_factory=lambda: np.zeros(6))
    calls: list = field(default_factory=list)
    fail_replans: bool = False

    def chain(self, x, sequence, *, offset=None):
        legs = []
        for j, task in enumerate(sequence):
            start = x + (offset if offset is not None and j > 0 else 0.0)
            legs.append(cubic_leg(self.scenario, start, task, self.duration))
            x = legs[-1].arrival_state
        return FakePlan(list(sequence), legs, [leg.arrival_state for leg in legs])

    def plan(self):
        start = self.scenario.start
        x0 = make_vehicle(self.scenario).rest_state(start.position, start.attitude)
        return self.chain(x0, list(TASKS), offset=self.offset)

    def replan(self, state, done, remaining):
        self.calls.append((np.array(state), list(done), list(remaining)))
        plan = self.chain(np.asarray(state, float), remaining)
        if self.fail_replans:
            plan.legs[0] = LegResult(
                **{**plan.legs[0].__dict__, "success": False, "status": "Infeasible"}
            )
        return plan

    @property
    def solves(self):
        return 2 + 2 * len(self.calls)


def make(scenario, **planner_options):
    planner = FakePlanner(scenario, **planner_options)
    plan = planner.plan()
    supervisor = MissionSupervisor(scenario, plan, planner)
    context = supervisor.CreateDefaultContext()
    return supervisor, context, planner, plan


def advance(supervisor, context, state, duration):
    """Runs the supervisor's periodic updates for `duration` [s] with the state input fixed."""
    supervisor.state_port.FixValue(context, np.asarray(state, float))
    simulator = Simulator(supervisor, context)
    simulator.AdvanceTo(context.get_time() + duration)
    return supervisor.get_progress(context)


def status(supervisor, context):
    return MissionStatus(supervisor.status_port.Eval(context))


def test_ports_and_sizes(scenario):
    supervisor, context, _, _ = make(scenario)
    assert supervisor.state_port.get_name() == "state" and supervisor.state_port.size() == 6
    assert supervisor.reference_port.get_name() == "reference"
    assert supervisor.reference_port.size() == 9
    assert supervisor.status_port.size() == len(MissionStatus.get_fields())


def test_reference_is_the_planned_leg_at_the_time_since_it_started(scenario):
    supervisor, context, _, plan = make(scenario)
    leg = plan.legs[0]
    dq = leg.q[-1] - leg.q[0]
    for t in (0.0, 2.5, 5.0, 7.3):
        context.SetTime(t)
        tau = t / leg.toa
        expected_q = leg.q[0] + (3 * tau**2 - 2 * tau**3) * dq
        expected_v = (6 * tau - 6 * tau**2) / leg.toa * dq
        mass = np.array([12.731, 12.731, 0.085])
        expected_u = (6 - 12 * tau) / leg.toa**2 * dq * mass
        reference = supervisor.reference_port.Eval(context)
        np.testing.assert_allclose(reference[:3], expected_q, atol=1e-12)
        np.testing.assert_allclose(reference[3:6], expected_v, atol=1e-12)
        np.testing.assert_allclose(reference[6:], expected_u, atol=1e-12)


def test_reference_holds_the_arrival_after_the_toa(scenario):
    supervisor, context, _, plan = make(scenario)
    context.SetTime(plan.legs[0].toa + 3.0)
    reference = supervisor.reference_port.Eval(context)
    np.testing.assert_allclose(reference, np.concatenate([plan.legs[0].q[-1], np.zeros(6)]))


def test_capture_errors_at_the_capture_pose(scenario):
    supervisor, _, _, plan = make(scenario)
    distance_error, angle, speed = supervisor.capture_errors(plan.legs[0].arrival_state, TASKS[0])
    assert distance_error == pytest.approx(0.0, abs=1e-12)
    assert angle == pytest.approx(0.0, abs=1e-12)
    assert speed == 0.0
    assert supervisor.is_captured(plan.legs[0].arrival_state, TASKS[0])
    assert not supervisor.is_captured(plan.legs[0].arrival_state, TASKS[1])


def at_arrival(supervisor, context, plan):
    """The context at the first leg's TOA (the reference holds its arrival); the arrival state."""
    context.SetTime(plan.legs[0].toa)
    return plan.legs[0].arrival_state.copy()


def test_advances_on_capture(scenario):
    supervisor, context, planner, plan = make(scenario)
    arrival = at_arrival(supervisor, context, plan)
    progress = advance(supervisor, context, arrival, 0.05)  # the update at t = TOA captures
    toa = plan.legs[0].toa
    assert progress.done == (TASKS[0],)
    assert progress.active.task == TASKS[1]
    assert progress.active.start_time == pytest.approx(toa)
    assert progress.active.leg is plan.legs[1]  # the plan's next leg, not a replan
    assert planner.calls == []
    capture = progress.captures[0]
    assert capture.task == TASKS[0] and capture.time == pytest.approx(toa)
    expected_reward = scenario.reward.R * math.exp(-scenario.reward.alpha * toa)
    assert capture.reward == pytest.approx(expected_reward)
    values = status(supervisor, context)
    assert values.task == TASKS[1] and values.tasks_done == 1 and values.replans == 0
    assert values.reward == pytest.approx(expected_reward)


def test_capture_reward_counts_the_time_since_the_previous_capture(scenario):
    supervisor, context, _, plan = make(scenario)
    progress = supervisor.step(
        supervisor.get_progress(context), None, plan.legs[0].arrival_state, 8.0
    )
    progress = supervisor.step(progress, None, plan.legs[1].arrival_state, 20.0)
    R, alpha = scenario.reward.R, scenario.reward.alpha
    assert [c.leg_time for c in progress.captures] == [8.0, 12.0]
    assert progress.reward == pytest.approx(
        R * math.exp(-alpha * 8.0) + R * math.exp(-alpha * 12.0)
    )
    assert progress.complete and progress.active is None
    # The reference holds the last arrival.
    np.testing.assert_allclose(progress.reference(30.0)[:3], plan.legs[1].q[-1])


@pytest.mark.parametrize("what", ["distance", "angle", "speed"])
def test_does_not_advance_without_capture(scenario, what):
    supervisor, context, planner, plan = make(scenario)
    state = at_arrival(supervisor, context, plan)
    line_of_sight = np.array([math.cos(state[2]), math.sin(state[2])])
    if what == "distance":
        state[:2] -= 0.02 * line_of_sight  # ||r_ct|| = d_cap + 2 cm, tolerance 1 cm
    elif what == "angle":
        state[2] += math.radians(6.0)  # beyond phi_max + tolerance = 5 deg
    else:
        state[3:5] = 0.02 * line_of_sight  # 2 cm/s, tolerance 1 cm/s
    assert not supervisor.is_captured(state, TASKS[0])
    progress = advance(supervisor, context, state, 0.35)
    assert progress.done == () and progress.active.task == TASKS[0]
    assert planner.calls == []


def test_follows_the_plan_when_the_arrival_is_within_xi(scenario):
    offset = np.r_[0.05, 0.0, 0.0, 0.0, 0.0, 0.0]  # the plan's leg 2 starts 5 cm (< xi) away
    supervisor, context, planner, plan = make(scenario, offset=offset)
    progress = advance(supervisor, context, at_arrival(supervisor, context, plan), 0.05)
    assert progress.active.leg is plan.legs[1]
    assert planner.calls == [] and progress.replans == ()


def test_replans_from_the_true_state_when_the_arrival_deviates_beyond_xi(scenario):
    offset = np.r_[0.2, 0.0, 0.0, 0.0, 0.0, 0.0]  # the plan's leg 2 starts 0.2 m (> xi) away
    supervisor, context, planner, plan = make(scenario, offset=offset)
    arrival = at_arrival(supervisor, context, plan)
    progress = advance(supervisor, context, arrival, 0.05)
    assert len(planner.calls) == 1
    state, done, remaining = planner.calls[0]
    np.testing.assert_allclose(state, arrival)
    assert done == [TASKS[0]] and remaining == [TASKS[1]]
    (record,) = progress.replans
    assert record.reason == "arrival" and record.deviation == pytest.approx(0.2)
    assert record.succeeded
    np.testing.assert_allclose(progress.active.leg.start_state, arrival)  # from the true state
    assert status(supervisor, context).replans == 1


def test_replans_when_the_tracking_deviation_exceeds_xi(scenario):
    supervisor, context, planner, plan = make(scenario)
    off = plan.legs[0].start_state + np.r_[0.0, 0.15, 0.0, 0.0, 0.0, 0.0]  # 0.15 m off
    progress = advance(supervisor, context, off, 0.05)
    (call,) = planner.calls
    assert call[1] == [] and call[2] == list(TASKS)  # the active task and the rest
    assert progress.replans[0].reason == "tracking"
    assert progress.active.task == TASKS[0] and progress.active.start_time == 0.0
    np.testing.assert_allclose(progress.active.leg.start_state, off)
    # The new leg starts at the true state: no further replan.
    advance(supervisor, context, off, 0.35)
    assert len(planner.calls) == 1


def test_tracking_replans_are_at_least_replan_interval_apart(scenario):
    supervisor, context, planner, plan = make(scenario)
    interval = scenario.simulation.replan_interval
    off = plan.legs[0].start_state + np.r_[0.0, 0.15, 0.0, 0.0, 0.0, 0.0]
    advance(supervisor, context, off, 0.05)
    assert len(planner.calls) == 1
    farther = off + np.r_[0.0, 0.15, 0.0, 0.0, 0.0, 0.0]  # 0.15 m off the new leg
    advance(supervisor, context, farther, interval - 0.1)
    assert len(planner.calls) == 1
    advance(supervisor, context, farther, 0.2)
    assert len(planner.calls) == 2


def test_a_failed_replan_keeps_the_leg_and_retries_later(scenario):
    supervisor, context, planner, plan = make(scenario, fail_replans=True)
    off = plan.legs[0].start_state + np.r_[0.0, 0.15, 0.0, 0.0, 0.0, 0.0]
    retry = scenario.simulation.replan_interval
    progress = advance(supervisor, context, off, retry - 0.05)
    assert len(planner.calls) == 1  # not retried at every update
    assert not progress.replans[0].succeeded and "Infeasible" in progress.replans[0].failure
    assert progress.active.leg is plan.legs[0] and not progress.failure
    assert status(supervisor, context).replans == 0
    advance(supervisor, context, off, 0.1)
    assert len(planner.calls) == 2  # tried again after replan_interval


def test_replans_from_a_state_projected_out_of_the_keep_out(scenario):
    supervisor, _, _, _ = make(scenario)
    obstacle = scenario.obstacles[1]
    keep_out = scenario.keep_out_radius(obstacle)
    inside = np.r_[obstacle.center[0] + keep_out - 0.03, obstacle.center[1], 0.3, 0.25, 0.0, 0.0]
    projected = supervisor.planning_state(inside)
    assert np.linalg.norm(projected[:2] - obstacle.center) == pytest.approx(keep_out + 1e-3)
    assert projected[3] == pytest.approx(scenario.bounds.speed)  # speed clipped to its bound
    free = np.r_[0.0, 1.0, 0.3, 0.1, 0.0, 0.0]
    np.testing.assert_array_equal(supervisor.planning_state(free), free)


def test_fails_when_the_capture_does_not_come_within_the_timeout(scenario):
    supervisor, context, _, plan = make(scenario)
    leg = plan.legs[0]
    short = np.concatenate([leg.q[-1] - [0.03, 0.0, 0.0], np.zeros(3)])  # 3 cm short of capture
    context.SetTime(leg.toa)
    progress = advance(supervisor, context, short, scenario.simulation.settle_timeout - 0.05)
    assert progress.active is not None and not progress.failure
    progress = advance(supervisor, context, short, 0.2)
    assert progress.active is None and "not captured" in progress.failure
    assert not progress.complete
    values = status(supervisor, context)
    assert values.failed == 1 and values.complete == 0 and values.task == 0


def test_status_reports_tracking_error_and_leg_time(scenario):
    supervisor, context, _, plan = make(scenario)
    context.SetTime(4.0)
    reference = supervisor.reference_port.Eval(context)
    supervisor.state_port.FixValue(
        context, np.concatenate([reference[:2] + [0.03, 0.04], reference[2:6]])
    )
    values = status(supervisor, context)
    assert values.tracking_error == pytest.approx(0.05)
    assert values.leg_time == pytest.approx(4.0)
    assert values.solves == 2


def test_progress_state_is_abstract_and_clones_share_the_planner(scenario):
    supervisor, context, planner, _ = make(scenario)
    clone = context.Clone()
    assert isinstance(supervisor.get_progress(clone), MissionProgress)
    assert supervisor.get_planner(clone) is planner
    assert supervisor.get_progress(clone) is supervisor.get_progress(context)  # immutable value


# --- the spatial vehicle: 6 coordinates, 3-D capture geometry, spheres ---------------------------

SPATIAL_TASKS = (6, 1)


@pytest.fixture(scope="module")
def debris3d():
    scenario = load_scenario("debris3d")
    return scenario.replace(tasks=[scenario.task(i) for i in SPATIAL_TASKS])


def make_spatial(scenario):
    planner = FakeSpatialPlanner(scenario, list(SPATIAL_TASKS))
    plan = planner.plan()
    supervisor = MissionSupervisor(scenario, plan, planner)
    return supervisor, supervisor.CreateDefaultContext(), planner, plan


def test_spatial_ports_reference_and_hold_are_sized_by_the_vehicle(debris3d):
    supervisor, context, _, plan = make_spatial(debris3d)
    assert supervisor.state_port.size() == 12 and supervisor.reference_port.size() == 18
    leg = plan.legs[0]
    context.SetTime(0.5 * leg.toa)
    reference = supervisor.reference_port.Eval(context)
    np.testing.assert_allclose(reference[:6], leg.q[0] + 0.5 * (leg.q[-1] - leg.q[0]), atol=1e-12)
    np.testing.assert_allclose(reference[6:12], 1.5 / leg.toa * (leg.q[-1] - leg.q[0]), atol=1e-12)
    context.SetTime(leg.toa + 1.0)
    np.testing.assert_array_equal(
        supervisor.reference_port.Eval(context), np.concatenate([leg.q[-1], np.zeros(12)])
    )
    progress = supervisor.step(supervisor.get_progress(context), None, leg.arrival_state, 30.0)
    progress = supervisor.step(progress, None, plan.legs[1].arrival_state, 60.0)
    assert progress.complete and progress.hold.shape == (12,)
    np.testing.assert_array_equal(progress.reference(70.0), np.r_[plan.legs[1].q[-1], np.zeros(12)])


def test_spatial_capture_uses_the_3d_line_of_sight(debris3d):
    supervisor, _, _, plan = make_spatial(debris3d)
    arrival = plan.legs[0].arrival_state
    distance_error, angle, speed = supervisor.capture_errors(arrival, SPATIAL_TASKS[0])
    assert distance_error == pytest.approx(0.0, abs=1e-12) and angle == pytest.approx(0.0, abs=1e-7)
    assert speed == 0.0 and supervisor.is_captured(arrival, SPATIAL_TASKS[0])
    pitched = arrival.copy()
    pitched[4] += math.radians(6.0)  # v_c tilted 6 deg out of the line: beyond 4 + 1 deg
    assert not supervisor.is_captured(pitched, SPATIAL_TASKS[0])
    assert supervisor.capture_errors(pitched, SPATIAL_TASKS[0])[1] > math.radians(5.0)
    rising = arrival.copy()
    rising[8] = 0.02  # 2 cm/s along z
    assert supervisor.capture_errors(rising, SPATIAL_TASKS[0])[2] == pytest.approx(0.02)
    assert not supervisor.is_captured(rising, SPATIAL_TASKS[0])


def test_spatial_tracking_deviation_counts_z(debris3d):
    supervisor, context, planner, plan = make_spatial(debris3d)
    off = plan.legs[0].start_state + np.r_[0.0, 0.0, 0.15, np.zeros(9)]  # 0.15 m above the plan
    progress = advance(supervisor, context, off, 0.05)
    assert len(planner.calls) == 1 and progress.replans[0].reason == "tracking"
    assert progress.replans[0].deviation == pytest.approx(0.15)
    # The new leg starts at the true state: 0.05 s into it, the reference has barely moved.
    assert status(supervisor, context).tracking_error < 1e-4


def test_spatial_replan_state_is_projected_out_of_the_keep_out_sphere(debris3d):
    supervisor, _, _, _ = make_spatial(debris3d)
    obstacle = debris3d.obstacles[0]
    keep_out = debris3d.keep_out_radius(obstacle)
    direction = np.array([2.0, -1.0, 2.0]) / 3.0
    inside = np.r_[np.asarray(obstacle.center) + (keep_out - 0.05) * direction, np.zeros(3)]
    inside = np.r_[inside, 0.25, 0.0, 0.0, 0.0, 0.0, 0.0]
    projected = supervisor.planning_state(inside)
    np.testing.assert_allclose(
        projected[:3], np.asarray(obstacle.center) + (keep_out + 1e-3) * direction, atol=1e-12
    )
    assert projected[6] == pytest.approx(debris3d.bounds.speed)
    free = np.r_[0.0, 0.0, 0.0, 0.1, -0.2, 3.0, 0.1, 0.0, -0.1, 0.0, 0.2, 0.0]
    np.testing.assert_array_equal(supervisor.planning_state(free), free)


# --- arm captures (docs/method.md, section 11) ----------------------------------------------------
def make_arm(scenario):
    planner = FakePlanner(scenario)
    plan = planner.plan()
    supervisor = MissionSupervisor(scenario, plan, planner, capture="arm")
    return supervisor, supervisor.CreateDefaultContext(), planner, plan


def test_arm_capture_turns_the_thrusters_off_and_requests_the_arm(scenario):
    supervisor, context, _, plan = make_arm(scenario)
    assert supervisor.thrusters_port.Eval(context) == THRUSTERS_ON
    assert supervisor.capture_request_port.Eval(context)[0] == 0.0
    progress = supervisor.step(
        supervisor.get_progress(context), None, plan.legs[0].arrival_state, 8.0, [0, 0]
    )
    # The leg's reward is earned at the base's arrival.
    assert progress.captures[0].leg_time == 8.0
    assert progress.active.task == TASKS[0]  # the next leg waits for the arm
    # Arrived at rest: the next update releases the base and asks the arm.
    assert progress.capturing == TASKS[0] and progress.thrusters_on and not progress.released
    progress = supervisor.step(progress, None, plan.legs[0].arrival_state, 8.1, [0, 0])
    assert progress.released and not progress.thrusters_on
    supervisor.set_progress(context, progress)
    assert supervisor.thrusters_port.Eval(context) == THRUSTERS_OFF
    assert supervisor.capture_request_port.Eval(context)[0] == TASKS[0]


def test_arm_capture_station_keeps_until_the_base_is_at_rest(scenario):
    supervisor, context, _, plan = make_arm(scenario)
    arrival = plan.legs[0].arrival_state.copy()
    progress = supervisor.step(supervisor.get_progress(context), None, arrival, 8.0, [0, 0])
    moving = arrival.copy()
    moving[3] = 3 * scenario.arm.release_speed  # within the capture tolerance, not at rest
    held = supervisor.step(progress, None, moving, 8.1, [0, 0])
    assert held is progress and progress.thrusters_on and progress.capture_request == 0
    # A base that does not settle (a disturbance pushing) floats free after release_timeout.
    late = 8.0 + scenario.arm.release_timeout
    released = supervisor.step(progress, None, moving, late, [0, 0])
    assert released.released and released.capture_request == TASKS[0]


def test_arm_capture_waits_for_the_arm_then_starts_the_next_leg_from_the_true_state(scenario):
    supervisor, context, planner, plan = make_arm(scenario)
    progress = supervisor.get_progress(context)
    progress = supervisor.step(progress, None, plan.legs[0].arrival_state, 8.0, [0, 0])
    progress = supervisor.step(progress, None, plan.legs[0].arrival_state, 8.1, [0, 0])
    drifted = plan.legs[0].arrival_state + np.r_[0.01, -0.01, 0.02, 0, 0, 0]  # within xi
    waiting = supervisor.step(progress, None, drifted, 15.0, [0, 0])  # arm still busy
    assert waiting is progress
    progress = supervisor.step(progress, None, drifted, 18.5, [1, 0])  # the arm is stowed
    assert progress.capturing == 0 and progress.thrusters_on
    assert progress.active.task == TASKS[1] and progress.active.leg is plan.legs[1]
    assert progress.active.start_time == 18.5 and planner.calls == []
    # The next leg's TOA counts from the end of the capture phase, not from the arrival.
    progress = supervisor.step(progress, None, plan.legs[1].arrival_state, 30.0, [1, 0])
    assert [c.leg_time for c in progress.captures] == [8.0, 11.5]
    progress = supervisor.step(progress, None, plan.legs[1].arrival_state, 30.1, [1, 0])
    progress = supervisor.step(progress, None, plan.legs[1].arrival_state, 40.0, [2, 0])
    assert progress.complete


def test_arm_capture_replans_when_the_drift_is_beyond_xi(scenario):
    supervisor, context, planner, plan = make_arm(scenario)
    progress = supervisor.step(
        supervisor.get_progress(context), None, plan.legs[0].arrival_state, 8.0, [0, 0]
    )
    progress = supervisor.step(progress, planner, plan.legs[0].arrival_state, 8.1, [0, 0])
    drifted = plan.legs[0].arrival_state + np.r_[0.3, 0.0, 0.0, 0, 0, 0]  # beyond xi = 0.1
    progress = supervisor.step(progress, planner, drifted, 18.5, [1, 0])
    assert [r.reason for r in progress.replans] == ["arrival"]
    np.testing.assert_allclose(planner.calls[0][0], drifted)


def test_an_aborted_grasp_undoes_the_capture_and_flies_back(scenario):
    supervisor, context, planner, plan = make_arm(scenario)
    progress = supervisor.step(
        supervisor.get_progress(context), planner, plan.legs[0].arrival_state, 8.0, [0, 0]
    )
    progress = supervisor.step(progress, planner, plan.legs[0].arrival_state, 8.1, [0, 0])
    pushed = plan.legs[0].arrival_state + np.r_[0.05, 0.03, 0.1, 0, 0, 0]
    progress = supervisor.step(progress, planner, pushed, 25.0, [0, 1])  # the arm gave up
    assert progress.captures == () and progress.done == () and progress.reward == 0.0
    assert progress.capturing == 0 and progress.thrusters_on and progress.arm_aborts == 1
    (replan,) = progress.replans
    assert replan.reason == "regrasp" and replan.succeeded
    np.testing.assert_allclose(planner.calls[0][0], pushed)
    assert planner.calls[0][2] == list(TASKS)  # this task again first
    assert progress.active.task == TASKS[0] and progress.active.start_time == 25.0
    # The task's TOA clock kept running: captured again at 40 s, its leg took 40 s.
    progress = supervisor.step(progress, planner, progress.active.leg.arrival_state, 40.0, [0, 1])
    assert progress.capturing == TASKS[0] and progress.captures[0].leg_time == 40.0


def test_arm_capture_timeout_fails_the_mission(scenario):
    supervisor, context, _, plan = make_arm(scenario)
    progress = supervisor.step(
        supervisor.get_progress(context), None, plan.legs[0].arrival_state, 8.0, [0, 0]
    )
    progress = supervisor.step(progress, None, plan.legs[0].arrival_state, 8.1, [0, 0])
    late = 8.1 + supervisor.capture_timeout + 0.5
    timed_out = supervisor.step(progress, None, plan.legs[0].arrival_state, late, [0, 0])
    assert "longer than" in timed_out.failure and timed_out.active is None
    # Not counted, and the thrusters back on to hold the last pose.
    assert timed_out.captures == () and timed_out.done == () and timed_out.reward == 0.0
    assert timed_out.thrusters_on and timed_out.capture_request == 0


def test_pose_capture_has_no_arm_ports(scenario):
    supervisor, _, _, _ = make(scenario)
    assert supervisor.arm_status_port is None
    assert not supervisor.HasOutputPort("thrusters")
    with pytest.raises(ScenarioError, match="capture: must be one of arm, pose"):
        MissionSupervisor(
            scenario,
            supervisor.get_progress(supervisor.CreateDefaultContext()).plan,
            FakePlanner(scenario),
            capture="hand",
        )
