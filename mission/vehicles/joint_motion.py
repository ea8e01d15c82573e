"""The arm's joint motions: minimum-jerk (quintic) from one joint vector to another, at rest at both
ends (the reach, the corrective reaches and the stow, docs/method.md 11.3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class JointMotion:
    """Minimum-jerk (quintic) motion from `start` to `end` [rad] over `duration` [s]."""

    start: np.ndarray
    end: np.ndarray
    duration: float

    def at(self, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint angles, rates and accelerations at time `tau` (clamped to [0, duration])."""
        T = self.duration
        s = min(max(tau / T, 0.0), 1.0)
        delta = np.asarray(self.end, float) - np.asarray(self.start, float)
        shape = 10 * s**3 - 15 * s**4 + 6 * s**5
        rate = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
        accel = (60 * s - 180 * s**2 + 120 * s**3) / T**2
        return self.start + delta * shape, delta * rate, delta * accel
