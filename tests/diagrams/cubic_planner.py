"""A fake planner of planar legs for the supervisor's tests: rest-to-rest cubics along straight
lines (s = 3 tau^2 - 2 tau^3), for which the supervisor's cubic Hermite and first-order hold are
exact, so the tests are fast and exact. It records every replan it is asked for."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mission.legs.result import LegResult
from mission.vehicles.registry import make_vehicle

TASKS = (5, 3)  # table1's tasks the tests fly, in this order


def cubic_leg(scenario, x0, task_id, duration, knots=11) -> LegResult:
    """Rest-to-rest leg from x0 to the capture pose of the task, along s = 3 tau^2 - 2 tau^3."""
    vehicle = make_vehicle(scenario)
    p_WT = np.asarray(scenario.task(task_id).position, float)
    x0 = np.asarray(x0, float)
    heading = math.atan2(*(p_WT - x0[:2])[::-1])
    dq = vehicle.capture_pose(p_WT, heading) - x0[:3]
    tau = np.linspace(0.0, 1.0, knots)
    s, ds, dds = (
        3 * tau**2 - 2 * tau**3,
        (6 * tau - 6 * tau**2) / duration,
        (6 - 12 * tau) / duration**2,
    )
    inertia = np.array([vehicle.mass, vehicle.mass, vehicle.inertia])
    R, alpha = scenario.reward.R, scenario.reward.alpha
    return LegResult(
        success=True,
        status="fake",
        iterations=0,
        toa=duration,
        cost=0.0,
        reward=R * math.exp(-alpha * duration),
        t=tau * duration,
        q=x0[:3] + np.outer(s, dq),
        v=np.outer(ds, dq),
        u=np.outer(dds, dq) * inertia,
        wall_s=0.0,
        attempts=1,
        target=p_WT,
    )


@dataclass
class FakePlan:
    sequence: list
    legs: list
    predicted_states: list
    method: str = "fake"


@dataclass
class FakePlanner:
    """Chains cubic legs in the given order; `offset` shifts the planned start of leg 2 (and on)."""

    scenario: object
    duration: float = 10.0
    offset: np.ndarray = field(default_factory=lambda: np.zeros(6))
    calls: list = field(default_factory=list)
    fail_replans: bool = False

    def chain(self, x, sequence, *, offset=None):
        legs = []
        for j, task in enumerate(sequence):
            start = x + (offset if offset is not None and j > 0 else 0.0)
            legs.append(cubic_leg(self.scenario, start, task, self.duration))
            x = legs[-1].arrival_state
        return FakePlan(list(sequence), legs, [leg.arrival_state for leg in legs])

    def plan(self):
        start = self.scenario.start
        x0 = make_vehicle(self.scenario).rest_state(start.position, start.attitude)
        return self.chain(x0, list(TASKS), offset=self.offset)

    def replan(self, state, remaining):
        self.calls.append((np.array(state), list(remaining)))
        plan = self.chain(np.asarray(state, float), remaining)
        if self.fail_replans:
            plan.legs[0] = LegResult(
                **{**plan.legs[0].__dict__, "success": False, "status": "Infeasible"}
            )
        return plan

    @property
    def solves(self):
        return 2 + 2 * len(self.calls)
