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
