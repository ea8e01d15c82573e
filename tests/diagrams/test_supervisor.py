"""MissionSupervisor, the LeafSystem: its ports, its outputs from the progress in its abstract
state, and its periodic update (the rules themselves are tests/diagrams/test_mission_logic.py's).

The planner is a fake of exact planar cubics (tests/diagrams/cubic_planner.py).
"""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from diagrams.mission_progress import MissionProgress
from diagrams.supervisor import MissionStatus, MissionSupervisor
from diagrams.thruster_switch import THRUSTERS_OFF, THRUSTERS_ON
from mission.scenario.loading import load_scenario
from tests.diagrams.cubic_planner import TASKS, FakePlanner
from tests.fake_legs import FakePlanner as FakeSpatialPlanner


@pytest.fixture(scope="module")
def scenario():
    table1 = load_scenario("table1")
    return table1.replace(tasks=[table1.task(i) for i in TASKS])


def make(scenario, capture="pose", **planner_options):
    planner = FakePlanner(scenario, **planner_options)
    plan = planner.plan()
    supervisor = MissionSupervisor(scenario, plan, planner, capture=capture)
    context = supervisor.CreateDefaultContext()
    return supervisor, context, planner, plan


def advance(supervisor, context, state, duration, arm_status=None):
    """Runs the supervisor's periodic updates for `duration` [s] with its inputs fixed."""
    supervisor.state_port.FixValue(context, np.asarray(state, float))
    if arm_status is not None:
        supervisor.arm_status_port.FixValue(context, np.asarray(arm_status, float))
    simulator = Simulator(supervisor, context)
    simulator.AdvanceTo(context.get_time() + duration)
    return supervisor.get_progress(context)


def status(supervisor, context):
    return MissionStatus(supervisor.status_port.Eval(context))


def test_ports_and_sizes(scenario):
    supervisor, _, _, _ = make(scenario)
    assert supervisor.state_port.get_name() == "state" and supervisor.state_port.size() == 6
    assert supervisor.reference_port.get_name() == "reference"
    assert supervisor.reference_port.size() == 9
    assert supervisor.status_port.size() == len(MissionStatus.get_fields())
    assert supervisor.arm_status_port is None and not supervisor.HasOutputPort("thrusters")


def test_a_supervisor_without_a_planner_or_plan_is_refused_when_built(scenario):
    """Not mid-simulation, at the first replan."""
    planner = FakePlanner(scenario)
    plan = planner.plan()
    with pytest.raises(TypeError, match=r"planner: needs replan\(state, remaining\)"):
        MissionSupervisor(scenario, plan, None)
    with pytest.raises(TypeError, match="plan: expected a MissionPlan, got NoneType"):
        MissionSupervisor(scenario, None, planner)
    with pytest.raises(ValueError, match="start_time: must be a finite time"):
        MissionSupervisor(scenario, plan, planner, start_time=float("nan"))
    with pytest.raises(ValueError, match="start_time: must be a finite time"):
        MissionSupervisor(scenario, plan, planner, start_time="1")
    spatial = load_scenario("debris3d")
    with pytest.raises(ValueError, match="plan: its legs have 3 coordinates, the spatial vehicle"):
        MissionSupervisor(spatial.replace(tasks=[spatial.task(i) for i in TASKS]), plan, planner)


def test_reference_is_the_planned_leg_at_the_time_since_it_started(scenario):
    supervisor, context, _, plan = make(scenario)
    leg = plan.legs[0]
    dq = leg.q[-1] - leg.q[0]
    mass = np.array([12.731, 12.731, 0.085])
    for t in (0.0, 2.5, 5.0, 7.3):
        context.SetTime(t)
        tau = t / leg.toa
        reference = supervisor.reference_port.Eval(context)
        expected_q = leg.q[0] + (3 * tau**2 - 2 * tau**3) * dq
        expected_v = (6 * tau - 6 * tau**2) / leg.toa * dq
        expected_u = (6 - 12 * tau) / leg.toa**2 * dq * mass
        np.testing.assert_allclose(reference[:3], expected_q, atol=1e-12)
        np.testing.assert_allclose(reference[3:6], expected_v, atol=1e-12)
        np.testing.assert_allclose(reference[6:], expected_u, atol=1e-12)
    context.SetTime(leg.toa + 3.0)  # after the TOA: the arrival at rest
    np.testing.assert_allclose(
        supervisor.reference_port.Eval(context), np.concatenate([leg.q[-1], np.zeros(6)])
    )


def test_the_periodic_update_captures_and_advances(scenario):
    supervisor, context, planner, plan = make(scenario)
    toa = plan.legs[0].toa
    context.SetTime(toa)
    progress = advance(supervisor, context, plan.legs[0].arrival_state, 0.05)  # one update
    assert progress.done == (TASKS[0],) and progress.active.leg is plan.legs[1]
    assert progress.active.start_time == pytest.approx(toa)
    values = status(supervisor, context)
    assert values.task == TASKS[1] and values.tasks_done == 1 and values.replans == 0
    assert values.reward == pytest.approx(progress.captures[0].reward)
    assert planner.calls == []


def test_updates_that_change_nothing_keep_the_same_progress(scenario):
    supervisor, context, _, plan = make(scenario)
    before = supervisor.get_progress(context)
    after = advance(supervisor, context, plan.legs[0].start_state, 0.35)  # four updates
    assert after is before


def test_tracking_replans_are_replan_interval_apart_in_simulated_time(scenario):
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
    assert status(supervisor, context).replans == 2


def test_status_reports_tracking_error_leg_time_and_solves(scenario):
    supervisor, context, _, _ = make(scenario)
    context.SetTime(4.0)
    reference = supervisor.reference_port.Eval(context)
    supervisor.state_port.FixValue(
        context, np.concatenate([reference[:2] + [0.03, 0.04], reference[2:6]])
    )
    values = status(supervisor, context)
    assert values.tracking_error == pytest.approx(0.05)
    assert values.leg_time == pytest.approx(4.0)
    assert values.solves == 2 and values.complete == 0 and values.failed == 0


def test_status_of_a_failed_mission(scenario):
    supervisor, context, _, plan = make(scenario)
    progress = supervisor.get_progress(context)
    supervisor.set_progress(context, supervisor.logic.fail(progress, progress.hold, "test"))
    supervisor.state_port.FixValue(context, plan.legs[0].start_state)
    values = status(supervisor, context)
    assert values.failed == 1 and values.complete == 0 and values.task == 0
    assert values.leg_time == 0.0


def test_progress_state_is_abstract_and_clones_share_the_planner(scenario):
    supervisor, context, planner, _ = make(scenario)
    clone = context.Clone()
    assert isinstance(supervisor.get_progress(clone), MissionProgress)
    assert supervisor.get_planner(clone) is planner
    assert supervisor.get_progress(clone) is supervisor.get_progress(context)  # immutable value


# --- arm captures ---------------------------------------------------------------------------------
def test_arm_outputs_follow_the_capture_phase(scenario):
    supervisor, context, _, plan = make(scenario, capture="arm")
    assert supervisor.arm_status_port.get_name() == "arm_status"
    assert supervisor.thrusters_port.Eval(context) == THRUSTERS_ON
    assert supervisor.capture_request_port.Eval(context)[0] == 0.0
    released = dataclasses.replace(
        supervisor.get_progress(context), capturing=TASKS[0], released=True
    )
    supervisor.set_progress(context, released)
    assert supervisor.thrusters_port.Eval(context) == THRUSTERS_OFF
    assert supervisor.capture_request_port.Eval(context)[0] == TASKS[0]
    supervisor.state_port.FixValue(context, plan.legs[0].arrival_state)
    assert status(supervisor, context).capturing == TASKS[0]


def test_the_arm_status_input_ends_the_capture_phase(scenario):
    supervisor, context, _, plan = make(scenario, capture="arm")
    arrival = plan.legs[0].arrival_state
    context.SetTime(plan.legs[0].toa)
    progress = advance(supervisor, context, arrival, 0.15, arm_status=[0, 0])  # arrive, release
    assert progress.released and progress.capture_request == TASKS[0]
    progress = advance(supervisor, context, arrival, 0.1, arm_status=[1, 0])  # the arm is done
    assert progress.capturing == 0 and progress.active.task == TASKS[1]
    assert supervisor.thrusters_port.Eval(context) == THRUSTERS_ON


def test_an_unknown_capture_mode_is_refused(scenario):
    with pytest.raises(ValueError, match="capture"):
        make(scenario, capture="hand")


# --- the spatial vehicle ----------------------------------------------------------------------------
def test_spatial_ports_and_reference_are_sized_by_the_vehicle():
    scenario = load_scenario("debris3d")
    scenario = scenario.replace(tasks=[scenario.task(i) for i in (6, 1)])
    planner = FakeSpatialPlanner(scenario, [6, 1])
    plan = planner.plan()
    supervisor = MissionSupervisor(scenario, plan, planner)
    context = supervisor.CreateDefaultContext()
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
