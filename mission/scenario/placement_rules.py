"""The scenario's placement rules (part of `mission.scenario.validation.validate`): obstacles, start
and tasks of the vehicle's dimension, the start attitude within its bounds, every point inside the
workspace and outside every keep-out, task ids, and tasks apart (`ScenarioError` naming the field
and the value, e.g. `tasks[3].position: [0.4, 0.6] is inside obstacle 0 keep-out (...)`).
"""

from __future__ import annotations

import itertools
import math

from mission.scenario.planner_rules import fail as _fail
from mission.scenario.planner_rules import positive as _positive
from mission.scenario.vehicle_forms import FORMS

MAX_TASK_ID = 2**53  # the largest id a float64 signal carries exactly


def validate_placement(s) -> None:
    """The obstacles, the start and the tasks: their sizes, attitude, places and spacing."""
    form = FORMS[s.vehicle]
    dims, names = form.dims, form.position_text
    for i, obstacle in enumerate(s.obstacles):
        if len(obstacle.center) != dims:
            _fail(
                f"obstacles[{i}].center",
                f"must be {names} for the {s.vehicle} vehicle, got {obstacle.center}",
            )
        _positive(obstacle.radius, f"obstacles[{i}].radius")
    if len(s.start.position) != dims:
        _fail(
            "start.position", f"must be {names} for the {s.vehicle} vehicle, got {s.start.position}"
        )
    _validate_attitude(s)
    _check_free_point(s, s.start.position, "start.position")
    if not s.tasks:
        _fail("tasks", "at least one task is required")
    seen: set[int] = set()
    for i, task in enumerate(s.tasks):
        if task.id < 1:
            _fail(f"tasks[{i}].id", f"must be >= 1 (0 is the start), got {task.id}")
        if task.id > MAX_TASK_ID:  # the closed loop's signals carry ids as float64
            _fail(f"tasks[{i}].id", f"must be at most 2**53 = {MAX_TASK_ID}, got {task.id}")
        if task.id in seen:
            _fail(f"tasks[{i}].id", f"duplicate task id {task.id}")
        seen.add(task.id)
        if len(task.position) != dims:
            _fail(
                f"tasks[{i}].position",
                f"must be {names} for the {s.vehicle} vehicle, got {task.position}",
            )
        _check_free_point(s, task.position, f"tasks[{i}].position")
    _check_task_spacing(s)


def _check_task_spacing(s) -> None:
    """No two tasks closer than simulation.capture_distance_tol: one capture pose would capture
    both (the capture's distance test holds to within that tolerance), and the leg between them
    would be no transfer. (A task near the start is fine: table1's task 5 lies 0.146 m from it,
    and the first leg still goes to a capture pose d_cap from the task.)"""
    tol = s.simulation.capture_distance_tol
    if not tol > 0:
        return  # validate_simulation refuses it
    # Cells of side tol: a task is compared with the earlier tasks of its cell and the cells
    # around it only (a file may hold thousands), in the file's order, so the pair named is the
    # first an all-pairs loop would find.
    cells: dict[tuple[int, ...], list[int]] = {}
    points = [task.position for task in s.tasks]
    for i, p in enumerate(points):
        cell = tuple(math.floor(x / tol) for x in p)
        near = [
            j
            for offset in itertools.product((-1, 0, 1), repeat=len(cell))
            for j in cells.get(tuple(c + o for c, o in zip(cell, offset)), ())
            if math.dist(p, points[j]) < tol
        ]
        if near:
            j = min(near)
            _fail(
                f"tasks[{i}].position",
                f"{p} is {math.dist(p, points[j]):.4f} m from task {s.tasks[j].id}'s "
                f"(tasks[{j}]): closer than simulation.capture_distance_tol = {tol} m, where one "
                f"capture would take both",
            )
        cells.setdefault(cell, []).append(i)


def _validate_attitude(s) -> None:
    attitude, form = s.start.attitude, FORMS[s.vehicle]
    wanted = f"must be {form.attitude_text} [rad] for the {s.vehicle} vehicle, got {attitude}"
    if len(form.attitude) == 1:
        if isinstance(attitude, list):
            _fail("start.attitude", wanted)
        return
    if not isinstance(attitude, list) or len(attitude) != len(form.attitude):
        _fail("start.attitude", wanted)
    tilt = math.radians(s.bounds.tilt_deg)
    for i, name in enumerate(form.attitude):
        if name in form.tilted and abs(attitude[i]) > tilt:
            _fail(
                f"start.attitude[{i}]",
                f"{name} {attitude[i]} rad is beyond bounds.tilt_deg = {s.bounds.tilt_deg}",
            )
        elif name not in form.tilted and abs(attitude[i]) > 2 * math.pi:
            _fail(f"start.attitude[{i}]", f"{name} {attitude[i]} rad is outside [-2 pi, 2 pi]")


def _check_free_point(s, p: list[float], path: str) -> None:
    r = s.spacecraft.body_radius
    extents = [s.workspace.x, s.workspace.y, s.workspace.z][: FORMS[s.vehicle].dims]
    if not all(lo + r <= value <= hi - r for value, (lo, hi) in zip(p, extents)):
        _fail(path, f"{p} is outside the workspace (less body radius {r} m)")
    for j, obstacle in enumerate(s.obstacles):
        distance = math.dist(p, obstacle.center)
        if distance < s.keep_out_radius(obstacle):
            _fail(
                path,
                f"{p} is inside obstacle {j} keep-out "
                f"({distance:.3f} m < {s.keep_out_radius(obstacle):.3f} m)",
            )
