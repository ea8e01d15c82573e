"""Mission planning by tensor evolution (docs/method.md, section 5) and the two methods it is
compared with.

    nontensor  TOA from straight-line distance over a mean speed; GA; fine planning.
    tensor     Lambda = 1: every order-K tensor entry solved up front (refused above
               planner.max_solves); GA; fine planning.
    evolution  Lambda = 0: GA on the best predictions available; fine-plan the plan; learn from
               its legs; repeat. With planner.estimate: learned (the default) the learned leg
               model's optimistic bound guides it, and it stops when no plan can beat the best
               fine-planned one, on its solve budget or on the iteration cap
               (mission.planning.guided_evolution, docs/method.md 5.6). With planner.estimate:
               geometric it is the paper's loop: compare each predicted arrival with the fine
               one, recompute only the entries off by more than xi (refining an already computed
               entry with one more predecessor), repeat until every deviation is within xi or the
               iteration cap (mission.planning.evolution, 5.1).

Every method ends with fine planning of its plan, and the fine reward is the one reported. All
trajectory solves go through one LegCache per planner, which counts them and never repeats a leg.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import numpy as np

from mission.execution.executor import PoolExecutor, check_workers
from mission.legs.cache import LegCache
from mission.legs.capture_room import check_capture_room
from mission.legs.result import LegResult
from mission.legs.store import LegStore, problem_hash
from mission.number_kinds import is_integer
from mission.planning.evolution import IterationRecord, evolve, leg_deviation
from mission.planning.exact import dynamic_programming
from mission.planning.genetic import genetic_algorithm
from mission.planning.guided_evolution import evolve_guided
from mission.planning.methods import METHODS
from mission.planning.rewards import SequenceResult
from mission.planning.tensors import EffectivenessTensors, exhaustive_chain_count
from mission.reporting.progress import progress_bar, wants_progress
from mission.scenario.loading import require_scenario
from mission.scenario.types import Scenario
from mission.vehicles.registry import make_vehicle


class SolveBudgetError(ValueError):
    """The exhaustive tensor would need more solves than planner.max_solves allows."""


@dataclass
class MissionPlan:
    """A plan and its fine planning. Rewards are sums of R exp(-alpha TOA) over the legs."""

    method: str
    order: int
    sequence: list[int]  # task ids in visiting order
    legs: list[LegResult]  # fine legs; legs[0] starts at the plan's start state
    predicted_reward: float  # what the method's predictions promised for this sequence
    fine_reward: float  # what fine planning delivered (the reward that counts)
    # predicted arrival state [q, v] of each leg (6 planar, 12 spatial)
    predicted_states: list[np.ndarray] = field(repr=False)
    solves: int  # distinct legs solved by this planner so far
    iterations: int  # evolution iterations (1 for the other methods)
    wall_s: float
    deviations: list[float] = field(default_factory=list)  # ||p_predicted - p_fine|| [m], inf
    # where the prediction was a geometric estimate (no state prediction)
    sources: list[str] = field(default_factory=list)  # where each leg's prediction came from
    sequencer: SequenceResult | None = field(default=None, repr=False)
    store_hits: int = 0  # of the solves, legs read from the persistent leg store
    # dense order-K predictions W when they fit
    reward_tensor: np.ndarray | None = field(default=None, repr=False)
    history: list[IterationRecord] = field(default_factory=list, repr=False)  # evolution iterations
    # guided evolution: the learned model's online (held-out) errors (LearnedEstimate.error_summary)
    model_error: dict | None = None

    @property
    def success(self) -> bool:
        return all(leg.success for leg in self.legs)


def _check_cache(cache: LegCache, scenario: Scenario, executor, store) -> None:
    """A given cache brings its own executor and store, and must serve the scenario's legs."""
    if executor is not None or store is not None:
        raise ValueError(
            "cache: a LegCache brings its own executor and store; give them to it "
            "(LegCache(scenario, executor=..., store=...)), not beside it"
        )
    if problem_hash(cache.scenario) != problem_hash(scenario):
        raise ValueError(
            f"cache: a LegCache of another leg problem ({cache.scenario.name!r}), not "
            f"{scenario.name!r}'s: its legs were solved for other bounds, obstacles or model"
        )


def exhaustive_solves(scenario: Scenario, order: int, num_tasks: int | None = None) -> int:
    """Solves the exhaustive tensor's entries take (before fine planning's longer chains), of
    order `order` on `num_tasks` of the scenario's tasks (all when None)."""
    tasks = len(scenario.tasks) if num_tasks is None else num_tasks
    return exhaustive_chain_count(tasks, order)  # (it stops at the tasks there are)


def check_tensor_budget(scenario: Scenario, order: int, num_tasks: int | None = None) -> None:
    """SolveBudgetError if the exhaustive tensor of order `order` on `num_tasks` of the
    scenario's tasks (all when None) needs more solves than planner.max_solves: a check of the
    settings alone, before any planner is made (a script's up-front refusal)."""
    tasks = len(scenario.tasks) if num_tasks is None else num_tasks
    needed, limit = exhaustive_solves(scenario, order, tasks), scenario.planner.max_solves
    if needed > limit:
        raise SolveBudgetError(
            f"planner.max_solves: the exhaustive tensor (M = {tasks}, K = {order}) needs "
            f"{needed} solves, above max_solves = {limit}; lower the order or raise --max-solves"
        )


class MissionPlanner:
    """Plans a scenario's mission with one method; `replan` re-plans from any state (closed loop).

    Args:
        scenario: the mission.
        method: "nontensor", "tensor" or "evolution".
        order: K (the scenario's planner.order when None).
        progress: show progress on stderr (default: in a terminal or a notebook; with True a
            log gets a line every 30 s, mission.reporting.progress).
        workers: local processes for batches of independent legs (scenario's default), when
            neither `cache` nor `executor` is given.
        cache: the LegCache to solve through (a new one when None).
        executor: where a new cache solves batches of legs (`mission.execution.executor`).
        store: the persistent LegStore of a new cache (`mission.legs.store`), or its folder.

    Raises:
        TypeError: a scenario that is no Scenario.
        ValueError: an unknown method, an order outside [1, M], workers < 1, a store opened
            for another leg problem, a cache of another leg problem, or a cache with an
            executor or a store beside it (the cache's own serve).
        ScenarioError: a task without room for a capture pose (mission.legs.capture_room).
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        method: str = "evolution",
        order: int | None = None,
        progress: bool | None = None,
        workers: int | None = None,
        cache: LegCache | None = None,
        executor=None,
        store=None,
    ):
        require_scenario(scenario)
        if method not in METHODS:
            raise ValueError(f"method: unknown {method!r} (expected one of {', '.join(METHODS)})")
        if isinstance(store, (str, os.PathLike)):  # a folder: the store of this scenario there
            store = LegStore(store, scenario)
        if cache is not None:
            _check_cache(cache, scenario, executor, store)
        self.scenario = scenario
        self.method = method
        self.order = order if order is not None else scenario.planner.order
        if not is_integer(self.order) or not 1 <= self.order <= len(scenario.tasks):
            raise ValueError(f"order: must be in [1, {len(scenario.tasks)}], got {self.order!r}")
        self.progress = wants_progress() if progress is None else progress
        self.workers = workers if workers is not None else scenario.planner.workers
        check_workers(self.workers)
        # a task no leg can end at, named before anything starts (processes, solves)
        check_capture_room(scenario, make_vehicle(scenario))
        self._own_executor = None  # a pool made here is shut down after each plan
        if cache is None and executor is None and self.workers > 1:
            executor = self._own_executor = PoolExecutor(self.workers)
        self.cache = cache or LegCache(scenario, executor=executor, store=store)
        self.tensors: EffectivenessTensors | None = None

    @property
    def solves(self) -> int:
        return self.cache.solves

    def exhaustive_solves(self, num_tasks: int | None = None) -> int:
        """Solves the exhaustive tensor's entries take (before fine planning's longer chains)."""
        return exhaustive_solves(self.scenario, self.order, num_tasks)

    def check_budget(self, num_tasks: int | None = None) -> None:
        """Raises SolveBudgetError if this is the exhaustive tensor (method "tensor") and it
        would exceed planner.max_solves; nothing for the other methods, which solve on demand."""
        if self.method == "tensor":
            check_tensor_budget(self.scenario, self.order, num_tasks)

    def plan(self) -> MissionPlan:
        """Plans every task of the scenario from its start state."""
        return self._run(start_state=None, task_ids=self.scenario.task_ids)

    def replan(self, state, remaining: list[int]) -> MissionPlan:
        """Plans the `remaining` tasks from `state` (e.g. the true state in closed loop; the tasks
        already done are flown, only the state they led to matters).

        Every leg already solved from the same state to the same target is reused.

        Raises:
            ValueError: `remaining` is empty, repeats a task, names one the scenario lacks or
                holds a non-integer; `state` is not the vehicle's [q, v] of finite numbers.
        """
        remaining = list(remaining)
        known = set(self.scenario.task_ids)
        if (
            not remaining
            or not all(is_integer(task) for task in remaining)
            or len(set(remaining)) != len(remaining)
            or not set(remaining) <= known
        ):
            raise ValueError(
                f"remaining: expected distinct task ids of the scenario ({sorted(known)}), "
                f"got {remaining}"
            )
        size = 2 * make_vehicle(self.scenario).num_positions
        try:
            start = np.asarray(state, float).reshape(size)
        except (TypeError, ValueError):
            start = None
        if start is None or not np.all(np.isfinite(start)):
            raise ValueError(f"state: expected the vehicle's [q, v], {size} finite numbers")
        return self._run(start_state=start, task_ids=[int(task) for task in remaining])

    # --- the three methods -------------------------------------------------------------------
    def _run(self, *, start_state, task_ids) -> MissionPlan:
        try:
            return self._run_method(start_state=start_state, task_ids=task_ids)
        finally:
            if self._own_executor is not None:
                self._own_executor.close()  # restarted on the next batch, if any

    def _run_method(self, *, start_state, task_ids) -> MissionPlan:
        started = time.perf_counter()
        order = 1 if self.method == "nontensor" else min(self.order, len(task_ids))
        estimate = self.scenario.planner.estimate if self.method == "evolution" else "geometric"
        tensors = EffectivenessTensors(
            self.cache, order, start_state=start_state, task_ids=task_ids, estimate=estimate
        )
        self.tensors = tensors
        if self.method == "nontensor":
            plan = self._plan_once(tensors, iterations=1)
        elif self.method == "tensor":
            self.check_budget(len(task_ids))
            tensors.mark_all()
            self._compute_marked(tensors)
            plan = self._plan_once(tensors, iterations=1)
        else:
            bar = progress_bar(self.progress, "evolution", total=None, unit="iterations")
            loop = evolve_guided if tensors.estimate.carries_state else evolve
            plan, plan.history = loop(self, tensors, bar)
            bar.close()
        plan.wall_s = time.perf_counter() - started
        return plan

    def _plan_once(self, tensors, *, iterations: int) -> MissionPlan:
        """Sequence on the current predictions, then fine-plan that sequence."""
        try:  # the dense order-K predictions the sequencer orders on, kept for checks
            W = tensors.reward_tensor()
        except ValueError:
            W = None
        result = self.sequence(tensors)
        if self.method == "nontensor":  # its predictions are the geometric estimates only
            predict = lambda j: tensors.geometric(tensors.chain_for(result.sequence, j, depth=1))  # noqa: E731
        else:
            predict = lambda j: tensors.predict_in_plan(result.sequence, j)  # noqa: E731
        predictions = [predict(j) for j in range(len(result.sequence))]
        legs = self._fine_plan(tensors, result.sequence)
        plan = self.make_plan(tensors, result, predictions, legs, iterations)
        plan.reward_tensor = W
        return plan

    # --- pieces ------------------------------------------------------------------------------
    def sequence(self, tensors: EffectivenessTensors, initial_population=None) -> SequenceResult:
        """Orders the tasks on the tensors' current predictions (GA on the sparse entries; the
        DP needs the dense order-K view and raises DenseTensorTooLarge where it does not fit).
        A GA started from `initial_population` (an earlier run's `population`) stops after
        planner.ga.restart_stall_generations generations without gain."""
        if self.scenario.planner.sequencer == "dp":
            return dynamic_programming(tensors.reward_tensor())
        ga = self.scenario.planner.ga
        restarted = initial_population is not None
        return genetic_algorithm(
            tensors,
            population=ga.population,
            generations=ga.generations,
            crossover_probability=ga.crossover_probability,
            mutation_probability=ga.mutation_probability,
            tournament_size=ga.tournament_size,
            elite_count=ga.elite_count,
            stall_generations=ga.restart_stall_generations if restarted else ga.stall_generations,
            seed=self.scenario.planner.seed,
            initial_population=initial_population,
        )

    def _fine_plan(self, tensors, sequence) -> list[LegResult]:
        """Each leg of the sequence solved from the true arrival state of the previous one."""
        return [tensors.compute(tuple(sequence[: j + 1])) for j in range(len(sequence))]

    def _compute_marked(self, tensors, *, show: bool = True) -> None:
        """Computes the marked chains level by level (chain length): given the shorter chains,
        the legs of one level are independent, so each level is one `cache.solve_many` batch."""
        chains = tensors.marked_chains()
        what = "exhaustive tensor" if self.method == "tensor" else f"{self.method}: marked entries"
        bar = progress_bar(self.progress and show, what, total=len(chains), unit="legs")
        for length in sorted({len(chain) for chain in chains}):
            level = [chain for chain in chains if len(chain) == length]
            requests = [(tensors.state_of(c[:-1]), tensors.task_ids[c[-1] - 1]) for c in level]
            previous, self.cache.on_solve = self.cache.on_solve, lambda leg: bar.update(1)
            try:
                self.cache.solve_many(requests)
            finally:
                self.cache.on_solve = previous
            for chain in level:
                tensors.compute(chain)  # every leg is in the cache now
        bar.close()
        tensors.clear_marks()

    def make_plan(self, tensors, result, predictions, legs, iterations) -> MissionPlan:
        """A MissionPlan of a fully fine-planned sequence and the predictions it was chosen on."""
        ids = [tensors.task_ids[i - 1] for i in result.sequence]
        deviations = [leg_deviation(p, leg) for p, leg in zip(predictions, legs)]
        return MissionPlan(
            method=self.method,
            order=tensors.order,
            sequence=ids,
            legs=legs,
            predicted_reward=float(sum(p.reward for p in predictions)),
            fine_reward=float(sum(leg.reward for leg in legs)),
            predicted_states=[p.state for p in predictions],
            solves=self.solves,
            store_hits=self.cache.store_hits,
            iterations=iterations,
            wall_s=0.0,
            deviations=deviations,
            sources=[p.source for p in predictions],
            sequencer=result,
        )
