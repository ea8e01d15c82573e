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
        self._trie: tuple[np.ndarray, ...] | None = None
        self._window_table: np.ndarray | None = None  # window_rewards of every window
        self._context_table: np.ndarray | None = None  # context_flags of every window
        self.longest = 0  # the longest stored chain's length

    def __len__(self) -> int:
        return len(self.entries)

    def __contains__(self, chain) -> bool:
        return tuple(chain) in self.entries

    def add(self, chain: tuple[int, ...], leg: LegResult) -> None:
        """Stores a chain's entry; the first chain of the greatest length supplies "deeper"."""
        chain = tuple(chain)
        self.entries[chain] = leg
        self.longest = max(self.longest, len(chain))
        for length in range(2, len(chain)):  # a length-1 suffix (b,) is the leg X0 -> b: not
            suffix = chain[-length:]  # the last leg of a longer chain ending with b
            if len(self.deepest.get(suffix, ())) < len(chain):
                self.deepest[suffix] = chain
        self._trie = self._window_table = self._context_table = None

    def set_geometric(self, geometric: np.ndarray) -> None:
        """Replaces the geometric estimates (M+1, M+1)."""
        self.geometric = np.asarray(geometric, float)
        self._window_table = None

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

    def _arrays(self) -> tuple[np.ndarray, ...]:
        if self._trie is None:
            self._trie = self._build_trie()
        return self._trie

    def _walk(self, columns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Walks suffixes back through the trie: `columns` (L, N) holds N task rows by column, the
        last task in columns[-1], 0 = padding (at the front). Returns (node, alive): the deepest
        stored suffix reached and whether every task of the row was found."""
        child = self._arrays()[0]
        links, side, sink = child.ravel(), child.shape[1], child.shape[0] - 1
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
        Read from a dense table of every window where it has at most WINDOW_TABLE_CELLS cells."""
        windows = np.asarray(windows, dtype=np.intp)
        side = self.num_tasks + 1
        if side ** (self.order + 1) <= WINDOW_TABLE_CELLS:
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
        links, side, sink = child.ravel(), child.shape[1], child.shape[0] - 1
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
