"""Predicted legs (docs/method.md, sections 4.3 and 4.4): one leg's `Prediction`, and the learned
estimate's table of them (`PredictedLegs`): per row (a start state: a table row (p, a) or a
prefix-trie node) and target task, the predicted reward, the optimistic bonus (narrow and wide),
the TOA with its standard deviation, and the arrival state.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np

FIELDS = ("mean", "bonus", "wide_bonus", "toa", "std", "arrival")


@dataclass(frozen=True)
class Prediction:
    """The prediction of a chain's last leg."""

    state: np.ndarray  # predicted arrival state (nx,)
    reward: float  # predicted reward of the leg
    toa: float  # predicted TOA [s]
    # "computed", "deeper", "lower", "geometric", "learned" or "context" (the learned model's
    # prediction of a leg whose start no solved leg gives: docs/method.md 4.4)
    source: str
    chain: tuple[int, ...]  # the chain that supplied it (the asked-for chain for an estimate)
    toa_std: float = 0.0  # the learned estimate's standard deviation of the TOA [s]
    scale: float = 1.0  # the calibration factor toa_std includes (LearnedEstimate.observe)


class PredictedLegs:
    """Predicted legs by row (a start state) and target: rewards, bonus, TOA, arrival.

    The arrays are read-only outside `writing()`, so that the optimistic rewards the GA reads at
    every climb step (`rewards`) are summed once per change, not once per read."""

    def __init__(self, shape: tuple[int, int], state_size: int):
        self.mean = np.zeros(shape)  # predicted rewards
        self.bonus = np.zeros(shape)  # optimistic minus predicted reward
        self.wide_bonus = np.zeros(shape)  # the same with the context spread (LearnedEstimate)
        self.toa = np.zeros(shape)  # [s]
        self.std = np.zeros(shape)  # [s]
        self.arrival = np.zeros(shape + (state_size,))
        self._optimistic: dict[bool, np.ndarray] = {}  # wide -> mean + bonus
        self._lock()

    def rewards(self, optimistic: bool, wide: bool = False) -> np.ndarray:
        if not optimistic:
            return self.mean
        if wide not in self._optimistic:
            total = self.mean + (self.wide_bonus if wide else self.bonus)
            total.flags.writeable = False
            self._optimistic[wide] = total
        return self._optimistic[wide]

    @contextlib.contextmanager
    def writing(self):
        """The arrays writable (or replaceable) inside the block; the sums recomputed after."""
        for name in FIELDS:
            getattr(self, name).flags.writeable = True
        try:
            yield self
        finally:
            self._optimistic.clear()
            self._lock()

    def _lock(self) -> None:
        for name in FIELDS:
            getattr(self, name).flags.writeable = False

    def grow(self, rows: int) -> None:
        extra = rows - self.mean.shape[0]
        with self.writing():
            for name in FIELDS:
                array = getattr(self, name)
                setattr(self, name, np.concatenate([array, np.zeros((extra,) + array.shape[1:])]))
