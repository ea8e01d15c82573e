"""The chain store's vectorised scores are the prediction rule of docs/method.md, section 4.3.

`ChainStore.leg_rewards` (the suffix-trie gather the GA scores populations with) must give, for
every leg of every partial plan, exactly the reward that the rule gives leg by leg. Two references:
`EffectivenessTensors.predict_in_plan` (the planner's own rule) and `rule_4_3` below, written from
the method's text on the store's entries alone (no `deepest` index, no trie), so that a mistake
shared by the store's index and the planner would still show. Stores are random (fixed seeds):
chains of 1 to K + 2 tasks, with and without their prefixes, and whole fine-planned plans with
theirs; some of them failed solves (worth 0 whatever their reward field says); built up while
being scored (the trie is rebuilt on add).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from mission.legs.cache import LegCache
from mission.legs.solver import TransferSolver
from mission.planning.chain_store import ChainStore, leg_value
from mission.planning.tensors import EffectivenessTensors
from mission.scenario.loading import load_scenario
from tests.fake_legs import rest_to_rest_leg

NUM_TASKS = 6


@pytest.fixture(scope="module")
def cache():
    """A leg cache over table1's first six tasks; nothing is solved (the entries are fakes)."""
    full = load_scenario("table1")
    scenario = full.replace(tasks=full.tasks[:NUM_TASKS])
    return LegCache(scenario, solver=TransferSolver(scenario))


def fake_leg(cache, task_index: int, rng, *, failed: bool = False):
    """A fake leg into task `task_index` (1..M) with a random duration, so a distinct reward.

    A failed leg keeps its nonzero reward field: the rule must read leg_value (0), not reward."""
    scenario = cache.scenario
    x0 = cache.solver.start_state()
    task_id = scenario.task_ids[task_index - 1]
    leg = rest_to_rest_leg(scenario, x0, task_id, float(rng.uniform(10.0, 80.0)), knots=5)
    return dataclasses.replace(leg, success=False, status="Infeasible") if failed else leg


def rule_4_3(store: ChainStore, sequence, j: int) -> float:
    """docs/method.md 4.3, from the entries in the order they were added (dicts keep it)."""
    K, entries, prefix = store.order, store.entries, tuple(sequence[: j + 1])
    # 1. the longest computed chain of length >= K + 1 that ends the prefix
    for length in range(len(prefix), K, -1):
        if prefix[-length:] in entries:
            return leg_value(entries[prefix[-length:]])
    window = prefix[-(K + 1) :]
    # 2. the window itself, else the deepest computed chain ending with it (the first one added
    #    of the greatest length); a window of one task is the leg from X0: nothing ends with it
    if window in entries:
        return leg_value(entries[window])
    if len(window) >= 2:
        deeper = [c for c in entries if len(c) > len(window) and c[-len(window) :] == window]
        if deeper:
            longest = max(len(c) for c in deeper)
            return leg_value(entries[next(c for c in deeper if len(c) == longest)])
    # 3. the longest computed proper suffix of the window of length >= 2
    for length in range(len(window) - 1, 1, -1):
        if window[-length:] in entries:
            return leg_value(entries[window[-length:]])
    # 4. the geometric estimate of the leg s_j-1 -> s_j (row 0: from X0)
    return float(store.geometric[prefix[-2] if j else 0, prefix[-1]])


def random_chain(rng, order: int) -> tuple[int, ...]:
    length = int(rng.integers(1, order + 3))  # 1 .. K + 2
    return tuple(int(t) + 1 for t in rng.permutation(NUM_TASKS)[:length])


def random_plans(rng, count: int) -> list[np.ndarray]:
    """Partial plans (P, n) for every n = 1..M, distinct tasks per row."""
    return [
        np.array([rng.permutation(NUM_TASKS)[:n] + 1 for _ in range(count)])
        for n in range(1, NUM_TASKS + 1)
    ]


def assert_scores_follow_the_rule(tensors: EffectivenessTensors, plans) -> set[str]:
    """leg_rewards == rule_4_3 == predict_in_plan, exactly; returns the sources seen."""
    sources = set()
    for sequences in plans:
        scores = tensors.store.leg_rewards(sequences)
        assert scores.shape == sequences.shape
        for plan, row in zip(sequences, scores):
            plan = tuple(int(t) for t in plan)
            expected = [rule_4_3(tensors.store, plan, j) for j in range(len(plan))]
            planner = [tensors.predict_in_plan(plan, j) for j in range(len(plan))]
            np.testing.assert_array_equal(row, expected, err_msg=f"plan {plan}")
            np.testing.assert_array_equal(row, [p.reward for p in planner], err_msg=f"{plan}")
            sources |= {p.source for p in planner}
    return sources


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_leg_rewards_follow_the_prediction_rule_on_random_stores(cache, order, seed):
    rng = np.random.default_rng(100 * order + seed)
    tensors = EffectivenessTensors(cache, order)
    store = tensors.store
    plans = random_plans(rng, 40)
    sources, failed_read = set(), False
    for _ in range(4):  # grow the store and score it after every batch
        chains = [random_chain(rng, order) for _ in range(8)]
        chains.append(tuple(int(t) + 1 for t in rng.permutation(NUM_TASKS)))  # a fine plan
        for chain in chains:
            with_prefixes = rng.random() < 0.5 or len(chain) == NUM_TASKS  # as computed, or alone
            for length in range(1 if with_prefixes else len(chain), len(chain) + 1):
                failed = rng.random() < 0.2
                store.add(chain[:length], fake_leg(cache, chain[length - 1], rng, failed=failed))
        sources |= assert_scores_follow_the_rule(tensors, plans)
        failed_read |= bool((store.leg_rewards(plans[-1]) == 0).any())
    assert store.entries and any(not leg.success for leg in store.entries.values())
    # the random stores exercise every branch of the rule (order 1 has no lower order), failed
    # legs included
    assert sources == {"computed", "deeper", "geometric"} | ({"lower"} if order > 1 else set())
    assert failed_read


def test_every_rule_is_taken_on_a_hand_made_store(cache):
    """K = 2, one plan per rule (numbered in the comments, one per leg), each value named."""
    rng = np.random.default_rng(7)
    tensors = EffectivenessTensors(cache, 2)
    store = tensors.store
    legs = {}
    for chain in [(1,), (1, 2), (1, 2, 3), (1, 2, 3, 4), (5, 6, 4), (2, 6), (4, 3, 5, 2)]:
        legs[chain] = fake_leg(cache, chain[-1], rng)
        store.add(chain, legs[chain])
    value = {chain: leg_value(leg) for chain, leg in legs.items()}
    plans = {
        (1, 2, 3, 4): [value[(1,)], value[(1, 2)], value[(1, 2, 3)], value[(1, 2, 3, 4)]],  # 1
        (5, 6, 4): [store.geometric[0, 5], store.geometric[5, 6], value[(5, 6, 4)]],  # 4, 4, 1
        (3, 5, 2): [store.geometric[0, 3], store.geometric[3, 5], value[(4, 3, 5, 2)]],  # 4, 4, 2
        (4, 5, 2, 6): [*store.geometric[[0, 4, 5], [4, 5, 2]], value[(2, 6)]],  # 4, 4, 4, 3
    }
    for plan, expected in plans.items():
        np.testing.assert_array_equal(store.leg_rewards(np.array([plan]))[0], expected)
        assert [rule_4_3(store, plan, j) for j in range(len(plan))] == expected
        assert [tensors.predict_in_plan(plan, j).reward for j in range(len(plan))] == expected


def test_geometric_estimates_where_nothing_is_stored():
    rng = np.random.default_rng(3)
    geometric = rng.uniform(1.0, 100.0, (NUM_TASKS + 1, NUM_TASKS + 1))
    for order in (1, 2, 3):
        store = ChainStore(NUM_TASKS, order, geometric)
        for sequences in random_plans(rng, 20):
            previous = np.zeros_like(sequences)
            previous[:, 1:] = sequences[:, :-1]
            np.testing.assert_array_equal(
                store.leg_rewards(sequences), geometric[previous, sequences]
            )
        # the estimates can be replaced (the evolution refits them) and the scores follow
        store.set_geometric(2 * geometric)
        plans = np.array([rng.permutation(NUM_TASKS) + 1 for _ in range(10)])
        previous = np.concatenate([np.zeros((10, 1), int), plans[:, :-1]], axis=1)
        np.testing.assert_array_equal(store.leg_rewards(plans), 2 * geometric[previous, plans])


def test_deepest_is_the_first_stored_chain_of_the_greatest_length(cache):
    rng = np.random.default_rng(4)
    store = ChainStore(NUM_TASKS, 1, np.zeros((NUM_TASKS + 1, NUM_TASKS + 1)))
    first, second = fake_leg(cache, 3, rng), fake_leg(cache, 3, rng)
    store.add((1, 2, 3), first)
    store.add((4, 2, 3), second)  # as long: the first one stays
    assert store.deepest == {(2, 3): (1, 2, 3)}  # no (3,): that suffix is the leg from X0
    assert store.leg_rewards(np.array([[2, 3]]))[0, 1] == leg_value(first)
    store.add((5, 1, 2, 3), fake_leg(cache, 3, rng))  # longer: replaces it for every suffix
    store.add((6, 4, 2, 3), fake_leg(cache, 3, rng))  # as long again: the first one stays
    assert store.deepest == {(2, 3): (5, 1, 2, 3), (1, 2, 3): (5, 1, 2, 3), (4, 2, 3): (6, 4, 2, 3)}
    assert store.leg_rewards(np.array([[2, 3]]))[0, 1] == leg_value(store.entries[(5, 1, 2, 3)])
    store.add((2, 3), fake_leg(cache, 3, rng, failed=True))  # the window itself wins, even failed
    assert store.leg_rewards(np.array([[2, 3]]))[0, 1] == 0.0
    assert store.deepest[(2, 3)] == (5, 1, 2, 3)


def test_leg_value_is_the_reward_of_a_solved_leg_and_zero_for_a_failed_one(cache):
    rng = np.random.default_rng(5)
    leg = fake_leg(cache, 2, rng)
    assert leg_value(leg) == leg.reward > 0
    assert leg_value(dataclasses.replace(leg, success=False)) == 0.0


def test_all_chains_of_a_small_exhaustive_store_score_as_the_dense_rule(cache):
    """Every chain up to K + 1 stored (the exhaustive tensor), K = 2: every plan's legs read their
    own window, so the score is the window's entry, for every permutation of four of the tasks."""
    rng = np.random.default_rng(6)
    tensors = EffectivenessTensors(cache, 2)
    for chain in tensors.valid_chains():
        tensors.store.add(chain, fake_leg(cache, chain[-1], rng, failed=rng.random() < 0.1))
    plans = np.array(list(itertools.permutations(range(1, NUM_TASKS + 1), 4)))
    scores = tensors.store.leg_rewards(plans)
    for plan, row in zip(plans, scores):
        windows = [tuple(plan[max(0, j - 2) : j + 1]) for j in range(4)]
        assert list(row) == [leg_value(tensors.entries[w]) for w in windows]
