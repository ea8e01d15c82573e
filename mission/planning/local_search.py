"""The memetic GA's hill climb (docs/method.md, section 7): best improvement over every swap,
inversion and insertion move (`mission.planning.moves`), to a local optimum.

Every step takes the best of all moves (the first in `neighbourhood` order among equals) while it
strictly improves. Two things make it cheaper without changing a choice:
    - on a model with windows (`rewards.has_windows`) a step with enough work scores the moves
      incrementally (`moves.neighbour_scores`) and scores in full only the moves whose score is
      unknown (a longer stored chain, or a computed prefix, may be read) or within rounding of
      the best;
    - a climb is deterministic, so one GA run keeps every plan a climb passed through with the
      local optimum it led to (`Climbs`): a later climb reaching such a plan jumps to the end,
      and counts the evaluations the climb would have made.
"""

from __future__ import annotations

import numpy as np

from mission.planning.moves import neighbour_scores
from mission.planning.rewards import has_windows, total_rewards

INCREMENTAL_WORK = 40_000  # legs that full scoring would score, above which a step is incremental
REMEMBER = True  # keep the climbs of a GA run (False: every climb from its start; for timing)


class Climbs:
    """The hill climbs of one GA run on one model, with their memo.

    Args:
        model: the leg-reward model (it must not change while the climbs are used).
        moves: (moves, M) position permutations (`moves.neighbourhood`).
    """

    def __init__(self, model, moves: np.ndarray):
        self.model, self.moves = model, moves
        self.windows = has_windows(model)
        self.memo: dict[bytes, tuple[np.ndarray, float, int]] = {}  # plan -> optimum, score, steps

    def climb(
        self, sequences: np.ndarray, fitness: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, int]:
        """Climbs each row to its local optimum; returns (sequences, rewards, evaluations), the
        evaluations counting every neighbour scored (as if no climb had been remembered)."""
        sequences, fitness = sequences.copy(), fitness.copy()
        paths: list[list[bytes]] = [[] for _ in sequences]
        steps = np.zeros(len(sequences), dtype=np.int64)  # evaluations of the whole neighbourhood
        active = np.arange(len(sequences))
        while active.size:
            active = self._recall(sequences, fitness, steps, paths, active)
            if not active.size:
                break
            rows = sequences[active]
            best_move, best_score = self._best_moves(rows, fitness[active])
            steps[active] += 1
            better = best_score > fitness[active]
            sequences[active[better]] = np.take_along_axis(
                rows[better], self.moves[best_move[better]], axis=1
            )
            fitness[active[better]] = best_score[better]
            active = active[better]
        for row, path in enumerate(paths if REMEMBER else ()):
            for done, key in enumerate(path):
                self.memo[key] = (
                    sequences[row].copy(),
                    float(fitness[row]),
                    int(steps[row]) - done,
                )
        return sequences, fitness, int(steps.sum()) * len(self.moves)

    def _recall(self, sequences, fitness, steps, paths, active) -> np.ndarray:
        """Rows whose plan a climb passed through before jump to its end; returns the others,
        their plan added to their path."""
        going = []
        for row in active:
            key = _key(sequences[row])
            known = self.memo.get(key) if REMEMBER else None
            if known is None:
                paths[row].append(key)
                going.append(row)
            else:
                sequences[row], fitness[row], left = known
                steps[row] += left
        return np.array(going, dtype=np.intp)

    def _best_moves(self, rows, fitness) -> tuple[np.ndarray, np.ndarray]:
        work = rows.size * len(self.moves)
        if self.windows and work >= INCREMENTAL_WORK:
            return incremental_best_moves(self.model, rows, fitness, self.moves)
        return full_best_moves(self.model, rows, fitness, self.moves)


def _key(sequence: np.ndarray) -> bytes:
    return sequence.astype(np.int16).tobytes()


def full_best_moves(W, rows, fitness, moves) -> tuple[np.ndarray, np.ndarray]:
    """The best move of each row and its score, every neighbour scored in full."""
    scores = total_rewards(W, rows[:, moves].reshape(-1, rows.shape[1]))
    scores = scores.reshape(len(rows), len(moves))
    best_move = np.argmax(scores, axis=1)
    return best_move, scores[np.arange(len(rows)), best_move]


def incremental_best_moves(W, rows, fitness, moves) -> tuple[np.ndarray, np.ndarray]:
    """As `full_best_moves`, from incremental scores: the neighbours whose score is unknown, and
    those within rounding of the best, are scored in full; the best of those is the best move
    (a row none of whose moves can improve it gets score -inf)."""
    legs = W.leg_rewards(rows)
    scores, unknown, tolerance = neighbour_scores(W, rows, fitness, legs)
    exact = np.full(scores.shape, -np.inf)
    where = np.nonzero(unknown)
    exact[where] = scores[where] = _rescore(W, rows, moves, where)
    top = scores.max(axis=1)
    hopeful = top + tolerance > fitness  # else no move can improve the row
    near = (scores >= (top - tolerance)[:, None]) & hopeful[:, None] & ~unknown
    where = np.nonzero(near)
    exact[where] = _rescore(W, rows, moves, where)
    best_move = np.argmax(exact, axis=1)
    return best_move, np.where(hopeful, exact[np.arange(len(rows)), best_move], -np.inf)


def _rescore(W, rows, moves, where) -> np.ndarray:
    """Full scores of the neighbours (row, move) in `where`."""
    row, move = where
    if not row.size:
        return np.zeros(0)
    return total_rewards(W, np.take_along_axis(rows[row], moves[move], axis=1))
