"""MissionLogic without Drake's framework: progress values built by hand or by earlier transitions,
the transitions called directly (no Diagram, no Simulator).

Capture criteria, the leg advance, replans (arrival, tracking, regrasp), failures, the arm's
capture phase, and the horizon that bounds a mission. The planar legs are exact cubics
(tests/diagrams/cubic_planner.py), the spatial ones tests/fake_legs.py's.
"""

import dataclasses
import math

import numpy as np
import pytest

from diagrams.mission_logic import MissionLogic, capture_timeout, mission_horizon
from diagrams.mission_progress import CaptureRecord, ReplanRecord
from mission.errors import ScenarioError
from mission.legs.result import LegResult
from mission.scenario.loading import load_scenario
from tests.diagrams.cubic_planner import TASKS, FakePlanner
from tests.fake_legs import FakePlanner as FakeSpatialPlanner


@pytest.fixture(scope="module")
def scenario():
    table1 = load_scenario("table1")
    return table1.replace(tasks=[table1.task(i) for i in TASKS])


def make(scenario, capture="pose", **planner_options):
    """(logic, planner, plan, progress at the plan's start at t = 0)."""
    planner = FakePlanner(scenario, **planner_options)
    plan = planner.plan()
    logic = MissionLogic(scenario, capture)
    return logic, planner, plan, logic.begin(plan, 0.0)


def shifted(state, *offset):
    """`state` with `offset` added to its first coordinates."""
    state = np.array(state, float)
    state[: len(offset)] += offset
    return state


def at_rest(state):
    n = len(state) // 2
    return np.concatenate([np.asarray(state, float)[:n], np.zeros(n)])


# --- capture criteria ---------------------------------------------------------------------------
def test_the_capture_pose_meets_every_capture_condition(scenario):
    logic, _, plan, _ = make(scenario)
    arrival = plan.legs[0].arrival_state
    distance_error, angle, speed, rate = logic.capture_errors(arrival, TASKS[0])
    assert distance_error == pytest.approx(0.0, abs=1e-12)
    assert angle == pytest.approx(0.0, abs=1e-12) and speed == 0.0 and rate == 0.0
    assert logic.is_captured(arrival, TASKS[0])
    assert not logic.is_captured(arrival, TASKS[1])


@pytest.mark.parametrize("what", ["distance", "angle", "speed", "turn"])
def test_no_capture_beyond_a_tolerance(scenario, what):
    logic, planner, plan, progress = make(scenario)
    state = plan.legs[0].arrival_state.copy()
    line_of_sight = np.array([math.cos(state[2]), math.sin(state[2])])
    if what == "distance":
        state[:2] -= 0.02 * line_of_sight  # ||r_ct|| = d_cap + 2 cm, tolerance 1 cm
    elif what == "angle":
        state[2] += math.radians(6.0)  # beyond phi_max + tolerance = 5 deg
    elif what == "speed":
        state[3:5] = 0.02 * line_of_sight  # 2 cm/s, tolerance 1 cm/s
    else:  # the base still, turning: its point at the target sweeps past at 2 cm/s or more
        state[5] = 0.02 / (logic.vehicle.mount_offset + logic.vehicle.capture_distance)
    assert not logic.is_captured(state, TASKS[0])
    assert logic.step(progress, planner, state, plan.legs[0].toa) is progress
    assert planner.calls == []


def test_an_unknown_capture_mode_is_refused(scenario):
    with pytest.raises(ScenarioError, match="capture: must be one of arm, pose"):
        MissionLogic(scenario, "hand")


# --- captures and the plan's legs -----------------------------------------------------------------
def test_a_capture_earns_its_reward_and_the_plans_next_leg_follows(scenario):
    logic, planner, plan, progress = make(scenario)
    toa = plan.legs[0].toa
    progress = logic.step(progress, planner, plan.legs[0].arrival_state, toa)
    assert progress.done == (TASKS[0],) and progress.remaining == [TASKS[1]]
    assert progress.active.task == TASKS[1] and progress.active.leg is plan.legs[1]
    assert progress.active.start_time == toa and progress.leg_started == toa
    R, alpha = scenario.reward.R, scenario.reward.alpha
    (capture,) = progress.captures
    assert (capture.task, capture.time, capture.leg_time) == (TASKS[0], toa, toa)
    assert capture.reward == pytest.approx(R * math.exp(-alpha * toa))
    assert planner.calls == []


def test_a_capture_counts_the_time_since_the_previous_capture(scenario):
    logic, planner, plan, progress = make(scenario)
    progress = logic.step(progress, planner, plan.legs[0].arrival_state, 8.0)
    progress = logic.step(progress, planner, plan.legs[1].arrival_state, 20.0)
    R, alpha = scenario.reward.R, scenario.reward.alpha
    assert [c.leg_time for c in progress.captures] == [8.0, 12.0]
    assert progress.reward == pytest.approx(
        R * math.exp(-alpha * 8.0) + R * math.exp(-alpha * 12.0)
    )
    assert progress.complete and progress.active is None
    np.testing.assert_allclose(progress.reference(30.0)[:3], plan.legs[1].q[-1])  # holds there


def test_the_next_leg_is_flown_as_planned_when_the_arrival_is_within_xi(scenario):
    offset = np.r_[0.05, 0.0, 0.0, 0.0, 0.0, 0.0]  # the plan's leg 2 starts 5 cm (< xi) away
    logic, planner, plan, progress = make(scenario, offset=offset)
    progress = logic.step(progress, planner, plan.legs[0].arrival_state, plan.legs[0].toa)
    assert progress.active.leg is plan.legs[1]
    assert planner.calls == [] and progress.replans == ()


def test_an_arrival_beyond_xi_of_the_next_start_replans_from_the_true_state(scenario):
    offset = np.r_[0.2, 0.0, 0.0, 0.0, 0.0, 0.0]  # the plan's leg 2 starts 0.2 m (> xi) away
    logic, planner, plan, progress = make(scenario, offset=offset)
    arrival = plan.legs[0].arrival_state
    progress = logic.step(progress, planner, arrival, plan.legs[0].toa)
    ((state, remaining),) = planner.calls
    np.testing.assert_allclose(state, arrival)
    assert remaining == [TASKS[1]] and progress.done == (TASKS[0],)
    (record,) = progress.replans
    assert record.reason == "arrival" and record.deviation == pytest.approx(0.2)
    assert record.succeeded and record.sequence == (TASKS[1],)
    np.testing.assert_allclose(progress.active.leg.start_state, arrival)
    assert progress.replan_after == -math.inf  # an arrival replan does not hold off tracking


# --- replans during a leg ---------------------------------------------------------------------------
def test_a_tracking_deviation_beyond_xi_replans_every_remaining_task(scenario):
    logic, planner, plan, progress = make(scenario)
    off = shifted(plan.legs[0].start_state, 0.0, 0.15)  # 0.15 m off at the leg's start
    progress = logic.step(progress, planner, off, 0.0)
    ((state, remaining),) = planner.calls
    np.testing.assert_allclose(state, off)
    assert remaining == list(TASKS) and progress.done == ()
    (record,) = progress.replans
    assert record.reason == "tracking" and record.deviation == pytest.approx(0.15)
    assert progress.replan_after == scenario.simulation.replan_interval
    assert progress.active.task == TASKS[0] and progress.active.start_time == 0.0
    np.testing.assert_allclose(progress.active.leg.start_state, off)
    # The new leg starts at the true state: no deviation, no further replan.
    assert logic.step(progress, planner, off, 0.1) is progress


def test_no_tracking_replan_before_replan_after(scenario):
    logic, planner, plan, progress = make(scenario)
    off = shifted(plan.legs[0].start_state, 0.0, 0.15)
    holding_off = dataclasses.replace(progress, replan_after=5.0)
    assert logic.step(holding_off, planner, off, 4.9) is holding_off
    assert planner.calls == []
    assert logic.step(holding_off, planner, off, 5.0).replans[0].reason == "tracking"


def test_a_failed_replan_is_recorded_and_the_active_leg_kept(scenario):
    logic, planner, plan, progress = make(scenario, fail_replans=True)
    off = shifted(plan.legs[0].start_state, 0.0, 0.15)
    progress = logic.step(progress, planner, off, 0.0)
    (record,) = progress.replans
    assert not record.succeeded and "Infeasible" in record.failure
    assert record.sequence == TASKS  # the old order
    assert progress.active.leg is plan.legs[0] and not progress.failure
    assert progress.successful_replans == 0
    assert progress.replan_after == scenario.simulation.replan_interval  # retried later


def test_the_mission_fails_once_max_replans_attempts_are_spent(scenario):
    logic, planner, plan, progress = make(scenario)
    max_replans = scenario.simulation.max_replans
    spent = tuple(ReplanRecord(float(k), "tracking", 0.2, TASKS) for k in range(max_replans))
    off = shifted(plan.legs[0].start_state, 0.0, 0.15)
    failed = logic.step(dataclasses.replace(progress, replans=spent), planner, off, 0.0)
    assert f"max_replans = {max_replans}" in failed.failure
    assert failed.active is None and not failed.complete and planner.calls == []
    np.testing.assert_array_equal(failed.reference(1.0), np.r_[off[:3], np.zeros(6)])


def test_a_replan_starts_from_the_state_projected_out_of_the_keep_out(scenario):
    logic = MissionLogic(scenario)
    obstacle = scenario.obstacles[1]
    keep_out = scenario.keep_out_radius(obstacle)
    inside = np.r_[obstacle.center[0] + keep_out - 0.03, obstacle.center[1], 0.3, 0.25, 0.0, 0.0]
    projected = logic.planning_state(inside)
    assert np.linalg.norm(projected[:2] - obstacle.center) == pytest.approx(keep_out + 1e-3)
    assert projected[3] == pytest.approx(scenario.bounds.speed)  # speed clipped to its bound
    free = np.r_[0.0, 1.0, 0.3, 0.1, 0.0, 0.0]
    np.testing.assert_array_equal(logic.planning_state(free), free)


# --- failures ---------------------------------------------------------------------------------------
def test_the_mission_fails_when_the_capture_misses_toa_plus_settle_timeout(scenario):
    logic, planner, plan, progress = make(scenario)
    leg = plan.legs[0]
    short = np.concatenate([leg.q[-1] - [0.03, 0.0, 0.0], np.zeros(3)])  # 3 cm short of capture
    deadline = leg.toa + scenario.simulation.settle_timeout
    assert logic.step(progress, planner, short, deadline) is progress
    failed = logic.step(progress, planner, short, deadline + 0.1)
    assert failed.active is None and "not captured" in failed.failure and not failed.complete
    assert failed.remaining == [] and planner.calls == []


def test_a_plan_whose_first_leg_has_no_solution_fails_at_its_start(scenario):
    planner = FakePlanner(scenario)
    plan = planner.plan()
    plan.legs[0] = LegResult(**{**plan.legs[0].__dict__, "success": False, "status": "Infeasible"})
    progress = MissionLogic(scenario).begin(plan, 0.0)
    assert progress.active is None
    assert progress.failure == f"the leg to task {TASKS[0]} has no solution (Infeasible)"
    np.testing.assert_array_equal(progress.hold, plan.legs[0].start_state)


def test_a_planner_that_returns_no_plan_is_a_failed_replan(scenario):
    logic, planner, plan, progress = make(scenario)
    planner.replan = lambda state, remaining: None  # a planner of one's own
    off = shifted(plan.legs[0].start_state, 0.0, 0.15)
    progress = logic.step(progress, planner, off, 0.0)
    (record,) = progress.replans
    assert record.failure == "the planner returned no plan" and record.sequence == TASKS
    assert progress.active.leg is plan.legs[0] and not progress.failure


def test_a_plan_without_legs_fails_naming_what_is_missing(scenario):
    plan = FakePlanner(scenario).plan()
    plan.legs, plan.sequence = [], []
    assert (
        MissionLogic(scenario).begin(plan, 0.0).failure == "plan has no leg for task (none named)"
    )


def test_a_state_that_is_not_finite_fails_the_mission_at_once(scenario):
    logic, planner, plan, progress = make(scenario)
    broken = np.full(6, np.nan)
    failed = logic.step(progress, planner, broken, 0.1)
    assert failed.failure.startswith("the vehicle state is not finite") and planner.calls == []
    np.testing.assert_array_equal(failed.hold, progress.hold)


def test_nothing_happens_before_the_plans_start_time(scenario):
    """A plan started at t0 > 0: at rest at its start before then, no capture, no reward."""
    logic, planner, plan = make(scenario)[:3]
    progress = logic.begin(plan, 5.0)
    arrival = plan.legs[0].arrival_state
    assert logic.step(progress, planner, arrival, 1.0) is progress  # captured only from t0 on
    np.testing.assert_array_equal(
        progress.active.reference(1.0), np.r_[plan.legs[0].q[0], np.zeros(6)]
    )
    np.testing.assert_allclose(
        progress.active.reference(5.0),
        np.r_[plan.legs[0].q[0], plan.legs[0].v[0], plan.legs[0].u[0]],
    )


# --- arm captures (docs/method.md, section 11) ------------------------------------------------------
def in_capture_phase(logic, plan, *, arrival=8.0, release=None):
    """Task TASKS[0] captured at `arrival`; released (thrusters off, arm asked) at `release`."""
    record = CaptureRecord(task=TASKS[0], time=arrival, reward=50.0, leg_time=arrival)
    return dataclasses.replace(
        logic.begin(plan, 0.0),
        done=(TASKS[0],),
        captures=(record,),
        hold=at_rest(plan.legs[0].arrival_state),
        capturing=TASKS[0],
        capture_started=arrival if release is None else release,
        released=release is not None,
    )


def test_an_arm_capture_station_keeps_then_floats_free_and_asks_the_arm(scenario):
    logic, planner, plan, progress = make(scenario, capture="arm")
    arrival = plan.legs[0].arrival_state
    progress = logic.step(progress, planner, arrival, 8.0, [0, 0])
    assert progress.captures[0].leg_time == 8.0  # the reward is earned at the arrival
    assert progress.capturing == TASKS[0] and progress.active.task == TASKS[0]
    assert logic.thrusters_on(progress) and progress.capture_request == 0
    moving = arrival.copy()
    moving[3] = 3 * scenario.arm.release_speed  # within the capture tolerance, not at rest
    assert logic.step(progress, planner, moving, 8.1, [0, 0]) is progress
    released = logic.step(progress, planner, arrival, 8.1, [0, 0])
    assert released.released and not logic.thrusters_on(released)
    assert released.capture_request == TASKS[0] and released.capture_started == 8.1
    # A base that never settles (a disturbance pushing) floats free after release_timeout.
    late = logic.step(progress, planner, moving, 8.0 + scenario.arm.release_timeout, [0, 0])
    assert late.released and late.capture_request == TASKS[0]


def test_a_held_base_keeps_its_thrusters_on_holding_where_it_was_released(scenario):
    """arm.base "held": the base is released to the arm at rest as before, but the thrusters stay
    on and hold the pose it has then (not the capture's: a reach planned there would end pulled
    back by the station keeping's last millimetres)."""
    held = scenario.replace(arm={"base": "held"})
    logic, planner, plan, progress = make(held, capture="arm")
    arrival = plan.legs[0].arrival_state
    progress = logic.step(progress, planner, arrival, 8.0, [0, 0])
    assert logic.thrusters_on(progress) and progress.hold is not None
    settled = shifted(at_rest(arrival), 0.004, -0.003)  # 5 mm from the capture's pose, at rest
    released = logic.step(progress, planner, settled, 8.1, [0, 0])
    assert released.released and released.capture_request == TASKS[0]
    assert logic.thrusters_on(released)  # held, not floating
    np.testing.assert_allclose(released.hold, settled)
    floating = MissionLogic(scenario, "arm")
    assert not floating.thrusters_on(released)
    assert floating.step(progress, planner, settled, 8.1, [0, 0]).hold is progress.hold


def test_the_next_leg_starts_from_the_true_state_once_the_arm_is_done(scenario):
    logic, planner, plan, _ = make(scenario, capture="arm")
    progress = in_capture_phase(logic, plan, release=8.1)
    drifted = shifted(plan.legs[0].arrival_state, 0.01, -0.01, 0.02)  # within xi
    assert logic.step(progress, planner, drifted, 15.0, [0, 0]) is progress  # the arm is busy
    progress = logic.step(progress, planner, drifted, 18.5, [1, 0])  # stowed
    assert progress.capturing == 0 and logic.thrusters_on(progress)
    assert progress.active.task == TASKS[1] and progress.active.leg is plan.legs[1]
    assert progress.active.start_time == 18.5 and planner.calls == []
    # The next leg's TOA counts from the end of the capture phase, not from the arrival.
    progress = logic.step(progress, planner, plan.legs[1].arrival_state, 30.0, [1, 0])
    assert [c.leg_time for c in progress.captures] == [8.0, 11.5]
    progress = logic.step(progress, planner, plan.legs[1].arrival_state, 30.1, [1, 0])
    assert logic.step(progress, planner, plan.legs[1].arrival_state, 40.0, [2, 0]).complete


def test_an_arm_capture_that_left_the_base_beyond_xi_replans(scenario):
    logic, planner, plan, _ = make(scenario, capture="arm")
    progress = in_capture_phase(logic, plan, release=8.1)
    drifted = shifted(plan.legs[0].arrival_state, 0.3)  # beyond xi = 0.1
    progress = logic.step(progress, planner, drifted, 18.5, [1, 0])
    assert [r.reason for r in progress.replans] == ["arrival"]
    np.testing.assert_allclose(planner.calls[0][0], drifted)
    assert planner.calls[0][1] == [TASKS[1]]


def test_an_aborted_grasp_undoes_the_capture_and_flies_back(scenario):
    logic, planner, plan, _ = make(scenario, capture="arm")
    progress = in_capture_phase(logic, plan, release=8.1)
    pushed = shifted(plan.legs[0].arrival_state, 0.05, 0.03, 0.1)
    progress = logic.step(progress, planner, pushed, 25.0, [0, 1])  # the arm gave up
    assert progress.captures == () and progress.done == () and progress.reward == 0.0
    assert progress.capturing == 0 and logic.thrusters_on(progress) and progress.arm_aborts == 1
    (replan,) = progress.replans
    assert replan.reason == "regrasp" and replan.succeeded
    np.testing.assert_allclose(planner.calls[0][0], pushed)
    assert planner.calls[0][1] == list(TASKS)  # this task again first
    assert progress.active.task == TASKS[0] and progress.active.start_time == 25.0
    # The task's TOA clock kept running: captured again at 40 s, its leg took 40 s.
    progress = logic.step(progress, planner, progress.active.leg.arrival_state, 40.0, [0, 1])
    assert progress.capturing == TASKS[0] and progress.captures[0].leg_time == 40.0


def test_an_arm_capture_longer_than_capture_timeout_fails_uncounted(scenario):
    logic, planner, plan, _ = make(scenario, capture="arm")
    progress = in_capture_phase(logic, plan, release=8.1)
    arrival = plan.legs[0].arrival_state
    limit = 8.1 + capture_timeout(scenario)
    assert logic.step(progress, planner, arrival, limit, [0, 0]) is progress
    timed_out = logic.step(progress, planner, arrival, limit + 0.1, [0, 0])
    assert "longer than" in timed_out.failure and timed_out.active is None
    # Not counted, and the thrusters back on to hold the last pose.
    assert timed_out.captures == () and timed_out.done == () and timed_out.reward == 0.0
    assert logic.thrusters_on(timed_out) and timed_out.capture_request == 0


def test_the_horizon_outlasts_a_hung_arm(scenario):
    """A sequencer that never answers, on a base that never comes to rest, fails the mission; the
    simulation's horizon allows each leg's capture phase that long, so the supervisor says so
    before the simulation stops."""
    logic, planner, plan, progress = make(scenario, capture="arm")
    arrival = plan.legs[0].arrival_state
    time = plan.legs[0].toa
    progress = logic.step(progress, planner, arrival, time, [0, 0])
    assert progress.capturing == TASKS[0]
    drifting = arrival.copy()
    drifting[3] = 0.005  # [m/s], above release_speed: released only after release_timeout
    sim = scenario.simulation
    while progress.active is not None and time < 1e3:
        time = round(time + sim.supervisor_period, 9)
        progress = logic.step(progress, planner, drifting, time, [0, 0])
    assert "longer than" in progress.failure
    legs = len(plan.sequence) + sim.max_replans
    leg_budget = scenario.bounds.duration[1] + sim.settle_timeout + sim.supervisor_period
    capture_budget = mission_horizon(scenario, plan, "arm") / legs - leg_budget
    assert time - plan.legs[0].toa <= capture_budget + 1e-9
    assert mission_horizon(scenario, plan, "pose") == pytest.approx(legs * leg_budget)


# --- the spatial vehicle: 6 coordinates, 3-D capture geometry, spheres ----------------------------
SPATIAL_TASKS = (6, 1)


@pytest.fixture(scope="module")
def debris3d():
    scenario = load_scenario("debris3d")
    return scenario.replace(tasks=[scenario.task(i) for i in SPATIAL_TASKS])


def make_spatial(scenario):
    planner = FakeSpatialPlanner(scenario, list(SPATIAL_TASKS))
    plan = planner.plan()
    logic = MissionLogic(scenario)
    return logic, planner, plan, logic.begin(plan, 0.0)


def test_spatial_capture_uses_the_3d_line_of_sight(debris3d):
    logic, _, plan, _ = make_spatial(debris3d)
    arrival = plan.legs[0].arrival_state
    distance_error, angle, speed, _ = logic.capture_errors(arrival, SPATIAL_TASKS[0])
    assert distance_error == pytest.approx(0.0, abs=1e-12) and angle == pytest.approx(0.0, abs=1e-7)
    assert speed == 0.0 and logic.is_captured(arrival, SPATIAL_TASKS[0])
    pitched = arrival.copy()
    pitched[4] += math.radians(6.0)  # v_c tilted 6 deg out of the line: beyond 4 + 1 deg
    assert not logic.is_captured(pitched, SPATIAL_TASKS[0])
    assert logic.capture_errors(pitched, SPATIAL_TASKS[0])[1] > math.radians(5.0)
    rising = arrival.copy()
    rising[8] = 0.02  # 2 cm/s along z
    assert logic.capture_errors(rising, SPATIAL_TASKS[0])[2] == pytest.approx(0.02)
    assert not logic.is_captured(rising, SPATIAL_TASKS[0])
    turning = arrival.copy()
    turning[11] = 0.05  # yawing at 0.05 rad/s (about world z), the base still
    speed = logic.capture_errors(turning, SPATIAL_TASKS[0])[2]
    axis_distance = np.linalg.norm((logic.targets[SPATIAL_TASKS[0]] - arrival[:3])[:2])
    assert speed == pytest.approx(0.05 * axis_distance) and axis_distance > 0.5
    assert not logic.is_captured(turning, SPATIAL_TASKS[0])  # its grasp point sweeps past
    rolling = arrival.copy()
    rolling[9] = 0.3  # rolling about the line of sight at the rate bound: no point on it moves
    _, _, speed, rate = logic.capture_errors(rolling, SPATIAL_TASKS[0])
    assert speed == pytest.approx(0.0, abs=1e-9) and rate == pytest.approx(0.3)
    assert not logic.is_captured(rolling, SPATIAL_TASKS[0])  # the body's rate is tested too


def test_the_base_is_at_rest_by_its_body_rate_not_each_euler_rate(debris3d):
    logic = MissionLogic(debris3d, "arm")
    state = np.zeros(12)
    state[9:12] = 0.0015  # each Euler rate below arm.release_rate (0.002 rad/s) ...
    assert logic.vehicle.body_rate(state) == pytest.approx(0.0015 * math.sqrt(3))
    assert not logic.at_rest(state)  # ... the body turning at 0.0026 rad/s
    state[9:12] = 0.001
    assert logic.at_rest(state)


def test_spatial_tracking_deviation_counts_z(debris3d):
    logic, planner, plan, progress = make_spatial(debris3d)
    off = shifted(plan.legs[0].start_state, 0.0, 0.0, 0.15)  # 0.15 m above the plan
    progress = logic.step(progress, planner, off, 0.0)
    assert len(planner.calls) == 1 and progress.replans[0].reason == "tracking"
    assert progress.replans[0].deviation == pytest.approx(0.15)
    # The new leg starts at the true state: 0.05 s into it, the reference has barely moved.
    assert logic.deviation(off, progress.reference(0.05)) < 1e-4


def test_spatial_two_captures_complete_the_mission_holding_the_last_pose(debris3d):
    logic, planner, plan, progress = make_spatial(debris3d)
    progress = logic.step(progress, planner, plan.legs[0].arrival_state, 30.0)
    progress = logic.step(progress, planner, plan.legs[1].arrival_state, 60.0)
    assert progress.complete and progress.hold.shape == (12,)
    np.testing.assert_array_equal(progress.reference(70.0), np.r_[plan.legs[1].q[-1], np.zeros(12)])


def test_spatial_replan_state_is_projected_out_of_the_keep_out_sphere(debris3d):
    logic = MissionLogic(debris3d)
    obstacle = debris3d.obstacles[0]
    keep_out = debris3d.keep_out_radius(obstacle)
    direction = np.array([2.0, -1.0, 2.0]) / 3.0
    inside = np.r_[np.asarray(obstacle.center) + (keep_out - 0.05) * direction, np.zeros(3)]
    inside = np.r_[inside, 0.25, 0.0, 0.0, 0.0, 0.0, 0.0]
    projected = logic.planning_state(inside)
    np.testing.assert_allclose(
        projected[:3], np.asarray(obstacle.center) + (keep_out + 1e-3) * direction, atol=1e-12
    )
    assert projected[6] == pytest.approx(debris3d.bounds.speed)
    free = np.r_[0.0, 0.0, 0.0, 0.1, -0.2, 3.0, 0.1, 0.0, -0.1, 0.0, 0.2, 0.0]
    np.testing.assert_array_equal(logic.planning_state(free), free)
    # a yaw past its 2 pi bound is the same orientation a turn back, not the bound (6.7 deg off)
    for yaw, expected in ((6.40, 6.40 - 2 * math.pi), (-13.0, -13.0 + 4 * math.pi)):
        turned = logic.planning_state(np.r_[free[:5], yaw, free[6:]])
        assert turned[5] == pytest.approx(expected, abs=1e-12)
        np.testing.assert_array_equal(np.r_[turned[:5], turned[6:]], np.r_[free[:5], free[6:]])
