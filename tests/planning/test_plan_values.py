"""The prefix trie of computed chains (mission/planning/plan_values.py): which leading legs of a
plan are exact, the node its next leg starts from, and the exact rewards, for many plans at once
(docs/method.md, section 4.4)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from mission.planning.plan_values import PrefixIndex


def leg(reward: float, success: bool = True):
    return SimpleNamespace(reward=reward, success=success)


def tensors_with(entries: dict, num_tasks: int = 4):
    return SimpleNamespace(entries=dict(entries), num_tasks=num_tasks)


def test_a_trie_without_chains_knows_no_leg():
    index = PrefixIndex(tensors_with({}))
    exact, node, values = index.walk(np.array([[1, 2, 3, 4], [4, 3, 2, 1]]))
    assert exact.tolist() == [0, 0] and node.tolist() == [0, 0]
    assert not values.any()


def test_exact_legs_are_the_computed_prefix_and_stop_where_the_plan_leaves_it():
    tensors = tensors_with({(1,): leg(10.0), (1, 2): leg(9.0), (3,): leg(8.0)})
    index = PrefixIndex(tensors)
    tensors.entries[(1, 2, 4)] = leg(7.0, success=False)  # computed later, unreachable: worth 0
    plans = np.array([[1, 2, 4, 3], [1, 2, 3, 4], [3, 1, 2, 4], [2, 1, 3, 4], [1, 3, 2, 4]])
    exact, node, values = index.walk(plans)
    assert exact.tolist() == [3, 2, 1, 0, 1]
    chains = [index.chains[i] for i in node]
    assert chains == [(1, 2, 4), (1, 2), (3,), (), (1,)]
    np.testing.assert_array_equal(
        values,
        [[10, 9, 0, 0], [10, 9, 0, 0], [8, 0, 0, 0], [0, 0, 0, 0], [10, 0, 0, 0]],
    )
    # (3, 1) is not computed, so (3, 1, 2) cannot be exact even though (1, 2) is.
    _, path, _ = index.walk(plans, nodes=True)
    sink = index.sink
    assert path[2].tolist() == [0, index.ids[(3,)], sink, sink, sink]
    assert path[0].tolist() == [0, index.ids[(1,)], index.ids[(1, 2)], index.ids[(1, 2, 4)], sink]


def test_a_chain_whose_prefix_is_missing_is_not_in_the_trie():
    index = PrefixIndex(tensors_with({(2, 3): leg(5.0)}))
    exact, node, _ = index.walk(np.array([[2, 3, 1, 4]]))
    assert exact.tolist() == [0] and node.tolist() == [0]
    assert (2, 3) not in index.ids
