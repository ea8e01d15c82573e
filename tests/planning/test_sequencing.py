"""Tests for mission.planning.rewards: reward evaluation, exact optimisers and the GA."""

import dataclasses
import itertools

import numpy as np
import pytest

from mission.planning import local_search
from mission.planning.bounds import OptimisticRewards
from mission.planning.chain_store import ChainStore
from mission.planning.exact import brute_force, dynamic_programming
from mission.planning.genetic import genetic_algorithm
from mission.planning.moves import neighbour_scores, neighbourhood
from mission.planning.rewards import (
    DenseLegRewards,
    SequenceResult,
    leg_indices,
    sequence_rewards,
    total_rewards,
)
from tests.planning.test_guided_evolution import _learned_tensors


def random_weights(tasks: int, order: int, seed: int) -> np.ndarray:
    """Uniform rewards in [10, 100] of shape (M + 1,) * (K + 1)."""
    return np.random.default_rng(seed).uniform(10.0, 100.0, size=(tasks + 1,) * (order + 1))


def turning_weights(tasks: int, seed: int, turn_bonus: float = 15.0) -> np.ndarray:
    """K = 2 instance with predecessor coupling: task value minus distance plus
    ``turn_bonus`` times the cosine of the turn angle at ``a``."""
    rng = np.random.default_rng(seed)
    points = np.vstack([[0.0, 0.0], rng.uniform(-10.0, 10.0, size=(tasks, 2))])
    value = np.concatenate([[0.0], rng.uniform(20.0, 40.0, size=tasks)])
    side = tasks + 1
    W = np.zeros((side,) * 3)
    for c, a, b in itertools.product(range(side), repeat=3):
        incoming, outgoing = points[a] - points[c], points[b] - points[a]
        norms = np.linalg.norm(incoming) * np.linalg.norm(outgoing)
        straight = incoming @ outgoing / norms if norms > 0 else 0.0
        W[c, a, b] = value[b] - np.linalg.norm(outgoing) + turn_bonus * straight
    return W


def is_permutation(sequence: tuple[int, ...], tasks: int) -> bool:
    return sorted(sequence) == list(range(1, tasks + 1))


# --- sequence_rewards / leg_indices -------------------------------------------------


def test_sequence_rewards_matches_hand_sum_order_2():
    W = np.zeros((4, 4, 4))
    W[0, 0, 1], W[0, 1, 2], W[1, 2, 3] = 1.0, 10.0, 100.0  # 1 -> 2 -> 3
    W[0, 0, 3], W[0, 3, 2], W[3, 2, 1] = 2.0, 20.0, 200.0  # 3 -> 2 -> 1
    W[2, 1, 3] = 5000.0  # context (2, 1) read only by sequences ... 2, 1, 3
    W[0, 2, 1] = 7.0
    W[0, 0, 2] = 3.0
    rewards = sequence_rewards(W, np.array([[1, 2, 3], [3, 2, 1], [2, 1, 3]]))
    np.testing.assert_allclose(rewards, [111.0, 222.0, 3.0 + 7.0 + 5000.0])
    assert leg_indices((1, 2, 3), order=2) == [(0, 0, 1), (0, 1, 2), (1, 2, 3)]


def test_sequence_rewards_matches_hand_sum_order_1():
    W = np.arange(16, dtype=float).reshape(4, 4)  # W[a, b] = 4 a + b
    rewards = sequence_rewards(W, np.array([[1, 2, 3], [3, 1, 2]]))
    np.testing.assert_allclose(rewards, [W[0, 1] + W[1, 2] + W[2, 3], W[0, 3] + W[3, 1] + W[1, 2]])
    assert leg_indices([3, 1, 2], order=1) == [(0, 3), (3, 1), (1, 2)]


def test_vectorised_rewards_equal_per_leg_sum_order_3():
    tasks, order = 5, 3
    W = random_weights(tasks, order, seed=4)
    rng = np.random.default_rng(5)
    population = np.array([rng.permutation(np.arange(1, tasks + 1)) for _ in range(40)])
    expected = [sum(W[index] for index in leg_indices(row, order=order)) for row in population]
    np.testing.assert_allclose(sequence_rewards(W, population), expected, rtol=0, atol=1e-12)


def test_sequence_rewards_rejects_non_permutations():
    W = random_weights(3, 2, seed=0)
    with pytest.raises(ValueError, match="permutation"):
        sequence_rewards(W, np.array([[1, 1, 2]]))
    with pytest.raises(ValueError, match="shape"):
        sequence_rewards(W, np.array([1, 2, 3]))


# --- exact optimisers -----------------------------------------------------------------


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_dynamic_programming_equals_brute_force(order, seed):
    W = random_weights(6, order, seed)
    exact, enumerated = dynamic_programming(W), brute_force(W)
    assert exact.reward == pytest.approx(enumerated.reward, abs=1e-9)
    assert sequence_rewards(W, np.array([exact.sequence]))[0] == pytest.approx(
        enumerated.reward, abs=1e-9
    )
    assert exact.sequence == enumerated.sequence
    assert enumerated.evaluations == 720 and exact.generations == enumerated.generations == 0


@pytest.mark.parametrize("seed", [0, 1])
def test_dynamic_programming_equals_brute_force_with_turn_coupling(seed):
    W = turning_weights(6, seed)
    exact, enumerated = dynamic_programming(W), brute_force(W)
    assert exact.reward == pytest.approx(enumerated.reward, abs=1e-9)
    assert exact.sequence == enumerated.sequence
    # The coupling is not vacuous: without the turn bonus the optimum plan is different.
    assert dynamic_programming(turning_weights(6, seed, turn_bonus=0.0)).sequence != exact.sequence


def test_exact_optimisers_break_ties_lexicographically():
    W = np.random.default_rng(3).integers(0, 3, size=(7,) * 3).astype(float)  # many ties
    assert dynamic_programming(W).sequence == brute_force(W).sequence
    flat = np.ones((6, 6, 6))
    assert dynamic_programming(flat).sequence == brute_force(flat).sequence == (1, 2, 3, 4, 5)


def test_order_larger_than_task_count_is_padding_only():
    W = random_weights(2, 4, seed=7)
    expected = max(W[0, 0, 0, 0, 1] + W[0, 0, 0, 1, 2], W[0, 0, 0, 0, 2] + W[0, 0, 0, 2, 1])
    assert dynamic_programming(W).reward == pytest.approx(expected)
    assert brute_force(W).reward == pytest.approx(expected)


def test_dont_care_entries_are_never_read():
    tasks, order = 6, 2
    clean = random_weights(tasks, order, seed=21)
    read = np.zeros(clean.shape, dtype=bool)  # (0, ..., 0, t_1, ..., t_j), distinct t >= 1
    for index in itertools.product(range(tasks + 1), repeat=order + 1):
        tail = index[len(index) - len(np.trim_zeros(index, "f")) :]
        read[index] = len(tail) >= 1 and 0 not in tail and len(set(tail)) == len(tail)
    garbage = np.where(read, clean, 1e9)
    for solver in (dynamic_programming, brute_force, genetic_algorithm):
        assert solver(garbage) == solver(clean)


def test_exact_optimiser_size_limits():
    with pytest.raises(ValueError, match="M = 15"):
        dynamic_programming(np.zeros((16, 16)))
    with pytest.raises(ValueError, match="M = 10"):
        brute_force(np.zeros((11, 11)))


# --- genetic algorithm ------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(10))
def test_genetic_algorithm_finds_dp_optimum(seed):
    W = random_weights(8, 2, seed=100 + seed)
    result = genetic_algorithm(W)
    assert is_permutation(result.sequence, 8)
    assert result.reward == pytest.approx(dynamic_programming(W).reward, abs=1e-9)
    assert result.reward == pytest.approx(sequence_rewards(W, np.array([result.sequence]))[0])


def test_genetic_algorithm_finds_optimum_with_turn_coupling():
    W = turning_weights(8, seed=3)
    assert genetic_algorithm(W).reward == pytest.approx(dynamic_programming(W).reward, abs=1e-9)


def test_genetic_algorithm_is_deterministic_for_a_seed():
    W = random_weights(9, 2, seed=11)
    assert genetic_algorithm(W, seed=5) == genetic_algorithm(W, seed=5)
    plain = {"local_search_fraction": 0.0, "seed": 6}
    assert genetic_algorithm(W, **plain) == genetic_algorithm(W, **plain)


def test_plain_genetic_algorithm_stops_on_stall_and_counts_evaluations():
    flat = np.ones((8, 8, 8))  # every sequence ties, so the best never improves
    result = genetic_algorithm(
        flat, population=20, elite_count=3, stall_generations=7, local_search_fraction=0.0
    )
    assert result.generations == 7
    assert result.evaluations == 20 + 7 * (20 - 3)
    assert result.reward == pytest.approx(7.0)


def test_genetic_algorithm_respects_generation_cap_and_tiny_population():
    W = random_weights(7, 1, seed=2)
    result = genetic_algorithm(W, population=2, tournament_size=1, elite_count=1, generations=3)
    assert result.generations == 3 and is_permutation(result.sequence, 7)
    assert result.reward == pytest.approx(sequence_rewards(W, np.array([result.sequence]))[0])


# --- small M -----------------------------------------------------------------------------


@pytest.mark.parametrize("order", [1, 2])
def test_single_task(order):
    W = random_weights(1, order, seed=1)
    expected = W[(0,) * order + (1,)]
    for solver in (dynamic_programming, brute_force, genetic_algorithm):
        result = solver(W)
        assert isinstance(result, SequenceResult)
        assert result.sequence == (1,) and result.reward == pytest.approx(expected)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_two_tasks(order):
    W = random_weights(2, order, seed=order)
    pad = (0,) * (order - 1)
    rewards = {(1, 2): W[pad + (0, 1)] + W[pad + (1, 2)], (2, 1): W[pad + (0, 2)] + W[pad + (2, 1)]}
    best = max(rewards, key=rewards.get)
    for solver in (dynamic_programming, brute_force, genetic_algorithm):
        result = solver(W)
        assert result.sequence == best and result.reward == pytest.approx(rewards[best])


# --- validation -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("W", "message"),
    [
        (np.zeros((3, 4)), "equal dimensions"),
        (np.zeros(4), "ndim"),
        (np.zeros((1, 1)), "at least one task"),
        (np.full((3, 3, 3), np.nan), "non-finite"),
        (np.array([["a", "b"], ["c", "d"]]), "numeric"),
    ],
)
def test_invalid_weights_raise(W, message):
    for solver in (dynamic_programming, brute_force, genetic_algorithm):
        with pytest.raises(ValueError, match=message):
            solver(W)
    with pytest.raises(ValueError, match=message):
        sequence_rewards(W, np.array([[1, 2]]))


def test_single_infinite_entry_is_rejected():
    W = random_weights(4, 2, seed=0)
    W[1, 1, 1] = np.inf  # a don't-care entry, still must be finite
    with pytest.raises(ValueError, match="1 non-finite"):
        dynamic_programming(W)


@pytest.mark.parametrize(
    ("options", "name"),
    [
        ({"population": 1}, "population"),
        ({"population": 10.5}, "population"),
        ({"generations": 0}, "generations"),
        ({"crossover_probability": 1.5}, "crossover_probability"),
        ({"mutation_probability": -0.1}, "mutation_probability"),
        ({"tournament_size": 0}, "tournament_size"),
        ({"population": 5, "tournament_size": 6}, "tournament_size"),
        ({"population": 5, "elite_count": 5}, "elite_count"),
        ({"stall_generations": 0}, "stall_generations"),
        ({"local_search_fraction": 2.0}, "local_search_fraction"),
    ],
)
def test_invalid_ga_options_raise(options, name):
    with pytest.raises(ValueError, match=name):
        genetic_algorithm(random_weights(4, 1, seed=0), **options)


def test_leg_indices_rejects_bad_order():
    with pytest.raises(ValueError, match="order"):
        leg_indices((1, 2), order=0)


# --- incremental local search ---------------------------------------------------------------


@dataclasses.dataclass
class StoredLeg:
    """What the chain store reads of a solved leg."""

    success: bool
    reward: float


def random_store(tasks: int, order: int, seed: int, plans: int = 6) -> ChainStore:
    """A chain store as the evolution leaves it: every leg from X0, random order-K chains with
    their prefixes, some failed, and whole fine-planned plans with every prefix (long chains)."""
    rng = np.random.default_rng(seed)
    store = ChainStore(tasks, order, rng.uniform(20.0, 90.0, (tasks + 1, tasks + 1)))
    chains = [tuple(int(t) + 1 for t in rng.permutation(tasks)[: order + 1]) for _ in range(tasks)]
    chains += [tuple(int(t) + 1 for t in rng.permutation(tasks)) for _ in range(plans)]
    chains += [(t,) for t in range(1, tasks + 1)]
    for chain in chains:
        for length in range(1, len(chain) + 1):
            if chain[:length] not in store:
                leg = StoredLeg(bool(rng.random() > 0.1), float(rng.uniform(10.0, 80.0)))
                store.add(chain[:length], leg)
    return store


def near_plans(store: ChainStore, rng, count: int) -> np.ndarray:
    """Random plans, and stored plans with a few tasks swapped (their legs read long chains)."""
    tasks = store.num_tasks
    plans = [rng.permutation(tasks) + 1 for _ in range(count)]
    stored = [np.array(c) for c in store.entries if len(c) == tasks]
    for plan in stored:
        swapped = plan.copy()
        a, b = rng.choice(tasks, 2, replace=False)
        swapped[[a, b]] = swapped[[b, a]]
        plans += [plan, swapped]
    return np.array(plans, dtype=np.intp)


def learned_plans(tensors, rng, count: int) -> np.ndarray:
    """Random plans, and every longest computed chain completed at random (plans whose leading
    legs read their computed prefix: the moves there read more than their window)."""
    tasks = tensors.num_tasks
    plans = [rng.permutation(tasks) + 1 for _ in range(count)]
    chains = tensors.entries
    for chain in [c for c in chains if not any(d[: len(c)] == c != d for d in chains)]:
        rest = [t for t in rng.permutation(tasks) + 1 if t not in chain]
        plans.append(np.array(list(chain) + rest))
    return np.array(plans, dtype=np.intp)


def model_and_plans(kind: str, tasks: int, order: int, seed: int, count: int):
    """A leg-reward model of each kind the GA scores incrementally, and plans to move from:
    dense weights, a chain store, the learned estimate (as the evolution's tensors) and its
    optimistic bound (narrow and wide, as the guided evolution's GA runs)."""
    rng = np.random.default_rng(seed)
    if kind == "dense":
        model = DenseLegRewards(random_weights(tasks, order, seed=seed))
        return model, np.array([rng.permutation(tasks) + 1 for _ in range(count)])
    if kind == "store":
        model = random_store(tasks, order, seed=seed)
        return model, near_plans(model, rng, count)
    tensors = _learned_tensors(tasks, computed=tasks + 5, seed=seed)  # order 2
    model = {
        "learned": tensors,
        "optimistic": OptimisticRewards(tensors),
        "wide": OptimisticRewards(tensors, wide=True),
    }[kind]
    return model, learned_plans(tensors, rng, count)


@pytest.mark.parametrize(
    ("order", "kind"),
    [(1, "dense"), (2, "dense"), (3, "dense"), (1, "store"), (2, "store")]
    + [(2, "learned"), (2, "optimistic"), (2, "wide")],
)
def test_incremental_move_scores_are_the_full_scores(order, kind):
    """Every move's incremental score is within its tolerance of scoring the new plan in full,
    except the moves flagged unknown (a longer stored chain, or a computed prefix, may be read);
    on the stores and the learned estimate some moves are flagged and far more are not."""
    tasks = 9
    model, plans = model_and_plans(kind, tasks, order, seed=order, count=12)
    moves = neighbourhood(tasks)
    legs = model.leg_rewards(plans)
    scores, unknown, tolerance = neighbour_scores(model, plans, legs.sum(axis=1), legs)
    full = total_rewards(model, plans[:, moves].reshape(-1, tasks)).reshape(scores.shape)
    error = np.where(unknown, 0.0, np.abs(scores - full))
    assert np.all(error <= tolerance[:, None]), error.max()
    assert 0 < tolerance.max() < 1e-4
    if kind == "dense":
        assert not unknown.any()
    else:
        assert unknown.any() and not unknown.all()
    if kind == "store":
        wrong = np.abs(scores - full) > tolerance[:, None]
        assert wrong.any() and np.all(unknown[wrong])  # the flags catch every long-chain read


def reference_climb(model, plan: np.ndarray) -> tuple[np.ndarray, float, int]:
    """Best improvement over every move, each neighbour scored in full, ties to the first move."""
    moves, evaluations = neighbourhood(len(plan)), 0
    score = total_rewards(model, plan[None])[0]
    while True:
        neighbours = plan[moves]
        scores = total_rewards(model, neighbours)
        evaluations += len(moves)
        best = int(np.argmax(scores))
        if not scores[best] > score:
            return plan, score, evaluations
        plan, score = neighbours[best], scores[best]


@pytest.mark.parametrize("kind", ["dense", "store", "learned", "optimistic", "wide"])
def test_climbs_make_the_reference_climbs_choices_and_remember_them(kind, monkeypatch):
    monkeypatch.setattr(local_search, "INCREMENTAL_WORK", 0)  # every step incremental
    tasks = 10
    model, plans = model_and_plans(kind, tasks, 2, seed=9, count=6)
    climbs = local_search.Climbs(model, neighbourhood(tasks))
    expected = [reference_climb(model, plan) for plan in plans]
    for _ in range(2):  # the second time every climb is remembered
        climbed, rewards, evaluations = climbs.climb(plans, total_rewards(model, plans))
        np.testing.assert_array_equal(climbed, [plan for plan, _, _ in expected])
        np.testing.assert_array_equal(rewards, [reward for _, reward, _ in expected])
        assert evaluations == sum(count for _, _, count in expected)
    assert len(climbs.memo) >= len(plans)


@pytest.mark.parametrize("kind", ["dense", "store", "learned", "wide"])
def test_the_ga_gives_the_same_result_with_incremental_and_full_scoring(kind, monkeypatch):
    tasks = 12 if kind in ("dense", "store") else 10  # the learned estimate on table1's 10 tasks
    model, _ = model_and_plans(kind, tasks, 2, seed=4, count=0)
    monkeypatch.setattr(local_search, "INCREMENTAL_WORK", 0)
    incremental = genetic_algorithm(model, seed=2, generations=40)
    monkeypatch.setattr(local_search, "INCREMENTAL_WORK", np.inf)
    assert genetic_algorithm(model, seed=2, generations=40) == incremental


def test_a_run_continues_from_an_earlier_population():
    W = random_weights(9, 2, seed=12)
    first = genetic_algorithm(W, seed=1, generations=3)
    assert first.population.shape == (100, 9) and tuple(first.population[0]) == first.sequence
    again = genetic_algorithm(W, seed=1, generations=3, initial_population=first.population)
    assert again.reward >= first.reward  # the best of the first run is in the first generation
    assert again == genetic_algorithm(W, seed=1, generations=3, initial_population=first.population)
    with pytest.raises(ValueError, match="initial_population: every row must be a permutation"):
        genetic_algorithm(W, initial_population=[[1] * 9])
    with pytest.raises(ValueError, match=r"initial_population: must have shape \(P, 9\)"):
        genetic_algorithm(W, initial_population=np.arange(1, 9)[None])


class MisdeclaredWindows(DenseLegRewards):
    """A model whose declared windows are not what its legs read."""

    def window_rewards(self, windows):
        return super().window_rewards(windows) + 1.0


def test_a_model_whose_windows_disagree_with_its_legs_is_scored_in_full(monkeypatch):
    model = MisdeclaredWindows(random_weights(10, 2, seed=5))
    monkeypatch.setattr(local_search, "INCREMENTAL_WORK", np.inf)
    full = genetic_algorithm(model, seed=1, generations=20)
    monkeypatch.setattr(local_search, "INCREMENTAL_WORK", 0)
    with pytest.warns(RuntimeWarning, match="window_rewards disagrees with leg_rewards"):
        assert genetic_algorithm(model, seed=1, generations=20) == full
