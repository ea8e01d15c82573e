"""ArmCaptureLogic without Drake's framework: the reach -> grasp -> stow phases, the carrier codes
and the records, with progress values built by hand or by earlier transitions and the
transitions called directly (no Diagram, no Simulator).

Plant states are hand-made on the planar vehicle's own GraspPlanner: the base at task 5's capture
pose, the arm stowed or at the planned grasp. The closed loop (the arm actually tracking the
reference on a free-floating base) is tests/diagrams/test_diagram.py's arm mission.
"""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.math import RotationMatrix

from diagrams.arm_logic import ArmCaptureLogic, ArmCaptureRecord, ArmPhase, base_displacement
from diagrams.carrier import Carrier, hold_slot_code
from mission.scenario.loading import load_scenario
from mission.vehicles.grasp import GraspPlanner
from mission.vehicles.joint_motion import JointMotion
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
    logic = ArmCaptureLogic(scenario, planner, targets)
    velocities = np.zeros(plant.num_velocities())
    return scenario, vehicle, logic, positions, velocities


def plant_state(positions, velocities, logic, joints=None, base_shift=None):
    positions = positions.copy()
    if joints is not None:
        positions[logic.arm_indices] = joints
    if base_shift is not None:
        base = logic.vehicle.plant_indices(logic.planner.plant)
        positions[base] += base_shift
    return np.concatenate([positions, velocities])


def test_idle_holds_the_stowed_arm_with_every_debris_at_its_task(setup):
    _, vehicle, logic, positions, velocities = setup
    progress = logic.initial()
    assert progress.phase == ArmPhase.IDLE and progress.completed == 0
    assert progress.carrier == (Carrier.AT_TASK,) * len(TASKS)
    na = len(vehicle.arm_joints)
    np.testing.assert_array_equal(
        progress.reference(3.0), np.concatenate([vehicle.stowed_joints, np.zeros(2 * na)])
    )
    # No request, nothing to do.
    assert logic.step(progress, plant_state(positions, velocities, logic), 0, 3.0) is progress


def test_a_request_plans_the_reach_from_stowed_to_the_grasp(setup):
    scenario, vehicle, logic, positions, velocities = setup
    state = plant_state(positions, velocities, logic)
    progress = logic.step(logic.initial(), state, TASKS[0], 10.0)
    assert progress.phase == ArmPhase.REACH and progress.task == TASKS[0]
    assert progress.reaches == 1 and progress.reach_start == 10.0
    assert progress.release_speed == 0.0  # the base was at rest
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
    scenario, vehicle, logic, positions, velocities = setup
    stowed = plant_state(positions, velocities, logic)
    progress = logic.step(logic.initial(), stowed, TASKS[0], 10.0)
    grasp = progress.motion.end
    # Still reaching: nothing changes before T_reach.
    assert logic.step(progress, stowed, TASKS[0], 12.0) is progress
    # The reach ends where the free-floating base's reaction has carried the base: grasped.
    arrived = logic.planner.predict_base(positions, progress.motion)
    at_target = plant_state(arrived, velocities, logic, joints=grasp)
    progress = logic.step(progress, at_target, TASKS[0], 15.1)
    assert progress.phase == ArmPhase.STOW and progress.reaches == 1
    assert progress.carrier == (Carrier.IN_GRIPPER, Carrier.AT_TASK)
    assert progress.grasp_error < scenario.arm.ik_position_tol
    np.testing.assert_allclose(progress.motion.start, grasp)  # no step in the reference
    np.testing.assert_allclose(progress.motion.end, vehicle.stowed_joints)
    # Stowed again, the base moved 3 cm and turned 0.02 rad: the record says so.
    drifted = plant_state(positions, velocities, logic, base_shift=[0.03, 0.0, 0.02])
    progress = logic.step(progress, drifted, TASKS[0], 15.1 + scenario.arm.stow_time)
    assert progress.phase == ArmPhase.IDLE and progress.completed == 1
    assert progress.carrier == (hold_slot_code(0), Carrier.AT_TASK)
    (record,) = progress.records
    assert record.task == TASKS[0] and record.reach_s == pytest.approx(5.1)
    assert record.end_time == pytest.approx(20.1)
    # The arm's reaction: start -> grasp; the phase's: start -> stowed.
    base = vehicle.plant_indices(logic.planner.plant)
    moved = arrived[base] - positions[base]
    assert record.drift_position == pytest.approx(np.linalg.norm(moved[:2]), abs=1e-9)
    assert record.drift_attitude == pytest.approx(abs(moved[2]), abs=1e-9)
    assert record.drift_position > 1e-3  # millimetres: the reaction is real
    assert record.phase_drift_position == pytest.approx(0.03, abs=1e-9)
    assert record.phase_drift_attitude == pytest.approx(0.02, abs=1e-9)
    # A request for a task already captured is ignored.
    assert logic.step(progress, drifted, TASKS[0], 25.0) is progress


def test_the_second_capture_goes_to_the_next_hold_slot(setup):
    scenario, _, logic, positions, velocities = setup
    pose = logic.base_pose(positions)
    first = ArmCaptureRecord(
        task=TASKS[0],
        start_time=10.0,
        reach_s=5.0,
        grasp_error=1e-4,
        end_time=20.0,
        drift_position=0.0,
        drift_attitude=0.0,
        phase_drift_position=0.0,
        phase_drift_attitude=0.0,
        release_speed=0.0,
        axis_angle=0.0,
        predicted_tool_error=0.0,
    )
    stowing = dataclasses.replace(
        logic.initial(),
        carrier=(hold_slot_code(0), Carrier.IN_GRIPPER),
        phase=ArmPhase.STOW,
        task=TASKS[1],
        motion=JointMotion(logic.stowed, logic.stowed, scenario.arm.stow_time),
        phase_start=30.0,
        base_start=pose,
        base_grasp=pose,
        records=(first,),
    )
    state = plant_state(positions, velocities, logic)
    assert logic.step(stowing, state, TASKS[1], 34.9) is stowing  # still stowing
    progress = logic.step(stowing, state, TASKS[1], 35.0)
    assert progress.completed == 2 and progress.records[0] is first
    assert progress.carrier == (hold_slot_code(0), hold_slot_code(1))
    assert progress.records[1].task == TASKS[1] and progress.records[1].end_time == 35.0


def test_corrects_then_aborts_when_the_tool_does_not_reach_the_target(setup):
    scenario, vehicle, logic, positions, velocities = setup
    arm = scenario.arm
    stowed = plant_state(positions, velocities, logic)
    progress = logic.step(logic.initial(), stowed, TASKS[0], 10.0)
    time = 10.0 + arm.reach_time
    # The arm never moved (as if the base had floated away): corrective reaches from the true
    # state, arm.corrections of them, each arm.correction_time long.
    for k in range(arm.corrections):
        progress = logic.step(progress, stowed, TASKS[0], time)
        assert progress.phase == ArmPhase.REACH and progress.reaches == 2 + k
        assert progress.motion.duration == arm.correction_time
        time += arm.correction_time
    progress = logic.step(progress, stowed, TASKS[0], time)
    assert progress.phase == ArmPhase.GRASP  # no correction left: wait for the grasp
    assert logic.step(progress, stowed, TASKS[0], time + arm.grasp_timeout) is progress
    progress = logic.step(progress, stowed, TASKS[0], time + arm.grasp_timeout + 0.1)
    assert progress.phase == ArmPhase.ABORT and "from the target" in progress.abort_reason
    assert progress.carrier == (Carrier.AT_TASK,) * 2  # the debris stays where it is
    np.testing.assert_allclose(progress.motion.end, vehicle.stowed_joints)
    time += arm.grasp_timeout + 0.1 + arm.stow_time
    progress = logic.step(progress, stowed, TASKS[0], time)
    assert progress.phase == ArmPhase.IDLE and progress.completed == 0
    (abort,) = progress.aborts
    assert abort.task == TASKS[0] and abort.time == time
    assert progress.awaiting_clear


def test_after_an_abort_a_new_reach_waits_for_the_request_to_drop(setup):
    _, _, logic, positions, velocities = setup
    stowed = plant_state(positions, velocities, logic)
    after_abort = dataclasses.replace(logic.initial(), awaiting_clear=True)
    # The old request is not taken for a new one: the supervisor first flies back and asks again.
    assert logic.step(after_abort, stowed, TASKS[0], 40.0) is after_abort
    cleared = logic.step(after_abort, stowed, 0, 40.1)
    assert not cleared.awaiting_clear and cleared.phase == ArmPhase.IDLE
    progress = logic.step(cleared, stowed, TASKS[0], 40.2)
    assert progress.phase == ArmPhase.REACH and progress.reaches == 1


def test_base_displacement_of_two_poses():
    start = (np.zeros(3), np.eye(3))
    end = (np.array([0.3, 0.4, 0.0]), RotationMatrix.MakeZRotation(0.25).matrix())
    distance, angle = base_displacement(start, end)
    assert distance == pytest.approx(0.5) and angle == pytest.approx(0.25)
    turned = (np.zeros(3), RotationMatrix.MakeXRotation(-math.pi / 2).matrix())
    assert base_displacement(end, (end[0], end[1]))[1] == pytest.approx(0.0, abs=1e-12)
    assert base_displacement(start, turned)[1] == pytest.approx(math.pi / 2)


def test_needs_one_target_per_task(setup):
    scenario, _, logic, _, _ = setup
    with pytest.raises(ValueError, match="one target per task"):
        ArmCaptureLogic(scenario, logic.planner, {TASKS[0]: np.zeros(3)})


def test_a_missing_planner_or_a_target_that_is_no_point_is_named(setup):
    scenario, _, logic, _, _ = setup
    targets = dict(logic.targets)
    with pytest.raises(TypeError, match="planner: expected a GraspPlanner .* got NoneType"):
        ArmCaptureLogic(scenario, None, targets)
    task = TASKS[0]
    for bad in (targets[task][:2], [0.0, np.nan, 1.0], "here"):
        with pytest.raises(ValueError, match=rf"targets\[{task}\]: must be a finite 3-D point"):
            ArmCaptureLogic(scenario, logic.planner, {**targets, task: bad})
