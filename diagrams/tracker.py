"""Trajectory tracking: feed-forward input plus PD feedback.

    u = u_ff + K_p (q_ref - q) + K_d (v_ref - v)

per coordinate of the vehicle (docs/method.md, sections 2 and 10): q = [x, y, theta] planar or
[x, y, z, roll, pitch, yaw] spatial, v = q', u the generalized forces of q, the attitude errors
wrapped to (-pi, pi]. The mission Diagram saturates u to the vehicle's input bounds with Drake's
`Saturation` after this system and samples it with a ZeroOrderHold every
`simulation.control_period` (diagrams/builder.py): the law, a function of its inputs only, runs
once per control step. Gains come per coordinate group, translation
and attitude. Planar, D = diag(m, m, Izz) has no Coriolis term, so a PD loop per axis around the
planned feed-forward tracks the transcribed trajectory up to its transcription error. Spatial, D(q)
couples the coordinates (attitude kinematics, offset centre of mass); the feed-forward is the
plan's own D(q) q'' + C q', exact on the plan, and the per-coordinate PD closes the small errors
around it.

The gains, unless the scenario gives them, are the planar tuning per unit mass (translation,
`translation_gains`) and per unit inertia (attitude, `attitude_gains`): one loop on every body,
docs/method.md 11.6.

Two gain sets: transfer gains while the reference moves, and stiffer station-keeping ("capture")
gains on the translation while it holds a pose at rest (v_ref = 0 and u_ff = 0 exactly: what the
supervisor outputs after a leg's TOA and once the mission is over). Capture needs the pose within
about a centimetre while a disturbance pushes; a transfer only needs to stay near the plan (the
supervisor replans when it drifts beyond xi), and soft transfer gains spend less force fighting
disturbances.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from mission.scenario.types import Scenario, Spacecraft
from mission.vehicles.base import wrap_angle
from mission.vehicles.registry import make_vehicle

# The gains were tuned on the planar default spacecraft (12.731 kg, Izz 0.085 kg m^2): per unit
# mass and inertia (docs/method.md 11.6) they are the same loops on every body.
TUNED_ON = Spacecraft()
# attitude: 0.2 N m/rad and 0.3 N m s/rad there (omega_n 1.53 rad/s, zeta 1.15)
ATTITUDE_STIFFNESS = 0.2 / TUNED_ON.inertia  # [1/s^2]
ATTITUDE_DAMPING = 0.3 / TUNED_ON.inertia  # [1/s]
# translation: transfers 1 N/m and 5 N s/m (omega_n 0.28 rad/s, zeta 0.70), station keeping
# 8 N/m and 16 N s/m (omega_n 0.79 rad/s, zeta 0.79)
POSITION_STIFFNESS = 1.0 / TUNED_ON.mass  # [1/s^2]
VELOCITY_DAMPING = 5.0 / TUNED_ON.mass  # [1/s]
CAPTURE_STIFFNESS = 8.0 / TUNED_ON.mass  # [1/s^2]
CAPTURE_DAMPING = 16.0 / TUNED_ON.mass  # [1/s]


class TrajectoryTracker(LeafSystem):
    """Inputs `reference` (3 n) = [q_ref, v_ref, u_ff] and `state` (2 n) = [q, v]; output
    `generalized_force` (n, unsaturated), for a vehicle with n coordinates (3 planar, 6
    spatial)."""

    def __init__(self, kp, kd, *, attitude_indices, kp_hold=None, kd_hold=None):
        """
        Args:
            kp: transfer position gains per coordinate (n) [N/m or N m/rad].
            kd: transfer velocity gains per coordinate (n) [N s/m or N m s/rad].
            attitude_indices: the angle coordinates of q, whose errors are wrapped.
            kp_hold, kd_hold: station-keeping gains (n each), used while the reference is at rest;
                the transfer gains when None.
        """
        super().__init__()
        self.kp = _gains("kp", kp)
        n = self.num_coordinates = len(self.kp)
        if n == 0:
            raise ValueError("TrajectoryTracker needs at least one coordinate (kp is empty)")
        self.kd = _gains("kd", kd, n)
        self.kp_hold = self.kp if kp_hold is None else _gains("kp_hold", kp_hold, n)
        self.kd_hold = self.kd if kd_hold is None else _gains("kd_hold", kd_hold, n)
        indices = np.asarray(attitude_indices).ravel()
        if indices.size and not np.issubdtype(indices.dtype, np.integer):
            raise ValueError(f"attitude_indices must be integers, got {attitude_indices}")
        self.attitude_indices = indices.astype(int)
        gains = np.concatenate([self.kp, self.kd, self.kp_hold, self.kd_hold])
        if not np.all(np.isfinite(gains) & (gains >= 0)):  # NaN and inf too
            raise ValueError(f"TrajectoryTracker needs finite gains >= 0, got {gains}")
        if np.any((self.attitude_indices < 0) | (self.attitude_indices >= n)):
            raise ValueError(f"attitude_indices {attitude_indices} are not coordinates of q ({n})")
        self.reference_port = self.DeclareVectorInputPort("reference", 3 * n)
        self.state_port = self.DeclareVectorInputPort("state", 2 * n)
        self.generalized_force_port = self.DeclareVectorOutputPort(
            "generalized_force",
            BasicVector(n),
            self._calc_generalized_force,
            # A function of the inputs only: no time, state or parameter change invalidates it.
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> TrajectoryTracker:
        """Gains per group from `scenario.simulation` (translation: `translation_gains`, the
        capture gains while holding; attitude: `attitude_gains` throughout)."""
        sim = scenario.simulation
        vehicle = make_vehicle(scenario)
        attitude = list(vehicle.attitude_indices)
        ka, kw = attitude_gains(sim, vehicle)
        kp, kd, kp_hold, kd_hold = translation_gains(sim, vehicle)

        def per_coordinate(translation: float, rotation: np.ndarray) -> np.ndarray:
            gains = np.full(vehicle.num_positions, translation)
            gains[attitude] = rotation
            return gains

        return cls(
            per_coordinate(kp, ka),
            per_coordinate(kd, kw),
            attitude_indices=attitude,
            kp_hold=per_coordinate(kp_hold, ka),
            kd_hold=per_coordinate(kd_hold, kw),
        )

    def gains(self, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K_p, K_d) for this reference: station keeping when it is a pose at rest."""
        at_rest = not np.asarray(reference)[self.num_coordinates :].any()
        return (self.kp_hold, self.kd_hold) if at_rest else (self.kp, self.kd)

    def control(self, reference: np.ndarray, state: np.ndarray) -> np.ndarray:
        """The command u (n) for one reference [q_ref, v_ref, u_ff] and state [q, v].

        Raises:
            ValueError: an input of another size, or not finite (a NaN command would reach the
                plant, and Drake stops the process on a non-finite state).
        """
        reference, state = np.asarray(reference, float), np.asarray(state, float)
        n = self.num_coordinates
        for name, value, size in (("reference", reference, 3 * n), ("state", state, 2 * n)):
            if value.shape != (size,):
                raise ValueError(
                    f"TrajectoryTracker: {name} has shape {value.shape}, expected ({size},)"
                )
            if not np.isfinite(value).all():
                raise ValueError(f"TrajectoryTracker: {name} is not finite: {value}")
        q_error = reference[:n] - state[:n]
        q_error[self.attitude_indices] = wrap_angle(q_error[self.attitude_indices])
        v_error = reference[n : 2 * n] - state[n:]
        kp, kd = self.gains(reference)
        return reference[2 * n :] + kp * q_error + kd * v_error

    def _calc_generalized_force(self, context, output) -> None:
        reference = self.reference_port.Eval(context)
        state = self.state_port.Eval(context)
        output.SetFromVector(self.control(reference, state))


def translation_gains(sim, vehicle) -> tuple[float, float, float, float]:
    """(K_p, K_d, K_p hold, K_d hold) on every translation coordinate: `simulation.position_gain`,
    `velocity_gain`, `capture_position_gain` and `capture_velocity_gain` where the scenario gives
    them, else POSITION_STIFFNESS, VELOCITY_DAMPING, CAPTURE_STIFFNESS and CAPTURE_DAMPING times
    the vehicle's mass (the planar loops on every body: the planar gains on a heavier body left
    its station keeping slow and underdamped)."""
    mass = vehicle.mass
    return (
        _given_or_scaled(sim.position_gain, POSITION_STIFFNESS, mass),
        _given_or_scaled(sim.velocity_gain, VELOCITY_DAMPING, mass),
        _given_or_scaled(sim.capture_position_gain, CAPTURE_STIFFNESS, mass),
        _given_or_scaled(sim.capture_velocity_gain, CAPTURE_DAMPING, mass),
    )


def attitude_gains(sim, vehicle) -> tuple[np.ndarray, np.ndarray]:
    """(K_p, K_d) per attitude coordinate: `simulation.attitude_gain` and `angular_rate_gain`
    where the scenario gives them, else ATTITUDE_STIFFNESS and ATTITUDE_DAMPING times the
    vehicle's inertia about each attitude axis (one loop, omega_n 1.53 rad/s and zeta 1.15, on
    every body: the planar gains on the spatial body left its attitude underdamped)."""
    inertias = vehicle.attitude_inertias
    return (
        _given_or_scaled(sim.attitude_gain, ATTITUDE_STIFFNESS, inertias),
        _given_or_scaled(sim.angular_rate_gain, ATTITUDE_DAMPING, inertias),
    )


def _given_or_scaled(given, per_unit, amounts):
    """A gain the scenario gives (null: none), for each of `amounts` (a mass, or inertias); else
    the gain per unit times each amount."""
    if given is None:
        return per_unit * amounts
    return np.full(np.shape(amounts), float(given)) if np.ndim(amounts) else float(given)


def _gains(name: str, values, n: int | None = None) -> np.ndarray:
    """`values` as a flat float array of n gains (any number when n is None); ValueError naming
    the argument otherwise."""
    try:
        gains = np.asarray(values, float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"TrajectoryTracker: {name} must be numbers, got {values!r}") from None
    if n is not None and gains.size != n:
        raise ValueError(
            f"TrajectoryTracker: {name} has {gains.size} gains, expected {n} (one per "
            "coordinate, as kp)"
        )
    return gains
