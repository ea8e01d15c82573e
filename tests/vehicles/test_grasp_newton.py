"""The grasp IK's Levenberg-Marquardt path (mission/vehicles/grasp_newton.py) against IPOPT.

For each built-in vehicle, 12 targets scattered 2 cm about the capture point of task 1 (where the
legs leave the base), each solved from the canonical seeds both ways. Tolerances and why:
- the same joints within 1e-6 rad where IPOPT succeeds from the same seed (it fails on one
  inspector4 target that Levenberg-Marquardt grasps): both minimise the same cost to its one minimum near the seed;
  measured differences are 5e-9 rad (table1), 3e-11 (debris3d), 2e-7 (inspector4), IPOPT's own
  stopping tolerance, so a wrong Jacobian (a sign, the axis term) fails;
- the cost no higher than IPOPT's + 1e-12;
- a grasp the IK program would reject is never returned: with a minimum distance no pose can meet,
  or a target out of reach, the fast path defers (None) and `GraspPlanner.solve` falls back to IPOPT.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mission.vehicles.grasp import AXIS_TOL, POSITION_WEIGHT
from mission.vehicles.grasp_newton import NewtonGrasp
from tests.vehicles.test_grasp import capture_setup


@pytest.fixture(scope="module", params=["table1", "debris3d", "inspector4"])
def setup(request):
    return capture_setup(request.param)


def targets_about(vehicle, p_WT, count: int = 12) -> list[np.ndarray]:
    rng = np.random.default_rng(3)
    dims = vehicle.position_dims
    return [p_WT + np.r_[rng.normal(0.0, 0.02, dims), np.zeros(3 - dims)] for _ in range(count)]


def grasp_cost(solution) -> float:
    return POSITION_WEIGHT * solution.tool_error**2 + (1.0 - math.cos(solution.axis_angle))


def test_levenberg_marquardt_finds_ipopts_grasps(setup):
    vehicle, planner, positions, p_WT = setup
    compared = 0
    for target in targets_about(vehicle, p_WT):
        fast = planner.solve(positions, target)  # from the first seed
        assert fast.status == "Levenberg-Marquardt" and fast.success
        assert fast.tool_error <= planner.settings.ik_position_tol
        u = planner.line_of_sight(positions, target)
        slow = planner.solve_from(positions, target, u, planner.seeds[0])
        if not slow.success:  # IPOPT failed from this seed (inspector4, once): nothing to match
            continue
        compared += 1
        assert np.abs(fast.joints - slow.joints).max() < 1e-6
        assert grasp_cost(fast) <= grasp_cost(slow) + 1e-12
    assert compared >= 10


def test_the_fast_path_defers_where_a_constraint_binds(setup):
    vehicle, planner, positions, p_WT = setup
    u = planner.line_of_sight(positions, p_WT)
    axis = AXIS_TOL if planner.axis_attainable else None
    seed = planner.seeds[0]
    assert planner.newton.solve(positions, p_WT, u, seed) is not None
    # every pose collides at a 10 m minimum distance (when the model has collision geometry)
    crowded = NewtonGrasp(planner, POSITION_WEIGHT, 10.0, planner.box, axis)
    if planner.plant.num_collision_geometries() > 1:
        assert crowded.solve(positions, p_WT, u, seed) is None
    # a target 5 m away: the arm stretches to a joint limit or misses the box
    far = p_WT + 5.0 * u
    assert planner.newton.solve(positions, far, u, seed) is None
    assert not planner.solve(positions, far).success
