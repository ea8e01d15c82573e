"""Trajectory tracking: feed-forward input plus PD feedback, saturated to the input bounds.

    u = clip(u_ff + K_p (q_ref - q) + K_d (v_ref - v), u_min, u_max)

per axis, with q = [x, y, theta], v = q', u = [Fx, Fy, tau] generalized forces in the world frame
W (docs/method.md, section 2), the attitude error wrapped to (-pi, pi]. The plant is D = diag(m, m, Izz) with
no Coriolis term, so a PD loop per axis around the planned feed-forward tracks the transcribed
trajectory up to its transcription error.

Two gain sets: transfer gains while the reference moves, and stiffer station-keeping ("capture")
gains while it holds a pose at rest (v_ref = 0 and u_ff = 0 exactly: what the supervisor outputs
after a leg's TOA and once the mission is over). Capture needs the pose within about a centimetre
while a disturbance pushes; a transfer only needs to stay near the plan (the supervisor replans
when it drifts beyond xi), and soft transfer gains spend less force fighting disturbances.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from mission.scenario import Scenario
from mission.vehicle import make_vehicle

REFERENCE_SIZE = 9  # [q_ref (3), v_ref (3), u_ff (3)]


def wrap_to_pi(angle):
    """Wraps angles [rad] to (-pi, pi]; works elementwise on arrays."""
    return -np.remainder(-np.asarray(angle) + math.pi, 2 * math.pi) + math.pi


class TrajectoryTracker(LeafSystem):
    """Inputs `reference` (9) and `state` (6); output `generalized_force` (3) [N, N, N m] in W."""

    def __init__(self, kp, kd, u_min, u_max, *, kp_hold=None, kd_hold=None):
        """
        Args:
            kp: transfer position gains per axis (3) [N/m, N/m, N m/rad].
            kd: transfer velocity gains per axis (3) [N s/m, N s/m, N m s/rad].
            u_min, u_max: saturation per axis (3) [N, N, N m].
            kp_hold, kd_hold: station-keeping gains (3 each), used while the reference is at rest;
                the transfer gains when None.
        """
        super().__init__()
        self.kp = np.asarray(kp, float).reshape(3)
        self.kd = np.asarray(kd, float).reshape(3)
        self.kp_hold = self.kp if kp_hold is None else np.asarray(kp_hold, float).reshape(3)
        self.kd_hold = self.kd if kd_hold is None else np.asarray(kd_hold, float).reshape(3)
        self.u_min = np.asarray(u_min, float).reshape(3)
        self.u_max = np.asarray(u_max, float).reshape(3)
        gains = np.concatenate([self.kp, self.kd, self.kp_hold, self.kd_hold])
        if np.any(gains < 0) or np.any(self.u_min > self.u_max):
            raise ValueError("TrajectoryTracker needs gains >= 0 and u_min <= u_max")
        self.reference_port = self.DeclareVectorInputPort("reference", REFERENCE_SIZE)
        self.state_port = self.DeclareVectorInputPort("state", 6)
        self.generalized_force_port = self.DeclareVectorOutputPort(
            "generalized_force", BasicVector(3), self._calc_generalized_force
        )

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> TrajectoryTracker:
        """Gains from `scenario.simulation`, saturation from the vehicle's input bounds."""
        sim = scenario.simulation
        kp = [sim.position_gain, sim.position_gain, sim.attitude_gain]
        kd = [sim.velocity_gain, sim.velocity_gain, sim.angular_rate_gain]
        kp_hold = [sim.capture_position_gain, sim.capture_position_gain, sim.attitude_gain]
        kd_hold = [sim.capture_velocity_gain, sim.capture_velocity_gain, sim.angular_rate_gain]
        u_min, u_max = make_vehicle(scenario).input_bounds()
        return cls(kp, kd, u_min, u_max, kp_hold=kp_hold, kd_hold=kd_hold)

    def gains(self, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K_p, K_d) for this reference: station keeping when it is a pose at rest."""
        at_rest = not np.any(np.asarray(reference)[3:])
        return (self.kp_hold, self.kd_hold) if at_rest else (self.kp, self.kd)

    def control(self, reference: np.ndarray, state: np.ndarray) -> np.ndarray:
        """The saturated command for one reference [q_ref, v_ref, u_ff] and state [q, v]."""
        reference, state = np.asarray(reference, float), np.asarray(state, float)
        q_error = reference[:3] - state[:3]
        q_error[2] = wrap_to_pi(q_error[2])
        v_error = reference[3:6] - state[3:]
        kp, kd = self.gains(reference)
        u = reference[6:] + kp * q_error + kd * v_error
        return np.clip(u, self.u_min, self.u_max)

    def _calc_generalized_force(self, context, output) -> None:
        reference = self.reference_port.Eval(context)
        state = self.state_port.Eval(context)
        output.SetFromVector(self.control(reference, state))
