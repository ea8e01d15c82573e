"""Task effectiveness evaluation tensors (METHOD.md section 2): predictions of arrival states and
leg rewards, computed lazily from trajectory solves, estimated where not computed yet.

Every prediction is a *chain* of task indices (t_1, ..., t_n): the plan 0 -> t_1 -> ... -> t_n flown
from the start state X0, each leg solved from the previous leg's arrival. The chain's entry is its
last leg, t_n-1 -> t_n, and its arrival state at t_n. In the paper's notation:
    U_K(m_1, ..., m_K+1)             = arrival state of the chain (m_1, ..., m_K+1)   (EASPT_K)
    Phi_K(m_K -> m_K+1 | m_1..m_K-1) = reward of the last leg of that chain           (ETUPT_K)
and row 0 (legs from X0) is the chain of length 1. An order-K plan looks up, for its leg into s_j,
the chain of the last K+1 tasks (s_j-K, ..., s_j), shorter near the start, where it is exact.

Indices: 0 is the start, 1..M the tasks in scenario order (ids are mapped). Dense tensors have shape
(M+1,)*(K+1): cell [c_1..c_K-1, a, b] is the chain (c..., a, b) with zero padding dropped, so
[0, 0, b] is the leg X0 -> b and [0, a, b] the chain (a, b).

Where a chain is not computed, its prediction is, in order: a computed deeper chain ending with it
(more context, e.g. from fine planning or refinement), the longest computed shorter chain ending
with the same leg (lower order), then the geometric estimate (straight-line distance over the
scenario's mean speed). The geometric estimate predicts a reward but no arrival state: its `state`
(at rest at the capture pose facing along the line) only keeps arrays dense, and the planner treats
its deviation from any fine arrival as beyond xi.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from mission.legs import LegCache
from mission.transfer import LegResult


@dataclass(frozen=True)
class Prediction:
    state: np.ndarray  # predicted arrival state (6,)
    reward: float  # predicted reward of the leg
    toa: float  # predicted TOA [s]
    source: str  # "computed", "deeper", "lower" or "geometric"
    chain: tuple[int, ...]  # the chain that supplied it (the asked-for chain for "geometric")


class EffectivenessTensors:
    """EASPT_K, ETUPT_K and Lambda_K over one start state and one set of tasks.

    Args:
        cache: the leg cache (counts and reuses solves; may be shared between tensors).
        order: K >= 1.
        start_state: X0 (6,); the scenario's start at rest when None.
        task_ids: the tasks planned over (default: all of the scenario's, in order).
    """

    def __init__(self, cache: LegCache, order: int, *, start_state=None, task_ids=None):
        self.cache = cache
        self.scenario = cache.scenario
        self.order = order
        self.task_ids = list(task_ids if task_ids is not None else self.scenario.task_ids)
        self.num_tasks = len(self.task_ids)
        if not 1 <= order <= self.num_tasks:
            raise ValueError(f"order {order} must be in [1, {self.num_tasks}]")
        self.start_state = (
            np.asarray(start_state, float) if start_state is not None else cache.solver.start_state()
        )
        self.positions = np.array(
            [cache.solver.vehicle.position(self.start_state)]
            + [self.scenario.task(i).position for i in self.task_ids]
        )
        self.entries: dict[tuple[int, ...], LegResult] = {}
        self._deepest: dict[tuple[int, ...], tuple[int, ...]] = {}  # suffix -> longest chain
        self.lambda_table = np.zeros((self.num_tasks + 1,) * (order + 1), dtype=bool)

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
        if chain not in self.entries:
            start = self.state_of(chain[:-1])
            self.entries[chain] = self.cache.solve(start, self.task_ids[chain[-1] - 1])
            for length in range(1, len(chain)):
                suffix = chain[-length:]
                if len(self._deepest.get(suffix, ())) < len(chain):
                    self._deepest[suffix] = chain
        return self.entries[chain]

    def chain_for(self, sequence: tuple[int, ...], j: int, depth: int | None = None):
        """The chain a plan `sequence` (indices) uses for its leg into sequence[j]: the last
        `depth` + 1 tasks (order K + 1 by default), shorter near the start."""
        length = self.order + 1 if depth is None else depth + 1
        return tuple(sequence[max(0, j + 1 - length) : j + 1])

    @staticmethod
    def chain_of_cell(cell: tuple[int, ...]) -> tuple[int, ...]:
        """Dense-tensor cell [c..., a, b] -> chain, dropping the zero padding."""
        return tuple(i for i in cell if i != 0)

    def valid_cells(self):
        """Every cell [c..., a, b] that some plan reads: distinct nonzero tasks, padding first."""
        K, M = self.order, self.num_tasks
        for b in range(1, M + 1):
            for length in range(0, K + 1):  # tasks before b in the chain
                for prefix in itertools.permutations([i for i in range(1, M + 1) if i != b], length):
                    yield (0,) * (K - length) + prefix + (b,)

    # --- predictions -------------------------------------------------------------------------
    def predict(self, chain: tuple[int, ...]) -> Prediction:
        """Best available prediction of a chain's last leg (see the module docstring)."""
        chain = tuple(chain)
        if chain in self.entries:
            return self._from_leg(self.entries[chain], "computed", chain)
        if chain in self._deepest:
            best = self._deepest[chain]
            return self._from_leg(self.entries[best], "deeper", best)
        for length in range(len(chain) - 1, 1, -1):
            shorter = chain[-length:]
            if shorter in self.entries:
                return self._from_leg(self.entries[shorter], "lower", shorter)
        return self.geometric(chain)

    def predict_in_plan(self, sequence: tuple[int, ...], j: int) -> Prediction:
        """Prediction for leg j of a plan: the longest computed chain that ends the plan's prefix
        (s_1..s_j), if it is at least order K; else the order-K chain's best prediction."""
        for length in range(j + 1, self.order, -1):
            chain = self.chain_for(sequence, j, depth=length - 1)
            if chain in self.entries:
                return self._from_leg(self.entries[chain], "computed", chain)
        return self.predict(self.chain_for(sequence, j))

    def geometric(self, chain: tuple[int, ...]) -> Prediction:
        a = chain[-2] if len(chain) > 1 else 0
        b = chain[-1]
        p_a, p_b = self.positions[a], self.positions[b]
        distance = float(np.linalg.norm(p_b - p_a))
        toa = distance / self.scenario.planner.mean_speed
        vehicle = self.cache.solver.vehicle
        q = vehicle.capture_pose(p_b, vehicle.heading_towards(p_a, p_b))
        state = np.concatenate([q, np.zeros(vehicle.num_velocities)])
        return Prediction(state, self.cache.solver.reward(toa), toa, "geometric", chain)

    def _from_leg(self, leg: LegResult, source: str, chain) -> Prediction:
        if not leg.success:  # an unreachable leg is worth nothing; keep its last state
            return Prediction(leg.arrival_state, 0.0, leg.toa, source, chain)
        return Prediction(leg.arrival_state, leg.reward, leg.toa, source, chain)

    # --- dense tensors -----------------------------------------------------------------------
    def reward_tensor(self) -> np.ndarray:
        """ETUPT_K as a dense (M+1,)*(K+1) array of predicted rewards (0 in unused cells)."""
        W = np.zeros(self.lambda_table.shape)
        for cell in self.valid_cells():
            W[cell] = self.predict(self.chain_of_cell(cell)).reward
        return W

    def state_tensor(self) -> np.ndarray:
        """EASPT_K as a dense (M+1,)*(K+1) x 6 array of predicted arrival states (0 unused)."""
        U = np.zeros(self.lambda_table.shape + (6,))
        for cell in self.valid_cells():
            U[cell] = self.predict(self.chain_of_cell(cell)).state
        return U

    def computed_table(self) -> np.ndarray:
        """True where the cell's order-K chain has been computed."""
        table = np.zeros(self.lambda_table.shape, dtype=bool)
        for cell in self.valid_cells():
            table[cell] = self.chain_of_cell(cell) in self.entries
        return table

    def cell_of_chain(self, chain: tuple[int, ...]) -> tuple[int, ...]:
        return (0,) * (self.order + 1 - len(chain)) + tuple(chain)

    # --- Lambda ------------------------------------------------------------------------------
    def mark_all(self) -> None:
        """Lambda = 1 everywhere (the exhaustive tensor method)."""
        for cell in self.valid_cells():
            self.lambda_table[cell] = True

    def marked_chains(self) -> list[tuple[int, ...]]:
        """Chains Lambda marks, shortest first (their prefixes are needed first), then by index."""
        cells = [tuple(int(i) for i in c) for c in np.argwhere(self.lambda_table)]
        chains = [self.chain_of_cell(c) for c in cells]
        return sorted(chains, key=lambda c: (len(c), c))

    def clear_marks(self) -> None:
        self.lambda_table[...] = False
