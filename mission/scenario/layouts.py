"""Seeded random layouts: tasks, obstacles and a start that make a valid, reachable scenario.

    scenario, text = random_layout(tasks=10, obstacles=3, seed=0)   # text: the scenario's YAML

Rules (on top of the validation every scenario file gets, which the layout is run through):
    - obstacles: radius uniform in OBSTACLE_RADIUS [m]; each keep-out circle stays a body
      diameter away from the table's edges (less the body radius) and from every other keep-out,
      so the free space is connected and every point of it can be reached;
    - start and tasks: inside the table less the body radius, outside every keep-out, at least
      MIN_SPACING apart;
    - every task has room for a capture pose: some approach heading puts the body's centre (at
      mount offset + capture distance from the task) inside the table and outside every keep-out.

The dimension comes from the scenario's workspace (x, y for the planar vehicle); only the planar
vehicle's transfers exist today, so `vehicle="spatial"` is rejected by the scenario validation.
Coordinates are rounded to the millimetre before the checks, so the written file is what was
checked.
"""

from __future__ import annotations

import math

import numpy as np

from mission.errors import ScenarioError
from mission.scenario.loading import parse_scenario
from mission.scenario.types import Capture, Scenario, Spacecraft, Workspace
from mission.scenario.validation import VEHICLES

OBSTACLE_RADIUS = (0.10, 0.20)  # [m]
MIN_SPACING = 0.30  # between tasks and the start [m]
HEADINGS = 72  # approach headings tried for a capture pose (planar)
TRIES = 2000  # samples per object before the layout is declared impossible
DECIMALS = 3  # [m] millimetres


class LayoutError(ValueError):
    """No valid layout could be drawn (too many objects for the table); one line."""


def random_layout(
    *, tasks: int, obstacles: int, seed: int, vehicle: str = "planar"
) -> tuple[Scenario, str]:
    """Draws a valid layout and returns it as a validated Scenario and its YAML text.

    Raises:
        LayoutError: a count is out of range, or the objects do not fit on the table.
        ScenarioError: the layout fails the scenario validation (e.g. an unavailable vehicle).
    """
    if vehicle not in VEHICLES:
        raise LayoutError(f"--vehicle: unknown {vehicle!r} (expected one of {', '.join(VEHICLES)})")
    if vehicle != "planar":
        raise LayoutError(
            f"--vehicle {vehicle}: random layouts are not available yet (planar only)"
        )
    if tasks < 1:
        raise LayoutError(f"--tasks: must be >= 1, got {tasks}")
    if obstacles < 0:
        raise LayoutError(f"--obstacles: must be >= 0, got {obstacles}")
    rng = np.random.default_rng(seed)
    box = _free_box(Workspace(), Spacecraft())
    placed = _place_obstacles(rng, box, obstacles)
    keep_outs = [(c, r + Spacecraft().body_radius + Spacecraft().margin) for c, r in placed]
    points = _place_points(rng, box, keep_outs, tasks + 1)
    name = f"random-m{tasks}-o{obstacles}-s{seed}"
    text = _yaml(name, vehicle, points[0], points[1:], placed, (tasks, obstacles, seed))
    return parse_scenario(text, source=f"{name}.yaml"), text


def _free_box(workspace: Workspace, spacecraft: Spacecraft) -> np.ndarray:
    """(dims, 2) bounds of the body centre: the table less the body radius."""
    r = spacecraft.body_radius
    extents = [
        getattr(workspace, axis)
        for axis in ("x", "y", "z")
        if getattr(workspace, axis, None) is not None
    ]
    return np.array([[lo + r, hi - r] for lo, hi in extents])


def _uniform(rng, box) -> np.ndarray:
    return np.round(rng.uniform(box[:, 0], box[:, 1]), DECIMALS)


def _place_obstacles(rng, box, count: int) -> list[tuple[np.ndarray, float]]:
    spacecraft = Spacecraft()
    gap = 2 * spacecraft.body_radius  # a body diameter between keep-outs and from the edges
    extra = spacecraft.body_radius + spacecraft.margin
    placed: list[tuple[np.ndarray, float]] = []
    for index in range(count):
        for _ in range(TRIES):
            radius = round(float(rng.uniform(*OBSTACLE_RADIUS)), DECIMALS)
            keep_out = radius + extra
            inner = box + np.array([keep_out + gap, -(keep_out + gap)])
            if np.any(inner[:, 0] >= inner[:, 1]):
                raise LayoutError(f"--obstacles: obstacle {index} does not fit on the table")
            center = _uniform(rng, inner)
            if all(math.dist(center, c) >= keep_out + r + extra + gap for c, r in placed):
                placed.append((center, radius))
                break
        else:
            raise LayoutError(f"--obstacles {count}: no room for obstacle {index}; use fewer")
    return placed


def _place_points(rng, box, keep_outs, count: int) -> list[np.ndarray]:
    """The start, then the tasks: free points with room for a capture pose."""
    points: list[np.ndarray] = []
    for index in range(count):
        for _ in range(TRIES):
            p = _uniform(rng, box)
            if not _free(p, box, keep_outs):
                continue
            if any(math.dist(p, q) < MIN_SPACING for q in points):
                continue
            if index > 0 and not _has_capture_pose(p, box, keep_outs):
                continue
            points.append(p)
            break
        else:
            what = "the start" if index == 0 else f"task {index}"
            raise LayoutError(
                f"--tasks {count - 1}: no room for {what}; use fewer tasks or obstacles"
            )
    return points


def _free(p, box, keep_outs) -> bool:
    inside = bool(np.all((box[:, 0] <= p) & (p <= box[:, 1])))
    return inside and all(math.dist(p, c) >= r for c, r in keep_outs)


def _has_capture_pose(p, box, keep_outs) -> bool:
    reach = Spacecraft().mount_offset + Capture().distance
    for angle in np.linspace(0.0, 2 * math.pi, HEADINGS, endpoint=False):
        body = p - reach * np.array([math.cos(angle), math.sin(angle)])  # approaching along angle
        if _free(body, box, keep_outs):
            return True
    return False


def _yaml(name, vehicle, start, tasks, obstacles, recipe) -> str:
    def point(p) -> str:
        return "[" + ", ".join(f"{float(x):.3f}" for x in p) + "]"

    count, holes, seed = recipe
    lines = [
        f"# Random layout: mission scenario random --tasks {count} --obstacles {holes} "
        f"--seed {seed} --vehicle {vehicle}",
        "# Every parameter not listed takes its default from mission/scenario/types.py.",
        f"name: {name}",
        f"vehicle: {vehicle}",
        f"start: {{position: {point(start)}, attitude: 0.0}}   # [m], [rad]; at rest",
        "tasks:                     # task points [m]",
        *[f"  - {{id: {i}, position: {point(p)}}}" for i, p in enumerate(tasks, start=1)],
    ]
    if obstacles:
        lines.append("obstacles:                 # centre [m], radius [m]")
        lines += [f"  - {{center: {point(c)}, radius: {r:.3f}}}" for c, r in obstacles]
    return "\n".join(lines) + "\n"


__all__ = ["LayoutError", "ScenarioError", "random_layout"]
