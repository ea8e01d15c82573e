"""Trajectory panels of a spatial planning run: three orthographic views of the workspace.

Each view (x-y from above, x-z and y-z from the sides) shows the workspace box, the obstacles'
spheres and keep-out spheres (their outlines: circles of the same radii about the projected
centres), the tasks and the start, and each method's fine paths (the transcription's cubic Hermite
between knots) with the line of sight v_c = R_WB e_x at each arrival.
"""

from __future__ import annotations

import numpy as np

from mission.scenario.types import Scenario
from mission.vehicles.rigid_body import rotation

VIEWS = ((0, 1), (0, 2), (1, 2))  # (horizontal, vertical) coordinate of each view
AXIS_NAMES = ("x", "y", "z")
SIGHT_ARROW = 0.3  # length of the arrival line-of-sight arrows [m]


def draw_scene_view(ax, scenario: Scenario, view: tuple[int, int]) -> None:
    """The workspace, the obstacles with their keep-out circles, the tasks and the start, seen
    along the coordinate that `view` leaves out."""
    import matplotlib.patches as patches

    i, j = view
    extents = (scenario.workspace.x, scenario.workspace.y, scenario.workspace.z)
    (a_lo, a_hi), (b_lo, b_hi) = extents[i], extents[j]
    ax.add_patch(patches.Rectangle((a_lo, b_lo), a_hi - a_lo, b_hi - b_lo, fill=False, lw=1.2))
    for k, obstacle in enumerate(scenario.obstacles):
        center = (obstacle.center[i], obstacle.center[j])
        ax.add_patch(patches.Circle(center, obstacle.radius, color="tab:red", alpha=0.5))
        keep_out = scenario.keep_out_radius(obstacle)
        ax.add_patch(patches.Circle(center, keep_out, color="tab:red", fill=False, ls="--", lw=0.8))
        ax.annotate(f"O{k}", center, ha="center", va="center", fontsize=7, color="white")
    for task in scenario.tasks:
        point = (task.position[i], task.position[j])
        ax.plot(*point, marker="*", color="tab:green", ms=8)
        ax.annotate(str(task.id), point, xytext=(4, 4), textcoords="offset points", fontsize=7)
    start = scenario.start.position
    ax.plot(start[i], start[j], marker="s", color="black", ms=5)
    ax.set_aspect("equal")
    ax.set_xlim(a_lo - 0.1, a_hi + 0.1)
    ax.set_ylim(b_lo - 0.1, b_hi + 0.1)
    ax.set_xlabel(f"{AXIS_NAMES[i]} [m]")
    ax.set_ylabel(f"{AXIS_NAMES[j]} [m]")


def draw_plan_view(ax, plan, colour: str, view: tuple[int, int], path_of) -> None:
    """The plan's fine paths in `view`; `path_of(leg)` gives a leg's (M, 3) sampled positions."""
    i, j = view
    for leg in plan.legs:
        path = path_of(leg)
        ax.plot(path[:, i], path[:, j], color=colour, lw=1.2, ls="-" if leg.success else ":")
        q = np.asarray(leg.q[-1], float)
        sight = rotation(q[3:6]) @ np.array([1.0, 0.0, 0.0])
        ax.arrow(
            q[i],
            q[j],
            SIGHT_ARROW * sight[i],
            SIGHT_ARROW * sight[j],
            width=0.02,
            color=colour,
            length_includes_head=True,
        )


def trajectory_panels(fig, grid, scenario: Scenario, plans: dict, colours: dict, path_of) -> None:
    """One column per method, one row per view, in rows 0-2 of the GridSpec `grid`."""
    for column, (name, plan) in enumerate(plans.items()):
        for row, view in enumerate(VIEWS):
            ax = fig.add_subplot(grid[row, column])
            draw_scene_view(ax, scenario, view)
            draw_plan_view(ax, plan, colours.get(name, "tab:purple"), view, path_of)
            if row == 0:
                sequence = " ".join(map(str, plan.sequence))
                ax.set_title(f"{name}: {sequence}\nfine reward {plan.fine_reward:.2f}", fontsize=9)
