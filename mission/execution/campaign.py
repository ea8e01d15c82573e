"""Campaigns: the planning methods on many seeded random layouts, resumable, on any executor.

    result = run_campaign(CampaignSpec(tasks=10, obstacles=3, count=20, seed=0), "campaign.json")

Layout i of a campaign with seed S is `random_layout(tasks, obstacles, seed=S + i, vehicle=...)`,
the same as `mission scenario random --seed S+i --vehicle V` (planar or spatial: one code path), or
with a base scenario (`base=`, `--base B`: your own spacecraft and settings) drawn for it. Each layout is one job on the executor (a worker runs every
method on it, its legs one after another, and returns plain numbers), so the layouts of a campaign
run side by side. After each layout the output JSON is rewritten atomically: a killed campaign
loses only the layouts it was running, and a rerun with the same output runs only the layouts not
in it yet.

    {"campaign": {"vehicle", "tasks", "obstacles", "seed", "methods", "overrides"[, "base"]},
     "layouts": [{"index", "seed", "name", "methods": {method: {"fine_reward", "relative_reward",
                  "predicted_reward", "solves", "store_hits", "iterations", "wall_s", "sequence",
                  "success", "failed_statuses"[, "model_error"]}}}, ...],
     "summary": {method: {...distributions...}}}

A method's `relative_reward` is its fine reward over the best fine reward of the layout's methods.
The guided evolution's `model_error` is its learned model's online error on the legs it solved
after predicting them (`LearnedEstimate.error_summary`).
"""

from __future__ import annotations

import dataclasses
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

from mission.errors import MissionError, ScenarioError
from mission.execution.campaign_summary import (
    METHOD_NUMBERS,
    format_summary,  # noqa: F401  (importable from here, where it was defined before)
    plot_campaign,  # noqa: F401  (the same)
    summarise,
)
from mission.execution.executor import SerialExecutor
from mission.legs.store import LegStore
from mission.number_kinds import is_integer, is_number
from mission.planning.methods import METHODS
from mission.planning.planner import MissionPlanner
from mission.planning.tensors import exhaustive_chain_count
from mission.reporting.files import write_json_atomic
from mission.reporting.progress import progress_bar
from mission.reporting.report import plan_summary
from mission.scenario.layout_base import LayoutBase
from mission.scenario.layouts import (
    LayoutError,
    check_layout_arguments,
    layout_vehicle,
    random_layout,
)

# Layouts one campaign may hold: its output (about 1.3 kB a layout) is rewritten whole after each
# layout, so the writes grow with the square of the count (10,000 layouts: 13 MB a rewrite).
MAX_LAYOUTS = 10_000


@dataclass(frozen=True)
class CampaignSpec:
    tasks: int = 10
    obstacles: int = 3
    count: int = 20
    seed: int = 0
    methods: tuple[str, ...] = METHODS
    overrides: dict = field(default_factory=dict)  # scenario fields, e.g. {"solver": {"knots": 11}}
    # the layouts' vehicle, "planar" or "spatial"; None: the base's, or planar without a base
    vehicle: str | None = None
    base: LayoutBase | None = None  # the layouts drawn for this scenario's spacecraft and settings

    def __post_init__(self):
        # (tasks, obstacles and seed: the layouts' own rules, `check_layout_arguments`)
        if not is_integer(self.count) or not 1 <= self.count <= MAX_LAYOUTS:
            raise CampaignError(
                f"count: must be an integer from 1 to {MAX_LAYOUTS} (the output is rewritten "
                f"after each layout; split a larger campaign by its seed), got {self.count!r:.30}"
            )
        methods = (self.methods,) if isinstance(self.methods, str) else tuple(self.methods)
        unknown = [m for m in methods if m not in METHODS]
        if not methods or unknown:
            raise CampaignError(
                f"methods: one or more of {', '.join(METHODS)}, got {list(methods)!r}"
            )
        object.__setattr__(self, "methods", methods)
        # Resolved once, so that the header names the vehicle (LayoutError if not the base's).
        object.__setattr__(self, "vehicle", layout_vehicle(self.vehicle, self.base))

    def header(self) -> dict:
        """What identifies a campaign's results (the count may grow between runs); a base by
        its name and the digest of its settings."""
        header = {
            "vehicle": self.vehicle,
            "tasks": self.tasks,
            "obstacles": self.obstacles,
            "seed": self.seed,
            "methods": list(self.methods),
            "overrides": self.overrides,
        }
        return header if self.base is None else {**header, "base": self.base.header()}


class CampaignError(MissionError):
    """A campaign that cannot run (bad settings), or whose output cannot be resumed (another
    campaign's, or unreadable)."""


def layout_scenario(spec: CampaignSpec, index: int):
    """The validated Scenario of layout `index` (seed spec.seed + index), overrides applied."""
    scenario, _ = random_layout(
        tasks=spec.tasks,
        obstacles=spec.obstacles,
        seed=spec.seed + index,
        vehicle=spec.vehicle,
        base=spec.base,
    )
    for name, values in spec.overrides.items():
        if not dataclasses.is_dataclass(getattr(scenario, name, None)) or not isinstance(
            values, dict
        ):
            blocks = [f.name for f in dataclasses.fields(scenario)]
            blocks = [b for b in blocks if dataclasses.is_dataclass(getattr(scenario, b))]
            raise CampaignError(
                f"overrides: expected {{block: {{field: value}}}} of a scenario's blocks ("
                f"{', '.join(blocks)}), e.g. {{'solver': {{'knots': 11}}}}; got {name!r}: {values!r}"
            )
    if not spec.overrides:
        return scenario
    try:  # a dict changes the fields of its block it names (Scenario.replace)
        return scenario.replace(**spec.overrides)
    except ScenarioError as error:
        raise CampaignError(f"overrides: {error}") from None


def draw_layouts(spec: CampaignSpec, indices, *, progress: bool = False):
    """Draws the layouts `indices` before any is planned, so that a campaign refuses up front a
    layout that cannot be drawn instead of failing at it hours in (about 10-20 ms a layout: with
    `progress`, a bar, since a count of many thousands takes minutes); returns the first one's
    Scenario (None when `indices` is empty).

    Raises:
        LayoutError: counts or a vehicle no seed could draw.
        CampaignError: a layout that cannot be drawn, naming it, its seed and why.
    """
    check_layout_arguments(
        tasks=spec.tasks, obstacles=spec.obstacles, vehicle=spec.vehicle, seed=spec.seed
    )
    first = None
    bar = progress_bar(progress, "drawing layouts", total=len(indices), unit="layouts")
    try:
        for index in indices:
            try:
                scenario = layout_scenario(spec, index)
            except LayoutError as error:
                raise CampaignError(
                    f"layout {index} (seed {spec.seed + index}): {error} (or another --seed)"
                ) from None
            first = scenario if first is None else first
            bar.update(1)
    finally:
        bar.close()
    return first


def check_budget(spec: CampaignSpec, scenario) -> None:
    """Refuses up front a campaign whose exhaustive tensor would exceed planner.max_solves on
    its layouts (every layout of a spec has the same count).

    Raises:
        CampaignError: naming the count and the limit.
    """
    if "tensor" not in spec.methods:
        return
    order, limit = min(scenario.planner.order, spec.tasks), scenario.planner.max_solves
    needed = exhaustive_chain_count(spec.tasks, order)
    if needed > limit:
        raise CampaignError(
            f"--tasks {spec.tasks}: the exhaustive tensor (K = {order}) needs {needed} solves per "
            f"layout, above planner.max_solves = {limit}; use fewer tasks or leave out the tensor "
            f"(--methods nontensor evolution)"
        )


def run_layout(
    spec: CampaignSpec,
    index: int,
    store_root: str | None,
    workers: int = 1,
    progress: bool = False,
) -> dict:
    """Plans layout `index` with every method of the spec (in a worker); returns plain data.
    `workers` > 1: each planner solves its batches of legs on that many local processes (only
    where the layout runs in this process: a pool worker cannot start a pool). `progress`: the
    planners' own bars, beneath the campaign's (only where the layout runs in this process)."""
    scenario = layout_scenario(spec, index)
    store = LegStore(store_root, scenario) if store_root else None
    methods = {}
    for method in spec.methods:
        plan = MissionPlanner(
            scenario, method=method, progress=progress, workers=workers, store=store
        ).plan()
        methods[method] = {
            **plan_summary(plan),
            "success": plan.success,
            "failed_statuses": sorted({leg.status for leg in plan.legs if not leg.success}),
            **({"model_error": plan.model_error} if plan.model_error else {}),
        }
    best = max(result["fine_reward"] for result in methods.values())
    for result in methods.values():
        result["relative_reward"] = result["fine_reward"] / best if best > 0 else 0.0
    return {"index": index, "seed": spec.seed + index, "name": scenario.name, "methods": methods}


def run_campaign(
    spec: CampaignSpec,
    out: str | Path,
    *,
    executor=None,
    store_root=None,
    progress: bool = False,
    on_layout=None,
    planner_workers: int = 1,
    drawn: bool = False,
) -> dict:
    """Runs the layouts of `spec` not yet in `out`, rewriting `out` after each one.

    Args:
        spec: the campaign.
        out: the output JSON; resumed when it holds layouts of the same campaign.
        executor: runs the layouts (`mission.execution.executor`; in this process when None).
        store_root: the leg store's folder, or None for no store.
        progress: progress on stderr (`mission.reporting.progress`: a bar, a notebook widget, or a
            line at most every 30 s in a log).
        on_layout: optional callback(layout) after each layout is written.
        planner_workers: local processes of each planner (layouts one after another in this
            process, each planner's legs in parallel: the executor must then be serial).
        drawn: the caller has drawn every layout already (`draw_layouts`, as `mission
            campaign` does before it opens the store): not drawn again up front.

    Returns:
        The campaign's data, as written.

    Raises:
        CampaignError: `out` holds another campaign's results or cannot be read, a layout to run
            cannot be drawn, the exhaustive tensor would exceed planner.max_solves, or
            `planner_workers` > 1 with an executor that is not serial.
        LayoutError: the spec's tasks, obstacles, seed or vehicle cannot make layouts
            (`mission.scenario.layouts.check_layout_arguments`).
        OutputError: `out` cannot be written.
    """
    check_budget(spec, draw_layouts(spec, [0]))  # every layout of a spec has the same count
    executor = executor or SerialExecutor()
    if planner_workers > 1 and not isinstance(executor, SerialExecutor):
        raise CampaignError(
            f"planner workers ({planner_workers}) run the layouts one after another: "
            f"give no layout executor ({executor.description})"
        )
    done = {layout["index"]: layout for layout in _resume(out, spec)}
    todo = [i for i in range(spec.count) if i not in done]
    if not drawn:  # every layout still to run, before the first is planned (layout 0 was above)
        draw_layouts(spec, [index for index in todo if index != 0], progress=progress)
    bar = progress_bar(
        progress, f"campaign ({executor.description})", total=spec.count, unit="layouts"
    )
    bar.update(spec.count - len(todo))
    data = _data(spec, done)
    root = None if store_root is None else str(store_root)
    # Layouts run in this process show their planners' progress too: a layout takes minutes.
    inner = progress and isinstance(executor, SerialExecutor)
    jobs = [(spec, index, root, planner_workers, inner) for index in todo]
    for _, layout in executor.map(run_layout, jobs):
        done[layout["index"]] = layout
        data = _data(spec, done)
        write_json_atomic(out, data)
        bar.update(1)
        bar.set_postfix_str(f"layout {layout['index']} ({layout['name']})")
        if on_layout is not None:
            on_layout(layout)
    bar.close()
    if not todo:
        write_json_atomic(out, data)
    return data


def tensor_plans(data: dict) -> dict[int, dict]:
    """The exhaustive tensor's plan record of each layout of campaign `data`, by layout seed (the
    reference a benchmark compares the other methods with, computed once)."""
    return {
        lay["seed"]: lay["methods"]["tensor"]
        for lay in data["layouts"]
        if "tensor" in lay["methods"]
    }


def _resume(out, spec: CampaignSpec) -> list[dict]:
    path = Path(out)
    if not path.exists():
        return []
    try:
        data = json.loads(path.read_text(encoding="utf-8"), parse_constant=_not_a_number)
    except (OSError, ValueError) as error:  # not JSON, not UTF-8, NaN, an integer too long
        raise CampaignError(f"--out {path}: cannot resume from it ({error})") from None
    held = data.get("campaign") if isinstance(data, dict) else None
    if held != spec.header():
        raise CampaignError(
            f"--out {path}: holds a campaign with other settings "
            f"({_differences(held, spec.header())}); use another file"
        )
    layouts = data.get("layouts", [])
    if not isinstance(layouts, list):
        raise CampaignError(f"--out {path}: layouts: expected a list; use another file")
    for i, layout in enumerate(layouts):
        problem = _layout_problem(layout, spec)
        if problem:
            raise CampaignError(f"--out {path}: layouts[{i}]: {problem}; use another file")
    beyond = sorted(layout["index"] for layout in layouts if layout["index"] >= spec.count)
    if beyond:  # resuming would drop finished layouts
        raise CampaignError(
            f"--out {path}: holds layouts up to index {beyond[-1]} (seed "
            f"{spec.seed + beyond[-1]}), beyond --count {spec.count}; give --count "
            f"{beyond[-1] + 1} or more to resume it, or another --out"
        )
    return layouts


def _differences(held, wanted: dict) -> str:
    """The settings a campaign file holds that are not this campaign's, named one by one
    ("tasks 10, not 8; methods tensor, not tensor evolution": the file's value first): the whole
    header would not fit on one line."""
    if not isinstance(held, dict):
        return "no campaign header"
    out = []
    for key in [*wanted, *(k for k in held if k not in wanted)]:
        if key not in held:
            out.append(f"{key} {_shown(wanted[key])} not in the file")
        elif key not in wanted:
            out.append(f"{key} {_shown(held[key])} only in the file")
        elif held[key] != wanted[key]:
            if isinstance(held[key], dict) and isinstance(wanted[key], dict):
                out.append(f"{key}: {_differences(held[key], wanted[key])}")
            else:
                out.append(f"{key} {_shown(held[key])}, not {_shown(wanted[key])}")
    return "; ".join(out)


def _shown(value) -> str:
    """A header value in a message: a list as its items, a mapping key by key, a digest by its
    first 12 digits."""
    if isinstance(value, list):
        return " ".join(map(str, value))
    if isinstance(value, dict):
        return ", ".join(f"{key} {_shown(item)}" for key, item in value.items()) or "{}"
    text = str(value)
    return text[:12] + "..." if re.fullmatch(r"[0-9a-f]{32,}", text) else text


def _not_a_number(constant: str):
    """json's hook for NaN and Infinity, which no campaign writes (it writes null)."""
    raise ValueError(f"{constant} is not a number a campaign writes")


def _layout_problem(layout, spec: CampaignSpec) -> str:
    """What is wrong with a layout record read back from a campaign's output ("" if nothing):
    its index and seed must be the spec's, and every method of the spec recorded with its
    numbers."""
    if not isinstance(layout, dict):
        return "expected a mapping"
    index = layout.get("index")
    if not is_integer(index) or index < 0:
        return f"index: expected an integer >= 0, got {index!r}"
    if layout.get("seed") != spec.seed + index:
        return f"seed: layout {index} of this campaign has seed {spec.seed + index}"
    methods = layout.get("methods")
    if not isinstance(methods, dict) or not isinstance(layout.get("name"), str):
        return "expected its name and its methods"
    for method in spec.methods:
        record = methods.get(method)
        if not isinstance(record, dict):
            return f"methods.{method}: missing"
        for key in METHOD_NUMBERS:
            value = record.get(key)
            if not is_number(value):
                return f"methods.{method}.{key}: expected a number, got {value!r}"
        if not isinstance(record.get("success"), bool):
            return f"methods.{method}.success: expected true or false"
    return ""


def _data(spec: CampaignSpec, done: dict) -> dict:
    layouts = [done[index] for index in sorted(done)]
    return {"campaign": spec.header(), "layouts": layouts, "summary": summarise(layouts)}
