"""Where the mission stands: immutable values, no Drake framework (diagrams/mission_logic.py moves
them on, diagrams/supervisor.py holds the current one in a Diagram's abstract state).

Everything is in the vehicle's coordinates (docs/method.md): a state x = [q, v] has 2 n entries,
n = 3 (planar: x, y, theta) or 6 (spatial: x, y, z, roll, pitch, yaw); positions in m and angles in
rad in the world frame W, times in s of simulation time.

- `CaptureRecord`, `ReplanRecord`: what happened (one per capture, one per replan attempt).
- `ActiveLeg`: a planned leg being flown, its reference built once as a PiecewisePolynomial.
- `MissionProgress`: the plan followed, the active leg, the captures and replans so far, the arm's
  capture phase (the arm asked; the thrusters off unless arm.base is held), a failure message.
- `rest_reference`: a pose held at rest as a reference [q, 0, 0] (also the arm sequencer's).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from pydrake.trajectories import PiecewisePolynomial


@dataclass(frozen=True)
class CaptureRecord:
    """One capture (the base's arrival at the task's capture pose)."""

    task: int
    time: float  # simulation time of the capture (the base's arrival) [s]
    reward: float  # R exp(-alpha leg_time)
    leg_time: float  # the leg's time of arrival: since the previous capture phase ended [s]


@dataclass(frozen=True)
class ReplanRecord:
    """One replan attempt of the remaining tasks from the true state."""

    time: float  # [s]
    # "arrival" (capture off the plan's next start) | "tracking" (deviation mid-leg) |
    # "regrasp" (the arm gave an attempt up: the base flies back to the capture pose)
    reason: str
    deviation: float  # the deviation that triggered it [m]
    sequence: tuple[int, ...]  # the new order of the remaining tasks (the old one if it failed)
    failure: str = ""  # why the replan failed; "" when it succeeded

    @property
    def succeeded(self) -> bool:
        return not self.failure


@dataclass(frozen=True)
class ActiveLeg:
    """A planned leg being flown: the task it captures, the leg, and its reference trajectory
    from `start_time` (tau = time - start_time)."""

    task: int
    leg: object  # mission.legs.result.LegResult
    start_time: float  # simulation time at which tau = 0 [s]
    # [q; v; u] (3 n rows): q the cubic Hermite through the knots' (t, q, v), v its derivative,
    # u the first-order hold through the knots' (t, u); stacked segment by segment so that the
    # reference is one evaluation per control step
    trajectory: PiecewisePolynomial

    @classmethod
    def start(cls, task: int, leg, start_time: float) -> ActiveLeg:
        """The leg to `task` flown from simulation time `start_time` [s]."""
        t = np.asarray(leg.t, float)
        q = PiecewisePolynomial.CubicHermite(t, np.asarray(leg.q).T, np.asarray(leg.v).T)
        v = q.derivative(1)
        u = PiecewisePolynomial.FirstOrderHold(t, np.asarray(leg.u).T)
        segments = [
            np.vstack([trajectory.getPolynomialMatrix(i) for trajectory in (q, v, u)])
            for i in range(q.get_number_of_segments())
        ]
        stacked = PiecewisePolynomial(segments, q.get_segment_times())
        return cls(task, leg, float(start_time), stacked)

    def reference(self, time: float) -> np.ndarray:
        """[q_ref, v_ref, u_ff] (3 n) at simulation `time` [s]: the leg's start at rest before
        it starts, the arrival at rest after the TOA."""
        tau = time - self.start_time
        if tau >= self.leg.toa:
            return self.arrival_reference
        if tau < 0.0:
            return self.start_reference
        return self.trajectory.value(tau).ravel()

    @functools.cached_property
    def start_reference(self) -> np.ndarray:
        """The reference before the leg starts: its start at rest, no feed-forward."""
        return rest_reference(self.leg.q[0])

    @functools.cached_property
    def arrival_reference(self) -> np.ndarray:
        """The reference after the TOA: the arrival at rest."""
        return rest_reference(self.leg.q[-1])


@dataclass(frozen=True)
class MissionProgress:
    """Where the mission stands. Immutable: transitions make new values with
    `dataclasses.replace` (so copying a Drake context that holds one costs nothing)."""

    plan: object  # the MissionPlan being followed (its legs[0] started at the last (re)plan)
    leg_index: int  # index of the active leg in plan.legs / plan.sequence
    active: ActiveLeg | None  # None once complete or failed
    hold: np.ndarray  # (2 n) reference state [q, v = 0] while no leg is active
    done: tuple[int, ...] = ()
    captures: tuple[CaptureRecord, ...] = ()
    replans: tuple[ReplanRecord, ...] = ()  # attempts, failed ones included
    failure: str = ""  # why the mission failed; "" when it has not
    replan_after: float = -math.inf  # no tracking replan before this time [s]
    leg_started: float = 0.0  # when the approach to the active task began (its TOA clock) [s]
    capturing: int = 0  # the task the arm is capturing (arm captures); 0 if none
    capture_started: float = 0.0  # the base's arrival; from the release on, the release [s]
    released: bool = False  # the base, at rest, is handed to the arm (floating unless held)
    arm_aborts: int = 0  # the sequencer's aborted attempts handled so far

    def __deepcopy__(self, memo):
        return self  # immutable

    @property
    def remaining(self) -> list[int]:
        """Tasks not captured yet, the active one first, in the plan's order."""
        if self.active is None:
            return []
        return list(self.plan.sequence[self.leg_index :])

    @property
    def complete(self) -> bool:
        return self.active is None and not self.failure

    @property
    def capture_request(self) -> int:
        """The task the arm should capture now (0: none)."""
        return self.capturing if self.released else 0

    # Cached: the status port reads these at every publish, and a progress never changes.
    @functools.cached_property
    def reward(self) -> float:
        return float(sum(capture.reward for capture in self.captures))

    @functools.cached_property
    def successful_replans(self) -> int:
        return sum(record.succeeded for record in self.replans)

    def reference(self, time: float) -> np.ndarray:
        """[q_ref, v_ref, u_ff] (3 n) at simulation `time` [s]: the active leg's, or the hold pose
        at rest while no leg is flown (a capture phase, the mission over)."""
        if self.active is None or self.capturing:
            return self.hold_reference
        return self.active.reference(time)

    @functools.cached_property
    def hold_reference(self) -> np.ndarray:
        """The reference while no leg is flown: the hold pose at rest."""
        return rest_reference(self.hold[: len(self.hold) // 2])


def rest_reference(q) -> np.ndarray:
    """[q, 0, 0]: positions q held at rest (zero rates, zero feed-forward or acceleration), as
    the supervisor's and the sequencer's references give them. Read-only: a progress builds it
    once and every control step reads the same array."""
    q = np.asarray(q, float)
    reference = np.concatenate([q, np.zeros(2 * len(q))])
    reference.setflags(write=False)
    return reference
