"""A seeded, piecewise-constant random disturbance on the spacecraft's generalized forces.

Every `period` seconds a new sample is drawn and held: [Fx, Fy] ~ N(0, sigma^2) each [N] in the
world frame W, and tau ~ N(0, (sigma * torque_arm)^2) [N m] (a force of the same size acting at
`torque_arm` metres from the centre of mass). Sample k (held on [k period, (k + 1) period)) depends
only on (seed, k), so a run is reproducible and independent of the integrator's step sizes.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class RandomForceDisturbance(LeafSystem):
    """Output `generalized_force` (3): the held disturbance sample [Fx, Fy, tau] in W.

    The sample is discrete state, refreshed by a periodic discrete update at k * period, so the
    integrator sees its jumps as events rather than as discontinuities inside a step.
    """

    def __init__(self, sigma: float, *, period: float, torque_arm: float, seed: int):
        """
        Args:
            sigma: standard deviation of Fx and Fy [N], >= 0.
            period: hold time of a sample [s], > 0.
            torque_arm: tau's standard deviation is sigma * torque_arm [m], >= 0.
            seed: random seed; the same seed gives the same sequence of samples.
        """
        super().__init__()
        if sigma < 0 or torque_arm < 0 or not period > 0:
            raise ValueError(
                f"disturbance needs sigma >= 0, torque_arm >= 0, period > 0; "
                f"got {sigma}, {torque_arm}, {period}"
            )
        self.scale = np.array([sigma, sigma, sigma * torque_arm])
        self.period = float(period)
        self.seed = int(seed)
        self._sample_index = self.DeclareDiscreteState(BasicVector(self.sample(0)))
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._refresh)
        self.generalized_force_port = self.DeclareStateOutputPort(
            "generalized_force", self._sample_index
        )

    def sample(self, k: int) -> np.ndarray:
        """The sample held on [k period, (k + 1) period): [Fx, Fy, tau] [N, N, N m]."""
        rng = np.random.default_rng([self.seed, int(k)])
        return self.scale * rng.standard_normal(3)

    def _refresh(self, context, discrete_state) -> None:
        k = round(context.get_time() / self.period)
        discrete_state.get_mutable_vector(self._sample_index).SetFromVector(self.sample(k))
