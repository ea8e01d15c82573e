"""The capture geometry's batched methods (headings_towards, attitude_changes, capture_poses, which
the learned leg model featurises its tables with) give, row by row, exactly the one-leg methods'
values, for every built-in vehicle, whole turns and the tilt bound included."""

from __future__ import annotations

import numpy as np
import pytest

from mission.scenario.loading import load_scenario
from mission.vehicles.registry import make_vehicle


@pytest.mark.parametrize("name", ["table1", "debris3d", "inspector4"])
def test_batched_capture_geometry_is_the_one_leg_geometry_row_by_row(name):
    vehicle = make_vehicle(load_scenario(name))
    rng = np.random.default_rng(3)
    count, d = 500, vehicle.position_dims
    q_from = np.zeros((count, vehicle.num_positions))
    q_from[:, :d] = rng.uniform(-3.0, 3.0, (count, d))
    attitude = np.array(vehicle.attitude_indices, dtype=int)
    q_from[:, attitude] = rng.uniform(-7.0, 7.0, (count, attitude.size))  # whole turns too
    targets = rng.uniform(-3.0, 3.0, (count, d))
    targets[:50, : d - 1] = q_from[:50, : d - 1]  # straight above or below: the tilt bound
    headings = vehicle.headings_towards(q_from[:, :d], targets)
    changes = vehicle.attitude_changes(q_from, headings)
    poses = vehicle.capture_poses(targets, headings)
    assert headings.shape[0] == changes.shape[0] == poses.shape[0] == count
    for i in range(count):
        heading = vehicle.heading_towards(q_from[i, :d], targets[i])
        np.testing.assert_array_equal(headings[i], np.atleast_1d(heading))
        np.testing.assert_array_equal(changes[i], vehicle.attitude_change(q_from[i], heading))
        np.testing.assert_array_equal(poses[i], vehicle.capture_pose(targets[i], heading))


def _rotation(vehicle, q):
    """R_WB of a configuration, written here from the coordinates' definitions (docs/method.md 2
    and 10.1): the planar heading about z, the spatial Rz(yaw) Ry(pitch) Rx(roll)."""
    from mission.vehicles.rigid_body import rotation

    if vehicle.position_dims == 2:
        c, s = np.cos(q[2]), np.sin(q[2])
        return np.array([[c, -s], [s, c]])
    return rotation(np.asarray(q[3:6]))


@pytest.mark.parametrize("name", ["table1", "debris3d"])
def test_point_speed_is_the_rate_of_the_body_fixed_point(name):
    """The capture's speed (`Vehicle.point_speed`) is how fast the body's point at the target
    moves: the central difference of p_WB + R_WB r_B along the state's own velocities, for
    turning and translating states."""
    vehicle = make_vehicle(load_scenario(name))
    rng = np.random.default_rng(11)
    n, d = vehicle.num_positions, vehicle.position_dims
    for _ in range(50):
        state = rng.uniform(-0.5, 0.5, 2 * n)
        point = rng.uniform(-1.0, 1.0, d)
        q, v = state[:n], state[n:]
        r_B = _rotation(vehicle, q).T @ (point - q[:d])  # fixed in the body
        h = 1e-6

        def world(t, r_B=r_B, q=q, v=v):
            moved = q + t * v
            return moved[:d] + _rotation(vehicle, moved) @ r_B

        expected = np.linalg.norm((world(h) - world(-h)) / (2 * h))
        assert vehicle.point_speed(state, point) == pytest.approx(expected, rel=1e-6, abs=1e-9)
    turning = np.zeros(2 * n)
    turning[n + vehicle.attitude_indices[-1]] = 0.04  # a pure turn about z, 0.04 rad/s
    at_half_metre = np.zeros(d)
    at_half_metre[0] = 0.5
    assert vehicle.point_speed(turning, at_half_metre) == pytest.approx(0.02)  # 0.04 x 0.5 m
    assert vehicle.body_rate(turning) == pytest.approx(0.04)


def test_body_rate_is_the_norm_of_the_angular_velocity():
    """The spatial body rate from Euler-angle rates: ||E(phi) phi'||, the same norm in the
    world frame (R is a rotation), and the rate of the rotation R_WB itself."""
    vehicle = make_vehicle(load_scenario("debris3d"))
    rng = np.random.default_rng(5)
    for _ in range(50):
        state = rng.uniform(-0.8, 0.8, 12)
        h = 1e-6
        R = [_rotation(vehicle, state[:6] + t * state[6:]) for t in (-h, h)]
        R_dot = (R[1] - R[0]) / (2 * h)
        omega_hat = R_dot @ _rotation(vehicle, state[:6]).T  # [omega_W]x
        omega = np.array([omega_hat[2, 1], omega_hat[0, 2], omega_hat[1, 0]])
        assert vehicle.body_rate(state) == pytest.approx(np.linalg.norm(omega), rel=1e-6)
