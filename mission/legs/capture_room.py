"""Room for a capture pose at a task, checked before any leg to it is solved.

A leg ends at rest in a capture pose: the target d_cap (`capture.distance`) from the mount, which
sits `spacecraft.mount_offset` along the body axis, the line of sight within `phi_max`
(`capture.cone_half_angle_deg`) of that axis; the body's centre inside the workspace (less its
radius) and outside every keep-out, its attitude within the bounds. So the centre lies about
r = mount_offset + d_cap from the target, in a direction the vehicle can look along
(`Vehicle.capture_directions`: any heading in the plane; in space any yaw, the elevation within
the tilt bound plus phi_max, the most the line of sight can add). A task with no such place
around it can never be captured: every leg to it would end in IPOPT's `Local_infeasibility`
after all its attempts (seconds each). The random layouts never draw one
(`mission.scenario.layouts`); for a hand-written file the planner, or `mission leg`, says so in
one line naming the task, before any solve.

The check is a necessary condition, never stricter than the leg problem: the directions are a
grid (`Vehicle.capture_directions` gives its step), and a place counts as free when it is free
to within half a grid step of arc at r, plus the few tenths of a millimetre by which a line of
sight phi_max off the axis brings the centre closer than r. Room narrower than that (a few
millimetres) is let through, and its legs fail as before.
"""

from __future__ import annotations

import math

import numpy as np

from mission.errors import ScenarioError


def check_capture_room(scenario, vehicle, task_ids=None) -> None:
    """ScenarioError naming the first task of `task_ids` (every task when None) with no place
    for the body at capture: inside the vehicle's position bounds and outside every keep-out."""
    circles = [
        (np.asarray(o.center, float), scenario.keep_out_radius(o)) for o in scenario.obstacles
    ]
    mount, distance, reach = vehicle.mount_offset, vehicle.capture_distance, vehicle.capture_reach
    phi = math.radians(scenario.capture.cone_half_angle_deg)
    directions, step = vehicle.capture_directions(phi)
    # how far inside a bound or a keep-out a place may seem and still be free (the docstring)
    off_axis = reach - math.sqrt(mount**2 + distance**2 + 2 * mount * distance * math.cos(phi))
    slack = reach * step / 2 + off_axis
    dims = directions.shape[1]
    lower, upper = (bound[:dims] for bound in vehicle.state_bounds())
    wanted = scenario.task_ids if task_ids is None else list(task_ids)
    for i, task in enumerate(scenario.tasks):
        if task.id not in wanted:
            continue
        centres = np.asarray(task.position, float) - reach * directions
        free = np.all((centres >= lower - slack) & (centres <= upper + slack), axis=1)
        for centre, radius in circles:
            free &= np.linalg.norm(centres - centre, axis=1) >= radius - slack
        if not free.any():
            raise ScenarioError(
                f"tasks[{i}].position {list(task.position)} (task {task.id}) has no room for a "
                f"capture pose: {reach:.3f} m short of it (spacecraft.mount_offset + "
                f"capture.distance), in every direction the {scenario.vehicle} vehicle can "
                "capture along, the body would be inside a keep-out or outside the workspace; "
                "move the task or the obstacles"
            )
