"""Task sequencing for a multi-target spacecraft mission.

A plan visits tasks ``1..M`` once each from the start ``0``: ``0 -> s1 -> ... -> sM``.
Leg ``a -> b`` after the ``K - 1`` tasks ``c_1..c_{K-1}`` (oldest first) earns
``W[c_1, ..., c_{K-1}, a, b]``, with ``W`` of shape ``(M + 1,) * (K + 1)``. Contexts
before the start are padded with ``0``: with ``K = 2`` the legs of ``(s1, s2, s3)``
read ``W[0, 0, s1]``, ``W[0, s1, s2]`` and ``W[s1, s2, s3]``. Entries no valid
sequence reads (repeated tasks, ``b == 0``) are don't-care but must be finite.

Instead of a dense ``W``, the GA and brute force take any *leg-reward model*: an object
with ``num_tasks`` (M), ``order`` (K) and ``leg_rewards(sequences) -> (P, n)`` giving the
reward of every leg of every (partial) plan in a ``(P, n)`` array (the planner passes its
sparse tensors this way, so any K works). :class:`DenseLegRewards` wraps a dense ``W``.

A model may also declare its legs' *windows*, which lets the GA's hill climb score its moves
incrementally (`mission.planning.moves`, docs/method.md 13.3): ``window_rewards(windows) -> (N,)``,
the reward of a leg whose last K + 1 tasks are a row of ``windows`` (N, K + 1) (zero-padded at the
front for the first K legs), and ``context_flags(windows) -> (N,) bool | None``, True where a leg
whose last K + 2 tasks are a row of ``windows`` (N, K + 2) may be worth something else (None: no
leg ever is). A model whose first legs read the whole prefix (the learned estimate, from the
arrival it predicts) adds ``prefix_legs(sequences) -> (P,)``, how many leading legs of each plan do,
and ``leading_legs(sequences, rows, positions, tasks) -> (N,)``, the leg to ``tasks[i]`` after the
first ``positions[i]`` tasks of plan ``rows[i]`` (NaN: unknown). Where a leg is not flagged,
``leg_rewards`` must give its window's value; the climb checks this on every plan it scores and
falls back to full scoring where it does not hold.

The optimisers that use these models: `mission.planning.genetic` (a permutation genetic
algorithm, any ``M``) and `mission.planning.exact` (dynamic programming, ``M <= 14``, and
brute-force enumeration, ``M <= 9``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from mission.number_kinds import is_integer


@dataclasses.dataclass(frozen=True)
class SequenceResult:
    """Outcome of a sequencing run.

    Attributes:
        sequence: Task ids ``1..M`` in visiting order.
        reward: Predicted total reward, legs summed in flight order (as in
            :func:`sequence_rewards`).
        evaluations: Number of complete-sequence fitness evaluations performed.
        generations: Genetic-algorithm generations run (``0`` for DP / brute force).
        population: The GA's last population, best first ((P, M) read-only array), to start a
            later run from (`genetic_algorithm(..., initial_population=...)`); None for DP and
            brute force. Not compared.
    """

    sequence: tuple[int, ...]
    reward: float
    evaluations: int
    generations: int
    population: np.ndarray | None = dataclasses.field(default=None, compare=False, repr=False)


class DenseLegRewards:
    """The leg-reward model of a dense ``W`` of shape ``(M + 1,) * (K + 1)``.

    Raises:
        ValueError: If ``W`` is not such a finite numeric array.
    """

    def __init__(self, W: np.ndarray):
        try:
            array = np.asarray(W, dtype=np.float64)
        except (TypeError, ValueError) as error:
            raise ValueError(f"W must be a numeric array: {error}") from None
        if array.ndim < 2:
            raise ValueError(
                f"W must have ndim >= 2 (order K = ndim - 1 >= 1), got ndim {array.ndim}"
            )
        if len(set(array.shape)) != 1:
            raise ValueError(
                f"W must have equal dimensions (M + 1,) * (K + 1), got shape {array.shape}"
            )
        if array.shape[0] < 2:
            raise ValueError(f"W must have side M + 1 >= 2 (at least one task), got {array.shape}")
        if not np.all(np.isfinite(array)):
            bad = int(array.size - np.count_nonzero(np.isfinite(array)))
            raise ValueError(f"W has {bad} non-finite entries (fill don't-care entries with 0)")
        self.W, self.num_tasks, self.order = array, array.shape[0] - 1, array.ndim - 1

    def leg_rewards(self, sequences: np.ndarray) -> np.ndarray:
        """``(P, n)`` rewards of the legs of ``(P, n)`` partial plans (zero-padded windows)."""
        count, tasks = sequences.shape
        padded = np.zeros((count, self.order + tasks), dtype=np.intp)
        padded[:, self.order :] = sequences
        columns = [
            self.W[tuple(padded[:, leg + offset] for offset in range(self.order + 1))]
            for leg in range(tasks)
        ]
        return np.stack(columns, axis=1) if columns else np.zeros((count, 0))

    def window_rewards(self, windows: np.ndarray) -> np.ndarray:
        """(N,) rewards of legs with the (N, K + 1) windows (zero-padded), W at the window."""
        return self.W[tuple(np.asarray(windows, dtype=np.intp).T)]

    def context_flags(self, windows: np.ndarray) -> None:
        """None: a dense W reads nothing beyond the window."""
        return None

    def dense(self) -> np.ndarray:
        return self.W


def has_windows(model) -> bool:
    """Whether a leg-reward model declares its legs' windows (`window_rewards` and
    `context_flags`), which lets the GA's local search score moves incrementally. A model whose
    legs may read more than any window (e.g. the whole prefix) says so with `windowed` False."""
    return (
        hasattr(model, "window_rewards")
        and hasattr(model, "context_flags")
        and getattr(model, "windowed", True)
    )


def leg_reward_model(W) -> tuple:
    """Returns ``(leg-reward model, M, K)``; raises ValueError naming what is wrong."""
    if hasattr(W, "leg_rewards"):
        tasks, order = getattr(W, "num_tasks", None), getattr(W, "order", None)
        for name, value in (("num_tasks", tasks), ("order", order)):
            if not is_integer(value) or value < 1:
                raise ValueError(f"leg-reward model: {name} must be an integer >= 1, got {value!r}")
        return W, int(tasks), int(order)
    model = DenseLegRewards(W)
    return model, model.num_tasks, model.order


def total_rewards(W, sequences: np.ndarray) -> np.ndarray:
    """Unchecked vectorised total reward of each row of ``sequences`` (legs in flight order)."""
    legs = W.leg_rewards(sequences)
    total = np.zeros(len(sequences))
    for leg in range(sequences.shape[1]):
        total += legs[:, leg]
    return total


def sequence_rewards(W, sequences: np.ndarray) -> np.ndarray:
    """Predicted total reward of each sequence in a population.

    Args:
        W: Reward array of shape ``(M + 1,) * (K + 1)`` or a leg-reward model.
        sequences: ``(P, M)`` integer array whose rows are permutations of ``1..M``.

    Returns:
        ``(P,)`` float array of the summed leg rewards (legs summed in flight order).

    Raises:
        ValueError: If ``W`` is invalid or a row is not a permutation of ``1..M``.
    """
    W, tasks, _ = leg_reward_model(W)
    array = np.asarray(sequences)
    if array.ndim != 2 or array.shape[1] != tasks:
        raise ValueError(f"sequences must have shape (P, {tasks}), got {array.shape}")
    if array.size and not np.issubdtype(array.dtype, np.integer):
        raise ValueError(f"sequences must be an integer array, got dtype {array.dtype}")
    array = array.astype(np.intp, copy=False)
    if np.any(np.sort(array, axis=1) != np.arange(1, tasks + 1)):
        raise ValueError(f"every row of sequences must be a permutation of 1..{tasks}")
    return total_rewards(W, array)


def leg_indices(sequence: Sequence[int], order: int) -> list[tuple[int, ...]]:
    """Index tuples ``(c_1, ..., c_{K-1}, a, b)`` into ``W`` read by each leg.

    Args:
        sequence: Task ids in visiting order (the start ``0`` is implied).
        order: Order ``K >= 1``; e.g. ``leg_indices((3, 1), order=2)`` is
            ``[(0, 0, 3), (0, 3, 1)]``.

    Raises:
        ValueError: If ``order`` is not an integer >= 1.
    """
    if not is_integer(order) or order < 1:
        raise ValueError(f"order must be an integer >= 1, got {order!r}")
    padded = [0] * order + [int(task) for task in sequence]
    return [tuple(padded[leg : leg + order + 1]) for leg in range(len(padded) - order)]
