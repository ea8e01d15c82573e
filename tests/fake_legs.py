"""Hand-made legs for any vehicle: rest-to-rest cubics, exact for the supervisor's interpolation.

A leg from the rest state x0 to the capture pose of a task moves every coordinate along
s(tau) = 3 tau^2 - 2 tau^3 (tau = t / T); its feed-forward is the vehicle's own inverse dynamics
u = D(q) q'' + C(q, q') q' at the knots. It ignores obstacles: fine for testing the wiring.
"""

from __future__ import annotations

import math

import numpy as np

from mission.legs.result import LegResult
from mission.vehicles.registry import make_vehicle


def rest_to_rest_leg(scenario, x0, task_id: int, duration: float, knots: int = 21) -> LegResult:
    vehicle = make_vehicle(scenario)
    n, dims = vehicle.num_positions, vehicle.position_dims
    x0 = np.asarray(x0, float)
    p_WT = np.asarray(scenario.task(task_id).position, float)
    heading = vehicle.heading_towards(x0[:dims], p_WT)
    q0 = x0[:n]
    dq = vehicle.capture_pose(p_WT, heading) - q0
    dq[list(vehicle.attitude_indices)] = vehicle.attitude_change(q0, heading)
    tau = np.linspace(0.0, 1.0, knots)
    s = 3 * tau**2 - 2 * tau**3
    ds = (6 * tau - 6 * tau**2) / duration
    dds = (6 - 12 * tau) / duration**2
    q, v, a = q0 + np.outer(s, dq), np.outer(ds, dq), np.outer(dds, dq)
    u = vehicle.inverse_dynamics(q.T, v.T, a.T).T
    R, alpha = scenario.reward.R, scenario.reward.alpha
    return LegResult(
        success=True,
        status="fake",
        iterations=0,
        toa=duration,
        cost=0.0,
        reward=R * math.exp(-alpha * duration),
        t=tau * duration,
        q=q,
        v=v,
        u=u,
        wall_s=0.0,
        attempts=1,
        target=p_WT,
    )


def gentle_duration(scenario, x0, task_id: int) -> float:
    """A duration [s] that keeps the cubic within the speed bound and far inside the force bound
    (peak speed 1.5 L / T <= 0.1 m/s, peak acceleration 6 L / T^2 well below F / m)."""
    vehicle = make_vehicle(scenario)
    p_WT = np.asarray(scenario.task(task_id).position, float)
    length = float(np.linalg.norm(p_WT - np.asarray(x0, float)[: vehicle.position_dims]))
    return max(10.0, 1.5 * length / 0.1, math.sqrt(6 * length * 20.0 / 0.3))


class FakePlan:
    method = "fake"
    order = 1

    def __init__(self, scenario, x0, sequence):
        self.sequence, self.legs = list(sequence), []
        x = np.asarray(x0, float)
        for task in self.sequence:
            leg = rest_to_rest_leg(scenario, x, task, gentle_duration(scenario, x, task))
            self.legs.append(leg)
            x = leg.arrival_state
        self.predicted_states = [leg.arrival_state for leg in self.legs]
        self.fine_reward = sum(leg.reward for leg in self.legs)


class FakePlanner:
    """plan(): the scenario's tasks in the given order from its start; replan() from any state."""

    def __init__(self, scenario, sequence):
        self.scenario, self.sequence, self.calls = scenario, list(sequence), []

    def plan(self):
        start = self.scenario.start
        x0 = make_vehicle(self.scenario).rest_state(start.position, start.attitude)
        return FakePlan(self.scenario, x0, self.sequence)

    def replan(self, state, remaining):
        self.calls.append((np.array(state), list(remaining)))
        return FakePlan(self.scenario, state, remaining)

    @property
    def solves(self):
        return 0
