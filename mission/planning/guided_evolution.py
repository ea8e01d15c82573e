"""Guided tensor evolution (docs/method.md, section 5.6): the evolution with the learned estimate.

Each iteration:
    1. refit the learned leg model to every leg solved so far, at planner.optimism
       (`bounds.Bounds.look`);
    2. order the tasks with the GA on the optimistic predictions (the exact legs of computed
       prefixes, the others at their TOA lowered by planner.optimism standard deviations): its
       plan's value bounds what any plan could still earn; where it does not beat the best
       fine-planned plan by more than planner.tolerance of it, look again with the context legs
       widened by the TOA spread across histories (`bounds.Bounds`), and stop if that bound agrees;
       below planner.widen_below solves per task, a bound reached is looked at again with the
       optimism doubled (up to MAX_WIDENINGS times) before it stops the loop;
    3. take up to planner.candidates distinct plans: the optimistic plan and the plan the GA
       orders on the predicted (mean) rewards; then, until the candidates' next legs number
       planner.batch_legs, the best plans of the optimistic GA's last population whose next leg
       is none of theirs;
    4. fine-plan them side by side: their next legs are independent and go to
       `LegCache.solve_many` as one batch (the executor's workers solve them at once); a
       candidate is left once its optimistic value (legs solved so far exact, the rest
       optimistic) no longer beats the best fine-planned plan.
From the second iteration on, each GA starts from its own last population (the predictions have
changed by a few legs) and stops after planner.ga.restart_stall_generations without gain.
The loop also stops at planner.max_iterations, or on its solve budget (`Planner.solve_budget`:
planner.solves_per_task per task for the first planner.budget_tasks tasks,
planner.solves_per_later_task for each further one), the finish's included (`_Budget`): the loop
spends only what leaves the solves to finish the reserved plan, the GA's plan on the predicted
rewards (solved legs exact) as of the last iteration whose finish still fitted. The plan returned
is the best fully fine-planned plan; if the budget stopped the loop, or none was finished, the
GA's plan on the predicted rewards (or, when its finish no longer fits, the reserved plan) is
fine-planned to its end when it predicts more than the best (`_finish`). Those solves count too,
in the last iteration's record.

Every leg solved while a learned prediction stood for it is compared with that prediction before
the model sees it (`LearnedEstimate.observe`): the online, held-out error of the model, which
also calibrates the uncertainty of the predictions made from a guessed start state.
"""

from __future__ import annotations

import time

import numpy as np

from mission.planning.bounds import Bounds
from mission.planning.evolution import IterationRecord, leg_deviation
from mission.planning.rewards import SequenceResult
from mission.wording import counted


class _Candidate:
    """A plan being fine-planned: its sequencing result, how many of its legs are solved, and
    each leg's prediction when the plan was chosen (`planned`: what its MissionPlan reports and
    what the learned model is scored against)."""

    def __init__(self, result, tensors):
        self.result = result
        self.sequence = tuple(result.sequence)
        self.done = _solved_legs(tensors, self.sequence)
        # what the plan was chosen on: its legs' predictions before any of them was solved
        self.planned = [
            tensors.predict_in_plan(self.sequence, j) for j in range(len(self.sequence))
        ]

    @property
    def complete(self) -> bool:
        return self.done == len(self.sequence)

    @property
    def next_chain(self) -> tuple[int, ...]:
        return self.sequence[: self.done + 1]


def evolve_guided(planner, tensors, bar):
    """Runs the loop; returns (plan, history). `planner` supplies sequencing and plan records."""
    settings = planner.scenario.planner
    cache = tensors.cache
    budget = _Budget(tensors, settings.solve_budget(tensors.num_tasks))
    bounds = Bounds(planner, tensors, cache.solves + settings.widening_floor(tensors.num_tasks))
    started, history, best = time.perf_counter(), [], None
    mean_population = None  # the mean GA's last (Bounds keeps the optimistic GAs')
    for iteration in range(1, settings.max_iterations + 1):
        before = cache.solves
        optimistic, bound, stop = bounds.look(best, settings.tolerance)  # refits first
        predicted = float(tensors.leg_rewards(np.array([bound.sequence]))[0].sum())
        if not stop:  # the plan on the predictions: a candidate, and the plan the budget keeps
            mean = planner.sequence(tensors, mean_population)
            mean_population = mean.population
            budget.reserve(mean)
            stop = "" if budget.affords(1) else "budget"
        if stop:
            history.append(
                _record(iteration, tensors, bound, predicted, [], 0, 0, before, started, stop)
            )
            history[-1].wide_bound = optimistic.wide
            break
        candidates = _candidates(planner, optimistic, bound, mean)
        finished, fine_legs, beyond = _fine_plan(
            optimistic, candidates, best, budget, settings.tolerance, settings.xi
        )
        for candidate in finished:
            plan = planner.make_plan(  # with the predictions the plan was chosen on
                tensors,
                candidate.result,
                candidate.planned,
                _legs(tensors, candidate),
                iteration,
            )
            if best is None or plan.fine_reward > best.fine_reward:
                best = plan
        stop = "cap" if iteration == settings.max_iterations else ""
        history.append(
            _record(
                iteration,
                tensors,
                bound,
                predicted,
                finished,
                fine_legs,
                beyond,
                before,
                started,
                stop,
            )
        )
        history[-1].wide_bound = optimistic.wide
        bar.set_postfix_str(f"iteration {iteration}, {counted(cache.solves, 'solve')}")
        bar.update(1)
    before = cache.solves
    if best is None or history[-1].stop == "budget":
        best = _finish(planner, bounds.narrow, best, budget, len(history))
    if cache.solves > before:
        elapsed = time.perf_counter() - started
        history[-1].add_final_solves(cache.solves - before, cache.solves, elapsed)
    best.solves, best.store_hits, best.iterations = cache.solves, cache.store_hits, len(history)
    best.model_error = tensors.estimate.error_summary()
    return best, history


class _Budget:
    """The loop's solves: `limit` more than the cache held at the start, the finish's included.
    The plan reserved is the one the finish can complete: the loop spends a solve only if the
    reserved plan's unsolved legs still fit beside it."""

    def __init__(self, tensors, limit: int):
        self.tensors = tensors
        self.limit = tensors.cache.solves + limit
        self.reserved = None  # a SequenceResult

    def unsolved(self, result) -> int:
        """Legs of `result`'s plan whose prefix is not computed: what finishing it solves."""
        return len(result.sequence) - _solved_legs(self.tensors, result.sequence)

    def reserve(self, result) -> None:
        """Reserves the solves to finish `result` when they fit beside those spent; otherwise the
        plan reserved before stands (its unsolved legs only become fewer)."""
        fits = self.tensors.cache.solves + self.unsolved(result) <= self.limit
        if fits or self.reserved is None:
            self.reserved = result

    def affords(self, solves: int) -> bool:
        """Whether `solves` more leave the reserved plan's finish within the budget."""
        return self.affordable(solves) == solves

    def affordable(self, solves: int) -> int:
        """How many of `solves` more leave the reserved plan's finish within the budget."""
        if self.reserved is None:
            return solves
        left = self.limit - self.tensors.cache.solves - self.unsolved(self.reserved)
        return max(0, min(solves, left))


def _finish(planner, optimistic, best, budget: _Budget, iterations: int):
    """The budget stopped the loop, or no plan was finished: the GA's plan on the predicted
    rewards (solved legs exact), or the reserved plan when that one's finish no longer fits the
    budget, fine-planned to its end if it predicts more than the best plan (always when there is
    none); the better of the two."""
    tensors = optimistic.tensors
    budget.reserve(planner.sequence(tensors))
    result = budget.reserved
    predicted = float(tensors.leg_rewards(np.array([result.sequence]))[0].sum())
    if best is not None and predicted <= best.fine_reward:
        return best
    plan = _fine_plan_to_end(planner, optimistic, result, iterations)
    return plan if best is None or plan.fine_reward > best.fine_reward else best


def _fine_plan_to_end(planner, optimistic, result, iterations: int):
    """The plan of sequencing `result` fine-planned to its end, whatever the budget."""
    tensors = optimistic.tensors
    candidate = _Candidate(result, tensors)
    _fine_plan(optimistic, [candidate], None, None, 0.0, planner.scenario.planner.xi)
    return planner.make_plan(
        tensors, result, candidate.planned, _legs(tensors, candidate), iterations
    )


def _solved_legs(tensors, sequence) -> int:
    """The plan's leading legs whose prefix is computed (exact, no solve needed)."""
    return int(tensors.estimate.prefixes.walk(np.array([sequence]))[0][0])


def _candidates(planner, optimistic, bound, mean) -> list[_Candidate]:
    """The optimistic plan; if planner.candidates > 1, the GA's plan on the predicted rewards
    when that one is distinct and not solved to its end yet; then alternatives (`_alternatives`)
    until the candidates' next legs number planner.batch_legs. (The guided loop always runs the
    GA: the scenario rules refuse the DP with the learned estimate.)"""
    settings, tensors = planner.scenario.planner, optimistic.tensors
    candidates = [_Candidate(bound, tensors)]
    if settings.candidates > 1:
        mean = _Candidate(mean, tensors)
        if mean.sequence != candidates[0].sequence and not mean.complete:
            candidates.append(mean)
    return candidates + _alternatives(bound.population, optimistic, candidates, settings.batch_legs)


def _alternatives(population, optimistic, chosen, count: int) -> list[_Candidate]:
    """The best plans of the optimistic GA's last population (best first) that are not solved to
    their end and whose next leg is no chosen plan's next leg, until the chosen plans' next legs
    number `count`: the legs of one batch, independent of each other."""
    legs = {c.next_chain for c in chosen}
    if len(legs) >= count:
        return []
    tensors = optimistic.tensors
    done = tensors.estimate.prefixes.walk(population)[0]
    out = []
    for sequence, solved in zip(population, done):
        chain = tuple(int(task) for task in sequence[: solved + 1])
        if solved == len(sequence) or chain in legs:
            continue
        plan = tuple(int(task) for task in sequence)
        out.append(_Candidate(SequenceResult(plan, optimistic.value(plan), 0, 0), tensors))
        legs.add(chain)
        if len(legs) == count:
            break
    return out


def _fine_plan(optimistic, candidates, best, budget, tolerance: float, xi: float):
    """Fine-plans the candidates side by side, one batch per depth step; returns (the finished
    candidates, the legs fine-planned, the legs whose predicted arrival was beyond xi). A candidate
    is left once it cannot win (`_can_win`), or when its next leg does not fit the `_Budget` (None:
    no limit) beside those of the candidates before it. Each leg's prediction is kept
    on its candidate, and the learned estimate sees how far the prediction the plan was chosen on
    was off (`LearnedEstimate.observe`)."""
    tensors = optimistic.tensors
    active, finished, fine_legs, beyond = list(candidates), [], 0, 0
    while active:
        for candidate in active:
            if candidate.complete:
                finished.append(candidate)
        active = [
            c
            for c in active
            if not c.complete and _can_win(optimistic, c, best, finished, tolerance)
        ]
        if not active:
            break
        chains = {c.sequence[: c.done + 1]: c for c in active}
        if budget is not None:  # the first candidates' legs (the optimistic plan's first) that fit
            chains = dict(list(chains.items())[: budget.affordable(len(chains))])
            active = [c for c in active if c.sequence[: c.done + 1] in chains]
            if not active:
                break
        predictions = {
            chain: tensors.predict_in_plan(c.sequence, c.done) for chain, c in chains.items()
        }
        tensors.compute_many(list(chains))
        for chain, prediction in predictions.items():
            leg = tensors.entries[chain]
            tensors.estimate.observe(chains[chain].planned[len(chain) - 1], leg)
            beyond += leg_deviation(prediction, leg) > xi
            fine_legs += 1
        for candidate in active:
            candidate.done += 1
    return finished, fine_legs, beyond


def _can_win(optimistic, candidate, best, finished, tolerance: float) -> bool:
    """Whether the candidate's optimistic value (solved legs exact, the rest optimistic) still
    beats the best fine-planned plan's (this iteration's finished candidates included) by more
    than the tolerance: the test the loop stops on, so the optimistic plan always gets a leg."""
    rewards = [best.fine_reward] if best is not None else []
    rewards += [sum(leg.reward for leg in _legs(optimistic.tensors, c)) for c in finished]
    if not rewards:
        return True
    return optimistic.value(candidate.sequence) > max(rewards) * (1 + tolerance)


def _legs(tensors, candidate) -> list:
    return [tensors.entries[candidate.sequence[: j + 1]] for j in range(len(candidate.sequence))]


def _record(
    iteration, tensors, bound, predicted, finished, fine_legs, beyond, before, started, stop
):
    cache = tensors.cache
    fine = [sum(leg.reward for leg in _legs(tensors, c)) for c in finished]
    return IterationRecord(
        iteration=iteration,
        sequence=[tensors.task_ids[i - 1] for i in bound.sequence],
        predicted_reward=predicted,
        fine_reward=max(fine) if fine else None,
        fine_legs=fine_legs,
        beyond_xi=beyond,
        requested=0,
        refinements=0,
        new_solves=cache.solves - before,
        request_solves=0,
        fine_solves=cache.solves - before,
        cumulative_solves=cache.solves,
        wall_s=time.perf_counter() - started,
        optimistic_reward=float(bound.reward),
        optimism=tensors.estimate.optimism,
        candidates=len(finished),
        model_legs=tensors.estimate.model.legs,
        stop=stop,
    )
