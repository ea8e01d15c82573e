"""The mesh of a leg: where its intervals (Hermite-Simpson) or segments (Radau) break, as fractions
of the free duration T, and its refinement where the independent check found the largest defect.

A mesh is in fractions of T, so it does not change when IPOPT stretches the duration: the cone's
final approach covers the same nodes for every T, and a refined mesh carries over to a re-solve.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

REFINE_SHARE = 0.25  # intervals whose defect is at least this share of the largest are split


@dataclass(frozen=True)
class Mesh:
    """Breaks 0 = b_0 < b_1 < ... < b_K = 1 (fractions of T) of K intervals or segments, and the
    collocation points per segment where the transcription has segments (Radau's degree)."""

    breaks: tuple[float, ...]
    degree: int | None = None

    @classmethod
    def uniform(cls, intervals: int, degree: int | None = None) -> Mesh:
        return cls(tuple(np.linspace(0.0, 1.0, intervals + 1).tolist()), degree)

    @property
    def intervals(self) -> int:
        return len(self.breaks) - 1

    @property
    def lengths(self) -> np.ndarray:
        """Interval lengths as fractions of T (K,)."""
        return np.diff(np.asarray(self.breaks))

    def split(self, intervals) -> Mesh:
        """The mesh with each of `intervals` (indices) halved."""
        breaks = list(self.breaks)
        for k in sorted(set(int(i) for i in intervals), reverse=True):
            breaks.insert(k + 1, 0.5 * (breaks[k] + breaks[k + 1]))
        return Mesh(tuple(breaks), self.degree)

    def refined(self, defects) -> Mesh:
        """Halves the intervals whose defect (one per interval, >= 0) is at least REFINE_SHARE of
        the largest: the error is concentrated where it is made, and each halving cuts that
        interval's local error by 2^(order + 1)."""
        defects = np.asarray(defects, float)
        if defects.shape != (self.intervals,):
            raise ValueError(f"{defects.shape[0]} defects for {self.intervals} intervals")
        worst = float(defects.max())
        return self.split(np.flatnonzero(defects >= REFINE_SHARE * worst))


def cone_first_node(fractions, final_approach_fraction: float) -> int:
    """First node of the final approach: the last node at or before (1 - f) T, so that every node
    at t >= (1 - f) T is covered (fractions: the nodes' t / T, increasing from 0 to 1)."""
    fractions = np.asarray(fractions, float)
    limit = 1.0 - final_approach_fraction + 1e-12
    return int(np.flatnonzero(fractions <= limit)[-1])
