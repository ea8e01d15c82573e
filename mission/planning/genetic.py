"""A permutation genetic algorithm over task orders, memetic (docs/method.md, section 7): order
crossover, inversion / swap mutation, tournament selection and elitism, with a best-improvement
hill climb of a share of each generation's children. It orders on any leg-reward model
(`mission.planning.rewards`).
"""

from __future__ import annotations

import numpy as np

from mission.number_kinds import is_number
from mission.planning.local_search import Climbs
from mission.planning.moves import neighbourhood
from mission.planning.rewards import SequenceResult, leg_reward_model, total_rewards
from mission.scenario.planner_block import GeneticAlgorithm
from mission.scenario.planner_rules import validate_ga


def _greedy_sequence(W, tasks: int) -> np.ndarray:
    """Best-next-leg construction; ties go to the smallest task id."""
    sequence: list[int] = []
    for _ in range(tasks):
        candidates = np.array([t for t in range(1, tasks + 1) if t not in sequence], np.intp)
        partial = np.column_stack(
            [np.tile(np.array(sequence, np.intp), (len(candidates), 1)), candidates]
        )
        sequence.append(int(candidates[np.argmax(W.leg_rewards(partial)[:, -1])]))
    return np.array(sequence, dtype=np.intp)


def _validated(options: GeneticAlgorithm, local_search_fraction) -> GeneticAlgorithm:
    """The options, validated by the scenario's rules (`validate_ga`); the local-search share,
    which no scenario sets, is checked here."""
    validate_ga(options, path="genetic_algorithm")
    if not is_number(local_search_fraction) or not 0 <= local_search_fraction <= 1:
        raise ValueError(
            f"genetic_algorithm.local_search_fraction: must be in [0, 1], got {local_search_fraction!r}"
        )
    return options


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
    children: np.ndarray,
    climbs: Climbs | None,
    fraction: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, int]:
    """Rewards of ``children`` (a random ``fraction`` hill-climbed in place) and the
    number of evaluations used. Climbs run in batches of about 2**16 neighbours."""
    fitness, evaluations = total_rewards(W, children), len(children)
    if climbs is None:
        return fitness, evaluations
    chosen = np.flatnonzero(rng.random(len(children)) < fraction)
    for batch in np.array_split(chosen, max(1, -(-len(chosen) * len(climbs.moves) // 2**16))):
        children[batch], fitness[batch], used = climbs.climb(children[batch], fitness[batch])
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
    initial_population=None,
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
        initial_population: Optional ``(P0, M)`` permutations of ``1..M`` (e.g. the
            ``population`` of an earlier run on similar predictions) that start the first
            generation in place of the greedy individual and the first random ones (the first
            ``population`` of them if there are more).

    Returns:
        The best sequence found; ``evaluations`` includes local-search neighbours.
        ``M = 1`` returns ``(1,)`` with ``evaluations = 1``, ``generations = 0``.

    Raises:
        ValueError: If ``W`` or an option is invalid.
    """
    W, tasks, _ = leg_reward_model(W)
    options = GeneticAlgorithm(
        population=population,
        generations=generations,
        crossover_probability=crossover_probability,
        mutation_probability=mutation_probability,
        tournament_size=tournament_size,
        elite_count=elite_count,
        stall_generations=stall_generations,
    )
    ga = _validated(options, local_search_fraction)
    if tasks == 1:
        return SequenceResult((1,), float(total_rewards(W, np.ones((1, 1), np.intp))[0]), 1, 0)
    rng = np.random.default_rng(seed)
    climbs = Climbs(W, neighbourhood(tasks)) if local_search_fraction > 0 else None
    pool = _initial_pool(W, tasks, ga.population, rng)
    if initial_population is not None:
        given = _permutations(initial_population, tasks)[: ga.population]
        pool[: len(given)] = given
    return _generations(W, pool, ga, climbs, local_search_fraction, rng)


def _permutations(rows, tasks: int) -> np.ndarray:
    """`rows` as a (P, M) integer array of permutations of 1..M; ValueError naming it if not."""
    array = np.asarray(rows)
    name = "genetic_algorithm.initial_population"
    if array.ndim != 2 or array.shape[1] != tasks or not array.shape[0]:
        raise ValueError(f"{name}: must have shape (P, {tasks}), P >= 1, got {array.shape}")
    if not np.issubdtype(array.dtype, np.integer) or np.any(
        np.sort(array, axis=1) != np.arange(1, tasks + 1)
    ):
        raise ValueError(f"{name}: every row must be a permutation of 1..{tasks}")
    return array.astype(np.intp)


def _generations(W, pool, ga, climbs, local_search_fraction: float, rng) -> SequenceResult:
    """Runs the generations from `pool` until the cap or the stall; returns the best seen."""
    fitness = total_rewards(W, pool)
    evaluations, stall, generation, best = len(pool), 0, 0, int(np.argmax(fitness))
    best_sequence, best_reward = pool[best].copy(), fitness[best]
    while generation < ga.generations and stall < ga.stall_generations:
        generation, stall = generation + 1, stall + 1
        elites = np.argsort(-fitness, kind="stable")[: ga.elite_count]
        children = _breed(
            pool,
            fitness,
            elites,
            ga.tournament_size,
            ga.crossover_probability,
            ga.mutation_probability,
            rng,
        )
        child_fitness, used = _score_children(W, children, climbs, local_search_fraction, rng)
        evaluations += used
        pool = np.concatenate([pool[elites], children])
        fitness = np.concatenate([fitness[elites], child_fitness])
        best = int(np.argmax(fitness))
        if fitness[best] > best_reward:
            best_sequence, best_reward, stall = pool[best].copy(), fitness[best], 0
    population = pool[np.argsort(-fitness, kind="stable")]
    population.flags.writeable = False
    return SequenceResult(
        tuple(int(task) for task in best_sequence),
        float(best_reward),
        evaluations,
        generation,
        population,
    )


def _initial_pool(W, tasks: int, population: int, rng: np.random.Generator) -> np.ndarray:
    """The greedy best-next-leg individual, then random permutations."""
    pool = np.tile(np.arange(1, tasks + 1, dtype=np.intp), (population, 1))
    pool[1:] = rng.permuted(pool[1:], axis=1)
    pool[0] = _greedy_sequence(W, tasks)
    return pool
