"""What makes a plan another plan: the fields of a scenario that a plan depends on (tasks, start,
leg problem, reward, planner settings), and the first of them where two scenarios differ. A saved
plan (`mission.reporting.saved_plan`) and a closed loop given a planner or plan
(`diagrams.simulate`) are checked with it."""

from __future__ import annotations

import numpy as np

from mission.scenario.types import Scenario
from mission.vehicles.registry import make_vehicle

# What does not make a plan another plan: the name, the closed loop's settings (the simulation
# and the arm's captures, which no planner reads), and how the planning ran (its processes, its
# solve budget). Workers, Dask, the leg store and progress bars never change a plan
# (docs/method.md, section 9); only planner.workers is a scenario field.
NOT_PLAN_IDENTITY = {
    "name": None,
    "simulation": None,
    "arm": None,
    "planner": ("workers", "max_solves"),
}


# Compared first, so that a plan of another vehicle or layout is named by what says so most
# plainly (`vehicle`, not the bounds that come with it); the other fields in name order.
FIRST_COMPARED = ("vehicle", "spacecraft", "tasks", "start", "obstacles")


def plan_difference(planned: Scenario, given: Scenario):
    """(field, planned's value, given's value) of the first field a plan depends on (tasks, start,
    leg problem, reward, planner settings) where two scenarios differ, the vehicle, the
    spacecraft and the layout before the rest; None when a plan of one is a plan of the other."""
    a, b = _plan_relevant(planned), _plan_relevant(given)
    for key in FIRST_COMPARED:
        found = _first_difference(a.pop(key, None), b.pop(key, None), key)
        if found is not None:
            return found
    return _first_difference(a, b)


def plan_mismatch(
    plan, scenario: Scenario, *, all_tasks: bool = True, from_start: bool | None = None
) -> str:
    """Why `plan` cannot be a plan of `scenario` ("" when it can): no plan at all, legs in
    another vehicle's coordinates, tasks other than the scenario's (all of them with
    `all_tasks`; else some, as a replan of those remaining), a first leg that does not start at
    the scenario's start (with `from_start`, by default `all_tasks`: a replan starts where the
    vehicle was), or legs to other points. A report, a figure or a closed loop of one
    scenario's plan under another's name would mislabel it or fail deep in Drake. (A report
    and a figure take some of the tasks, `all_tasks=False`, but from the start: a report is
    read back from it, `mission.reporting.saved_plan`.)"""
    if not _is_a_plan(plan):
        return f"plan: expected a MissionPlan, got {type(plan).__name__}"
    sequence = sorted(plan.sequence or [])
    known = sorted(scenario.task_ids)
    if sequence != known if all_tasks else not set(sequence) <= set(known):
        return f"plan: visits tasks {sequence}, the scenario has {known}"
    vehicle = make_vehicle(scenario)
    legs = list(plan.legs or [])
    shapes = {np.shape(leg.q)[1] for leg in legs if np.ndim(leg.q) == 2}
    if shapes - {vehicle.num_positions}:
        return (
            f"plan: its legs have {', '.join(map(str, sorted(shapes)))} coordinates, the "
            f"{scenario.vehicle} vehicle of {scenario.name!r} {vehicle.num_positions}: a plan "
            "of another vehicle's scenario"
        )
    if (all_tasks if from_start is None else from_start) and legs:
        mismatch = _other_start(legs[0], vehicle, scenario)
        if mismatch:
            return mismatch
    return _other_layout(plan.sequence or [], legs, scenario)


def require_plan_of(scenario: Scenario, plan) -> None:
    """TypeError for no MissionPlan, ValueError for a plan that is not a whole plan of
    `scenario` from its start (`plan_mismatch`): what a closed loop flies."""
    mismatch = plan_mismatch(plan, scenario)
    if mismatch:
        raise (ValueError if _is_a_plan(plan) else TypeError)(mismatch)


def _is_a_plan(plan) -> bool:
    """A MissionPlan, or what quacks as one (its sequence and legs)."""
    return hasattr(plan, "sequence") and hasattr(plan, "legs")


def _other_start(first_leg, vehicle, scenario: Scenario) -> str:
    """Why a plan whose first leg does not start at the scenario's start state (at rest at its
    start position and attitude) is another scenario's plan ("" when it starts there)."""
    start = vehicle.rest_state(scenario.start.position, scenario.start.attitude)
    if first_leg.starts_at(start):
        return ""
    n = vehicle.num_positions
    planned = np.asarray(first_leg.start_state)
    # name what differs: the positions, or the rates where the positions agree
    name, part = (
        ("q", slice(0, n)) if not np.allclose(planned[:n], start[:n]) else ("v", slice(n, None))
    )
    return (
        f"plan: starts at {name} = {np.round(planned[part], 6).tolist()}, where "
        f"{scenario.name!r} starts at {name} = {np.round(start[part], 6).tolist()} (at rest): a "
        "plan from another start"
    )


def _other_layout(sequence, legs, scenario: Scenario) -> str:
    """Why legs whose targets are not the scenario's task points are another layout's plan
    ("" when each leg goes to its task's point)."""
    for task, leg in zip(sequence, legs):
        target = getattr(leg, "target", None)
        position = np.asarray(scenario.task(task).position, float)
        if target is not None and (
            np.shape(target) != position.shape or not np.allclose(target, position, atol=1e-9)
        ):
            return (
                f"plan: its leg to task {task} goes to {np.asarray(target).tolist()}, where "
                f"{scenario.name!r} has task {task} at {position.tolist()}: a plan of another "
                "layout"
            )
    return ""


def _plan_relevant(scenario: Scenario) -> dict:
    """The scenario's plain data that a saved plan depends on: tasks, start, leg problem,
    reward and the planner's settings (not those of NOT_PLAN_IDENTITY)."""
    data = scenario.to_dict()
    for key, fields in NOT_PLAN_IDENTITY.items():
        if fields is None:
            data.pop(key, None)
        elif isinstance(data.get(key), dict):
            data[key] = {k: v for k, v in data[key].items() if k not in fields}
    return data


def _first_difference(a, b, path: str = ""):
    """(dotted path, a's value, b's value) of the first place where plain data a and b differ,
    or None when they are equal."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b), key=str):
            found = _first_difference(a.get(key), b.get(key), f"{path}.{key}" if path else key)
            if found is not None:
                return found
        return None
    if isinstance(a, list) and isinstance(b, list):
        for i, (x, y) in enumerate(zip(a, b)):
            found = _first_difference(x, y, f"{path}[{i}]")
            if found is not None:
                return found
        return None if len(a) == len(b) else (f"len({path})", len(a), len(b))
    return None if a == b else (path, a, b)


def short(value, limit: int = 60) -> str:
    """repr(value), clipped to `limit` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def describe(difference, here: str = "here") -> str:
    """`field is X there, Y <here>` for a `plan_difference`, each value clipped."""
    field, planned, given = difference
    return f"{field} is {short(planned)} there, {short(given)} {here}"
