"""Saved plans: a `mission plan --report` file read back as the scenario and a method's
MissionPlan, ready to fly without re-planning (`mission simulate --plan REPORT`)."""

from __future__ import annotations

import json
import stat
from pathlib import Path

from mission.errors import ScenarioError
from mission.legs.check import LegChecker
from mission.legs.result import LegResult, count_field, number_field
from mission.number_kinds import is_integer
from mission.planning.plan_identity import describe, plan_difference, short
from mission.planning.planner import MissionPlan
from mission.scenario.loading import read_text_file
from mission.scenario.types import Scenario
from mission.vehicles.models import spacecraft_digest
from mission.vehicles.registry import make_vehicle

GIVEN = "in --scenario's"  # where the other value of a plan mismatch is


def load_plan(path: str | Path, method: str, *, scenario: Scenario | None = None):
    """The scenario and the `method`'s plan saved in a `mission plan --report` JSON file.

    Args:
        path: the report.
        method: which of its methods' plans.
        scenario: when given, it must be the report's in everything its plan depends on
            (tasks, start, leg problem, reward, planner settings: `plan_identity`); only its
            name, `simulation`, `arm`, `planner.workers` and `planner.max_solves` may differ.
            The report's own scenario is used when None.

    Returns:
        (scenario, MissionPlan) with the report's fine legs, ready to fly without re-planning.

    Raises:
        ScenarioError: the file is not such a report, lacks the method, or its legs do not chain
            from the start state through the sequence (one line naming the file and the field).
    """
    path = Path(path)
    text = _read_report(path)
    try:
        report = json.loads(text)
        saved = Scenario.from_dict(report["scenario"], source=f"--plan {path}: scenario")
        methods = dict(report["methods"])
    except ScenarioError:  # its scenario block, named (say, a model file since moved)
        raise
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise ScenarioError(
            f"--plan {path}: not a `mission plan --report` file ({type(error).__name__}: {error})"
        ) from None
    if method not in methods:
        raise ScenarioError(
            f"--plan {path}: has no {method!r} plan (it has: "
            f"{', '.join(methods) or 'none'}); choose one with --method"
        )
    entry = methods[method]
    if scenario is not None:
        difference = plan_difference(saved, scenario)
        if difference is not None:
            raise ScenarioError(
                f"--plan {path}: planned for another scenario ({saved.name!r}: "
                f"{describe(difference, GIVEN)})"
            )
    scenario = scenario or saved
    _check_model(path, report.get("model_sha256"), scenario)
    try:
        legs = [_saved_leg(scenario, j, leg) for j, leg in enumerate(entry["legs"])]
        plan = _saved_plan(scenario, method, entry, legs)
        _check_against_the_plant(scenario, plan)
    except KeyError as error:
        raise ScenarioError(f"--plan {path}: methods.{method}: no field {error}") from None
    except (TypeError, ValueError) as error:
        raise ScenarioError(f"--plan {path}: methods.{method}: {error}") from None
    return scenario, plan


def _read_report(path: Path) -> str:
    """The report's text; a path that is no readable file is one line saying what it is (a
    folder, a device such as /dev/zero, a loop of links), never a read without end."""
    shown = f"--plan {path}"
    try:
        status = path.stat()
    except FileNotFoundError:
        raise ScenarioError(f"{shown}: no such file (a `mission plan --report` file)") from None
    except OSError as error:
        raise ScenarioError(f"{shown}: cannot read ({error.strerror or error})") from None
    if not (stat.S_ISREG(status.st_mode) or stat.S_ISDIR(status.st_mode)):
        raise ScenarioError(f"{shown}: not a regular file (a `mission plan --report` file)")
    return read_text_file(path, shown, limit=None)  # a folder: "cannot read (Is a directory)"


def _check_against_the_plant(scenario: Scenario, plan: MissionPlan) -> None:
    """Each solved leg passes the independent check against the plant for the scenario it is
    flown in (mission.legs.check): a report whose scenario or legs were edited since (a task
    moved, a bound lowered, an input changed) is refused, not flown to a failed capture."""
    checker = LegChecker(scenario.to_dict())
    for j, (target, leg) in enumerate(zip(plan.sequence, plan.legs)):
        if not leg.success:  # a failed leg is the plan's own record, reported when it flies
            continue
        failures = checker.check(leg.to_dict(), leg.start_state, leg.target).failures
        if failures:
            raise ValueError(
                f"legs[{j}] (to task {target}) fails the check against the plant and this "
                f"scenario ({failures[0]}): the report was edited, or its legs are another "
                "scenario's; plan again"
            )


def _check_model(path: Path, planned: str | None, scenario: Scenario) -> None:
    """A plan's legs were solved for its model file's content (a report older than the field
    holds none: not checked)."""
    craft = scenario.spacecraft
    if isinstance(planned, str) and planned != spacecraft_digest(craft):
        raise ScenarioError(
            f"--plan {path}: planned for another version of the spacecraft model "
            f"{craft.model} (the file has changed since); plan again"
        )


def _saved_leg(scenario: Scenario, j: int, leg) -> LegResult:
    """Leg j of a saved plan, for its target; errors name the leg."""
    if (
        not isinstance(leg, dict)
        or not is_integer(leg.get("to"))
        or leg["to"] not in scenario.task_ids
    ):
        got = leg.get("to") if isinstance(leg, dict) else leg
        raise ValueError(
            f"legs[{j}]: expected a leg to one of the scenario's task ids, got {got!r:.40}"
        )
    try:
        return LegResult.from_dict(leg, scenario.task(leg["to"]).position)
    except KeyError as error:
        raise ValueError(f"legs[{j}]: no field {error}") from None
    except (TypeError, ValueError) as error:
        raise ValueError(f"legs[{j}]: {error}") from None


def _saved_plan(scenario: Scenario, method: str, entry: dict, legs: list):
    sequence = entry["sequence"]
    if not isinstance(sequence, list) or not all(is_integer(task) for task in sequence):
        raise ValueError(f"sequence: expected a list of task ids, got {short(sequence)}")
    if sorted(sequence) != sorted(scenario.task_ids) or len(legs) != len(sequence):
        raise ValueError("its sequence and legs do not visit every task of the scenario once")
    flown = [leg["to"] for leg in entry["legs"]]
    if flown != sequence:
        raise ValueError(f"its legs fly to {flown}, its sequence is {sequence}")
    vehicle = make_vehicle(scenario)
    state = vehicle.rest_state(scenario.start.position, scenario.start.attitude)
    for j, leg in enumerate(legs):
        if leg.q.shape[1] != vehicle.num_positions:
            raise ValueError(
                f"legs[{j}]: q has {leg.q.shape[1]} columns, the {scenario.vehicle} vehicle's "
                f"coordinates {vehicle.num_positions}"
            )
        if not leg.starts_at(state):
            where = "the previous leg arrives" if j else "the scenario starts (at rest)"
            raise ValueError(f"legs[{j}] does not start where {where}")
        state = leg.arrival_state
    return MissionPlan(
        method=method,
        order=count_field(entry, "order"),
        sequence=sequence,
        legs=legs,
        predicted_reward=number_field(entry, "predicted_reward"),
        fine_reward=number_field(entry, "fine_reward"),
        predicted_states=[leg.arrival_state for leg in legs],
        solves=count_field(entry, "solves"),
        store_hits=count_field(entry, "store_hits", 0),
        iterations=count_field(entry, "iterations"),
        wall_s=number_field(entry, "wall_s"),
    )
