"""Sparse storage of computed tensor entries, keyed by chain, and the vectorised lookup that the
sequencers score whole populations of plans with (docs/method.md, section 4.2).

A chain (t_1, ..., t_n) is the plan 0 -> t_1 -> ... -> t_n flown from the start state; its entry is
the solved last leg. Only computed chains are stored, so memory grows with the entries computed and
never with (M+1)^(K+1). For scoring, the stored chains are indexed by a suffix trie: node ids for
every suffix (t_i, ..., t_n) of a stored chain, with an array `child[node, task]` that extends a
suffix by one task at its front. A plan's leg j is scored by walking its prefix backwards from
s_j through that array, one numpy gather per step for the whole population.

The rule a leg j of a plan is scored by (the planner's prediction rule, docs/method.md 4.3), with
the window w = the last min(j + 1, K + 1) tasks of the prefix s_1..s_j:
    1. the longest computed chain of length >= K + 1 that ends the prefix (more context than K);
    2. else w itself if computed, else the deepest computed chain ending with w ("deeper"; for
       w of length >= 2 only: (b,) is the leg X0 -> b, no longer chain ends with that leg);
    3. else the longest computed proper suffix of w of length >= 2 ("lower order");
    4. else the geometric estimate of the leg s_j-1 -> s_j.
"""

from __future__ import annotations

import numpy as np

from mission.legs.result import LegResult


def leg_value(leg: LegResult) -> float:
    """A solved leg's predicted reward: its reward, or 0 when it is unreachable."""
    return float(leg.reward) if leg.success else 0.0


class ChainStore:
    """Computed entries by chain; `leg_rewards` scores plans from them without dense arrays.

    Args:
        num_tasks: M (tasks are indices 1..M, 0 is the start).
        order: K >= 1.
        geometric: (M+1, M+1) geometric reward estimates of the legs a -> b (row 0: from X0).
    """

    def __init__(self, num_tasks: int, order: int, geometric: np.ndarray):
        self.num_tasks = num_tasks
        self.order = order
        self.geometric = np.asarray(geometric, float)
        self.entries: dict[tuple[int, ...], LegResult] = {}
        self.deepest: dict[tuple[int, ...], tuple[int, ...]] = {}  # suffix -> longest chain
        self._trie: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def __len__(self) -> int:
        return len(self.entries)

    def __contains__(self, chain) -> bool:
        return tuple(chain) in self.entries

    def add(self, chain: tuple[int, ...], leg: LegResult) -> None:
        """Stores a chain's entry; the first chain of the greatest length supplies "deeper"."""
        chain = tuple(chain)
        self.entries[chain] = leg
        for length in range(2, len(chain)):  # a length-1 suffix (b,) is the leg X0 -> b: not
            suffix = chain[-length:]  # the last leg of a longer chain ending with b
            if len(self.deepest.get(suffix, ())) < len(chain):
                self.deepest[suffix] = chain
        self._trie = None

    def set_geometric(self, geometric: np.ndarray) -> None:
        """Replaces the geometric estimates (M+1, M+1)."""
        self.geometric = np.asarray(geometric, float)

    # --- vectorised scoring ------------------------------------------------------------------
    def _build_trie(self) -> tuple[np.ndarray, ...]:
        """Per suffix node: child links, its entry's value, and the value of rules 2-3 for a window
        ending at this node ("window") or for a longer window that this node is the deepest stored
        suffix of ("lower"). NaN where a rule has nothing."""
        ids: dict[tuple[int, ...], int] = {(): 0}
        for chain in self.entries:
            for length in range(1, len(chain) + 1):
                ids.setdefault(chain[-length:], len(ids))
        sink = len(ids)  # no stored chain has this suffix
        child = np.full((sink + 1, self.num_tasks + 1), sink, dtype=np.int32)
        entry = np.full(sink + 1, np.nan)
        window = np.full(sink + 1, np.nan)
        lower = np.full(sink + 1, np.nan)  # longest suffix of length >= 2 (this node included)
        for suffix, node in sorted(ids.items(), key=lambda item: len(item[0])):
            if not suffix:
                continue
            parent = ids[suffix[1:]]
            child[parent, suffix[0]] = node
            if suffix in self.entries:
                entry[node] = leg_value(self.entries[suffix])
            deeper = self.deepest.get(suffix)
            if not np.isnan(entry[node]):
                window[node] = entry[node]
            elif deeper is not None:
                window[node] = leg_value(self.entries[deeper])
            else:
                window[node] = lower[parent]
            lower[node] = (
                entry[node] if len(suffix) >= 2 and suffix in self.entries else lower[parent]
            )
        return child, entry, window, lower

    def leg_rewards(self, sequences: np.ndarray) -> np.ndarray:
        """Predicted reward of every leg of every (partial) plan, by the module's rule.

        Args:
            sequences: (P, n) task indices, each row distinct tasks in visiting order, n <= M.

        Returns:
            (P, n) predicted leg rewards; column j is the leg into sequences[:, j].
        """
        if self._trie is None:
            self._trie = self._build_trie()
        child, entry, window_value, lower_value = self._trie
        sequences = np.asarray(sequences, dtype=np.intp)
        count, n = sequences.shape
        K, sink = self.order, len(entry) - 1
        previous = np.zeros_like(sequences)
        previous[:, 1:] = sequences[:, :-1]
        result = self.geometric[previous, sequences].T  # work leg-major: (n, P), rows contiguous
        tasks = np.ascontiguousarray(sequences.T)
        links, side = child.ravel(), self.num_tasks + 1
        node = np.zeros((n, count), dtype=np.intp)  # deepest stored suffix reached so far
        alive = np.ones((n, count), dtype=bool)  # the walk is still inside the trie
        window = np.full((n, count), np.nan)  # rules 2 and 3
        longer = np.full((n, count), np.nan)  # rule 1
        for d in range(n):  # suffix length d + 1 for legs j >= d: prepend task s_(j-d)
            step = links[node[d:] * side + tasks[: n - d]]
            ok = alive[d:] & (step != sink)
            node[d:] = np.where(ok, step, node[d:])
            alive[d:] = ok
            if d <= K:  # the window of leg j has length min(j, K) + 1: legs d (d < K), d.. (d = K)
                rows = slice(d, d + 1) if d < K else slice(d, n)
                here = node[rows]
                window[rows] = np.where(alive[rows], window_value[here], lower_value[here])
            if d >= K:
                if not ok.any():
                    break
                value = entry[node[d:]]
                longer[d:] = np.where(ok & ~np.isnan(value), value, longer[d:])
        result = np.where(np.isnan(window), result, window)
        return np.where(np.isnan(longer), result, longer).T
