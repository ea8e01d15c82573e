"""The rules of the `planner` block and its genetic algorithm (`validate_planner`,
`validate_ga`), and the primitive rules every validation module shares: each failure raises
`ScenarioError` naming the field and the value."""

from __future__ import annotations

import math

from mission.errors import ScenarioError
from mission.number_kinds import is_integer, is_number

# What the evolution predicts unsolved legs with (docs/method.md, sections 4.3 and 4.4).
ESTIMATES = ("learned", "geometric")
# The exact DP sequencer's largest M: its table has 2^M (M + 1)^K states (docs/method.md, 7).
MAX_DP_TASKS = 14


def fail(path: str, message: str):
    raise ScenarioError(f"{path}: {message}")


def positive(value: float, path: str) -> None:
    if not value > 0:
        fail(path, f"must be > 0, got {value}")


def one_of(value, names, path: str) -> None:
    if value not in names:
        fail(path, f"unknown {value!r} (expected one of {', '.join(names)})")


def validate_planner(planner, num_tasks: int) -> None:
    """The `planner` block's rules (a `mission.scenario.planner_block.Planner`, for `num_tasks` tasks)."""
    if not 1 <= planner.order <= num_tasks:
        fail("planner.order", f"must be in [1, number of tasks = {num_tasks}], got {planner.order}")
    positive(planner.xi, "planner.xi")
    positive(planner.mean_speed, "planner.mean_speed")
    if planner.sequencer not in ("ga", "dp"):
        fail("planner.sequencer", f"must be 'ga' or 'dp', got {planner.sequencer!r}")
    if not 0 <= planner.estimate_quantile <= 1:
        fail("planner.estimate_quantile", f"must be in [0, 1], got {planner.estimate_quantile}")
    if planner.max_iterations < 1:
        fail("planner.max_iterations", f"must be >= 1, got {planner.max_iterations}")
    if planner.estimate not in ESTIMATES:
        fail("planner.estimate", f"must be one of {', '.join(ESTIMATES)}, got {planner.estimate!r}")
    if planner.sequencer == "dp" and planner.estimate == "learned":
        # the learned estimate's legs read their whole prefix: no order-K tensor holds them
        fail(
            "planner.sequencer",
            "'dp' needs planner.estimate: geometric (`mission plan --estimate geometric`; the "
            "learned estimate's predictions depend on the whole plan, the DP's tensor on the last "
            "K + 1 tasks)",
        )
    if planner.sequencer == "dp" and num_tasks > MAX_DP_TASKS:
        fail("planner.sequencer", f"'dp' takes at most {MAX_DP_TASKS} tasks, got {num_tasks}")
    for key in ("optimism", "tolerance", "widen_below"):
        value = getattr(planner, key)
        if not is_number(value) or not value >= 0:
            fail(f"planner.{key}", f"must be a number >= 0, got {value!r}")
    positive(planner.solves_per_task, "planner.solves_per_task")
    positive(planner.solves_per_later_task, "planner.solves_per_later_task")
    integer(planner.seed, "planner.seed", 0)  # NumPy's generators take no negative seed
    integer(planner.budget_tasks, "planner.budget_tasks", 1)
    integer(planner.candidates, "planner.candidates", 1)
    integer(planner.batch_legs, "planner.batch_legs", 1)
    if planner.workers < 1:
        fail("planner.workers", f"must be >= 1, got {planner.workers}")
    if not is_integer(planner.max_solves) or planner.max_solves < 1:
        fail("planner.max_solves", f"must be an integer >= 1, got {planner.max_solves!r}")
    validate_ga(planner.ga)


def validate_ga(ga, path: str = "planner.ga") -> None:
    """The genetic algorithm's options (a `mission.scenario.planner_block.GeneticAlgorithm`), the one set
    of rules for scenarios and for `mission.planning.genetic.genetic_algorithm`; raises
    ScenarioError naming `path`.<field>."""
    integer(ga.population, f"{path}.population", 2)
    integer(ga.generations, f"{path}.generations", 1)
    integer(ga.tournament_size, f"{path}.tournament_size", 1, ga.population, "population")
    integer(ga.elite_count, f"{path}.elite_count", 0, ga.population - 1, "population - 1")
    integer(ga.stall_generations, f"{path}.stall_generations", 1)
    integer(ga.restart_stall_generations, f"{path}.restart_stall_generations", 1)
    for key in ("crossover_probability", "mutation_probability"):
        fraction(getattr(ga, key), f"{path}.{key}")


def integer(value, path: str, low: int, high: float = math.inf, high_name: str = "") -> None:
    if not is_integer(value) or not low <= value <= high:
        bound = f"[{low}, {high_name or high}]" if high < math.inf else f">= {low}"
        fail(path, f"must be an integer {'in ' if high < math.inf else ''}{bound}, got {value!r}")


def fraction(value, path: str) -> None:
    """A probability or share: a number in [0, 1]."""
    if not is_number(value) or not 0 <= value <= 1:
        fail(path, f"must be in [0, 1], got {value!r}")
