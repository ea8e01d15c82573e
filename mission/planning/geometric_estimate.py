"""The paper's estimate of the legs no computed entry predicts (docs/method.md, section 4.3):
TOA = distance / planner.mean_speed, refitted during the evolution to TOA = a + b distance
lowered to a quantile of the legs solved; no arrival state and no uncertainty.
"""

from __future__ import annotations

import numpy as np

from mission.planning.predicted_legs import Prediction


class GeometricEstimate:
    """The paper's estimate, calibrated on the legs solved (docs/method.md, section 4.3)."""

    name = "geometric"
    carries_state = False  # its state is a made-up capture pose, never trusted against xi

    def __init__(self, tensors):
        self.tensors = tensors
        self.toa_model = (0.0, 1.0 / tensors.scenario.planner.mean_speed)  # TOA = a + b distance

    def table(self) -> np.ndarray:
        """(M+1, M+1) rewards of the legs a -> b (row 0: from X0)."""
        side = self.tensors.num_tasks + 1
        table = np.zeros((side, side))
        for a in range(side):
            for b in range(1, side):
                if a != b:
                    table[a, b] = self.predict((a, b) if a else (b,)).reward
        return table

    def refit(self) -> bool:
        """Refits TOA = a + b distance to the computed legs (once there are at least 2 M of them,
        over three distances or more), lowered so that a share `planner.estimate_quantile` of
        them was faster: still optimistic, but no longer by the mean speed's wide margin.
        Returns whether the estimate changed."""
        tensors = self.tensors
        d, toa = [], []
        for chain, leg in tensors.entries.items():
            if leg.success:
                a = chain[-2] if len(chain) > 1 else 0
                d.append(float(np.linalg.norm(tensors.positions[chain[-1]] - tensors.positions[a])))
                toa.append(leg.toa)
        if len(d) < 2 * tensors.num_tasks or len(set(d)) < 3:
            return False  # too few legs to tell a fit from noise: keep the optimistic mean speed
        slope, intercept = np.polyfit(d, toa, 1)
        if slope <= 0:
            return False
        residuals = np.asarray(toa) - (intercept + slope * np.asarray(d))
        intercept += float(np.quantile(residuals, tensors.scenario.planner.estimate_quantile))
        self.toa_model = (max(float(intercept), 0.0), float(slope))
        return True

    def predict(self, chain: tuple[int, ...]):
        tensors = self.tensors
        a = chain[-2] if len(chain) > 1 else 0
        p_a, p_b = tensors.positions[a], tensors.positions[chain[-1]]
        toa = self.toa_model[0] + self.toa_model[1] * float(np.linalg.norm(p_b - p_a))
        vehicle = tensors.cache.solver.vehicle
        q = vehicle.capture_pose(p_b, vehicle.heading_towards(p_a, p_b))
        state = np.concatenate([q, np.zeros(vehicle.num_velocities)])
        return Prediction(state, tensors.cache.solver.reward(toa), toa, "geometric", chain)
