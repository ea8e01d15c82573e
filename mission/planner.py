"""Mission planning by tensor evolution (METHOD.md section 3) and the two methods it is compared with.

    nontensor  TOA from straight-line distance over a mean speed; GA; fine planning.
    tensor     Lambda = 1: every order-K tensor entry solved up front; GA; fine planning.
    evolution  Lambda = 0: GA on the best predictions available; fine-plan the plan; compare each
               predicted arrival with the fine one; recompute only the entries off by more than xi
               (refining an already computed entry with one more predecessor); repeat until every
               deviation is within xi or the iteration cap is reached.

Every method ends with fine planning of its plan, and the fine reward is the one reported. All
trajectory solves go through one LegCache per planner, which counts them and never repeats a leg.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import numpy as np

from mission.legs import LegCache
from mission.progress import progress_bar
from mission.scenario import Scenario
from mission.sequencing import SequenceResult, dynamic_programming, genetic_algorithm
from mission.tensors import EffectivenessTensors, Prediction
from mission.transfer import LegResult

METHODS = ("nontensor", "tensor", "evolution")


@dataclass
class MissionPlan:
    """A plan and its fine planning. Rewards are sums of R exp(-alpha TOA) over the legs."""

    method: str
    order: int
    sequence: list[int]  # task ids in visiting order
    legs: list[LegResult]  # fine legs; legs[0] starts at the plan's start state
    predicted_reward: float  # what the method's predictions promised for this sequence
    fine_reward: float  # what fine planning delivered (the reward that counts)
    predicted_states: list[np.ndarray]  # predicted arrival state (6,) of each leg
    solves: int  # distinct legs solved by this planner so far
    iterations: int  # evolution iterations (1 for the other methods)
    wall_s: float
    deviations: list[float] = field(default_factory=list)  # ||p_predicted - p_fine|| [m], inf
    # where the prediction was a geometric estimate (no state prediction)
    sources: list[str] = field(default_factory=list)  # where each leg's prediction came from
    sequencer: SequenceResult | None = None
    store_hits: int = 0  # of the solves, legs read from the persistent leg store
    reward_tensor: np.ndarray | None = None  # the predictions W the sequencer ordered the tasks on

    @property
    def success(self) -> bool:
        return all(leg.success for leg in self.legs)


class MissionPlanner:
    """Plans a scenario's mission with one method; `replan` re-plans from any state (closed loop).

    Args:
        scenario: the mission.
        method: "nontensor", "tensor" or "evolution".
        order: K (the scenario's planner.order when None).
        progress: show progress bars on stderr (default: when stderr is a terminal).
        workers: local processes for batches of independent legs (scenario's default), when
            neither `cache` nor `executor` is given.
        cache: the LegCache to solve through (a new one when None).
        executor: where a new cache solves batches of legs (`mission.executor`).
        store: the persistent LegStore of a new cache (`mission.store`).
    """

    def __init__(self, scenario: Scenario, *, method: str = "evolution", order: int | None = None,
                 progress: bool | None = None, workers: int | None = None,
                 cache: LegCache | None = None, executor=None, store=None):
        if method not in METHODS:
            raise ValueError(f"method: unknown {method!r} (expected one of {', '.join(METHODS)})")
        self.scenario = scenario
        self.method = method
        self.order = order if order is not None else scenario.planner.order
        if not 1 <= self.order <= len(scenario.tasks):
            raise ValueError(f"order: must be in [1, {len(scenario.tasks)}], got {self.order}")
        self.progress = sys.stderr.isatty() if progress is None else progress
        self.workers = workers if workers is not None else scenario.planner.workers
        self._own_executor = None  # a pool made here is shut down after each plan
        if cache is None and executor is None and self.workers > 1:
            from mission.executor import PoolExecutor

            executor = self._own_executor = PoolExecutor(self.workers)
        self.cache = cache or LegCache(scenario, executor=executor, store=store)
        self.tensors: EffectivenessTensors | None = None

    @property
    def solves(self) -> int:
        return self.cache.solves

    def plan(self) -> MissionPlan:
        """Plans every task of the scenario from its start state."""
        return self._run(start_state=None, task_ids=self.scenario.task_ids)

    def replan(self, state, done: list[int], remaining: list[int]) -> MissionPlan:
        """Plans the `remaining` tasks from `state` (e.g. the true state in closed loop).

        Every leg already solved from the same state to the same target is reused.
        """
        del done  # the past legs are flown; only the state they led to matters
        return self._run(start_state=np.asarray(state, float), task_ids=list(remaining))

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
        tensors = EffectivenessTensors(self.cache, order, start_state=start_state, task_ids=task_ids)
        self.tensors = tensors
        if self.method == "nontensor":
            plan = self._plan_once(tensors, iterations=1)
        elif self.method == "tensor":
            tensors.mark_all()
            self._compute_marked(tensors)
            plan = self._plan_once(tensors, iterations=1)
        else:
            plan = self._evolve(tensors)
        plan.wall_s = time.perf_counter() - started
        return plan

    def _plan_once(self, tensors, *, iterations: int) -> MissionPlan:
        """Sequence on the current predictions, then fine-plan that sequence."""
        W = tensors.reward_tensor()
        result = self._sequence(W)
        if self.method == "nontensor":  # its predictions are the geometric estimates only
            predict = lambda j: tensors.geometric(tensors.chain_for(result.sequence, j, depth=1))  # noqa: E731
        else:
            predict = lambda j: tensors.predict_in_plan(result.sequence, j)  # noqa: E731
        predictions = [predict(j) for j in range(len(result.sequence))]
        legs = self._fine_plan(tensors, result.sequence)
        plan = self._make_plan(tensors, result, predictions, legs, iterations)
        plan.reward_tensor = W
        return plan

    def _evolve(self, tensors) -> MissionPlan:
        xi, cap = self.scenario.planner.xi, self.scenario.planner.max_iterations
        refinements: list[tuple[int, ...]] = []
        bar = progress_bar(self.progress, "evolution", total=None)
        for iteration in range(1, cap + 1):
            self._compute_marked(tensors, show=False)
            for chain in refinements:
                tensors.compute(chain)
            W = tensors.reward_tensor()
            result = self._sequence(W)
            sequence = result.sequence
            predictions = [tensors.predict_in_plan(sequence, j) for j in range(len(sequence))]
            legs = self._fine_plan(tensors, sequence)
            plan = self._make_plan(tensors, result, predictions, legs, iteration)
            plan.reward_tensor = W
            beyond = [j for j, d in enumerate(plan.deviations) if d > xi]
            bar.set_postfix_str(f"iteration {iteration}, {self.solves} solves, {len(beyond)} off")
            bar.update(1)
            if not beyond:
                break
            refinements = self._request(tensors, sequence, predictions, beyond)
        bar.close()
        return plan

    def _request(self, tensors, sequence, predictions: list[Prediction], beyond) -> list:
        """Lambda = 1 for the order-K entries beyond xi; chains to refine for computed ones."""
        refinements = []
        for j in beyond:
            prediction = predictions[j]
            own = prediction.chain == tensors.chain_for(sequence, j, depth=len(prediction.chain) - 1)
            if prediction.source == "computed" and own:
                # Computed with too little context: one more predecessor, up to the whole prefix.
                refinements.append(tensors.chain_for(sequence, j, depth=len(prediction.chain)))
            else:
                chain = tensors.chain_for(sequence, j)
                tensors.lambda_table[tensors.cell_of_chain(chain)] = True
        return refinements

    # --- pieces ------------------------------------------------------------------------------
    def _sequence(self, W) -> SequenceResult:
        if self.scenario.planner.sequencer == "dp":
            return dynamic_programming(W)
        ga = self.scenario.planner.ga
        return genetic_algorithm(
            W, population=ga.population, generations=ga.generations,
            crossover_probability=ga.crossover_probability,
            mutation_probability=ga.mutation_probability, tournament_size=ga.tournament_size,
            elite_count=ga.elite_count, stall_generations=ga.stall_generations,
            seed=self.scenario.planner.seed,
        )

    def _fine_plan(self, tensors, sequence) -> list[LegResult]:
        """Each leg of the sequence solved from the true arrival state of the previous one."""
        return [tensors.compute(tuple(sequence[: j + 1])) for j in range(len(sequence))]

    def _compute_marked(self, tensors, *, show: bool = True) -> None:
        """Computes the marked chains level by level (chain length): given the shorter chains,
        the legs of one level are independent, so each level is one `cache.solve_many` batch."""
        chains = tensors.marked_chains()
        bar = progress_bar(self.progress and show, f"{self.method} tensor", total=len(chains))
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

    def _make_plan(self, tensors, result, predictions, legs, iterations) -> MissionPlan:
        ids = [tensors.task_ids[i - 1] for i in result.sequence]
        deviations = [_deviation(p, leg) for p, leg in zip(predictions, legs)]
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


def _deviation(prediction: Prediction, leg: LegResult) -> float:
    """||p_predicted - p_fine|| [m]; infinite for a geometric estimate, which predicts a reward
    (from distance over mean speed) but no arrival state, so it never passes the xi test."""
    if prediction.source == "geometric":
        return float("inf")
    d = len(leg.target)  # the body position's dimensions are the target's
    return float(np.linalg.norm(prediction.state[:d] - leg.arrival_state[:d]))
