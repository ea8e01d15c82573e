"""The grasp IK, the minimum-jerk reach and the free-floating base's prediction (mission/vehicles/grasp.py).

The capture configuration is the vehicle's own capture pose (`capture_pose`) for task 1 seen from
the start, with the arm stowed: where a leg ends. The prediction is checked against an independent
free-floating simulation: Drake's forward dynamics (EvalTimeDerivatives of the unlocked plant)
integrated by RK4 at 2 ms, the arm driven by computed torque along the motion (plus a stiff PD on
the arm error), no force on the base.

Tolerances and why:
- tool on the target within 1 mm: the issue's IK requirement (the box half-width ik_position_tol
  is 1 mm; the solutions land within 1e-5 m);
- momentum along the predicted path < 1e-12: v_b = -M_bb^-1 M_ba v_a makes the base rows of M v
  zero to round-off, and those rows are the spatial momentum's components (planar: the linear
  momentum in the plane and the angular momentum about z; the bearing takes the rest);
- predicted vs simulated base 1e-6 m and 1e-6 rad: both are RK4 of smooth motions (20 steps for the
  prediction, 2500 for the simulation); measured differences are 2.7e-9 m and 5.4e-8 rad (planar)
  and 1.5e-8 m and 1.0e-8 rad (spatial), the prediction's step error, so the bound is 18x the
  worst of them; the drifts
  themselves are millimetres and degrees (2.7 mm and 1.9 deg planar, 11 mm and 0.35 deg spatial),
  so an error in the reaction model (the base held fixed, a link's momentum left out) fails.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mission.scenario.loading import load_scenario
from mission.vehicles.grasp import MIN_DISTANCE, GraspPlanner
from mission.vehicles.joint_motion import JointMotion
from mission.vehicles.registry import make_vehicle

SPATIAL_AXIS_LIMIT = math.acos((0.40**2 + 0.40**2 - 0.30**2) / (2 * 0.40 * 0.40))  # 44.05 deg
SIM_STEP = 0.002  # [s] RK4 step of the independent simulation
ARM_KP, ARM_KD = 400.0, 40.0  # [1/s^2], [1/s] the simulation's PD on the arm (computed torque)


def capture_setup(name: str):
    """(vehicle, planner, plant positions at the capture pose with the arm stowed, 3-D target)."""
    scenario = load_scenario(name)
    vehicle = make_vehicle(scenario)
    planner = GraspPlanner(vehicle, scenario.arm)
    p_WT = np.asarray(scenario.task(1).position, float)
    heading = vehicle.heading_towards(np.asarray(scenario.start.position, float), p_WT)
    positions = planner.plant.GetPositions(planner.context).copy()  # the arm stowed
    positions[vehicle.plant_indices(planner.plant)] = vehicle.capture_pose(p_WT, heading)
    if vehicle.position_dims == 2:  # the planar task at the tool frame's height
        p_WT = np.array([*p_WT, planner.tool_pose(positions).translation()[2]])
    return vehicle, planner, positions, p_WT


@pytest.fixture(scope="module", params=["table1", "debris3d", "inspector4"])
def setup(request):
    return capture_setup(request.param)


def min_distance(planner: GraspPlanner, positions) -> float:
    """The smallest signed distance over the planner's collision candidate pairs."""
    planner.plant.SetPositions(planner.context, positions)
    query = planner.plant.get_geometry_query_input_port().Eval(planner.context)
    pairs = query.ComputeSignedDistancePairwiseClosestPoints(1.0)
    return min(pair.distance for pair in pairs)


def simulate(planner: GraspPlanner, positions, motion: JointMotion) -> np.ndarray:
    """Plant positions at the end of `motion` in the independent free-floating simulation."""
    plant, context = planner.plant, planner.context
    b, a = planner.base_index, planner.arm_index
    nq = plant.num_positions()
    port = plant.get_actuation_input_port()

    def derivatives(t, x):
        plant.SetPositionsAndVelocities(context, x)
        q_ref, v_ref, a_ref = motion.at(t)
        accel = a_ref + ARM_KP * (q_ref - x[a]) + ARM_KD * (v_ref - x[nq + a])
        M, bias = plant.CalcMassMatrix(context), plant.CalcBiasTerm(context)
        base_accel = -np.linalg.solve(M[np.ix_(b, b)], M[np.ix_(b, a)] @ accel + bias[b])
        port.FixValue(context, M[np.ix_(a, b)] @ base_accel + M[np.ix_(a, a)] @ accel + bias[a])
        return plant.EvalTimeDerivatives(context).CopyToVector()

    x = np.concatenate([positions, np.zeros(plant.num_velocities())])
    steps = round(motion.duration / SIM_STEP)
    for k in range(steps):
        t = k * SIM_STEP
        k1 = derivatives(t, x)
        k2 = derivatives(t + SIM_STEP / 2, x + SIM_STEP / 2 * k1)
        k3 = derivatives(t + SIM_STEP / 2, x + SIM_STEP / 2 * k2)
        k4 = derivatives(t + SIM_STEP, x + SIM_STEP * k3)
        x = x + SIM_STEP / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x[:nq]


def test_ik_puts_the_tool_on_the_target_without_collision(setup):
    vehicle, planner, positions, p_WT = setup
    solution = planner.solve(positions, p_WT)
    assert solution.success, solution.status
    assert solution.tool_error < 1e-3
    np.testing.assert_array_equal(solution.base, positions[planner.base_index])
    solved = positions.copy()
    solved[planner.arm_index] = solution.joints
    assert min_distance(planner, solved) >= MIN_DISTANCE - 1e-6
    limit = math.radians(170.0)
    assert np.all(np.abs(solution.joints) <= limit + 1e-9)
    if planner.axis_attainable:  # three planar joints, or the inspector's wrist: aligned
        assert solution.axis_angle < math.radians(1.0)
    else:  # the gripper is rigid with the forearm: the triangle's angle is the attainable minimum
        assert solution.axis_angle < math.radians(50.0)
        assert solution.axis_angle == pytest.approx(SPATIAL_AXIS_LIMIT, abs=math.radians(0.5))


# Which arms can lie along the line of sight (docs/method.md, section 11.2): found from the arms'
# own canonical grasps, not told
AXIS_ATTAINABLE = {
    "planar_spacecraft.sdf": True,
    "spatial_spacecraft.sdf": False,
    "inspector_spacecraft.urdf": True,
}


def test_the_seeds_are_grasps_of_the_canonical_capture_point(setup):
    """Every seed is a grasp of the point d_cap in front of the mount, with the base where the
    capture pose puts it; the shortest reach from the stowed angles comes first."""
    vehicle, planner, positions, _ = setup
    assert planner.axis_attainable == AXIS_ATTAINABLE[vehicle.model.name]
    assert 2 <= len(planner.seeds) <= 3  # each arm's elbow up and elbow down
    base = positions.copy()
    planner.tool_pose(base)  # puts the base where the capture pose does
    X_WB = planner.plant.EvalBodyPoseInWorld(planner.context, planner.body)
    p_WT = X_WB @ np.array([vehicle.mount_offset + vehicle.capture_distance, 0.0, 0.0])
    stowed = np.asarray(vehicle.stowed_joints)
    reach = [float(np.linalg.norm(seed - stowed)) for seed in planner.seeds]
    assert reach == sorted(reach)
    for seed in planner.seeds:
        grasp = base.copy()
        grasp[planner.arm_index] = seed
        tool = planner.tool_pose(grasp).translation()
        dims = vehicle.position_dims
        assert np.linalg.norm((tool - p_WT)[:dims]) < 1e-3


def test_the_stowed_arm_is_collision_free(setup):
    _, planner, positions, _ = setup
    assert min_distance(planner, positions) > 0.002


def test_joint_motion_is_at_rest_at_both_ends_and_hits_the_endpoints():
    start, end = np.array([2.8, -2.8, 2.8]), np.array([0.8, -1.7, 0.9])
    motion = JointMotion(start, end, 5.0)
    for tau, expected in ((0.0, start), (-1.0, start), (5.0, end), (7.0, end)):
        q, v, a = motion.at(tau)
        np.testing.assert_allclose(q, expected, atol=1e-15)
        np.testing.assert_allclose(v, 0.0, atol=1e-15)
        np.testing.assert_allclose(a, 0.0, atol=1e-15)
    q, v, _ = motion.at(2.5)  # symmetric: halfway at half time, the peak rate 15/8 delta / T
    np.testing.assert_allclose(q, (start + end) / 2, atol=1e-15)
    np.testing.assert_allclose(v, 15 / 8 * (end - start) / 5.0, atol=1e-15)


def test_the_predicted_path_keeps_zero_spatial_momentum(setup):
    vehicle, planner, positions, p_WT = setup
    solution = planner.solve(positions, p_WT)
    motion = JointMotion(positions[planner.arm_index], solution.joints, 5.0)
    plant, context = planner.plant, planner.context
    # [h; l] about the world origin; the air bearing takes the planar vehicle's h_x, h_y and l_z
    free = [2, 3, 4] if vehicle.position_dims == 2 else list(range(6))
    path = positions.copy()
    for t in np.linspace(0.0, 5.0, 11):
        q_arm, v_arm, _ = motion.at(t)
        path[planner.arm_index] = q_arm
        v = np.zeros(plant.num_velocities())
        v[planner.arm_index] = v_arm
        v[planner.base_index] = planner.base_rates(path, v_arm)  # q' = v for both base chains
        plant.SetPositions(context, path)
        plant.SetVelocities(context, v)
        momentum = plant.CalcSpatialMomentumInWorldAboutPoint(context, np.zeros(3)).get_coeffs()
        assert np.abs(momentum[free]).max() < 1e-12
        if 0 < t < 5.0:
            assert np.abs(v[planner.base_index]).max() > 1e-5  # the base does react


def test_predict_base_matches_a_free_floating_simulation(setup):
    vehicle, planner, positions, p_WT = setup
    solution = planner.solve(positions, p_WT)
    motion = JointMotion(positions[planner.arm_index], solution.joints, 5.0)
    predicted = planner.predict_base(positions, motion)
    simulated = simulate(planner, positions, motion)
    b, dims = planner.base_index, vehicle.position_dims
    drift = predicted[b] - positions[b]
    assert np.linalg.norm(drift[:dims]) > 1e-3  # millimetres of drift: the check has teeth
    np.testing.assert_allclose(predicted[b][:dims], simulated[b][:dims], rtol=0, atol=1e-6)
    np.testing.assert_allclose(predicted[b][dims:], simulated[b][dims:], rtol=0, atol=1e-6)
    np.testing.assert_allclose(simulated[planner.arm_index], solution.joints, atol=1e-6)


def test_a_held_base_ends_the_reach_where_it_is(setup):
    """arm.base "held": the thrusters keep the base still, so the reach's grasp is the one at the
    base as it is (one solve), and its predicted end has the base unmoved."""
    vehicle, planner, positions, p_WT = setup
    held = GraspPlanner(vehicle, dataclasses.replace(planner.settings, base="held"))
    grasp, motion = held.plan_reach(positions, p_WT, 5.0)
    assert grasp.success and grasp.tool_error < 1e-3, grasp
    np.testing.assert_array_equal(grasp.base, positions[held.base_index])
    end = held.reach_end(positions, motion)
    np.testing.assert_array_equal(end[held.base_index], positions[held.base_index])
    np.testing.assert_array_equal(end[held.arm_index], grasp.joints)
    floating = planner.reach_end(positions, motion)  # the reaction moves a floating base
    assert np.abs(floating[planner.base_index] - positions[planner.base_index]).max() > 1e-4


def test_plan_reach_lands_the_tool_on_the_target_despite_the_reaction(setup):
    vehicle, planner, positions, p_WT = setup
    grasp, motion = planner.plan_reach(positions, p_WT, 5.0)
    assert grasp.success, grasp.status
    assert grasp.tool_error < 1e-3
    np.testing.assert_array_equal(motion.start, positions[planner.arm_index])
    np.testing.assert_array_equal(motion.end, grasp.joints)
    # The independent simulation of the planned reach ends with the tool on the target too, while
    # the first solve alone (base assumed fixed) would miss it by the drift.
    final = simulate(planner, positions, motion)
    X_WT = planner.tool_pose(final)
    dims = vehicle.position_dims
    assert np.linalg.norm((p_WT - X_WT.translation())[:dims]) < 1e-3
    naive = planner.solve(positions, p_WT)
    naive_final = planner.predict_base(positions, JointMotion(motion.start, naive.joints, 5.0))
    assert planner.errors(naive_final, p_WT)[0] > 2e-3
