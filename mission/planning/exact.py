"""Exact sequencing on a leg-reward model (`mission.planning.rewards`): dynamic programming over
(visited set, last K tasks) for ``M <= MAX_DP_TASKS`` (14), and brute-force enumeration
(``M <= 9``). The tests and benchmarks verify the genetic algorithm against them.
"""

from __future__ import annotations

import itertools

import numpy as np

from mission.planning.rewards import SequenceResult, leg_reward_model, total_rewards
from mission.scenario.planner_rules import MAX_DP_TASKS

MAX_BRUTE_FORCE_TASKS = 9


def _dp_backward(
    W: np.ndarray, tasks: int, order: int, position: np.ndarray, layers: list[np.ndarray]
) -> list[np.ndarray]:
    """Backward value-to-go recursion; returns the smallest optimal next task per state.

    A layer-``n`` state is (mask with ``n`` bits, last ``K`` path entries as a C-order
    flat index over ``(M + 1,) * K``); next tasks are tried in increasing id order.
    """
    side, states, rest = tasks + 1, (tasks + 1) ** order, (tasks + 1) ** (order - 1)
    value_next = np.zeros((1, states))
    choices: list[np.ndarray] = [np.empty(0)] * tasks
    for layer in range(tasks - 1, -1, -1):
        masks = layers[layer]
        best = np.full((masks.size, states), -np.inf)
        choice = np.zeros((masks.size, states), dtype=np.int8)
        tail_values = value_next.reshape(-1, rest, side)
        for task in range(1, tasks + 1):
            bit = 1 << (task - 1)
            rows = np.flatnonzero((masks & bit) == 0)
            tail = tail_values[position[masks[rows] | bit], :, task]
            legs = W[..., task].reshape(side, rest)
            candidate = (legs[None, :, :] + tail[:, None, :]).reshape(rows.size, states)
            better = candidate > best[rows]
            best[rows] = np.where(better, candidate, best[rows])
            choice[rows] = np.where(better, task, choice[rows])
        value_next = best
        choices[layer] = choice
    return choices


def dynamic_programming(W: np.ndarray) -> SequenceResult:
    """Exact optimum by dynamic programming over (visited set, last ``K`` tasks).

    Costs about ``M * 2**(M - 1) * (M + 1)**K`` vectorised operations and
    ``2**M * (M + 1)**K`` bytes, so it takes ``M <= MAX_DP_TASKS`` (14). Ties: among sequences
    whose DP value (legs summed last to first) equals the maximum exactly, the
    lexicographically smallest is returned. ``reward`` is re-summed in flight order as
    in :func:`sequence_rewards`; ``evaluations`` is 1 (that re-summation).

    Args:
        W: Reward array of shape ``(M + 1,) * (K + 1)``.

    Returns:
        The optimal sequence with ``generations = 0``.

    Raises:
        ValueError: If ``W`` is invalid or ``M > 14``.
    """
    W, tasks, order = leg_reward_model(W)
    if not hasattr(W, "dense"):
        raise ValueError("dynamic_programming needs a dense W (a model with a dense() view)")
    if tasks > MAX_DP_TASKS:
        raise ValueError(f"dynamic_programming supports M <= {MAX_DP_TASKS} tasks, got M = {tasks}")
    masks = np.arange(1 << tasks, dtype=np.int64)
    counts = sum((masks >> bit) & 1 for bit in range(tasks))  # popcount, numpy 1.x safe
    layers = [np.flatnonzero(counts == layer) for layer in range(tasks + 1)]
    position = np.empty(counts.size, dtype=np.intp)
    for layer_masks in layers:
        position[layer_masks] = np.arange(layer_masks.size)
    choices = _dp_backward(W.dense(), tasks, order, position, layers)
    rest = (tasks + 1) ** (order - 1)
    mask, state, sequence = 0, 0, []
    for layer in range(tasks):
        task = int(choices[layer][position[mask], state])
        sequence.append(task)
        state = (state % rest) * (tasks + 1) + task
        mask |= 1 << (task - 1)
    reward = total_rewards(W, np.array([sequence], dtype=np.intp))[0]
    return SequenceResult(tuple(sequence), float(reward), 1, 0)


def brute_force(W) -> SequenceResult:
    """Exact optimum by scoring every permutation (``M <= 9``); ties (exact float
    equality) go to the lexicographically smallest sequence.

    Args:
        W: Reward array of shape ``(M + 1,) * (K + 1)``, or a leg-reward model.

    Returns:
        The optimal sequence with ``evaluations = M!`` and ``generations = 0``.

    Raises:
        ValueError: If ``W`` is invalid or ``M > 9``.
    """
    W, tasks, _ = leg_reward_model(W)
    if tasks > MAX_BRUTE_FORCE_TASKS:
        raise ValueError(
            f"brute_force supports M <= {MAX_BRUTE_FORCE_TASKS} tasks, got M = {tasks}"
        )
    candidates = np.array(list(itertools.permutations(range(1, tasks + 1))), dtype=np.intp)
    rewards = total_rewards(W, candidates)
    best = int(np.argmax(rewards))
    return SequenceResult(
        tuple(int(task) for task in candidates[best]), float(rewards[best]), len(candidates), 0
    )
