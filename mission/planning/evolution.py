"""Tensor evolution (docs/method.md, section 5): the loop, its cuts of wasted solves, and its history.

Each iteration:
    1. refit the geometric estimate to the legs computed so far (tensors.refit_estimate);
    2. order the tasks with the GA (or DP) on the predictions of the sparse tensors;
    3. solve the requested entries (Lambda = 1) that this plan reads, each chain length as one batch
       of independent legs through `LegCache.solve_many`, and re-sequence; repeat until the plan
       reads no unsolved request (requests no plan reads are never solved);
    4. fine-plan the plan leg by leg, stopping early (a) at the first leg whose predicted state is
       beyond xi of the fine one: the legs after it start from a state the plan did not predict;
       or (b) once the plan, with the legs solved so far, scores below the best fully fine-planned
       plan: the GA would no longer choose it;
    5. stop when every leg of a fully fine-planned plan is within xi; else request the order-K
       entry of each leg beyond xi (or, when that entry is already computed with too little
       context, its refinement with one more predecessor), and repeat.
The plan returned is the best fully fine-planned plan seen; if the iteration cap stops the loop
before the last plan is fully fine-planned, it is fine-planned to its end (those solves count too).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from mission.wording import counted


@dataclass
class IterationRecord:
    """One evolution iteration, as reported in `methods.evolution.history`."""

    iteration: int
    sequence: list[int]  # task ids of the iteration's plan
    predicted_reward: float  # the plan's predicted reward (the GA's objective)
    fine_reward: float | None  # the fine reward, when the plan was fine-planned to its end
    fine_legs: int  # legs of the plan fine-planned this iteration (up to the first beyond xi)
    beyond_xi: int  # fine-planned legs whose predicted arrival is beyond xi
    requested: int  # order-K entries marked in Lambda by this iteration
    refinements: int  # computed entries asked to be refined with one more predecessor
    new_solves: int  # trajectory solves made in this iteration
    request_solves: int  # of which for the entries and refinements asked for
    fine_solves: int  # of which for fine planning
    cumulative_solves: int
    wall_s: float  # wall time since the evolution started [s]
    # guided evolution (planner.estimate = learned, docs/method.md section 5.6) only:
    optimistic_reward: float | None = None  # the optimistic plan's value (the stopping bound)
    wide_bound: bool = False  # the bound is the wide one (the narrow one was reached, 5.6)
    optimism: float | None = None  # k of the look, above planner.optimism where widened (5.6)
    candidates: int = 0  # plans fine-planned to their end in this iteration
    model_legs: int = 0  # legs the learned model was fitted on in this iteration
    stop: str = ""  # why the loop stopped after this iteration: "bound", "budget", "cap" or ""

    def to_dict(self) -> dict:
        return asdict(self)

    def add_final_solves(self, solves: int, cumulative: int, wall_s: float) -> None:
        """Counts in this, the last record, the solves of a plan fine-planned to its end after
        the loop stopped (both loops' fall-backs)."""
        self.fine_solves += solves
        self.new_solves += solves
        self.cumulative_solves = cumulative
        self.wall_s = wall_s


def leg_deviation(prediction, leg) -> float:
    """||p_predicted - p_fine|| [m]; infinite for a geometric estimate, which predicts a reward
    (from distance over mean speed) but no arrival state, so it never passes the xi test."""
    if prediction.source == "geometric":
        return float("inf")
    d = len(leg.target)  # the body position's dimensions are the target's
    return float(np.linalg.norm(prediction.state[:d] - leg.arrival_state[:d]))


def request_for(tensors, sequence, j: int, prediction) -> tuple[str, tuple[int, ...]]:
    """What to compute for leg j beyond xi: ("entry", its order-K chain) when that chain is not
    computed, else ("refine", the chain with one more predecessor, up to the whole prefix)."""
    own = prediction.chain == tensors.chain_for(sequence, j, depth=len(prediction.chain) - 1)
    if prediction.source == "computed" and own:
        return "refine", tensors.chain_for(sequence, j, depth=len(prediction.chain))
    return "entry", tensors.chain_for(sequence, j)


def _reads(tensors, sequence, chain) -> bool:
    """Whether the plan `sequence` scores one of its legs with `chain` (its window, or a longer
    suffix of one of its prefixes)."""
    last = chain[-1]
    j = sequence.index(last)
    return tensors.chain_for(sequence, j, depth=len(chain) - 1) == chain


def evolve(planner, tensors, bar):
    """Runs the loop; returns (plan, history). `planner` supplies sequencing and plan records."""
    xi = planner.scenario.planner.xi
    cap = planner.scenario.planner.max_iterations
    cache = tensors.cache
    started, history, best = time.perf_counter(), [], None
    pending: dict[tuple[int, ...], str] = {}  # requested chains not solved yet -> kind
    for iteration in range(1, cap + 1):
        before = cache.solves
        tensors.refit_estimate()
        result = _sequence_on_read_requests(planner, tensors, pending)
        request_solves = cache.solves - before
        sequence = result.sequence
        predictions, legs, deviations = _fine_plan(tensors, sequence, best, xi)
        beyond = [j for j, d in enumerate(deviations) if d > xi]
        complete = len(legs) == len(sequence)
        plan = None
        if complete:
            plan = planner.make_plan(tensors, result, predictions, legs, iteration)
            if best is None or plan.fine_reward > best.fine_reward:
                best = plan
        asked = [request_for(tensors, sequence, j, predictions[j]) for j in beyond]
        asked = [(kind, chain) for kind, chain in asked if chain not in tensors.entries]
        for kind, chain in asked:
            pending.setdefault(chain, kind)
        history.append(
            IterationRecord(
                iteration=iteration,
                sequence=[tensors.task_ids[i - 1] for i in sequence],
                predicted_reward=float(result.reward),
                fine_reward=plan.fine_reward if plan is not None else None,
                fine_legs=len(legs),
                beyond_xi=len(beyond),
                requested=sum(kind == "entry" for kind, _ in asked),
                refinements=sum(kind == "refine" for kind, _ in asked),
                new_solves=cache.solves - before,
                request_solves=request_solves,
                fine_solves=cache.solves - before - request_solves,
                cumulative_solves=cache.solves,
                wall_s=time.perf_counter() - started,
            )
        )
        bar.set_postfix_str(
            f"iteration {iteration}, {counted(cache.solves, 'solve')}, {len(beyond)} off"
        )
        bar.update(1)
        if not beyond:
            break
    if not complete:  # the cap stopped the loop inside a plan: fine-plan the rest of it
        plan = _finish(planner, tensors, result, history, started)
        if best is None or plan.fine_reward > best.fine_reward:
            best = plan
    best.solves, best.store_hits, best.iterations = cache.solves, cache.store_hits, len(history)
    return best, history


def _sequence_on_read_requests(planner, tensors, pending: dict):
    """The GA's plan once it reads no unsolved request: the requests a plan reads are solved
    (each chain length one batch) and the tasks re-sequenced on what they teach; the others wait
    in `pending`."""
    result = planner.sequence(tensors)
    while True:
        needed = [c for c in pending if _reads(tensors, result.sequence, c)]
        if not needed:
            return result
        for chain in needed:
            tensors.mark(chain)
            del pending[chain]
        tensors.compute_many(tensors.marked_chains())
        tensors.clear_marks()
        result = planner.sequence(tensors)


def _fine_plan(tensors, sequence, best, xi: float):
    """Fine-plans `sequence` leg by leg: (predictions, legs, deviations) of the legs solved,
    stopping after the first leg whose predicted state is beyond xi, or once the plan scores
    below the best fully fine-planned plan."""
    predictions, legs, deviations = [], [], []
    for j in range(len(sequence)):
        prediction = tensors.predict_in_plan(sequence, j)
        leg = tensors.compute(sequence[: j + 1])
        predictions.append(prediction)
        legs.append(leg)
        deviations.append(leg_deviation(prediction, leg))
        if prediction.source != "geometric" and deviations[-1] > xi:
            break  # mispredicted: the legs after it start from a state nobody predicted
        if best is not None and j + 1 < len(sequence):
            now = float(tensors.leg_rewards(np.array([sequence]))[0].sum())
            if now < best.fine_reward:
                break  # the GA would now prefer the best fine-planned plan: re-sequence
    return predictions, legs, deviations


def _finish(planner, tensors, result, history, started):
    """The last iteration's plan fine-planned to its end (the cap stopped the loop inside it);
    its solves are added to the last history record."""
    cache, sequence, before = tensors.cache, result.sequence, tensors.cache.solves
    predictions = [tensors.predict_in_plan(sequence, j) for j in range(len(sequence))]
    legs = [tensors.compute(sequence[: j + 1]) for j in range(len(sequence))]
    plan = planner.make_plan(tensors, result, predictions, legs, history[-1].iteration)
    record = history[-1]
    record.fine_reward, record.fine_legs = plan.fine_reward, len(legs)
    record.add_final_solves(cache.solves - before, cache.solves, time.perf_counter() - started)
    return plan
