"""What the learned estimate knows of a plan (docs/method.md, section 4.4): how much of it is
solved exactly, and the state its first unsolved leg starts from.

A plan's leg j is *exact* when its whole prefix (s_1, ..., s_j) is a computed chain: its reward is
the fine reward. Computed chains are prefix-closed (a chain is computed after its prefixes), so a
plan's exact legs are a leading run, found by walking a prefix trie of the computed chains: one
numpy gather per leg for a whole GA population, stopping once every plan has left the trie.
The trie's node of a plan's exact prefix also names the state its next leg starts from (that
chain's arrival), which the learned estimate predicts the next leg from.
"""

from __future__ import annotations

import numpy as np

from mission.planning.chain_store import leg_value


class PrefixIndex:
    """The computed chains of some tensors as a prefix trie, extended as chains are computed.

    Node 0 is the empty prefix (the start state X0); node i > 0 is the chain `chains[i]`.
    """

    def __init__(self, tensors):
        self.tensors = tensors
        self.chains: list[tuple[int, ...]] = [()]
        self.ids: dict[tuple[int, ...], int] = {(): 0}
        # The exact reward of each node's last leg, and last the sink's: 0.
        self.values = np.zeros(2)
        self._child = np.zeros((2, tensors.num_tasks + 1), dtype=np.intp)
        self._child[:] = 1  # the sink (row 1 until nodes are added)
        self._seen = 0

    @property
    def sink(self) -> int:
        return len(self._child) - 1

    def update(self) -> list[int]:
        """Adds the chains computed since the last update; returns their node ids."""
        entries = self.tensors.entries
        if len(entries) == self._seen:
            return []
        new = []
        for chain in list(entries)[self._seen :]:
            if chain[:-1] in self.ids and chain not in self.ids:
                self.ids[chain] = len(self.chains)
                self.chains.append(chain)
                new.append(self.ids[chain])
        self._seen = len(entries)
        if new:
            self._rebuild()
        return new

    def _rebuild(self) -> None:
        count = len(self.chains)
        child = np.full((count + 1, self.tensors.num_tasks + 1), count, dtype=np.intp)
        for chain, node in self.ids.items():
            if chain:
                child[self.ids[chain[:-1]], chain[-1]] = node
        self._child = child
        entries = self.tensors.entries
        self.values = np.array([0.0] + [leg_value(entries[c]) for c in self.chains[1:]] + [0.0])

    def walk(self, sequences: np.ndarray, *, nodes: bool = False):
        """For (P, n) plans: (exact (P,) leading legs whose prefix is computed, node (P,) of that
        prefix, values (P, n) the exact rewards of those legs, 0 elsewhere); with `nodes`, node
        is (P, n + 1) instead: the node of each plan's prefix of every length up to `exact`
        (the sink beyond)."""
        self.update()
        sequences = np.asarray(sequences, dtype=np.intp)
        count, n = sequences.shape
        sink, width = self.sink, self._child.shape[1]
        child = self._child.ravel()
        # The sink's row leads to the sink, so a plan that left the trie stays out: each leg is
        # one flat gather (`take`: several times faster than 2-D fancy indexing), and the exact
        # legs are the leading run of nodes before the sink.
        path = np.full((count, n + 1), sink, dtype=np.intp)
        path[:, 0] = 0
        node = path[:, 0]
        for j in range(n):
            node = child.take(node * width + sequences[:, j])
            if (node == sink).all():
                break
            path[:, j + 1] = node
        inside = path[:, 1:] != sink
        exact = inside.sum(axis=1)
        values = self.values.take(path[:, 1:])  # the sink's value is 0
        if nodes:
            return exact, path, values
        return exact, path[np.arange(count), exact], values

    def leading_legs(self, sequences, rows, positions, tasks, first_legs: np.ndarray):
        """The learned estimate's value of a leg to `tasks[i]` at `positions[i]` of plan
        `sequences[rows[i]]` after that plan's first `positions[i]` tasks, a computed prefix
        (positions[i] <= its exact legs): `first_legs[node, task]`, the leg predicted from the
        prefix's arrival; NaN where the prefix through the new task is computed too (later legs
        may then be exact: score that plan in full)."""
        _, path, _ = self.walk(sequences, nodes=True)
        node = path[rows, positions]
        values = first_legs[node, tasks]
        return np.where(self._child[node, tasks] == self.sink, values, np.nan)
