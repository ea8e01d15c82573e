"""ArmCaptureSequencer, the LeafSystem: its ports, its outputs from the progress in its abstract
state, and its periodic update (the phases themselves are tests/diagrams/test_arm_logic.py's)."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from diagrams.arm_logic import ArmAbortRecord, ArmPhase
from diagrams.capture_sequencer import ArmCaptureSequencer
from diagrams.carrier import Carrier, hold_slot_code
from mission.scenario.loading import load_scenario
from mission.vehicles.grasp import GraspPlanner
from mission.vehicles.registry import make_vehicle

TASKS = (5, 3)


@pytest.fixture(scope="module")
def setup():
    table1 = load_scenario("table1")
    scenario = table1.replace(tasks=[table1.task(i) for i in TASKS])
    vehicle = make_vehicle(scenario)
    planner = GraspPlanner(vehicle, scenario.arm)
    plant = planner.plant
    positions = plant.GetPositions(planner.context).copy()
    p_WT = np.asarray(scenario.task(TASKS[0]).position, float)
    start = np.asarray(scenario.start.position, float)
    positions[vehicle.plant_indices(plant)] = vehicle.capture_pose(
        p_WT, vehicle.heading_towards(start, p_WT)
    )
    height = planner.tool_pose(positions).translation()[2]
    targets = {task.id: np.array([*task.position, height]) for task in scenario.tasks}
    sequencer = ArmCaptureSequencer(scenario, planner, targets)
    state = np.concatenate([positions, np.zeros(plant.num_velocities())])
    return scenario, vehicle, sequencer, state


def test_ports_and_the_idle_outputs(setup):
    _, vehicle, sequencer, state = setup
    assert sequencer.state_port.get_name() == "plant_state"
    assert sequencer.state_port.size() == len(state)
    assert sequencer.request_port.get_name() == "capture_request"
    context = sequencer.CreateDefaultContext()
    na = len(vehicle.arm_joints)
    np.testing.assert_array_equal(
        sequencer.arm_reference_port.Eval(context),
        np.concatenate([vehicle.stowed_joints, np.zeros(2 * na)]),
    )
    np.testing.assert_array_equal(sequencer.carrier_port.Eval(context), [0, 0])
    np.testing.assert_array_equal(sequencer.arm_status_port.Eval(context), [0, 0])


def test_outputs_follow_the_progress(setup):
    _, _, sequencer, _ = setup
    context = sequencer.CreateDefaultContext()
    progress = dataclasses.replace(
        sequencer.get_progress(context),
        carrier=(hold_slot_code(0), Carrier.IN_GRIPPER),
        aborts=(ArmAbortRecord(TASKS[0], 12.0, "test"),),
    )
    sequencer.set_progress(context, progress)
    np.testing.assert_array_equal(sequencer.carrier_port.Eval(context), [2, 1])
    np.testing.assert_array_equal(sequencer.arm_status_port.Eval(context), [0, 1])


@pytest.mark.parametrize("request_value", [7.0, np.nan, 4.6])  # 4.6 is not task 5
def test_a_request_for_no_task_names_the_tasks_it_knows(setup, request_value):
    _, _, sequencer, state = setup
    context = sequencer.CreateDefaultContext()
    sequencer.state_port.FixValue(context, state)
    sequencer.request_port.FixValue(context, [request_value])
    with pytest.raises(
        ValueError, match=rf"capture_request: .* names no task \(0, or one of \{sorted(TASKS)}"
    ):
        Simulator(sequencer, context).AdvanceTo(0.2)


def test_a_request_starts_the_reach_at_the_next_update(setup):
    scenario, vehicle, sequencer, state = setup
    context = sequencer.CreateDefaultContext()
    sequencer.state_port.FixValue(context, state)
    sequencer.request_port.FixValue(context, [0.0])
    simulator = Simulator(sequencer, context)
    simulator.AdvanceTo(0.25)
    assert sequencer.get_progress(context).phase == ArmPhase.IDLE  # no request, no reach
    sequencer.request_port.FixValue(context, [float(TASKS[0])])
    simulator.AdvanceTo(0.35)  # the update at 0.3 s plans the reach
    progress = sequencer.get_progress(context)
    assert progress.phase == ArmPhase.REACH and progress.motion_start == pytest.approx(0.3)
    # Halfway through the minimum-jerk reach the reference is halfway and at its peak rate.
    context.SetTime(0.3 + 0.5 * scenario.arm.reach_time)
    q, v, _ = np.split(sequencer.arm_reference_port.Eval(context), 3)
    motion = progress.motion
    np.testing.assert_allclose(q, 0.5 * (motion.start + motion.end))
    np.testing.assert_allclose(v, 1.875 / motion.duration * (motion.end - motion.start))
