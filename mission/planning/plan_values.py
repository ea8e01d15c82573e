"""What the guided evolution knows of a plan (docs/method.md, section 5.6): how much of it is
solved exactly, and its optimistic value.

A plan's leg j is *exact* when its whole prefix (s_1, ..., s_j) is a computed chain: its reward is
the fine reward. Computed chains are prefix-closed (a chain is computed after its prefixes), so a
plan's exact legs are a leading run, found by walking a prefix trie of the computed chains.

The optimistic leg-reward model scores a plan's exact legs by their rewards and every other leg by
the tensors' prediction plus the learned estimate's bonus (the reward at the TOA lowered by
planner.optimism standard deviations, less the predicted reward), so that its GA optimum bounds,
at that confidence, what any plan could still earn.
"""

from __future__ import annotations

import numpy as np


class PrefixIndex:
    """The computed chains of some tensors as a prefix trie, rebuilt when chains are added."""

    def __init__(self, tensors):
        self.tensors = tensors
        self._built_on = -1
        self._child = np.zeros((1, tensors.num_tasks + 1), dtype=np.intp)

    def exact_legs(self, sequences: np.ndarray) -> np.ndarray:
        """(P,) the number of leading legs of each (partial) plan whose prefix is computed."""
        child = self._trie()
        sequences = np.asarray(sequences, dtype=np.intp)
        sink = len(child) - 1
        node = np.zeros(len(sequences), dtype=np.intp)
        exact = np.zeros(len(sequences), dtype=np.intp)
        for j in range(sequences.shape[1]):
            node = child[node, sequences[:, j]]  # the sink's row leads to the sink
            inside = node != sink
            if not inside.any():
                break
            exact += inside
        return exact

    def _trie(self) -> np.ndarray:
        entries = self.tensors.entries
        if len(entries) != self._built_on:
            ids = {(): 0}
            for chain in sorted(entries, key=len):
                if chain[:-1] in ids:
                    ids[chain] = len(ids)
            sink = len(ids)
            child = np.full((sink + 1, self.tensors.num_tasks + 1), sink, dtype=np.intp)
            for chain, node in ids.items():
                if chain:
                    child[ids[chain[:-1]], chain[-1]] = node
            self._child, self._built_on = child, len(entries)
        return self._child


class OptimisticRewards:
    """The optimistic leg-reward model of tensors with a learned estimate (module docstring)."""

    def __init__(self, tensors, prefixes: PrefixIndex):
        self.tensors = tensors
        self.prefixes = prefixes
        self.num_tasks = tensors.num_tasks
        self.order = tensors.order

    def leg_rewards(self, sequences: np.ndarray) -> np.ndarray:
        sequences = np.asarray(sequences, dtype=np.intp)
        rewards = self.tensors.leg_rewards(sequences)
        estimate = self.tensors.estimate
        bonus = estimate.bonus.ravel()[estimate.cells(sequences)]
        exact = (
            np.arange(sequences.shape[1])[None, :] < self.prefixes.exact_legs(sequences)[:, None]
        )
        return rewards + np.where(exact, 0.0, bonus)

    def value(self, sequence) -> float:
        """The optimistic reward of one (partial) plan."""
        return float(self.leg_rewards(np.array([sequence]))[0].sum())
