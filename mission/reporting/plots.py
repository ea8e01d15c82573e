"""Figures of a planning run: the table with each method's fine trajectories (the paper's Fig. 5)
and bars of fine reward, trajectory solves and planning time (Fig. 6).

The trajectory panels are the vehicle's (`TRAJECTORY_PANELS`, by `scenario.vehicle`): one top view
per method for the planar table, three orthographic views per method for the spatial vehicle
(mission/reporting/plots_spatial.py)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mission.legs.residuals import hermite_positions
from mission.planning.planner import MissionPlan
from mission.reporting.files import save_figure_atomic
from mission.reporting.plots_spatial import trajectory_panels
from mission.reporting.report import check_plans_of
from mission.scenario.types import Scenario
from mission.wording import counted

METHOD_COLOURS = {"nontensor": "tab:gray", "tensor": "tab:blue", "evolution": "tab:orange"}


def draw_scene(ax, scenario: Scenario) -> None:
    """The table, the obstacles with their keep-out circles, the tasks and the start."""
    import matplotlib.patches as patches

    (x_lo, x_hi), (y_lo, y_hi) = scenario.workspace.x, scenario.workspace.y
    ax.add_patch(patches.Rectangle((x_lo, y_lo), x_hi - x_lo, y_hi - y_lo, fill=False, lw=1.5))
    for i, obstacle in enumerate(scenario.obstacles):
        ax.add_patch(patches.Circle(obstacle.center, obstacle.radius, color="tab:red", alpha=0.6))
        ax.add_patch(
            patches.Circle(
                obstacle.center,
                scenario.keep_out_radius(obstacle),
                color="tab:red",
                fill=False,
                ls="--",
                lw=0.8,
            )
        )
        ax.annotate(f"O{i}", obstacle.center, ha="center", va="center", fontsize=7, color="white")
    for task in scenario.tasks:
        ax.plot(*task.position, marker="*", color="tab:green", ms=9)
        ax.annotate(
            str(task.id), task.position, xytext=(4, 4), textcoords="offset points", fontsize=8
        )
    ax.plot(*scenario.start.position, marker="s", color="black", ms=6)
    ax.annotate(
        "start", scenario.start.position, xytext=(4, -10), textcoords="offset points", fontsize=8
    )
    ax.set_aspect("equal")
    ax.set_xlim(x_lo - 0.1, x_hi + 0.1)
    ax.set_ylim(y_lo - 0.1, y_hi + 0.1)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def draw_plan(ax, plan: MissionPlan, colour: str, samples_per_interval: int = 8) -> None:
    """Fine trajectories (cubic Hermite between knots) with an arrow for the attitude at arrival."""
    for leg in plan.legs:
        path = hermite_path(leg.t, leg.q[:, :2], leg.v[:, :2], samples_per_interval)
        ax.plot(path[:, 0], path[:, 1], color=colour, lw=1.4, ls="-" if leg.success else ":")
        x, y, theta = leg.q[-1]
        ax.arrow(x, y, 0.1 * math.cos(theta), 0.1 * math.sin(theta), width=0.008, color=colour)


def hermite_path(t, p, v, samples: int) -> np.ndarray:
    """Positions on the cubic Hermite through the samples (t, p, v), `samples` per interval: the
    leg's path between its samples (mission.legs.residuals.hermite_positions; a refined leg's
    steps are unequal)."""
    p = np.asarray(p)
    dims = p.shape[1]
    tau = np.linspace(0.0, 1.0, samples, endpoint=False)
    inner = hermite_positions(p, np.asarray(v), np.diff(np.asarray(t, float)), tau, dims=dims)
    return np.vstack([inner.reshape(-1, dims), p[-1:, :dims]])


def planar_panels(fig, grid, scenario: Scenario, plans: dict[str, MissionPlan]) -> None:
    """One top view of the table per method, in row 0 of `grid`."""
    for i, (name, plan) in enumerate(plans.items()):
        ax = fig.add_subplot(grid[0, i])
        draw_scene(ax, scenario)
        draw_plan(ax, plan, METHOD_COLOURS.get(name, "tab:purple"))
        ax.set_title(
            f"{name}: {' '.join(map(str, plan.sequence))}\nfine reward {plan.fine_reward:.2f}",
            fontsize=9,
        )


def spatial_panels(fig, grid, scenario: Scenario, plans: dict[str, MissionPlan]) -> None:
    """Three orthographic views (x-y, x-z, y-z) per method, in rows 0-2 of `grid`."""

    def path_of(leg, samples_per_interval: int = 8):
        return hermite_path(leg.t, leg.q[:, :3], leg.v[:, :3], samples_per_interval)

    trajectory_panels(fig, grid, scenario, plans, METHOD_COLOURS, path_of)


# vehicle -> (draw the trajectory panels, their rows' height ratios, figure height [in])
TRAJECTORY_PANELS = {
    "planar": (planar_panels, [1.6], 7.5),
    "spatial": (spatial_panels, [1.6, 1.0, 1.0], 14.0),
}


def plot_planning(scenario: Scenario, plans: dict[str, MissionPlan], path) -> Path:
    """Writes the figure to `path` (atomically) and returns the path; ValueError for a plan of
    another scenario."""
    from matplotlib.figure import Figure

    check_plans_of(scenario, plans)  # not pyplot: a notebook's backend stays its own

    names = list(plans)
    draw_panels, ratios, height = TRAJECTORY_PANELS[scenario.vehicle]
    # the methods' trajectory panels share the width above, the three bar charts below
    fig = Figure(figsize=(5.2 * max(len(names), 3), height), constrained_layout=True)
    outer = fig.add_gridspec(2, 1, height_ratios=[sum(ratios), 1])
    draw_panels(
        fig, outer[0].subgridspec(len(ratios), len(names), height_ratios=ratios), scenario, plans
    )
    grid = outer[1].subgridspec(1, 3)
    bars = (
        ("fine reward", lambda p: p.fine_reward),
        ("trajectory solves", lambda p: p.solves),
        ("planning time [s]", lambda p: p.wall_s),
    )
    for i, (label, value) in enumerate(bars):
        ax = fig.add_subplot(grid[0, i])
        values = [value(plans[n]) for n in names]
        ax.bar(names, values, color=[METHOD_COLOURS.get(n, "tab:purple") for n in names])
        for x, v in enumerate(values):
            ax.annotate(f"{v:.3g}", (x, v), ha="center", va="bottom", fontsize=8)
        ax.set_title(label, fontsize=9)
    fig.suptitle(
        f"scenario {scenario.name}: planning methods compared (order K = "
        f"{max(p.order for p in plans.values())})"
    )
    return save_figure_atomic(fig, path)


def plot_convergence(plan: MissionPlan, path, tensor: MissionPlan | None = None) -> Path:
    """The evolution's convergence: predicted and fine reward, and solves, against iteration.

    Args:
        plan: the evolution's plan, with its history.
        path: the figure's file (written atomically).
        tensor: the exhaustive tensor's plan, drawn as a reference line when it ran.
    """
    from matplotlib.figure import Figure  # not pyplot: a notebook's backend stays its own

    if not getattr(plan, "history", None):
        raise ValueError(
            "plan: no history to draw (only the evolution's plan has one; a plan read back "
            "with load_plan keeps none)"
        )
    fig = Figure(figsize=(7.5, 6.5), constrained_layout=True)
    top, bottom = fig.subplots(2, 1, sharex=True)
    _draw_convergence_rewards(top, plan, tensor)
    _draw_convergence_solves(bottom, plan.history)
    return save_figure_atomic(fig, path)


def _draw_convergence_rewards(top, plan: MissionPlan, tensor: MissionPlan | None) -> None:
    """Predicted and fine reward per iteration, and the reference lines."""
    history = plan.history
    iterations = [r.iteration for r in history]
    bound = [(r.iteration, r.optimistic_reward) for r in history if r.optimistic_reward]
    top.plot(
        iterations,
        [r.predicted_reward for r in history],
        "o-",
        color="tab:orange",
        # the guided loop's: the optimistic plan's predicted (mean) reward; the paper's loop's:
        # its GA's objective
        label="predicted (mean, optimistic plan)" if bound else "predicted (GA objective)",
    )
    if bound:  # the guided evolution: the optimistic bound it stops on
        top.plot(*zip(*bound), "v--", color="tab:purple", label="optimistic bound (stop test)")
    fine = [(r.iteration, r.fine_reward) for r in history if r.fine_reward is not None]
    if fine:
        top.plot(
            *zip(*fine), "s", color="tab:green", ms=8, label="fine (plan fine-planned to its end)"
        )
    top.axhline(
        plan.fine_reward,
        color="tab:green",
        ls=":",
        lw=1,
        label=f"evolution's plan: {plan.fine_reward:.2f}",
    )
    if tensor is not None:
        top.axhline(
            tensor.fine_reward,
            color="tab:blue",
            ls="--",
            label=f"exhaustive tensor: {tensor.fine_reward:.2f} ({counted(tensor.solves, 'solve')})",
        )
    top.set_ylabel("mission reward")
    top.legend(fontsize=8)
    top.grid(alpha=0.3)
    top.set_title(
        f"tensor evolution, K = {plan.order}: {' '.join(map(str, plan.sequence))}", fontsize=10
    )


def _draw_convergence_solves(bottom, history) -> None:
    """The solves of each iteration (fine planning, requests) and the cumulative count."""
    from matplotlib.ticker import MaxNLocator

    iterations = [r.iteration for r in history]
    width = 0.4
    bottom.bar(
        [i - width / 2 for i in iterations],
        [r.fine_solves for r in history],
        width,
        color="tab:green",
        label="fine-planning solves",
    )
    bottom.bar(
        [i + width / 2 for i in iterations],
        [r.request_solves for r in history],
        width,
        color="tab:purple",
        label="requested-entry solves",
    )
    twin = bottom.twinx()
    twin.plot(iterations, [r.cumulative_solves for r in history], "k.-", label="cumulative solves")
    twin.set_ylabel("cumulative solves")
    bottom.set_ylabel("solves in the iteration")
    for axis in (bottom, twin):  # counts: no tick at 1.5 solves
        axis.yaxis.set_major_locator(MaxNLocator(integer=True))
    bottom.set_xlabel("iteration")
    bottom.set_xticks(iterations)
    handles = bottom.get_legend_handles_labels()
    extra = twin.get_legend_handles_labels()
    bottom.legend(
        handles[0] + extra[0],
        handles[1] + extra[1],
        fontsize=8,
        ncol=3,
        loc="lower center",
        bbox_to_anchor=(0.5, 1.0),
        frameon=False,
    )
