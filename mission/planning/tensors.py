"""Task effectiveness evaluation tensors (docs/method.md, section 4): predictions of arrival states
and leg rewards, computed lazily from trajectory solves, estimated where not computed yet.

Every prediction is a *chain* of task indices (t_1, ..., t_n): the plan 0 -> t_1 -> ... -> t_n flown
from the start state X0, each leg solved from the previous leg's arrival. The chain's entry is its
last leg, t_n-1 -> t_n, and its arrival state at t_n. In the paper's notation:
    U_K(m_1, ..., m_K+1)             = arrival state of the chain (m_1, ..., m_K+1)   (EASPT_K)
    Phi_K(m_K -> m_K+1 | m_1..m_K-1) = reward of the last leg of that chain           (ETUPT_K)
and row 0 (legs from X0) is the chain of length 1. An order-K plan looks up, for its leg into s_j,
the chain of the last K+1 tasks (s_j-K, ..., s_j), shorter near the start, where it is exact.

Storage is sparse (mission.planning.chain_store): only computed chains are kept, and Lambda_K is the set of
chains marked for computing, so memory follows the entries computed, not (M+1)^(K+1). Dense views
(`reward_tensor`, `state_tensor`, `lambda_tensor`, `computed_table`) exist where they fit in
DENSE_CELLS_LIMIT cells and raise DenseTensorTooLarge otherwise.

Indices: 0 is the start, 1..M the tasks in scenario order (ids are mapped). Dense tensors have shape
(M+1,)*(K+1): cell [c_1..c_K-1, a, b] is the chain (c..., a, b) with zero padding dropped, so
[0, 0, b] is the leg X0 -> b and [0, a, b] the chain (a, b).

Where a chain is not computed, its prediction is, in order: a computed deeper chain ending with it
(more context, e.g. from fine planning or refinement), the longest computed shorter chain ending
with the same leg (lower order), then the geometric estimate (straight-line distance over the
scenario's mean speed, refitted to the computed legs by `refit_estimate`, which the
evolution calls). The geometric estimate predicts a reward but no arrival state: its `state`
(at rest at the capture pose facing along the line) only keeps arrays dense, and the planner treats
its deviation from any fine arrival as beyond xi.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from mission.legs.cache import LegCache
from mission.legs.result import LegResult
from mission.planning.chain_store import ChainStore, leg_value
from mission.planning.estimates import LearnedEstimate
from mission.planning.geometric_estimate import GeometricEstimate
from mission.planning.predicted_legs import Prediction

DENSE_CELLS_LIMIT = 20_000_000  # largest dense view built: 160 MB of float64 rewards


class DenseTensorTooLarge(ValueError):
    """A dense (M+1)^(K+1) view was asked for that does not fit in DENSE_CELLS_LIMIT cells."""


def exhaustive_chain_count(num_tasks: int, order: int) -> int:
    """Distinct chains of the exhaustive order-K tensor: sum over n = 1..K+1 of M!/(M-n)!.

    Each is one trajectory solve (every prefix of a chain is itself a chain of the count)."""
    return sum(math.perm(num_tasks, n) for n in range(1, min(order + 1, num_tasks) + 1))


class EffectivenessTensors:
    """EASPT_K, ETUPT_K and Lambda_K over one start state and one set of tasks, stored sparsely.

    The object is also a leg-reward model for mission.planning.rewards (`num_tasks`, `order`,
    `leg_rewards`), so the GA scores plans from the computed entries directly.

    Args:
        cache: the leg cache (counts and reuses solves; may be shared between tensors).
        order: K >= 1.
        start_state: X0 [q, v] (6 planar, 12 spatial); the scenario's start at rest when None.
        task_ids: the tasks planned over (default: all of the scenario's, in order).
    """

    def __init__(
        self, cache: LegCache, order: int, *, start_state=None, task_ids=None, estimate="geometric"
    ):
        self.cache = cache
        self.scenario = cache.scenario
        self.order = order
        self.task_ids = list(task_ids if task_ids is not None else self.scenario.task_ids)
        self.num_tasks = len(self.task_ids)
        if not 1 <= order <= self.num_tasks:
            raise ValueError(f"order {order} must be in [1, {self.num_tasks}]")
        self.start_state = (
            np.asarray(start_state, float)
            if start_state is not None
            else cache.solver.start_state()
        )
        self.positions = np.array(
            [cache.solver.vehicle.position(self.start_state)]
            + [self.scenario.task(i).position for i in self.task_ids]
        )
        self.plain = GeometricEstimate(self)  # distance over the mean speed, never refitted
        if estimate == "learned":
            self.estimate = LearnedEstimate(self, self.scenario.planner.optimism)
            fallback = np.zeros((self.num_tasks + 1,) * 2)  # unused: the estimate scores plans
        else:
            self.estimate = GeometricEstimate(self)
            fallback = self.estimate.table()
        self.store = ChainStore(self.num_tasks, order, fallback)
        self.marked: dict[tuple[int, ...], None] = {}  # Lambda_K = 1, in marking order

    @property
    def entries(self) -> dict[tuple[int, ...], LegResult]:
        """Computed chains and their last legs."""
        return self.store.entries

    @property
    def dense_shape(self) -> tuple[int, ...]:
        return (self.num_tasks + 1,) * (self.order + 1)

    # --- chains ------------------------------------------------------------------------------
    def state_of(self, chain: tuple[int, ...]) -> np.ndarray:
        """Arrival state of a chain, solving the chain's legs that are not computed yet."""
        if not chain:
            return self.start_state
        return self.compute(chain).arrival_state

    def compute(self, chain: tuple[int, ...]) -> LegResult:
        """The chain's last leg, solved from the arrival state of chain[:-1] (one solve at most per
        distinct start state and target, through the cache)."""
        chain = tuple(chain)
        if chain not in self.store.entries:
            start = self.state_of(chain[:-1])
            self.store.add(chain, self.cache.solve(start, self.task_ids[chain[-1] - 1]))
        return self.store.entries[chain]

    def compute_many(self, chains) -> None:
        """Computes `chains` and their prefixes, each chain length as one batch of independent
        legs through `LegCache.solve_many` (the seam where an executor solves them in parallel)."""
        wanted: dict[tuple[int, ...], None] = {}
        for chain in chains:
            for length in range(1, len(chain) + 1):
                wanted.setdefault(tuple(chain[:length]), None)
        for length in sorted({len(c) for c in wanted}):
            level = [c for c in wanted if len(c) == length and c not in self.store.entries]
            if not level:
                continue
            requests = [(self.state_of(c[:-1]), self.task_ids[c[-1] - 1]) for c in level]
            for chain, leg in zip(level, self.cache.solve_many(requests)):
                self.store.add(chain, leg)

    def chain_for(self, sequence: tuple[int, ...], j: int, depth: int | None = None):
        """The chain a plan `sequence` (indices) uses for its leg into sequence[j]: the last
        `depth` + 1 tasks (order K + 1 by default), shorter near the start."""
        length = self.order + 1 if depth is None else depth + 1
        return tuple(sequence[max(0, j + 1 - length) : j + 1])

    @staticmethod
    def chain_of_cell(cell: tuple[int, ...]) -> tuple[int, ...]:
        """Dense-tensor cell [c..., a, b] -> chain, dropping the zero padding."""
        return tuple(i for i in cell if i != 0)

    def cell_of_chain(self, chain: tuple[int, ...]) -> tuple[int, ...]:
        return (0,) * (self.order + 1 - len(chain)) + tuple(chain)

    def valid_chains(self):
        """Every chain some order-K plan reads, i.e. the exhaustive tensor's entries: distinct
        tasks, 1 to K + 1 of them (generated lazily)."""
        tasks = range(1, self.num_tasks + 1)
        for length in range(1, self.order + 2):
            yield from itertools.permutations(tasks, length)

    def valid_cells(self):
        """The dense cells of `valid_chains` (padding first)."""
        for chain in self.valid_chains():
            yield self.cell_of_chain(chain)

    # --- predictions -------------------------------------------------------------------------
    def predict(self, chain: tuple[int, ...]) -> Prediction:
        """Best available prediction of a chain's last leg (see the module docstring)."""
        chain = tuple(chain)
        entries = self.store.entries
        if chain in entries:
            return self._from_leg(entries[chain], "computed", chain)
        if self.estimate.carries_state:  # the learned estimate: the model, from the chain's
            return self.estimate.predict(chain)  # prefix as flown (docs/method.md, 4.4)
        if chain in self.store.deepest:
            best = self.store.deepest[chain]
            return self._from_leg(entries[best], "deeper", best)
        for length in range(len(chain) - 1, 1, -1):
            shorter = chain[-length:]
            if shorter in entries:
                return self._from_leg(entries[shorter], "lower", shorter)
        return self.estimate.predict(chain)

    def predict_in_plan(self, sequence: tuple[int, ...], j: int) -> Prediction:
        """Prediction for leg j of a plan: the longest computed chain that ends the plan's prefix
        (s_1..s_j), if it is at least order K; else the order-K chain's best prediction. This is
        the rule `leg_rewards` scores plans by. With the learned estimate: the computed prefix,
        then the model (docs/method.md, section 4.4)."""
        if self.estimate.carries_state:
            return self.estimate.predict_in_plan(sequence, j)
        for length in range(j + 1, self.order, -1):
            chain = self.chain_for(sequence, j, depth=length - 1)
            if chain in self.store.entries:
                return self._from_leg(self.store.entries[chain], "computed", chain)
        return self.predict(self.chain_for(sequence, j))

    def leg_rewards(self, sequences: np.ndarray) -> np.ndarray:
        """(P, n) predicted rewards of the legs of (P, n) partial plans, as `predict_in_plan`."""
        if self.estimate.carries_state:  # the learned estimate predicts every unsolved leg
            return self.estimate.leg_rewards(sequences)
        return self.store.leg_rewards(sequences)

    # The legs' windows, for the GA's incremental move scores (rewards.has_windows, moves): the
    # chain store's rules 2-4 (rule 1 flagged by `context_flags`) with the geometric estimate;
    # with the learned one, its table beyond each plan's leading legs (`prefix_legs`).
    @property
    def _windows(self):
        return self.estimate if self.estimate.carries_state else self.store

    @property
    def windowed(self) -> bool:
        return getattr(self._windows, "windowed", True)

    def window_rewards(self, windows: np.ndarray) -> np.ndarray:
        return self._windows.window_rewards(windows)

    def context_flags(self, windows: np.ndarray) -> np.ndarray | None:
        return self._windows.context_flags(windows)

    def prefix_legs(self, sequences: np.ndarray) -> np.ndarray | None:
        """(P,) leading legs of each plan that read more than their window (None: none)."""
        windows = self._windows
        return windows.prefix_legs(sequences) if hasattr(windows, "prefix_legs") else None

    def leading_legs(self, sequences, rows, positions, tasks) -> np.ndarray:
        return self._windows.leading_legs(sequences, rows, positions, tasks)

    def refit_estimate(self) -> None:
        """Refits the estimate to the legs computed so far (the evolution calls it once per
        iteration): the geometric line (docs/method.md, section 4.3), or the learned model."""
        if self.estimate.refit() and not self.estimate.carries_state:
            self.store.set_geometric(self.estimate.table())

    def geometric(self, chain: tuple[int, ...]) -> Prediction:
        """The plain geometric estimate of a chain's last leg: distance over the mean speed (the
        non-tensor method's prediction)."""
        return self.plain.predict(chain)

    def _from_leg(self, leg: LegResult, source: str, chain) -> Prediction:
        # an unreachable leg is worth nothing; keep its last state
        return Prediction(leg.arrival_state, leg_value(leg), leg.toa, source, chain)

    # --- dense views -------------------------------------------------------------------------
    def check_dense(self, what: str, per_cell: int = 1) -> None:
        """Raises DenseTensorTooLarge unless a dense view of `per_cell` values per cell fits."""
        cells = (self.num_tasks + 1) ** (self.order + 1) * per_cell
        if cells > DENSE_CELLS_LIMIT:
            raise DenseTensorTooLarge(
                f"dense {what} for M = {self.num_tasks}, K = {self.order} needs (M+1)^(K+1)"
                f"{f' x {per_cell}' if per_cell > 1 else ''} = {cells:.3g} cells, above the "
                f"limit of {DENSE_CELLS_LIMIT:.3g}; use the sparse entries (leg_rewards, predict)"
            )

    def reward_tensor(self) -> np.ndarray:
        """ETUPT_K as a dense (M+1,)*(K+1) array of predicted rewards (0 in unused cells)."""
        self.check_dense("ETUPT_K")
        W = np.zeros(self.dense_shape)
        for chain in self.valid_chains():
            W[self.cell_of_chain(chain)] = self.predict(chain).reward
        return W

    def state_tensor(self) -> np.ndarray:
        """EASPT_K as a dense (M+1,)*(K+1) x nx array of predicted arrival states [q, v] (nx = 6
        planar, 12 spatial; 0 in unused cells)."""
        nx = len(self.start_state)
        self.check_dense("EASPT_K", per_cell=nx)
        U = np.zeros(self.dense_shape + (nx,))
        for chain in self.valid_chains():
            U[self.cell_of_chain(chain)] = self.predict(chain).state
        return U

    def computed_table(self) -> np.ndarray:
        """True where the cell's order-K chain has been computed."""
        self.check_dense("computed table")
        table = np.zeros(self.dense_shape, dtype=bool)
        for chain in self.store.entries:
            if len(chain) <= self.order + 1:
                table[self.cell_of_chain(chain)] = True
        return table

    # --- Lambda ------------------------------------------------------------------------------
    def mark(self, chain: tuple[int, ...]) -> None:
        """Lambda = 1 for one chain."""
        self.marked.setdefault(tuple(chain), None)

    def mark_all(self) -> None:
        """Lambda = 1 everywhere (the exhaustive tensor method)."""
        for chain in self.valid_chains():
            self.marked.setdefault(chain, None)

    def marked_chains(self) -> list[tuple[int, ...]]:
        """Chains Lambda marks, shortest first (their prefixes are needed first), then by index."""
        return sorted(self.marked, key=lambda c: (len(c), c))

    def lambda_tensor(self) -> np.ndarray:
        """Lambda_K as a dense boolean (M+1,)*(K+1) array."""
        self.check_dense("Lambda_K")
        table = np.zeros(self.dense_shape, dtype=bool)
        for chain in self.marked:
            table[self.cell_of_chain(chain)] = True
        return table

    def clear_marks(self) -> None:
        self.marked.clear()
