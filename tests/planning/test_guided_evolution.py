"""The guided evolution (planner.estimate = learned) on the stub leg solver: its scores are its
predictions leg by leg, exact along computed prefixes; it stops on its bound or its budget with a
fully fine-planned plan; and it matches the exhaustive tensor with fewer solves."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mission.planning.bounds import OptimisticRewards
from mission.planning.planner import MissionPlanner
from mission.planning.tensors import EffectivenessTensors
from tests.planning.test_planner import make_cache, small_scenario


def _learned_tensors(num_tasks: int, computed: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    tensors = EffectivenessTensors(make_cache(small_scenario(num_tasks)), 2, estimate="learned")
    for _ in range(computed):
        chain = tuple(
            int(t) + 1 for t in rng.permutation(num_tasks)[: rng.integers(1, num_tasks + 1)]
        )
        tensors.compute(chain)
    tensors.refit_estimate()
    return tensors


@pytest.mark.parametrize("computed", [0, 3, 12])
def test_scores_are_the_predictions_leg_by_leg_and_exact_along_computed_prefixes(computed):
    tensors = _learned_tensors(6, computed)
    rng = np.random.default_rng(1)
    plans = np.array([rng.permutation(6) + 1 for _ in range(100)])
    scores = tensors.leg_rewards(plans)
    optimistic = OptimisticRewards(tensors).leg_rewards(plans)
    for plan, row, bound in zip(plans, scores, optimistic):
        plan = tuple(int(t) for t in plan)
        predictions = [tensors.predict_in_plan(plan, j) for j in range(6)]
        np.testing.assert_allclose(row, [p.reward for p in predictions], rtol=0, atol=1e-12)
        for j, p in enumerate(predictions):
            if plan[: j + 1] in tensors.entries:  # the prefix as flown: the fine reward
                assert p.source == "computed"
                assert row[j] == tensors.entries[plan[: j + 1]].reward == bound[j]
            else:
                assert bound[j] >= row[j]


def test_it_stops_on_its_bound_with_a_fine_planned_plan():
    scenario = small_scenario(6, solves_per_task=20.0)
    plan = MissionPlanner(
        scenario, method="evolution", progress=False, cache=make_cache(scenario)
    ).plan()
    last = plan.history[-1]
    assert last.stop == "bound"
    assert last.optimistic_reward <= plan.fine_reward * (1 + scenario.planner.tolerance)
    assert plan.fine_reward == max(r.fine_reward for r in plan.history if r.fine_reward)
    assert len(plan.legs) == 6 and plan.iterations == len(plan.history)


@pytest.mark.parametrize(
    "budget",
    [
        {"solves_per_task": 1.2},  # 6 tasks at 1.2
        {"solves_per_task": 2.0, "budget_tasks": 2, "solves_per_later_task": 1.0},  # 2 x 2 + 4 x 1
    ],
)
def test_it_keeps_to_its_solve_budget(budget):
    scenario = small_scenario(6, tolerance=0.0, **budget)
    assert scenario.planner.solve_budget(6) == 8
    cache = make_cache(scenario)
    plan = MissionPlanner(scenario, method="evolution", progress=False, cache=cache).plan()
    # the budget (8) holds the finish's solves too: the loop stops while they still fit
    assert plan.solves <= 8
    assert len(plan.legs) == 6 and all(leg.success for leg in plan.legs)
    assert plan.history[-1].stop == "budget"
    assert plan.history[-1].cumulative_solves == plan.solves  # a finish's solves recorded too


def test_it_is_deterministic_and_matches_the_exhaustive_tensor_with_fewer_solves():
    scenario = small_scenario(7)
    runs = [
        MissionPlanner(scenario, method=m, progress=False, cache=make_cache(scenario)).plan()
        for m in ("evolution", "evolution", "tensor")
    ]
    assert runs[0].sequence == runs[1].sequence
    assert runs[0].fine_reward == runs[1].fine_reward and runs[0].solves == runs[1].solves
    assert runs[0].fine_reward >= 0.99 * runs[2].fine_reward
    assert runs[0].solves <= 0.2 * runs[2].solves


def test_the_uncertainty_is_calibrated_on_the_errors_of_the_model_as_fitted_now():
    """An early, overconfident fit's errors (50 of its standard deviations) must not stay in the
    next fit's calibration: a layout's context uncertainty was scaled 57x that way for the whole
    run. A refit keeps the last scale only until its own predictions have MIN_CALIBRATION errors
    (so the next bound is not on deviations known to be too narrow); then its errors alone count."""
    from mission.planning.estimates import MIN_CALIBRATION
    from mission.planning.predicted_legs import Prediction

    tensors = _learned_tensors(6, 12)
    estimate = tensors.estimate
    legs = [leg for leg in tensors.entries.values() if leg.success]

    def observe(z: float) -> None:
        for leg in legs[:MIN_CALIBRATION]:
            scale = estimate.scales["context"]  # the model states 0.1 s, scaled by this
            toa = leg.toa + z * 0.1
            guess = Prediction(leg.arrival_state, 0.0, toa, "context", (1,), 0.1 * scale, scale)
            estimate.observe(guess, leg)

    observe(50.0)
    assert estimate.scales["context"] == pytest.approx(50.0)
    new = next(c for c in ((6, 5, 3), (6, 4), (6, 3)) if c not in tensors.entries)
    tensors.compute(new)  # one more leg: the next refit is another fit
    tensors.refit_estimate()
    assert estimate.scales["context"] == pytest.approx(50.0)  # until the new fit has errors
    observe(2.0)
    assert estimate.scales["context"] == pytest.approx(2.0)


def test_a_wider_batch_fine_plans_distinct_legs_side_by_side(monkeypatch):
    """planner.batch_legs = 2: every fine-planning step solves at least two distinct legs while
    two candidates can still win, so that two workers have work; the plan is still complete."""
    scenario = small_scenario(6, batch_legs=2, solves_per_task=20.0)
    batches = []
    compute_many = EffectivenessTensors.compute_many

    def recording(self, chains):
        batches.append(list(chains))
        return compute_many(self, chains)

    monkeypatch.setattr(EffectivenessTensors, "compute_many", recording)
    plan = MissionPlanner(
        scenario, method="evolution", progress=False, cache=make_cache(scenario)
    ).plan()
    assert len(plan.legs) == 6 and sorted(plan.sequence) == sorted(scenario.task_ids)
    assert len(batches[0]) == 2 and len(set(batches[0])) == 2
    assert batches[0][0][:-1] == batches[0][1][:-1] == ()  # both from the start: independent
    assert all(len(set(batch)) == len(batch) for batch in batches)


def test_a_restarted_ga_stops_sooner_on_the_same_predictions():
    """From the second iteration on, each GA starts from its last population and stops after
    planner.ga.restart_stall_generations without gain: on unchanged predictions it keeps its
    plan and runs fewer generations."""
    scenario = small_scenario(7)
    planner = MissionPlanner(
        scenario, method="evolution", progress=False, cache=make_cache(scenario)
    )
    tensors = _learned_tensors(7, 12)
    first = planner.sequence(tensors)
    again = planner.sequence(tensors, first.population)
    assert again.reward >= first.reward
    assert again.generations < first.generations
    assert scenario.planner.ga.restart_stall_generations <= again.generations


def test_on_the_budget_the_plan_predicted_best_is_finished_when_it_beats_the_best():
    """When the budget stops the loop, the GA's plan on the predicted rewards is fine-planned to
    its end if it predicts more than the best finished plan (a plan the loop found but could not
    finish is not lost), and left alone if it does not (no solve spent)."""
    from mission.planning.guided_evolution import _Budget, _finish

    tensors = _learned_tensors(6, 12)
    planner = MissionPlanner(
        small_scenario(6), method="evolution", progress=False, cache=tensors.cache
    )
    order = (1, 2, 3, 4, 5, 6)
    predictions = [tensors.predict_in_plan(order, j) for j in range(6)]
    legs = [tensors.compute(order[: j + 1]) for j in range(6)]
    finished = planner.make_plan(tensors, planner.sequence(tensors), predictions, legs, 1)
    poor = dataclasses.replace(finished, fine_reward=1e-3)
    plan = _finish(planner, OptimisticRewards(tensors), poor, _Budget(tensors, 6), 3)
    assert plan is not poor and plan.fine_reward > poor.fine_reward
    assert len(plan.legs) == 6 and all(leg.success for leg in plan.legs)
    rich, solves = dataclasses.replace(finished, fine_reward=1e9), tensors.cache.solves
    assert _finish(planner, OptimisticRewards(tensors), rich, _Budget(tensors, 6), 3) is rich
    assert tensors.cache.solves == solves


def test_the_finish_keeps_to_the_plan_reserved_when_a_new_one_no_longer_fits():
    """The budget reserves the solves to finish one plan; a plan predicted later that needs more
    than the budget has left does not take the reserve: the reserved plan is finished instead,
    and the budget holds."""
    from mission.planning.guided_evolution import _Budget

    tensors = _learned_tensors(6, 0)
    planner = MissionPlanner(
        small_scenario(6), method="evolution", progress=False, cache=tensors.cache
    )
    budget = _Budget(tensors, 7)
    first = planner.sequence(tensors)
    budget.reserve(first)
    assert budget.reserved is first and budget.unsolved(first) == 6
    assert budget.affords(1) and not budget.affords(2)
    tensors.compute((6,))  # two legs of another plan (more than the budget allowed: a test)
    tensors.compute((6, 5))
    other = dataclasses.replace(first, sequence=(6, 5, 1, 2, 3, 4))
    budget.reserve(other)  # 2 spent and its 4 unsolved legs fit in 7
    assert budget.reserved is other and budget.unsolved(other) == 4
    late = dataclasses.replace(first, sequence=(1, 2, 3, 4, 5, 6))  # 2 + 6 > 7
    budget.reserve(late)
    assert budget.reserved is other and budget.affords(1) and not budget.affords(2)


def test_the_context_spread_pools_the_toa_spread_across_histories():
    """A context prediction starts from one history's arrival at its task, not the plan's own:
    the spread is the pooled TOA deviation of the legs that share their last three tasks and
    differ before them (docs/method.md 4.4); failed legs say nothing of it."""
    from types import SimpleNamespace

    from mission.planning.estimates import context_spread

    def leg(toa, success=True):
        return SimpleNamespace(toa=toa, success=success)

    entries = {(1, 2, 3): leg(10.0), (4, 1, 2, 3): leg(12.0), (5, 4, 1, 2, 3): leg(14.0)}
    entries.update({(2, 3, 4): leg(20.0), (1, 2, 3, 4): leg(21.0), (9, 3, 4): leg(99.0)})
    entries[(6, 2, 3, 4)] = leg(500.0, success=False)
    # groups (1, 2, 3): 10, 12, 14 (squares 8, 2 dof); (2, 3, 4): 20, 21 (0.5, 1 dof)
    assert context_spread(entries) == pytest.approx(np.sqrt(8.5 / 3))
    assert context_spread({(1, 2): leg(5.0), (3, 1, 2): leg(9.0)}) == 0.0  # no shared (p, a, b)


def test_the_wide_bound_widens_the_context_legs_only():
    """The wide optimistic rewards hold the spread on the table's (context) legs: never below
    the narrow ones, equal on exact legs and on the first leg after them (from a solved arrival),
    above them somewhere once the spread is known."""
    tensors = _learned_tensors(6, 40)
    assert tensors.estimate.context_spread > 0
    rng = np.random.default_rng(2)
    plans = np.array([rng.permutation(6) + 1 for _ in range(200)])
    narrow = OptimisticRewards(tensors).leg_rewards(plans)
    wide = OptimisticRewards(tensors, wide=True).leg_rewards(plans)
    assert np.all(wide >= narrow - 1e-12)
    for plan, n, w in zip(plans, narrow, wide):
        exact = tensors.estimate.prefixes.walk(plan[None])[0][0]
        np.testing.assert_array_equal(w[: exact + 1], n[: exact + 1])
    assert np.any(wide > narrow + 1e-9)


def test_the_loop_stops_on_its_bound_only_when_the_wide_look_agrees(monkeypatch):
    """Where the narrow bound is reached the loop looks again with the context spread and goes
    on if that bound is not reached: the plan is never worse than with the narrow look alone,
    and a stop on the bound is a stop on the wide bound once the spread is known (the second
    look alone: no widened one)."""
    from mission.planning import estimates

    scenario = small_scenario(7, solves_per_task=20.0, widen_below=0.0)

    def plan():
        return MissionPlanner(
            scenario, method="evolution", progress=False, cache=make_cache(scenario)
        ).plan()

    both = plan()
    monkeypatch.setattr(estimates, "context_spread", lambda entries: 0.0)
    narrow_only = plan()
    assert both.fine_reward >= narrow_only.fine_reward
    assert both.solves >= narrow_only.solves
    assert not any(r.wide_bound for r in narrow_only.history)
    assert both.history[-1].stop == "bound" and both.history[-1].wide_bound


def test_a_bound_reached_below_widen_below_is_looked_at_again_with_a_doubled_optimism():
    """A bound reached with fewer solves than planner.widen_below per task doubles the optimism
    and looks again (docs/method.md 5.6): the loop goes on past the bound it stopped on, to a
    plan no worse, each look starting from planner.optimism, and stops on a bound only once
    the floor is reached or the widest look (MAX_WIDENINGS doublings) agrees."""
    from mission.planning.bounds import MAX_WIDENINGS, WIDENING

    def plan(widen_below):
        scenario = small_scenario(7, solves_per_task=20.0, widen_below=widen_below)
        return MissionPlanner(
            scenario, method="evolution", progress=False, cache=make_cache(scenario)
        ).plan()

    stopped = plan(0.0)
    assert stopped.history[-1].stop == "bound"
    assert {r.optimism for r in stopped.history} == {1.0}
    floor = stopped.solves // 7 + 1  # per task: above what the bound stopped at
    widened = plan(float(floor))
    assert widened.solves > stopped.solves
    assert widened.fine_reward >= stopped.fine_reward
    ks = [r.optimism for r in widened.history]
    assert max(ks) > 1.0 and set(ks) <= {WIDENING**n for n in range(MAX_WIDENINGS + 1)}
    for r in widened.history:
        if r.stop == "bound":
            assert r.cumulative_solves >= 7 * floor or r.optimism == WIDENING**MAX_WIDENINGS


def test_a_context_row_starts_from_the_deepest_chain_ending_at_its_first_task():
    """A table row (p, a) with no computed chain ending with (p, a) starts from the model's
    arrival at a predicted from the state at p: the arrival of the deepest computed chain ending
    at p (the first of that length), not the leg from the rest start X0 (docs/method.md 4.4)."""
    tensors = _learned_tensors(7, 12, seed=3)
    estimate = tensors.estimate
    entries = list(tensors.entries)
    for p, chain in estimate.deepest_at.items():
        longest = max(len(c) for c in entries if c[-1] == p and len(c) > 1)
        assert chain == next(c for c in entries if c[-1] == p and len(c) == longest)
    rows = [
        (p, a)
        for p in estimate.deepest_at
        for a in range(1, 8)
        if a != p and estimate._known_chain(p, a) is None
    ]
    assert rows
    starts = estimate._row_starts(rows)
    for (p, a), start in zip(rows, starts):
        origin = tensors.entries[estimate.deepest_at[p]].arrival_state
        expected = estimate.model.features(origin[None], tensors.positions[[a]])[1][0]
        np.testing.assert_allclose(start, expected)


def test_the_plan_reports_the_predictions_it_was_chosen_on(monkeypatch):
    """Its predicted reward, sources and deviations are its legs' predictions when the plan was
    chosen (before its legs were solved), as the tensor method's are: not each leg's prediction
    from the solved arrival before it, which is closer to the fine reward than the plan was."""
    from mission.planning import guided_evolution

    chosen = {}
    original = guided_evolution._Candidate.__init__

    def recording(self, result, tensors):
        original(self, result, tensors)
        chosen.setdefault(self.sequence, []).append(list(self.planned))

    monkeypatch.setattr(guided_evolution._Candidate, "__init__", recording)
    from mission.scenario.loading import load_scenario

    table1 = load_scenario("table1")  # real legs: the stub's plans are all chosen unfitted
    scenario = table1.replace(tasks=[table1.task(i) for i in (3, 6, 7, 8)])
    ids = list(scenario.task_ids)
    plan = MissionPlanner(scenario, method="evolution", progress=False).plan()
    assert "context" in plan.sources  # chosen on the fitted model, its later legs' starts unsolved
    candidates = chosen[tuple(ids.index(t) + 1 for t in plan.sequence)]
    assert any(
        plan.predicted_reward == sum(p.reward for p in planned)
        and plan.sources == [p.source for p in planned]
        for planned in candidates
    )
