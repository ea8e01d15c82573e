"""A seeded, piecewise-constant random disturbance on the spacecraft's generalized forces.

Every `period` seconds a new sample is drawn and held, in the vehicle's generalized forces: each
force coordinate ~ N(0, sigma^2) [N] in the world frame W ([Fx, Fy] planar, [Fx, Fy, Fz] spatial),
and each attitude coordinate's torque ~ N(0, (sigma * torque_arm)^2) [N m] (a force of the same
size acting at `torque_arm` metres from the centre of mass). Sample k (held on [k period, (k + 1) period)) depends
only on (seed, k), so a run is reproducible and independent of the integrator's step sizes.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from mission.number_kinds import is_integer, is_number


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
        values = (sigma, torque_arm, period)
        finite = all(is_number(x) and math.isfinite(x) for x in values)
        if not (finite and sigma >= 0 and torque_arm >= 0 and period > 0):
            raise ValueError(
                f"disturbance needs finite sigma >= 0, torque_arm >= 0, period > 0; "
                f"got {sigma}, {torque_arm}, {period}"
            )
        dims = (force_dims, torque_dims)
        # whole numbers >= 0 (NumPy's generators take no negative seed)
        if not (all(is_integer(n) and n >= 0 for n in (seed, *dims)) and sum(dims)):
            raise ValueError(
                f"disturbance needs an integer seed >= 0 and force_dims, torque_dims >= 0 (not "
                f"both 0); got {seed!r}, {force_dims!r}, {torque_dims!r}"
            )
        self.scale = np.array([sigma] * force_dims + [sigma * torque_arm] * torque_dims)
        self.period = float(period)
        self.seed = int(seed)
        self._sample_index = self.DeclareDiscreteState(BasicVector(self.sample(0)))
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._refresh)
        # A simulation started at t0 > 0 holds sample floor(t0 / period) until the next refresh.
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.generalized_force_port = self.DeclareStateOutputPort(
            "generalized_force", self._sample_index
        )

    def sample(self, k: int) -> np.ndarray:
        """The sample held on [k period, (k + 1) period): [forces [N], torques [N m]]."""
        rng = np.random.default_rng([self.seed, int(k)])
        return self.scale * rng.standard_normal(len(self.scale))

    def _initialize(self, context, discrete_state) -> None:
        k = math.floor(context.get_time() / self.period + 1e-9)  # (t0 on a boundary: that one)
        discrete_state.get_mutable_vector(self._sample_index).SetFromVector(self.sample(k))

    def _refresh(self, context, discrete_state) -> None:
        k = round(context.get_time() / self.period)
        discrete_state.get_mutable_vector(self._sample_index).SetFromVector(self.sample(k))
