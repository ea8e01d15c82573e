"""The memetic GA's neighbourhood (every swap, inversion and insertion move) and its incremental
evaluation (docs/method.md, sections 7 and 13.3).

A move changes the tasks at positions lo..hi of a plan, so on a model whose leg values depend only
on each leg's window (its last K + 1 tasks) it changes the values of the legs lo..hi + K alone, and
most of those read a window that the plan already has, forwards (an insertion shifts a block) or
backwards (an inversion reverses one). Per plan, the window values F (forwards) and R (backwards)
are computed once, with their prefix sums; a move's new score is then the plan's score plus a few
range sums and the values of the at most 2 K + 2 windows that straddle its ends. For every move,
which legs it changes, and which of them read a forward range, a backward range or a new window,
depends only on the move and M, so it is worked out once per (M, window width)
(`MoveTable`), and a climb step costs O(K) per move instead of O(M).

The models (`mission.planning.rewards`) say where that is exact: `context_flags` marks the legs
whose last K + 2 tasks may be read by a longer chain (the chain store's rule 1, docs/method.md 4.3);
a move whose new plan has such a leg at or after its first change is scored in full instead. The
hill climb re-scores the best moves in full before choosing, so it makes the same choices as
scoring every neighbour in full (`mission.planning.local_search`).
"""

from __future__ import annotations

import functools
import itertools
import warnings
from dataclasses import dataclass

import numpy as np


@functools.lru_cache(maxsize=16)
def neighbourhood(tasks: int) -> np.ndarray:
    """Position permutations of every swap, inversion and insertion move, distinct, sorted (the
    order in which ties between equally good moves are broken)."""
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
    moves = np.unique(np.array(moves, dtype=np.intp).reshape(-1, tasks), axis=0)
    moves.flags.writeable = False
    return moves


@dataclass(frozen=True)
class MoveTable:
    """What each move does to the windows of width w of a plan of M tasks.

    Leg p's window is the tasks at positions p - w + 1 .. p (positions < 0 are padding, M in the
    tables). After the move, leg p reads the positions moves[:, p - w + 1 .. p] of the old plan.
    Its new window is then an old leg's window (F, forwards), an old window reversed (R: R[q] is
    the window of positions q + w - 1, ..., q), or neither ("explicit").

    Attributes:
        first: (moves,) the first position the move changes.
        forward: runs (starts, stops, signs), each (moves, r), of the F values the move adds
            (+1: a new leg reads F[q]) or removes (-1: leg p's window changes, F[p] leaves), as
            [start, stop) ranges of F's prefix sums.
        backward: runs of the R values the new legs read (R[q] for q in [start, stop)).
        positions: (M + (M - w + 1) + n, w) the windows to evaluate per plan: F's, R's, then
            the n other new windows (each once), rows [backward_end, ...).
        explicit: (moves, e) each move's other new windows, as rows of positions[backward_end:]
            (n: none).
    """

    first: np.ndarray
    forward: tuple[np.ndarray, np.ndarray, np.ndarray]
    backward: tuple[np.ndarray, np.ndarray, np.ndarray]
    positions: np.ndarray
    backward_end: int
    explicit: np.ndarray


@functools.lru_cache(maxsize=16)
def move_table(tasks: int, width: int) -> MoveTable:
    moves = neighbourhood(tasks)
    count = len(moves)
    pad = np.full((count, width - 1), -1, dtype=np.intp)
    extended = np.concatenate([pad, moves], axis=1)
    view = np.lib.stride_tricks.sliding_window_view(extended, width, axis=1)  # (moves, M, w)
    identity = np.arange(tasks)[:, None] - np.arange(width - 1, -1, -1)[None, :]
    identity = np.where(identity < 0, -1, identity)
    changed = np.any(view != identity[None], axis=2)
    unpadded = (np.arange(tasks) >= width - 1)[None, :]
    steps = np.diff(view, axis=2)
    forward = changed & unpadded & np.all(steps == 1, axis=2)
    backward = changed & unpadded & np.all(steps == -1, axis=2)
    explicit = changed & ~forward & ~backward
    last = view[..., -1]
    forward_sign = -changed.astype(np.int8)
    rows, legs = np.nonzero(forward)
    forward_sign[rows, last[rows, legs]] += 1
    backward_sign = np.zeros((count, max(0, tasks - width + 1)), dtype=np.int8)
    rows, legs = np.nonzero(backward)
    backward_sign[rows, last[rows, legs]] = 1
    rows, legs = np.nonzero(explicit)
    positions = view[rows, legs]
    windows, which = np.unique(
        np.where(positions < 0, tasks, positions), axis=0, return_inverse=True
    )
    per_move = np.bincount(rows, minlength=count)
    rank = np.arange(len(rows)) - np.repeat(np.cumsum(per_move) - per_move, per_move)
    index = np.full((count, max(1, int(per_move.max(initial=0)))), len(windows), dtype=np.intp)
    index[rows, rank] = which.ravel()
    first = np.argmax(moves != np.arange(tasks)[None, :], axis=1)
    reverse = np.arange(max(0, tasks - width + 1))[:, None] + np.arange(width - 1, -1, -1)
    positions = np.concatenate([np.where(identity < 0, tasks, identity), reverse, windows])
    runs = _runs(forward_sign), _runs(backward_sign)
    return MoveTable(first, *runs, positions, tasks + len(reverse), index)


def _runs(signs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The runs of equal nonzero entries of each row of `signs` (moves, L): (starts, stops,
    signs), each (moves, r), [start, stop) ranges, rows with fewer runs padded by (0, 0, 0)."""
    count = len(signs)
    padded = np.pad(signs, ((0, 0), (1, 1)))
    edges = padded[:, 1:] != padded[:, :-1]  # a run starts or ends between two entries
    rows, cuts = np.nonzero(edges)
    begins = padded[rows, cuts + 1] != 0  # the entry after the cut is inside a run
    rows, starts = rows[begins], cuts[begins]
    per_move = np.bincount(rows, minlength=count)
    size = max(1, int(per_move.max(initial=0)))
    rank = np.arange(len(rows)) - np.repeat(np.cumsum(per_move) - per_move, per_move)
    ends = np.nonzero(edges & (padded[:, :-1] != 0))  # cuts after a run's last entry
    table = np.zeros((3, count, size), dtype=np.intp)
    table[0, rows, rank] = starts
    table[1, rows, rank] = ends[1]
    table[2, rows, rank] = signs[rows, starts]
    return table[0], table[1], table[2]


def _changes(values, sequences, table: MoveTable, width: int):
    """Per row of `sequences` (rows, M): the forward window values F (rows, M) under `values` (a
    function of (N, width) windows), the change of the summed window values by each move
    (rows, moves), and a bound on the magnitudes summed (rows,), for the rounding bound."""
    rows, tasks = sequences.shape
    padded = np.concatenate([sequences, np.zeros((rows, 1), dtype=np.intp)], axis=1)  # M: pad
    # `take` on flat or axis-1 indices: the same values as fancy indexing, several times faster
    flat = (np.arange(rows)[:, None] * (tasks + 1) + table.positions.ravel()[None, :]).ravel()
    every = values(padded.ravel().take(flat).reshape(-1, width)).reshape(rows, -1)
    forward, backward = every[:, :tasks], every[:, tasks : table.backward_end]
    explicit = np.concatenate([every[:, table.backward_end :], np.zeros((rows, 1))], axis=1)
    change = _run_sums(forward, table.forward) + _run_sums(backward, table.backward)
    for column in table.explicit.T:  # a few columns: faster than a reduction over them
        change += explicit.take(column, axis=1)
    bound = np.abs(every).max(axis=1) * (2 * tasks + table.explicit.shape[1])
    return forward, change, bound


def _run_sums(values: np.ndarray, runs) -> np.ndarray:
    """(rows, moves) signed sums of `values` (rows, L) over each move's runs."""
    starts, stops, signs = runs
    prefix = np.concatenate([np.zeros((len(values), 1)), np.cumsum(values, axis=1)], axis=1)
    total = np.zeros((len(values), len(starts)))
    for start, stop, sign in zip(starts.T, stops.T, signs.T):
        total += (prefix.take(stop, axis=1) - prefix.take(start, axis=1)) * sign
    return total


def _tail_sums(values: np.ndarray) -> np.ndarray:
    """(rows, M + 1) sums of values[:, p:] for p = 0..M."""
    tails = np.cumsum(values[:, ::-1], axis=1)[:, ::-1]
    return np.concatenate([tails, np.zeros((len(values), 1))], axis=1)


def neighbour_scores(model, sequences, fitness, legs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scores of every move of `neighbourhood(M)` applied to each row of `sequences`.

    Args:
        model: a leg-reward model with `window_rewards` and `context_flags`.
        sequences: (rows, M) plans; `fitness` (rows,) their scores; `legs` (rows, M) their legs'
            values (model.leg_rewards).

    Returns:
        (scores, unknown, tolerance): (rows, moves) scores, off the full score of the new plan by
        less than `tolerance` (rows,) (rounding) except where `unknown` (rows, moves) is True (a
        leg of the new plan may read a longer chain: score it in full).
    """
    tasks, width = sequences.shape[1], model.order + 1
    table = move_table(tasks, width)
    forward, change, scale = _changes(model.window_rewards, sequences, table, width)
    corrections = _tail_sums(legs - forward)  # rule 1 in the plan's legs, from `first` on
    scores = fitness[:, None] + change - corrections.take(table.first, axis=1)
    if model.context_flags(np.zeros((0, width + 1), dtype=np.intp)) is None:
        unknown, flagged = np.zeros(scores.shape, dtype=bool), np.zeros(legs.shape, dtype=bool)
    else:
        unknown, flagged = _context_flags(model, sequences, move_table(tasks, width + 1), width + 1)
    reach = model.prefix_legs(sequences) if hasattr(model, "prefix_legs") else None
    if reach is not None:
        _leading_legs(model, sequences, reach, table, width, scores, unknown)
        flagged = flagged | (np.arange(tasks)[None, :] < reach[:, None])
    inconsistent = np.any((legs != forward) & ~flagged, axis=1)  # the model's windows are wrong
    if inconsistent.any():
        warnings.warn(
            "leg-reward model: window_rewards disagrees with leg_rewards on legs it does not "
            "flag; those plans' moves are scored in full",
            RuntimeWarning,
            stacklevel=2,
        )
        unknown[inconsistent] = True
    scale += np.abs(fitness) + np.abs(corrections).max(axis=1)
    return scores, unknown, 1e-9 * (1.0 + scale)


def _context_flags(model, sequences, table: MoveTable, width: int):
    """(rows, moves) True where the new plan has a leg at or after the move's first change whose
    last K + 2 tasks `model.context_flags` marks (its value may not be its window's), and
    (rows, M) the plans' own marked legs."""
    flag = lambda windows: model.context_flags(windows).astype(float)  # noqa: E731
    forward, change, _ = _changes(flag, sequences, table, width)
    return (_tail_sums(forward)[:, table.first] + change) > 0.5, forward > 0.5


def _leading_legs(model, sequences, reach, table: MoveTable, width: int, scores, unknown) -> None:
    """In place, the moves whose first change falls among a plan's `reach` leading legs (those
    that read more than their window, `prefix_legs`): the legs before the change are the plan's,
    the new leg there is `model.leading_legs` instead of its window's value, and the legs after
    it read their windows; unknown where `leading_legs` is NaN (later legs may read more)."""
    row, move = np.nonzero(table.first[None, :] < reach[:, None])
    if not row.size:
        return
    tasks = sequences.shape[1]
    first = table.first[move]
    span = first[:, None] + np.arange(1 - width, 1)[None, :]  # the new window's positions
    old = neighbourhood(tasks)[move[:, None], np.maximum(span, 0)]  # ... in the old plan
    padded = np.concatenate([sequences, np.zeros((len(sequences), 1), dtype=np.intp)], axis=1)
    windows = padded[row[:, None], np.where(span >= 0, old, tasks)]
    value = model.leading_legs(sequences, row, first, windows[:, -1])
    scores[row, move] += value - model.window_rewards(windows)
    unknown[row, move] |= np.isnan(value)
