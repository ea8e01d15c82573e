"""ArmCaptureSequencer: the reach -> grasp -> stow phases, the carrier codes and the records.

The transitions are pure functions of (progress, plant state, request, time) (`step`), exercised
here with hand-made plant states on the planar vehicle's own GraspPlanner: the base at task 5's
capture pose, the arm stowed or at the planned grasp. The closed loop (the arm actually tracking
the reference on a free-floating base) is tests/test_diagram.py's arm mission.
"""

import math

import numpy as np
import pytest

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
    targets = {
        task.id: np.array([*task.position, height]) for task in scenario.tasks
    }  # the planar tool's height, as the builder's debris points
    sequencer = ArmCaptureSequencer(scenario, planner, targets)
    velocities = np.zeros(plant.num_velocities())
    return scenario, vehicle, sequencer, positions, velocities


def plant_state(positions, velocities, sequencer, joints=None, base_shift=None):
    positions = positions.copy()
    if joints is not None:
        positions[sequencer.arm_indices] = joints
    if base_shift is not None:
        base = sequencer.vehicle.plant_indices(sequencer.planner.plant)
        positions[base] += base_shift
    return np.concatenate([positions, velocities])


def initial(sequencer):
    return sequencer.get_progress(sequencer.CreateDefaultContext())


def test_idle_holds_the_stowed_arm(setup):
    scenario, vehicle, sequencer, _, _ = setup
    context = sequencer.CreateDefaultContext()
    na = len(vehicle.arm_joints)
    np.testing.assert_array_equal(
        sequencer.arm_reference_port.Eval(context),
        np.concatenate([vehicle.stowed_joints, np.zeros(2 * na)]),
    )
    np.testing.assert_array_equal(sequencer.carrier_port.Eval(context), [0, 0])
    np.testing.assert_array_equal(sequencer.arm_status_port.Eval(context), [0, 0])


def test_a_request_plans_the_reach_from_stowed_to_the_grasp(setup):
    scenario, vehicle, sequencer, positions, velocities = setup
    state = plant_state(positions, velocities, sequencer)
    progress = sequencer.step(initial(sequencer), state, TASKS[0], 10.0)
    assert progress.phase == "reach" and progress.task == TASKS[0] and progress.reaches == 1
    motion = progress.motion
    assert motion.duration == scenario.arm.reach_time
    np.testing.assert_allclose(motion.start, vehicle.stowed_joints)
    assert progress.predicted_tool_error < scenario.arm.ik_position_tol
    # The reference moves from stowed (at rest) to the grasp (at rest) over T_reach.
    q0, v0, _ = np.split(progress.reference(10.0), 3)
    q1, v1, _ = np.split(progress.reference(10.0 + motion.duration), 3)
    np.testing.assert_allclose(q0, vehicle.stowed_joints)
    np.testing.assert_allclose(q1, motion.end)
    assert not np.any(v0) and not np.any(v1)


def test_grasps_within_the_grasp_distance_then_stows_and_records(setup):
    scenario, vehicle, sequencer, positions, velocities = setup
    stowed = plant_state(positions, velocities, sequencer)
    progress = sequencer.step(initial(sequencer), stowed, TASKS[0], 10.0)
    grasp = progress.motion.end
    # Still reaching: nothing changes before T_reach.
    assert sequencer.step(progress, stowed, TASKS[0], 12.0) is progress
    # The reach ends where the free-floating base's reaction has carried the base: grasped.
    arrived = sequencer.planner.predict_base(positions, progress.motion)
    at_target = plant_state(arrived, velocities, sequencer, joints=grasp)
    progress = sequencer.step(progress, at_target, TASKS[0], 15.1)
    assert progress.phase == "stow" and progress.reaches == 1
    assert progress.carrier == (Carrier.IN_GRIPPER, Carrier.AT_TASK)
    assert progress.grasp_error < scenario.arm.ik_position_tol
    np.testing.assert_allclose(progress.motion.end, vehicle.stowed_joints)
    # Stowed again, the base moved 3 cm and turned 0.02 rad: the record says so.
    drifted = plant_state(positions, velocities, sequencer, base_shift=[0.03, 0.0, 0.02])
    progress = sequencer.step(progress, drifted, TASKS[0], 15.1 + scenario.arm.stow_time)
    assert progress.phase == "idle" and progress.completed == 1
    assert progress.carrier == (hold_slot_code(0), Carrier.AT_TASK)
    (record,) = progress.records
    assert record.task == TASKS[0] and record.reach_s == pytest.approx(5.1)
    # The arm's reaction: start -> grasp; the phase's: start -> stowed.
    base = vehicle.plant_indices(sequencer.planner.plant)
    moved = arrived[base] - positions[base]
    assert record.drift_position == pytest.approx(np.linalg.norm(moved[:2]), abs=1e-9)
    assert record.drift_attitude == pytest.approx(abs(moved[2]), abs=1e-9)
    assert record.drift_position > 1e-3  # millimetres: the reaction is real
    assert record.phase_drift_position == pytest.approx(0.03, abs=1e-9)
    assert record.phase_drift_attitude == pytest.approx(0.02, abs=1e-9)
    assert record.release_speed == 0.0
    # A request for a task already captured is ignored.
    assert sequencer.step(progress, drifted, TASKS[0], 25.0) is progress


def test_corrects_then_aborts_when_the_tool_does_not_reach_the_target(setup):
    scenario, vehicle, sequencer, positions, velocities = setup
    arm = scenario.arm
    stowed = plant_state(positions, velocities, sequencer)
    progress = sequencer.step(initial(sequencer), stowed, TASKS[0], 10.0)
    time = 10.0 + arm.reach_time
    # The arm never moved (as if the base had floated away): corrective reaches from the true
    # state, arm.corrections of them, each arm.correction_time long.
    for k in range(arm.corrections):
        progress = sequencer.step(progress, stowed, TASKS[0], time)
        assert progress.phase == "reach" and progress.reaches == 2 + k
        assert progress.motion.duration == arm.correction_time
        time += arm.correction_time
    progress = sequencer.step(progress, stowed, TASKS[0], time)
    assert progress.phase == "grasp"  # no correction left: wait for the grasp
    progress = sequencer.step(progress, stowed, TASKS[0], time + arm.grasp_timeout + 0.1)
    assert progress.phase == "abort" and "from the target" in progress.abort_reason
    assert progress.carrier == (0, 0)  # the debris stays where it is
    np.testing.assert_allclose(progress.motion.end, vehicle.stowed_joints)
    time += arm.grasp_timeout + 0.1 + arm.stow_time
    progress = sequencer.step(progress, stowed, TASKS[0], time)
    assert progress.phase == "idle" and progress.completed == 0
    (abort,) = progress.aborts
    assert abort.task == TASKS[0] and abort.time == time
    context = sequencer.CreateDefaultContext()
    context.get_mutable_abstract_state(0).set_value(progress)
    np.testing.assert_array_equal(sequencer.arm_status_port.Eval(context), [0, 1])
    # The old request is not taken for a new one: the supervisor first flies back and asks again.
    assert sequencer.step(progress, stowed, TASKS[0], time + 0.1) is progress
    progress = sequencer.step(progress, stowed, 0, time + 0.2)
    progress = sequencer.step(progress, stowed, TASKS[0], time + 0.3)
    assert progress.phase == "reach" and progress.reaches == 1 and progress.aborts == (abort,)


def test_needs_one_target_per_task(setup):
    scenario, _, sequencer, _, _ = setup
    with pytest.raises(ValueError, match="one target per task"):
        ArmCaptureSequencer(scenario, sequencer.planner, {TASKS[0]: np.zeros(3)})
    assert math.isfinite(sequencer.reach_time)
