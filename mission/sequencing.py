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

Optimisers: a permutation genetic algorithm (any ``M``), an exact dynamic programme
(``M <= 14``) and brute-force enumeration (``M <= 9``).
"""

from __future__ import annotations

import dataclasses
import itertools
import numbers
from collections.abc import Sequence

import numpy as np

MAX_DP_TASKS = 14
MAX_BRUTE_FORCE_TASKS = 9


@dataclasses.dataclass(frozen=True)
class SequenceResult:
    """Outcome of a sequencing run.

    Attributes:
        sequence: Task ids ``1..M`` in visiting order.
        reward: Predicted total reward, legs summed in flight order (as in
            :func:`sequence_rewards`).
        evaluations: Number of complete-sequence fitness evaluations performed.
        generations: Genetic-algorithm generations run (``0`` for DP / brute force).
    """

    sequence: tuple[int, ...]
    reward: float
    evaluations: int
    generations: int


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

    def dense(self) -> np.ndarray:
        return self.W


def _validate_weights(W) -> tuple:
    """Returns ``(leg-reward model, M, K)``; raises ValueError naming what is wrong."""
    if hasattr(W, "leg_rewards"):
        tasks, order = getattr(W, "num_tasks", None), getattr(W, "order", None)
        for name, value in (("num_tasks", tasks), ("order", order)):
            if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
                raise ValueError(f"leg-reward model: {name} must be an integer >= 1, got {value!r}")
        return W, int(tasks), int(order)
    model = DenseLegRewards(W)
    return model, model.num_tasks, model.order


def _rewards(W, sequences: np.ndarray, order: int) -> np.ndarray:
    """Unchecked vectorised total reward of each row of ``sequences`` (legs in flight order)."""
    del order  # the model knows its order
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
    W, tasks, order = _validate_weights(W)
    array = np.asarray(sequences)
    if array.ndim != 2 or array.shape[1] != tasks:
        raise ValueError(f"sequences must have shape (P, {tasks}), got {array.shape}")
    if array.size and not np.issubdtype(array.dtype, np.integer):
        raise ValueError(f"sequences must be an integer array, got dtype {array.dtype}")
    array = array.astype(np.intp, copy=False)
    if np.any(np.sort(array, axis=1) != np.arange(1, tasks + 1)):
        raise ValueError(f"every row of sequences must be a permutation of 1..{tasks}")
    return _rewards(W, array, order)


def leg_indices(sequence: Sequence[int], order: int) -> list[tuple[int, ...]]:
    """Index tuples ``(c_1, ..., c_{K-1}, a, b)`` into ``W`` read by each leg.

    Args:
        sequence: Task ids in visiting order (the start ``0`` is implied).
        order: Order ``K >= 1``; e.g. ``leg_indices((3, 1), order=2)`` is
            ``[(0, 0, 3), (0, 3, 1)]``.

    Raises:
        ValueError: If ``order`` is not an integer >= 1.
    """
    if isinstance(order, bool) or not isinstance(order, numbers.Integral) or order < 1:
        raise ValueError(f"order must be an integer >= 1, got {order!r}")
    padded = [0] * order + [int(task) for task in sequence]
    return [tuple(padded[leg : leg + order + 1]) for leg in range(len(padded) - order)]


def _greedy_sequence(W, tasks: int, order: int) -> np.ndarray:
    """Best-next-leg construction; ties go to the smallest task id."""
    del order
    sequence: list[int] = []
    for _ in range(tasks):
        candidates = np.array([t for t in range(1, tasks + 1) if t not in sequence], np.intp)
        partial = np.column_stack(
            [np.tile(np.array(sequence, np.intp), (len(candidates), 1)), candidates]
        )
        sequence.append(int(candidates[np.argmax(W.leg_rewards(partial)[:, -1])]))
    return np.array(sequence, dtype=np.intp)


def _check_int(name: str, value: object, low: int, high: float = np.inf) -> None:
    """Raises ValueError unless ``value`` is an int in ``[low, high]``."""
    integral = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if not integral or not low <= value <= high:
        raise ValueError(f"{name} must be an integer in [{low}, {high}], got {value!r}")


def _validate_ga_options(
    population: int,
    generations: int,
    crossover_probability: float,
    mutation_probability: float,
    tournament_size: int,
    elite_count: int,
    stall_generations: int,
    local_search_fraction: float,
) -> None:
    """Raises ValueError naming the first invalid genetic-algorithm option."""
    _check_int("population", population, 2)
    _check_int("generations", generations, 1)
    _check_int("tournament_size", tournament_size, 1, population)
    _check_int("elite_count", elite_count, 0, population - 1)
    _check_int("stall_generations", stall_generations, 1)
    for name, value in (
        ("crossover_probability", crossover_probability),
        ("mutation_probability", mutation_probability),
        ("local_search_fraction", local_search_fraction),
    ):
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not 0 <= value <= 1:
            raise ValueError(f"{name} must be a number in [0, 1], got {value!r}")


def _order_crossover(first: np.ndarray, second: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Vectorised OX1: keep a slice of ``first``; fill the free positions from just after
    the slice (wrapping) with ``second``'s remaining tasks read from the same position on."""
    count, tasks = first.shape
    cuts = np.sort(rng.integers(0, tasks, size=(count, 2)), axis=1)
    low, high = cuts[:, :1], cuts[:, 1:]
    positions = np.arange(tasks)[None, :]
    child = np.zeros_like(first)
    rows, cols = np.nonzero((positions >= low) & (positions <= high))
    child[rows, cols] = first[rows, cols]
    taken = np.zeros((count, tasks + 1), dtype=bool)
    taken[rows, first[rows, cols]] = True
    wrapped = (high + 1 + positions) % tasks
    donor = np.take_along_axis(second, wrapped, axis=1)
    keep_first = np.argsort(taken[np.arange(count)[:, None], donor], axis=1, kind="stable")
    donor = np.take_along_axis(donor, keep_first, axis=1)
    rows, ranks = np.nonzero(positions < tasks - (high - low + 1))
    child[rows, wrapped[rows, ranks]] = donor[rows, ranks]
    return child


def _mutate(children: np.ndarray, probability: float, rng: np.random.Generator) -> np.ndarray:
    """Applies inversion or swap mutation (50/50) to each child with ``probability``."""
    count, tasks = children.shape
    mutated = rng.random(count) < probability
    inversion = rng.random(count) < 0.5
    first = rng.integers(0, tasks, size=count)
    second = (first + rng.integers(1, tasks, size=count)) % tasks
    low = np.minimum(first, second)[:, None]
    high = np.maximum(first, second)[:, None]
    positions = np.arange(tasks)[None, :]
    inverted = np.where((positions >= low) & (positions <= high), low + high - positions, positions)
    swapped = np.where(positions == low, high, np.where(positions == high, low, positions))
    index = np.where(inversion[:, None], inverted, swapped)
    index = np.where(mutated[:, None], index, positions)
    return np.take_along_axis(children, index, axis=1)


def _neighbourhood_moves(tasks: int) -> np.ndarray:
    """Position permutations for every swap, inversion and insertion move."""
    base = list(range(tasks))
    moves = []
    for first, second in itertools.permutations(range(tasks), 2):
        low, high = min(first, second), max(first, second)
        moves.append(base[:low] + base[low : high + 1][::-1] + base[high + 1 :])  # inversion
        swapped = base.copy()
        swapped[low], swapped[high] = high, low
        moves.append(swapped)
        inserted = base.copy()
        inserted.insert(second, inserted.pop(first))
        moves.append(inserted)
    return np.unique(np.array(moves, dtype=np.intp).reshape(-1, tasks), axis=0)


def _local_search(
    W, order: int, sequences: np.ndarray, fitness: np.ndarray, moves: np.ndarray
) -> tuple[np.ndarray, np.ndarray, int]:
    """Best-improvement hill climb of each row; returns (sequences, rewards, evaluations)."""
    sequences, fitness = sequences.copy(), fitness.copy()
    active, evaluations = np.arange(len(sequences)), 0
    while active.size:
        neighbours = sequences[active][:, moves]
        scores = _rewards(W, neighbours.reshape(-1, sequences.shape[1]), order)
        scores = scores.reshape(active.size, len(moves))
        evaluations += scores.size
        best_move = np.argmax(scores, axis=1)
        best_score = scores[np.arange(active.size), best_move]
        better = best_score > fitness[active]
        sequences[active[better]] = neighbours[better, best_move[better]]
        fitness[active[better]] = best_score[better]
        active = active[better]
    return sequences, fitness, evaluations


def _breed(
    pool: np.ndarray,
    fitness: np.ndarray,
    elites: np.ndarray,
    tournament_size: int,
    crossover_probability: float,
    mutation_probability: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """Children by tournament selection (ties: first entrant), OX1 crossover and
    inversion/swap mutation; children equal to an elite or an earlier child are replaced
    by random permutations."""
    count = len(pool) - len(elites)
    entrants = rng.integers(0, len(pool), size=(2 * count, tournament_size))
    parents = entrants[np.arange(2 * count), np.argmax(fitness[entrants], axis=1)]
    mothers, fathers = pool[parents[:count]], pool[parents[count:]]
    crossed = _order_crossover(mothers, fathers, rng)
    crossing = rng.random(count) < crossover_probability
    children = np.where(crossing[:, None], crossed, mothers)
    children = _mutate(children, mutation_probability, rng)
    _, first = np.unique(np.concatenate([pool[elites], children]), axis=0, return_index=True)
    duplicate = ~np.isin(np.arange(len(elites), len(pool)), first)
    children[duplicate] = rng.permuted(children[duplicate], axis=1)
    return children


def _score_children(
    W,
    order: int,
    children: np.ndarray,
    moves: np.ndarray | None,
    fraction: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, int]:
    """Rewards of ``children`` (a random ``fraction`` hill-climbed in place) and the
    number of evaluations used. Climbs run in batches of about 2**16 neighbours."""
    fitness, evaluations = _rewards(W, children, order), len(children)
    if moves is None:
        return fitness, evaluations
    chosen = np.flatnonzero(rng.random(len(children)) < fraction)
    for batch in np.array_split(chosen, max(1, -(-len(chosen) * len(moves) // 2**16))):
        children[batch], fitness[batch], used = _local_search(
            W, order, children[batch], fitness[batch], moves
        )
        evaluations += used
    return fitness, evaluations


def genetic_algorithm(
    W,
    *,
    population: int = 100,
    generations: int = 300,
    crossover_probability: float = 0.9,
    mutation_probability: float = 0.3,
    tournament_size: int = 3,
    elite_count: int = 2,
    stall_generations: int = 60,
    seed: int = 0,
    local_search_fraction: float = 0.1,
) -> SequenceResult:
    """Permutation genetic algorithm over task orders (optionally memetic).

    Start: one greedy best-next-leg individual plus random permutations from
    ``numpy.random.default_rng(seed)``. Each generation keeps the ``elite_count`` best
    and breeds the rest: tournament selection, OX1 crossover with
    ``crossover_probability`` (else the first parent is copied), then with
    ``mutation_probability`` an inversion or swap mutation chosen at random. Children
    duplicating an elite or an earlier child become random permutations. Each child
    is then, with ``local_search_fraction``, hill-climbed to a local optimum (best
    improvement over all swap, inversion and insertion moves; ``0`` gives the plain
    GA, which converges prematurely far more often). Stops after ``generations`` or
    when the best has not strictly improved for ``stall_generations`` generations.
    Local search costs ``O(M**3)`` per step, so lower the fraction for large ``M``.

    Args:
        W: Reward array of shape ``(M + 1,) * (K + 1)``, or a leg-reward model.
        population: Individuals per generation, >= 2.
        generations: Maximum number of generations, >= 1.
        crossover_probability: Probability in ``[0, 1]`` of crossing a parent pair.
        mutation_probability: Probability in ``[0, 1]`` of mutating a child.
        tournament_size: Entrants per tournament, in ``[1, population]``.
        elite_count: Individuals copied unchanged, in ``[0, population)``.
        stall_generations: Generations without improvement before stopping, >= 1.
        seed: Seed for ``numpy.random.default_rng``; equal seeds give equal results.
        local_search_fraction: Probability in ``[0, 1]`` that a child is hill-climbed.

    Returns:
        The best sequence found; ``evaluations`` includes local-search neighbours.
        ``M = 1`` returns ``(1,)`` with ``evaluations = 1``, ``generations = 0``.

    Raises:
        ValueError: If ``W`` or an option is invalid.
    """
    W, tasks, order = _validate_weights(W)
    _validate_ga_options(
        population,
        generations,
        crossover_probability,
        mutation_probability,
        tournament_size,
        elite_count,
        stall_generations,
        local_search_fraction,
    )
    if tasks == 1:
        return SequenceResult((1,), float(_rewards(W, np.ones((1, 1), np.intp), order)[0]), 1, 0)
    rng = np.random.default_rng(seed)
    moves = _neighbourhood_moves(tasks) if local_search_fraction > 0 else None
    pool = np.tile(np.arange(1, tasks + 1, dtype=np.intp), (population, 1))
    pool[1:] = rng.permuted(pool[1:], axis=1)
    pool[0] = _greedy_sequence(W, tasks, order)
    fitness = _rewards(W, pool, order)
    evaluations, stall, generation, best = population, 0, 0, int(np.argmax(fitness))
    best_sequence, best_reward = pool[best].copy(), fitness[best]
    while generation < generations and stall < stall_generations:
        generation, stall = generation + 1, stall + 1
        elites = np.argsort(-fitness, kind="stable")[:elite_count]
        children = _breed(
            pool, fitness, elites, tournament_size, crossover_probability, mutation_probability, rng
        )
        child_fitness, used = _score_children(W, order, children, moves, local_search_fraction, rng)
        evaluations += used
        pool = np.concatenate([pool[elites], children])
        fitness = np.concatenate([fitness[elites], child_fitness])
        best = int(np.argmax(fitness))
        if fitness[best] > best_reward:
            best_sequence, best_reward, stall = pool[best].copy(), fitness[best], 0
    return SequenceResult(
        tuple(int(task) for task in best_sequence), float(best_reward), evaluations, generation
    )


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
    ``2**M * (M + 1)**K`` bytes, so it suits ``M`` up to about 12. Ties: among sequences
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
    W, tasks, order = _validate_weights(W)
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
    reward = _rewards(W, np.array([sequence], dtype=np.intp), order)[0]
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
    W, tasks, order = _validate_weights(W)
    if tasks > MAX_BRUTE_FORCE_TASKS:
        raise ValueError(
            f"brute_force supports M <= {MAX_BRUTE_FORCE_TASKS} tasks, got M = {tasks}"
        )
    candidates = np.array(list(itertools.permutations(range(1, tasks + 1))), dtype=np.intp)
    rewards = _rewards(W, candidates, order)
    best = int(np.argmax(rewards))
    return SequenceResult(
        tuple(int(task) for task in candidates[best]), float(rewards[best]), len(candidates), 0
    )
