"""Arm captures with the base held (arm.base "held", docs/method.md 11.3): the thrusters stay on
through the capture phase, hold the pose the base was released at and cancel the arm's reaction,
so the reach is planned for a base that does not move, and a disturbance that pushes a floating
base off its grasp is held off."""

from __future__ import annotations

import pytest

from diagrams import names
from diagrams.builder import make_mission_diagram
from diagrams.simulate import simulate_mission
from mission.errors import ScenarioError
from mission.scenario.loading import load_scenario
from mission.vehicles.grasp import grasp_planner_for
from mission.vehicles.registry import make_vehicle
from tests.diagrams.cubic_planner import TASKS, FakePlanner


def with_base(scenario, base: str):
    return scenario.replace(arm={"base": base})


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


def sources(diagram) -> dict:
    """{(system name, input port name): (system name, output port name)} of `diagram`."""
    return {
        (system.get_name(), system.get_input_port(int(i)).get_name()): (
            source.get_name(),
            source.get_output_port(int(j)).get_name(),
        )
        for (system, i), (source, j) in diagram.connection_map().items()
    }


def test_the_reaction_joins_the_command_the_arm_law_reads(two_tasks):
    """Held: the arm controller's reaction and the tracker's command are summed before the
    saturation, and the arm law reads the switched sum (the command the thrusters apply). Read
    off another signal, the spatial arm's law would miss the reaction's torque: inspector4's
    grasps went from 0.26 to 6.6 mm in a review's experiment. Floating: no adder."""
    for base in ("held", "floating"):
        scenario = with_base(two_tasks, base)
        planner = FakePlanner(scenario)
        wiring = sources(make_mission_diagram(scenario, plan=planner.plan(), planner=planner))
        commanded = wiring[(names.COMMANDED_FORCE_SELECTOR, "u0")]
        assert commanded[0] == names.THRUSTER_SWITCH, commanded
        saturated = wiring[(names.THRUST_SATURATION, "u0")][0]
        assert saturated == (names.REACTION_ADDER if base == "held" else names.TRACKER)
        if base == "held":
            assert wiring[(names.REACTION_ADDER, "u1")] == (names.ARM_CONTROLLER, "base_reaction")
            assert wiring[(names.REACTION_ADDER, "u0")][0] == names.TRACKER


def test_a_grasp_planner_for_the_other_base_is_refused(two_tasks):
    held, floating = with_base(two_tasks, "held"), with_base(two_tasks, "floating")
    planner = FakePlanner(held)
    grasp_planner = grasp_planner_for(floating, make_vehicle(floating))
    with pytest.raises(ValueError, match="made for arm.base 'floating', the scenario flies 'held'"):
        make_mission_diagram(
            held, plan=planner.plan(), planner=planner, grasp_planner=grasp_planner
        )


def test_a_reach_too_quick_for_the_thrusters_to_hold_is_refused():
    """The reaction grows as 1 / reach_time^2: inspector4's arm over a 2 s reach needs 0.47 N m of
    its 0.1 N m of torque; the message names the reach that fits (4.3 s)."""
    inspector4 = load_scenario("inspector4")
    quick = inspector4.replace(arm={"base": "held", "reach_time": 2.0})
    with pytest.raises(
        ScenarioError,
        match=r"arm.reach_time: .* above bounds.torque = 0.1 N m: a reach of at least 4.3 s fits",
    ):
        grasp_planner_for(quick, make_vehicle(quick))
    grasp_planner_for(with_base(inspector4, "held"), make_vehicle(inspector4))  # 5 s: fits
    # the stow is the reach reversed, with the thrusters on too: checked the same
    quick_stow = inspector4.replace(arm={"base": "held", "stow_time": 1.0})
    with pytest.raises(ScenarioError, match=r"arm.stow_time: .* a stow of at least 4.3 s fits"):
        grasp_planner_for(quick_stow, make_vehicle(quick_stow))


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
