"""Arm captures with the base held (arm.base "held", docs/method.md 11.3): the thrusters stay on
through the capture phase, hold the pose the base was released at and cancel the arm's reaction,
so the reach is planned for a base that does not move, and a disturbance that pushes a floating
base off its grasp is held off."""

from __future__ import annotations

import dataclasses

import pytest

from diagrams.builder import make_mission_diagram
from diagrams.names import REACTION_ADDER
from diagrams.simulate import simulate_mission
from mission.scenario.loading import load_scenario
from tests.diagrams.cubic_planner import TASKS, FakePlanner


def with_base(scenario, base: str):
    return dataclasses.replace(scenario, arm=dataclasses.replace(scenario.arm, base=base))


@pytest.fixture(scope="module")
def two_tasks():
    table1 = load_scenario("table1")
    return table1.replace(tasks=[table1.task(i) for i in TASKS])


@pytest.fixture(scope="module")
def calm(two_tasks):
    return simulate_mission(with_base(two_tasks, "held"), method="nontensor", progress=False)


def test_a_held_base_stays_put_while_the_arm_reaches_and_grasps_on_target(calm):
    """A floating base recoils by millimetres and degrees (tests/diagrams/test_diagram.py,
    `check_arm_captures`); held, by micrometres: 0.04 mm measured, 0.3-0.4 mm without the
    reaction's feed-forward, 5 mm when held at the capture's pose instead of the release's."""
    assert calm.complete, calm.failure
    assert [record.task for record in calm.arm_captures] == calm.sequence
    for record in calm.arm_captures:
        assert record.reaches == 1 and record.grasp_error < 5e-4, record
        assert record.drift_position < 2e-4 and record.drift_attitude < 1e-3, record


def test_only_a_held_base_gets_the_reaction_adder(two_tasks):
    for base, added in (("held", True), ("floating", False)):
        scenario = with_base(two_tasks, base)
        planner = FakePlanner(scenario)
        diagram = make_mission_diagram(scenario, plan=planner.plan(), planner=planner)
        assert (REACTION_ADDER in {system.get_name() for system in diagram.GetSystems()}) == added


def test_a_held_base_grasps_at_the_first_reach_where_a_floating_one_regrasps(two_tasks):
    """The same seeded disturbance (sigma 0.05 N, a tenth of the thrusters' bound): the floating
    base drifts off its grasps and regrasps; the held one takes each at its first reach."""
    floating = simulate_mission(
        with_base(two_tasks, "floating"), method="nontensor", progress=False, disturbance=0.05
    )
    held = simulate_mission(
        with_base(two_tasks, "held"), method="nontensor", progress=False, disturbance=0.05
    )
    assert floating.complete and held.complete, (floating.failure, held.failure)
    assert any(replan.reason == "regrasp" for replan in floating.replans)
    assert held.replans == []
    for record in held.arm_captures:
        assert record.reaches == 1 and record.grasp_error <= two_tasks.arm.grasp_distance
