"""A seeded, piecewise-constant random disturbance on the spacecraft's generalized forces.

Every `period` seconds a new sample is drawn and held, in the vehicle's generalized forces: each
force coordinate ~ N(0, sigma^2) [N] in the world frame W ([Fx, Fy] planar, [Fx, Fy, Fz] spatial),
and each attitude coordinate's torque ~ N(0, (sigma * torque_arm)^2) [N m] (a force of the same
size acting at `torque_arm` metres from the centre of mass). Sample k (held on [k period, (k + 1) period)) depends
only on (seed, k), so a run is reproducible and independent of the integrator's step sizes.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class RandomForceDisturbance(LeafSystem):
    """Output `generalized_force` (force_dims + torque_dims): the held sample [forces, torques].

    The sample is discrete state, refreshed by a periodic discrete update at k * period, so the
    integrator sees its jumps as events rather than as discontinuities inside a step.
    """

    def __init__(
        self,
        sigma: float,
        *,
        period: float,
        torque_arm: float,
        seed: int,
        force_dims: int = 2,
        torque_dims: int = 1,
    ):
        """
        Args:
            sigma: standard deviation of each force [N], >= 0.
            period: hold time of a sample [s], > 0.
            torque_arm: a torque's standard deviation is sigma * torque_arm [m], >= 0.
            seed: random seed; the same seed gives the same sequence of samples.
            force_dims, torque_dims: the vehicle's force and torque coordinates (the defaults are
                the planar vehicle's [Fx, Fy, tau]; the spatial vehicle has 3 and 3).
        """
        super().__init__()
        if sigma < 0 or torque_arm < 0 or not period > 0:
            raise ValueError(
                f"disturbance needs sigma >= 0, torque_arm >= 0, period > 0; "
                f"got {sigma}, {torque_arm}, {period}"
            )
        self.scale = np.array([sigma] * force_dims + [sigma * torque_arm] * torque_dims)
        self.period = float(period)
        self.seed = int(seed)
        self._sample_index = self.DeclareDiscreteState(BasicVector(self.sample(0)))
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._refresh)
        self.generalized_force_port = self.DeclareStateOutputPort(
            "generalized_force", self._sample_index
        )

    def sample(self, k: int) -> np.ndarray:
        """The sample held on [k period, (k + 1) period): [forces [N], torques [N m]]."""
        rng = np.random.default_rng([self.seed, int(k)])
        return self.scale * rng.standard_normal(len(self.scale))

    def _refresh(self, context, discrete_state) -> None:
        k = round(context.get_time() / self.period)
        discrete_state.get_mutable_vector(self._sample_index).SetFromVector(self.sample(k))
