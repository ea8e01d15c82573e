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


SINK = 1  # the trie node of suffixes no stored chain has
WINDOW_TABLE_CELLS = 2**21  # the largest dense table of window values kept (16 MB)
CONTEXT_TABLE_CELLS = 2**24  # the largest dense table of context flags kept (16 MB)


def _codes(windows: np.ndarray, side: int) -> np.ndarray:
    """Each row of `windows` (N, L) as one integer, base `side` (the first column most
    significant)."""
    codes = np.zeros(len(windows), dtype=np.int64)
    for column in windows.T:
        codes = codes * side + column
    return codes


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
        self.longest = 0  # the longest stored chain's length
        # the suffix trie, grown by `add`: node 0 is the empty suffix, node SINK has none
        self._links: dict[tuple[int, int], int] = {}  # (node, task in front) -> node
        self._child = np.full((64, num_tasks + 1), SINK, dtype=np.int32)
        self._parent, self._depth = [0, SINK], [0, 0]
        self._entry = [np.nan, np.nan]  # the node's own entry value
        self._deepest = [-1, -1]  # node of the deepest chain ending with it (suffixes >= 2)
        self._trie: tuple[np.ndarray, ...] | None = None  # (child, entry, window, lower)
        self._window_table: np.ndarray | None = None  # window_rewards of every window
        self._context_table: np.ndarray | None = None  # context_flags of every window

    def __len__(self) -> int:
        return len(self.entries)

    def __contains__(self, chain) -> bool:
        return tuple(chain) in self.entries

    def add(self, chain: tuple[int, ...], leg: LegResult) -> None:
        """Stores a chain's entry; the first chain of the greatest length supplies "deeper".
        The trie grows by the chain's new suffixes: O(length) work, not a rebuild."""
        chain = tuple(chain)
        self.entries[chain] = leg
        self.longest = max(self.longest, len(chain))
        for length in range(2, len(chain)):  # a length-1 suffix (b,) is the leg X0 -> b: not
            suffix = chain[-length:]  # the last leg of a longer chain ending with b
            if len(self.deepest.get(suffix, ())) < len(chain):
                self.deepest[suffix] = chain
        nodes = self._suffix_nodes(chain)
        self._entry[nodes[-1]] = leg_value(leg)
        for length in range(2, len(chain)):
            node = nodes[length - 1]
            if self._deepest[node] < 0 or self._depth[self._deepest[node]] < len(chain):
                self._deepest[node] = nodes[-1]
        self._trie = self._window_table = self._context_table = None

    def _suffix_nodes(self, chain: tuple[int, ...]) -> list[int]:
        """The trie nodes of the suffixes of length 1..n of `chain`, created where missing."""
        node, nodes = 0, []
        for task in reversed(chain):
            found = self._links.get((node, task))
            if found is None:
                found = len(self._parent)
                if found >= len(self._child):
                    grown = np.full((2 * len(self._child), self.num_tasks + 1), SINK, np.int32)
                    grown[: len(self._child)] = self._child
                    self._child = grown
                self._links[(node, task)] = found
                self._child[node, task] = found
                self._parent.append(node)
                self._depth.append(self._depth[node] + 1)
                self._entry.append(np.nan)
                self._deepest.append(-1)
            node = found
            nodes.append(node)
        return nodes

    def set_geometric(self, geometric: np.ndarray) -> None:
        """Replaces the geometric estimates (M+1, M+1)."""
        self.geometric = np.asarray(geometric, float)
        self._window_table = None

    # --- vectorised scoring ------------------------------------------------------------------
    def _build_trie(self) -> tuple[np.ndarray, ...]:
        """Per suffix node: child links, its entry's value, and the value of rules 2-3 for a window
        ending at this node ("window") or for a longer window that this node is the deepest stored
        suffix of ("lower"). NaN where a rule has nothing. One vectorised pass per depth."""
        count = len(self._parent)
        parent, depth = np.array(self._parent), np.array(self._depth)
        entry, deepest = np.array(self._entry), np.array(self._deepest)
        window, lower = np.full(count, np.nan), np.full(count, np.nan)
        deeper = np.where(deepest >= 0, entry[np.maximum(deepest, 0)], np.nan)
        order = np.argsort(depth, kind="stable")
        bounds = np.searchsorted(depth[order], np.arange(1, depth.max(initial=0) + 2))
        for level, (first, last) in enumerate(zip(bounds[:-1], bounds[1:]), start=1):
            nodes = order[first:last]
            nodes = nodes[nodes != SINK]
            own, above = entry[nodes], lower[parent[nodes]]
            has = ~np.isnan(own)
            window[nodes] = np.where(has, own, np.where(deepest[nodes] >= 0, deeper[nodes], above))
            lower[nodes] = np.where(has & (level >= 2), own, above)
        return self._child[:count], entry, window, lower

    def _arrays(self) -> tuple[np.ndarray, ...]:
        if self._trie is None:
            self._trie = self._build_trie()
        return self._trie

    def _walk(self, columns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Walks suffixes back through the trie: `columns` (L, N) holds N task rows by column, the
        last task in columns[-1], 0 = padding (at the front). Returns (node, alive): the deepest
        stored suffix reached and whether every task of the row was found."""
        child = self._arrays()[0]
        links, side, sink = child.ravel(), child.shape[1], SINK
        node = np.zeros(columns.shape[1], dtype=np.intp)
        alive = np.ones(columns.shape[1], dtype=bool)
        for task in columns[::-1]:
            step = links[node * side + task]
            ok = alive & (step != sink)  # padding: child[node, 0] is the sink, a non-step
            node = np.where(ok, step, node)
            alive = ok | (alive & (task == 0))
        return node, alive

    def _window_values(self, columns, node, alive) -> np.ndarray:
        _, _, window_value, lower_value = self._arrays()
        value = np.where(alive, window_value[node], lower_value[node])
        geometric = self.geometric[columns[-2], columns[-1]]
        return np.where(np.isnan(value), geometric, value)

    def window_rewards(self, windows: np.ndarray) -> np.ndarray:
        """Rules 2-4 for legs read by their window alone: (N,) values of (N, K + 1) windows, the
        last K + 1 tasks of a prefix (zero-padded at the front when the prefix is shorter).
        Read from a dense table of every window where it has at most WINDOW_TABLE_CELLS cells
        (built once the windows asked for are a quarter of its cells: the GA's climbs)."""
        windows = np.asarray(windows, dtype=np.intp)
        side = self.num_tasks + 1
        cells = side ** (self.order + 1)
        if cells <= WINDOW_TABLE_CELLS and (
            self._window_table is not None or len(windows) * 4 >= cells
        ):
            if self._window_table is None:
                every = np.indices((side,) * (self.order + 1)).reshape(self.order + 1, -1)
                self._window_table = self._window_values(every, *self._walk(every))
            return self._window_table[_codes(windows, side)]
        columns = np.ascontiguousarray(windows.T)
        return self._window_values(columns, *self._walk(columns))

    def context_flags(self, windows: np.ndarray) -> np.ndarray:
        """(N,) True where a leg whose last K + 2 tasks are the row of `windows` (N, K + 2) may be
        scored by rule 1 from a chain longer than its window: the row is a suffix of a stored
        chain. Where False, the leg's value is `window_rewards` of its last K + 1 tasks. None
        when no stored chain is longer than K + 1 (then no leg reads beyond its window)."""
        if self.longest <= self.order + 1:
            return None
        windows = np.asarray(windows, dtype=np.intp)
        side = self.num_tasks + 1
        if side ** (self.order + 2) <= CONTEXT_TABLE_CELLS:
            if self._context_table is None:  # True at the suffixes of K + 2 tasks in the trie
                long = [c[-self.order - 2 :] for c in self.entries if len(c) > self.order + 1]
                self._context_table = np.zeros(side ** (self.order + 2), dtype=bool)
                self._context_table[_codes(np.array(long, dtype=np.intp), side)] = True
            return self._context_table[_codes(windows, side)] & (windows[:, 0] != 0)
        _, alive = self._walk(np.ascontiguousarray(windows.T))
        return alive & (windows[:, 0] != 0)

    def leg_rewards(self, sequences: np.ndarray) -> np.ndarray:
        """Predicted reward of every leg of every (partial) plan, by the module's rule.

        Each leg's window (rules 2-4) is one walk of K + 1 steps; rule 1 then walks on only the
        legs whose suffix is still in the trie, so the cost follows the context actually stored.

        Args:
            sequences: (P, n) task indices, each row distinct tasks in visiting order, n <= M.

        Returns:
            (P, n) predicted leg rewards; column j is the leg into sequences[:, j].
        """
        sequences = np.asarray(sequences, dtype=np.intp)
        count, n = sequences.shape
        K = self.order
        padded = np.zeros((n + K, count), dtype=np.intp)  # leg-major: rows contiguous
        padded[K:] = sequences.T
        columns = np.stack([padded[i : i + n].ravel() for i in range(K + 1)])  # (K+1, n P)
        node, alive = self._walk(columns)
        values = self._window_values(columns, node, alive).reshape(n, count)
        if self.longest > K + 1 and n > K + 1:
            shape = (n, count)
            self._longer_chains(padded[K:], node.reshape(shape), alive.reshape(shape), values)
        return values.T

    def _longer_chains(self, tasks, node, alive, values) -> None:
        """Rule 1 beyond the window, in place on the leg-major (n, P) arrays: walks on from each
        leg's full window, prepending earlier tasks (`tasks`, (n, P)) while the suffix is stored,
        and takes the longest stored chain met."""
        child, entry = self._arrays()[:2]
        links, side, sink = child.ravel(), child.shape[1], SINK
        K = self.order
        legs, rows = np.nonzero(alive[K + 1 :])
        legs = legs + K + 1
        node, back = node[legs, rows], legs - (K + 1)  # the next task to prepend is at `back`
        while rows.size:
            step = links[node * side + tasks[back, rows]]
            ok = step != sink
            rows, legs, node, back = rows[ok], legs[ok], step[ok], back[ok]
            value = entry[node]
            hit = ~np.isnan(value)
            values[legs[hit], rows[hit]] = value[hit]
            more = back > 0
            rows, legs, node, back = rows[more], legs[more], node[more], back[more] - 1
