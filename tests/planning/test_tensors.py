"""Sparse tensor storage: the vectorised scores the GA uses equal the per-leg prediction rule, the
dense views equal the sparse ones where they fit, and high orders neither allocate nor solve
more than the entries asked for."""

from __future__ import annotations

import numpy as np
import pytest

from mission.planning.genetic import genetic_algorithm
from mission.planning.planner import MissionPlanner, SolveBudgetError
from mission.planning.rewards import DenseLegRewards, sequence_rewards
from mission.planning.tensors import (
    DenseTensorTooLarge,
    EffectivenessTensors,
    exhaustive_chain_count,
)
from tests.planning.test_planner import make_cache, small_scenario


def _partly_computed(num_tasks: int, order: int, seed: int = 0) -> EffectivenessTensors:
    """Tensors with a random mix of short, order-K and long (fine-planning) chains computed."""
    rng = np.random.default_rng(seed)
    tensors = EffectivenessTensors(make_cache(small_scenario(num_tasks)), order=order)
    for _ in range(12):
        chain = tuple(
            int(t) + 1 for t in rng.permutation(num_tasks)[: rng.integers(1, num_tasks + 1)]
        )
        tensors.compute(chain)
    return tensors


@pytest.mark.parametrize("order", [1, 2, 3])
def test_vectorised_leg_rewards_follow_the_prediction_rule_leg_by_leg(order):
    tensors = _partly_computed(6, order)
    rng = np.random.default_rng(1)
    plans = np.array([rng.permutation(6) + 1 for _ in range(200)])
    scores = tensors.leg_rewards(plans)
    for plan, row in zip(plans, scores):
        expected = [tensors.predict_in_plan(tuple(plan), j).reward for j in range(6)]
        np.testing.assert_array_equal(row, expected)
    sources = {tensors.predict_in_plan(tuple(p), j).source for p in plans for j in range(6)}
    assert {"computed", "geometric"} <= sources  # the mix exercises more than one rule


def test_sparse_scores_equal_the_dense_tensor_when_no_chain_is_longer_than_the_order():
    tensors = EffectivenessTensors(make_cache(small_scenario(5)), order=2)
    for chain in [(1,), (1, 2), (1, 2, 3), (4, 2, 3), (5, 3), (2, 4, 1)]:
        tensors.compute(chain)
    plans = np.array([np.random.default_rng(s).permutation(5) + 1 for s in range(100)])
    dense = DenseLegRewards(tensors.reward_tensor())
    np.testing.assert_array_equal(tensors.leg_rewards(plans), dense.leg_rewards(plans))
    np.testing.assert_array_equal(
        sequence_rewards(tensors, plans), sequence_rewards(tensors.reward_tensor(), plans)
    )
    ga = dict(population=30, generations=40, seed=3)
    assert genetic_algorithm(tensors, **ga) == genetic_algorithm(tensors.reward_tensor(), **ga)


def test_order_ten_tensors_store_only_what_is_computed_and_refuse_dense_views():
    scenario = small_scenario(10)
    tensors = EffectivenessTensors(make_cache(scenario), order=10)
    tensors.compute((3, 1, 4, 10, 5, 9, 2, 6, 8, 7))
    assert len(tensors.entries) == 10 and tensors.cache.solves == 10
    with pytest.raises(DenseTensorTooLarge, match=r"K = 10 needs \(M\+1\)\^\(K\+1\)"):
        tensors.reward_tensor()
    plans = np.array([np.random.default_rng(s).permutation(10) + 1 for s in range(50)])
    assert tensors.leg_rewards(plans).shape == (50, 10)
    assert exhaustive_chain_count(10, 10) == sum(
        np.prod(range(10 - n + 1, 11), dtype=np.int64) for n in range(1, 11)
    )


def test_evolution_runs_at_every_order_up_to_the_number_of_tasks():
    scenario = small_scenario(6)
    for order in (1, 4, 6):
        cache = make_cache(scenario)
        plan = MissionPlanner(
            scenario, method="evolution", order=order, progress=False, cache=cache
        ).plan()
        assert sorted(plan.sequence) == scenario.task_ids
        assert plan.solves == cache.solves == len(set(cache.solver.calls))
        assert plan.history[-1].cumulative_solves == plan.solves


def test_exhaustive_tensor_states_its_count_and_refuses_above_max_solves():
    import dataclasses

    scenario = small_scenario(6)
    scenario = scenario.replace(planner=dataclasses.replace(scenario.planner, max_solves=100))
    cache = make_cache(scenario)
    planner = MissionPlanner(scenario, method="tensor", order=3, progress=False, cache=cache)
    assert planner.exhaustive_solves() == 6 + 30 + 120 + 360
    with pytest.raises(SolveBudgetError, match="needs 516 solves, above max_solves = 100"):
        planner.plan()
    assert cache.solves == 0  # refused before starting


def test_the_dense_state_tensor_holds_the_spatial_vehicles_twelve_states():
    from mission.legs.cache import LegCache
    from mission.scenario.loading import load_scenario

    debris3d = load_scenario("debris3d")
    scenario = debris3d.replace(tasks=debris3d.tasks[:3])
    tensors = EffectivenessTensors(LegCache(scenario), order=2)  # predictions only: no solve
    states = tensors.state_tensor()
    assert states.shape == (4, 4, 4, 12)
    np.testing.assert_array_equal(states[0, 0, 2], tensors.predict((2,)).state)
    assert tensors.cache.solves == 0
