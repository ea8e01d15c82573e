"""Room for a capture pose at every task, checked before any leg is solved.

A leg ends at rest at a capture pose: the manipulator's mount `spacecraft.mount_offset` +
`capture.distance` short of the task along the line of sight, the body inside the workspace
(less its radius), its attitude within the bounds and its centre outside every keep-out. A task
with no such pose anywhere around it can never be captured: every leg to it would end in
IPOPT's `Local_infeasibility` after all its attempts. The random layouts never draw one
(`mission.scenario.layouts`); a hand-written file is told so when its legs are set up, in one
line naming the task, instead. The poses tried are the vehicle's `capture_heading_grid()`
(planar: a heading every degree; spatial: every 2 degrees of yaw at every degree of pitch over
the tilt bound), so only room narrower than the grid's step (a few millimetres at the reach)
could be missed.
"""

from __future__ import annotations

import numpy as np

from mission.errors import ScenarioError

BOUND_TOLERANCE = 1e-9  # [m, rad] a pose on a bound is within it


def check_capture_room(scenario, vehicle, circles) -> None:
    """ScenarioError naming the first task of `scenario` without a capture pose the `vehicle`
    can stop at: inside its state bounds and outside every keep-out circle (centre, radius)."""
    headings = vehicle.capture_heading_grid()
    lower, upper = (bound[: vehicle.num_positions] for bound in vehicle.state_bounds())
    for i, task in enumerate(scenario.tasks):
        target = np.asarray(task.position, float)
        poses = vehicle.capture_poses(np.tile(target, (len(headings), 1)), headings)
        free = np.all(
            (poses >= lower - BOUND_TOLERANCE) & (poses <= upper + BOUND_TOLERANCE), axis=1
        )
        centres = poses[:, : len(target)]
        for centre, radius in circles:
            free &= np.linalg.norm(centres - centre, axis=1) >= radius
        if not free.any():
            reach = vehicle.mount_offset + vehicle.capture_distance
            raise ScenarioError(
                f"scenario {scenario.name!r}: tasks[{i}].position {list(task.position)} (task "
                f"{task.id}) has no room for a capture pose: {reach:.3f} m short of it "
                "(spacecraft.mount_offset + capture.distance), in every direction the body "
                "would be inside a keep-out, outside the workspace or beyond the attitude "
                "bounds; move the task or the obstacles"
            )
