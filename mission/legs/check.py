"""The independent check of a leg against the vehicle's MultibodyPlant, from plain data only.

Given the `scenario` block and one `legs[i]` record of a leg JSON (`mission leg --json`, a plan
report's legs), this builds the vehicle's plant in its transfer configuration (the model file and
stowed arm angles the scenario names, the arm locked; `load_transfer_plant`) and checks the leg
with nothing of the solver (no mission.legs.solver, .program, .transcriptions, .residuals, .guess,
and not the vehicles' constraint residuals or rigid-body model):
- dynamics: the plant's own time derivatives integrated by RK4 from the start state under the
  leg's inputs, first-order hold between its samples; the integrated body positions and
  attitudes at the samples within `solver.check_position_tol` [m] and `check_attitude_tol` [rad],
  and the integrated velocities and rates within those tolerances per VELOCITY_TIME (what carries
  the vehicle that far in a second: so the integrated arrival is at rest too, which no later
  sample's position would show);
- capture and cone on the planned samples (from the plant's kinematics: the mount at
  `mount_offset` along the body +x axis, the line of sight along it) and on the integrated path:
  its arrival within check_position_tol of d_cap, its final approach within phi_max plus the angle
  those tolerances allow (check_attitude_tol + check_position_tol / d_cap);
- clearance of the keep-out zones on the samples' cubic Hermite path (FINE points per interval)
  and on the integrated path;
- every bound at the samples, and the workspace, attitude, speed and rate bounds on the
  integrated path between them within the tolerances (in m, rad, m/s, rad/s);
- the duration, the cost (the exact first-order-hold integral) and the reward.

The solver runs this check after every solve (mission.legs.solver) and refines the mesh of a leg
that fails it; `check_leg` is the same check for a leg record read back from a file.

The integration is `mission.legs.integration` (RK4 under the first-order hold); a path that
diverges (leaves the finite numbers) fails the check, every figure of it None in the record.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields

import numpy as np

from mission.legs.integration import IntegrationDiverged, hermite_path, integrate_foh

FLOWN_POINTS = 8  # points per RK4 step on the integrated path (clearance)
FINE = 50  # points per sample interval on the planned path (clearance)
TOL_CAPTURE = 1e-4  # [m] | ||r_ct|| - d_cap | at the planned arrival
TOL_CONE_DEG = 1e-3  # [deg] beyond phi_max on the planned final approach
TOL_REST = 1e-9  # [m/s, rad/s] planned arrival velocity
VELOCITY_TIME = 1.0  # [s] velocity tolerances = the position and attitude tolerances per this
FLOWN_BOUNDS = (  # the integrated path's bounds, by kind of coordinate: (what, unit)
    ("leaves the workspace less the body radius", "m"),
    ("leaves an attitude bound", "rad"),
    ("exceeds the speed bound", "m/s"),
    ("exceeds the rate bound", "rad/s"),
)
# The check's revision, in its figures: a stored leg checked by an earlier revision is checked
# again when read (mission.legs.cache), not trusted and not solved again. 2: velocities checked;
# 3: the bounds on the integrated path between the samples.
CHECK_REVISION = 3


def check_revision(check: dict):
    """The revision of a leg's check figures (`LegCheck.to_dict`; 1 for figures written before
    revisions were, or for none)."""
    return check.get("revision", 1)


DEFAULT_TOLERANCES = (1e-3, 1e-3)  # [m, rad] when a scenario block names none


def load_transfer_plant(scenario: dict):
    """The vehicle of a scenario block (plain data) and its continuous plant and context in the
    transfer configuration (arm stowed and locked; the planar composite's mass properties)."""
    from mission.scenario.types import Scenario
    from mission.vehicles.registry import make_vehicle

    vehicle = make_vehicle(Scenario.from_dict(scenario, source="the leg's scenario block"))
    plant, context = vehicle.make_transfer_plant()
    return vehicle, plant, context


@dataclass(frozen=True)
class LegCheck:
    """The check's figures and the requirements a leg violates (none: it passes)."""

    position_error: float  # [m] largest |integrated - planned| body position coordinate
    attitude_error: float  # [rad] largest |integrated - planned| attitude coordinate
    velocity_error: float  # [m/s] largest |integrated - planned| velocity coordinate
    rate_error: float  # [rad/s] largest |integrated - planned| attitude rate coordinate
    arrival_error: float  # [m] | ||r_ct|| - d_cap | at the integrated arrival
    arrival_cone_deg: float  # largest line-of-sight angle on the integrated final approach [deg]
    flown_clearance: float  # [m] smallest margin of the integrated path to a keep-out zone
    failures: tuple[str, ...]

    @property
    def passed(self) -> bool:
        return not self.failures

    def to_dict(self) -> dict:
        """Plain data for reports and the leg store: a figure that is not finite as None (the
        clearance without obstacles; every figure of a path that diverged)."""
        figures = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "failures"}
        # an infinite clearance (no obstacle), or the figures of a path that diverged: None
        figures = {name: value if math.isfinite(value) else None for name, value in figures.items()}
        return {
            **figures,
            "passed": self.passed,
            "failures": list(self.failures),
            "revision": CHECK_REVISION,
        }


class TransferPlant:
    """The vehicle's plant for the check: x' of the base state under generalized forces, poses.

    Args:
        scenario: a scenario block (plain data, `Scenario.to_dict()`).
    """

    def __init__(self, scenario: dict):
        self.scenario = scenario
        self.vehicle, self.plant, self.context = load_transfer_plant(scenario)
        plant, context = self.plant, self.context
        self.index = np.asarray(self.vehicle.plant_indices(plant))
        self.n = len(self.index)
        self.dims = len(scenario["start"]["position"])  # p_WB = q[:dims]
        self.base = plant.GetBodyByName(self.vehicle.body_name)
        self.mount = scenario["spacecraft"]["mount_offset"]
        self._x = plant.GetPositionsAndVelocities(context).copy()  # the locked arm stays put
        self._force = np.zeros(plant.num_velocities())
        port = plant.get_applied_generalized_force_input_port()
        self._input = port.FixValue(context, self._force)
        self._rows = np.concatenate([self.index, plant.num_positions() + self.index])

    @functools.cached_property
    def limits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lower, upper) bounds of the base coordinates q (n each: the workspace less the body
        radius [m], the vehicle's own attitude bounds [rad]) and the limits of |v| (n: the speed
        on the positions [m/s], the rate on the attitudes [rad/s]): the scenario's values."""
        d, n = self.dims, self.n
        lower, upper = (b[:n].copy() for b in self.vehicle.state_bounds())
        workspace, r = self.scenario["workspace"], self.scenario["spacecraft"]["body_radius"]
        for axis, name in enumerate("xyz"[:d]):
            lower[axis], upper[axis] = workspace[name][0] + r, workspace[name][1] - r
        bounds = self.scenario["bounds"]
        speeds = np.r_[np.full(d, bounds["speed"]), np.full(n - d, bounds["angular_rate"])]
        return lower, upper, speeds

    def derivatives(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x' for the base state x = [q, v] (2n) under the generalized forces u (n)."""
        self._x[self._rows] = x
        self.plant.SetPositionsAndVelocities(self.context, self._x)
        self._force[self.index] = u
        self._input.GetMutableData().get_mutable_value().SetFromVector(self._force)
        derivative = self.plant.EvalTimeDerivatives(self.context).get_vector().CopyToVector()
        return derivative[self._rows]

    def base_pose(self, q: np.ndarray):
        """(p_WB, R_WB, p_WM) at base configuration q, from the plant's kinematics."""
        self._x[self.index] = q
        self.plant.SetPositionsAndVelocities(self.context, self._x)
        X_WB = self.plant.EvalBodyPoseInWorld(self.context, self.base)
        R = X_WB.rotation().matrix()
        return X_WB.translation(), R, X_WB.translation() + R @ np.array([self.mount, 0.0, 0.0])

    def sight(self, q, target) -> tuple[float, float]:
        """||r_ct|| [m] and angle(body +x, r_ct) [deg] at configuration q, in the vehicle's
        position dimensions (the plane for the planar vehicle)."""
        _, R, p_WM = self.base_pose(q)
        d = self.dims
        sight = np.asarray(target, float)[:d] - p_WM[:d]
        distance = float(np.linalg.norm(sight))
        cosine = float(R[:d, 0] @ sight) / (float(np.linalg.norm(R[:d, 0])) * distance)
        return distance, math.degrees(math.acos(min(1.0, max(-1.0, cosine))))


class LegChecker:
    """The independent check of one scenario's legs (one plant, reused).

    Args:
        scenario: a scenario block (plain data, `Scenario.to_dict()`).
    """

    def __init__(self, scenario: dict):
        self.scenario = scenario
        self.plant = TransferPlant(scenario)
        solver = scenario.get("solver", {})
        self.tol_position = solver.get("check_position_tol", DEFAULT_TOLERANCES[0])
        self.tol_attitude = solver.get("check_attitude_tol", DEFAULT_TOLERANCES[1])
        self.tol_velocity = self.tol_position / VELOCITY_TIME  # [m/s]
        self.tol_rate = self.tol_attitude / VELOCITY_TIME  # [rad/s]
        # [m, rad, m/s, rad/s]: of the position, attitude, velocity and rate coordinates
        self._tolerances = np.array(
            [self.tol_position, self.tol_attitude, self.tol_velocity, self.tol_rate]
        )
        craft = scenario["spacecraft"]
        self.keep_out = [
            (np.asarray(o["center"], float), o["radius"] + craft["body_radius"] + craft["margin"])
            for o in scenario["obstacles"]
        ]

    def check(self, leg: dict, start_state, target) -> LegCheck:
        """The figures and violated requirements of a leg record (t, q, v, u, toa, cost, reward)
        flown from `start_state` ([q, v] of the base, e.g. the record's first knot) to the
        capture of `target` (p_WT [m], the task's position).

        Raises:
            ValueError: the start state or the target is not of the vehicle's size.
        """
        t, q, v, u = (np.asarray(leg[key], float) for key in ("t", "q", "v", "u"))
        start, target = np.asarray(start_state, float), np.asarray(target, float)
        n, d = self.plant.n, self.plant.dims
        if start.shape != (2 * n,):
            raise ValueError(f"start_state: expected [q, v] of {2 * n} numbers, got {start.shape}")
        if target.shape != (d,):
            raise ValueError(
                f"target: expected the task's position, {d} coordinates [m], got {target.tolist()}"
            )
        try:
            samples, times, states, rates = integrate_foh(self.plant.derivatives, t, start, u)
        except IntegrationDiverged as error:  # no figure of the flown path can be had
            failures = [str(error), *_bounds(self.scenario, self.plant, t, q, v, u)]
            return LegCheck(*[math.inf] * 6, -math.inf, tuple(failures))
        failures: list[str] = []
        errors = self._dynamics(samples, q, v, start, failures)
        arrival = self._flown_capture(t, samples, target, failures)
        self._planned_capture(t, q, v, target, failures)
        # the integrated path between its RK4 steps, [q, v] (cubic Hermite, FLOWN_POINTS a step)
        flown = hermite_path(times, states, rates, FLOWN_POINTS).reshape(-1, 2 * n)
        flown_clearance = self._clearance(t, q, v, flown[:, :d], failures)
        failures += _bounds(self.scenario, self.plant, t, q, v, u)
        failures += self._flown_bounds(flown)
        failures += _cost_and_reward(self.scenario, leg, t, u)
        return LegCheck(*errors, *arrival, flown_clearance, tuple(failures))

    def local_defects(self, t, q, v, u) -> np.ndarray:
        """Per sample interval, how far the plant flown over that interval alone (from the planned
        state at its start) ends from the planned state at its end, in units of the tolerances:
        where the transcription's error is made (mesh refinement's measure): the larger of the
        position and attitude errors, each over its tolerance. (A velocity error over an interval
        is a position error there too; the measure predates the velocity check, and refined legs
        stay the legs they were.)"""
        t, u = np.asarray(t, float), np.asarray(u, float)
        x = np.hstack([np.asarray(q, float), np.asarray(v, float)])
        defects = np.empty(len(t) - 1)
        for k in range(len(t) - 1):
            try:
                end = integrate_foh(self.plant.derivatives, t[k : k + 2], x[k], u[k : k + 2])
            except IntegrationDiverged:
                defects[k] = math.inf  # the interval to refine first
                continue
            defects[k] = (self._errors(end[0][-1], x[k + 1])[:2] / self._tolerances[:2]).max()
        return defects

    def _errors(self, flown, planned) -> np.ndarray:
        """|flown - planned| of [q, v] states (..., 2n) as (..., 4): the largest of the position,
        attitude, velocity and rate coordinates (0 for a kind the vehicle has none of)."""
        return self._by_kind(np.abs(np.asarray(flown) - np.asarray(planned)), initial=0.0)

    def _by_kind(self, values, initial: float) -> np.ndarray:
        """The largest of values (..., 2n) over the position, attitude, velocity and rate
        coordinates, (..., 4) (`initial` for a kind the vehicle has none of)."""
        d, n = self.plant.dims, self.plant.n
        parts = [values[..., :d], values[..., d:n], values[..., n : n + d], values[..., n + d :]]
        return np.stack([part.max(axis=-1, initial=initial) for part in parts], axis=-1)

    # --- the requirements --------------------------------------------------------------------
    def _dynamics(self, samples, q, v, start, failures):
        if np.abs(np.concatenate([q[0], v[0]]) - start).max() > 1e-9:
            failures.append("the first sample is not the start state")
        errors = tuple(float(e) for e in self._errors(samples, np.hstack([q, v])).max(axis=0))
        names = ("positions", "attitudes", "velocities", "attitude rates")
        units = ("m", "rad", "m/s", "rad/s")
        for error, tol, name, unit in zip(errors, self._tolerances, names, units):
            if error > tol:
                failures.append(f"integrated {name} differ from the samples by {error:.2e} {unit}")
        return errors

    def _final_approach(self, t) -> np.ndarray:
        fraction = self.scenario["capture"]["final_approach_fraction"]
        return np.flatnonzero(t >= (1.0 - fraction) * t[-1] - 1e-9)

    def _flown_capture(self, t, samples, target, failures):
        capture, n = self.scenario["capture"], self.plant.n
        distance, _ = self.plant.sight(samples[-1, :n], target)
        error = abs(distance - capture["distance"])
        if error > self.tol_position:
            failures.append(f"integrated arrival {distance:.5f} m from the target, not d_cap")
        angles = [self.plant.sight(samples[k, :n], target)[1] for k in self._final_approach(t)]
        cone = max(angles)
        allowance = math.degrees(self.tol_attitude + self.tol_position / capture["distance"])
        if cone > capture["cone_half_angle_deg"] + allowance:
            failures.append(f"integrated final approach {cone:.3f} deg off the line of sight")
        return error, cone

    def _planned_capture(self, t, q, v, target, failures) -> None:
        capture = self.scenario["capture"]
        distance, _ = self.plant.sight(q[-1], target)
        if abs(distance - capture["distance"]) > TOL_CAPTURE:
            failures.append(f"capture distance {distance:.5f} m, expected {capture['distance']} m")
        if np.abs(v[-1]).max() > TOL_REST:
            failures.append(f"arrival velocity {np.abs(v[-1]).max():.2e}, expected rest")
        limit = capture["cone_half_angle_deg"] + TOL_CONE_DEG
        for k in self._final_approach(t):
            angle = self.plant.sight(q[k], target)[1]
            if angle > limit:
                failures.append(
                    f"line of sight {angle:.3f} deg off v_c at sample {k} ({t[k]:.2f} s)"
                )

    def _clearance(self, t, q, v, flown, failures) -> float:
        """Clearance of the planned path (the samples' cubic Hermite) and of the integrated one
        (`flown`: its body positions): the smallest margin of the integrated path [m]."""
        if not self.keep_out:
            return math.inf
        d = self.plant.dims
        planned = hermite_path(t, q[:, :d], v[:, :d], FINE).reshape(-1, d)
        tol = self.scenario["solver"]["constraint_tol"]
        margins = []
        for j, (center, radius) in enumerate(self.keep_out):
            gap = float(np.linalg.norm(planned - center, axis=1).min() - radius)
            if gap < -tol:
                failures.append(f"planned path enters obstacle {j} keep-out by {-gap:.2e} m")
            flown_gap = float(np.linalg.norm(flown - center, axis=1).min() - radius)
            if flown_gap < -self.tol_position:
                failures.append(
                    f"integrated path enters obstacle {j} keep-out by {-flown_gap:.2e} m"
                )
            margins.append(flown_gap)
        return min(margins)

    def _flown_bounds(self, path) -> list[str]:
        """The workspace, attitude, speed and rate bounds on the integrated path between its RK4
        steps (`path`: its states [q, v]), each within its tolerance: the samples can hold a
        bound that the path between them crosses."""
        n = self.plant.n
        lower, upper, speeds = self.plant.limits
        beyond = np.r_[
            np.maximum(lower - path[:, :n], path[:, :n] - upper).max(axis=0),
            np.abs(path[:, n:]).max(axis=0) - speeds,
        ]
        excess = self._by_kind(beyond, initial=-np.inf)
        return [
            f"integrated path {what} by {value:.2e} {unit}"
            for (what, unit), value, tol in zip(FLOWN_BOUNDS, excess, self._tolerances)
            if value > tol
        ]


def check_leg(scenario: dict, leg: dict, start_state, target, checker=None) -> list[str]:
    """The requirements a leg record violates (empty: it passes). `scenario` and `leg` are the
    plain records of a leg JSON or a plan report; `checker` a LegChecker to reuse across legs."""
    checker = checker or LegChecker(scenario)
    return list(checker.check(leg, start_state, target).failures)


def _bounds(scenario, plant: TransferPlant, t, q, v, u) -> list[str]:
    """Workspace, attitude, speed, rate, force, torque and duration bounds at the samples: the
    scenario's values (`TransferPlant.limits`; the attitude bounds are the vehicle's own)."""
    failures = []
    bounds, tol = scenario["bounds"], scenario["solver"]["constraint_tol"]
    d = plant.dims
    lower, upper, _ = plant.limits
    for axis, name in enumerate("xyz"[:d]):
        if q[:, axis].min() < lower[axis] - tol or q[:, axis].max() > upper[axis] + tol:
            failures.append(f"{name} leaves the workspace less the body radius")
    beyond = np.maximum(lower[d:] - q[:, d:], q[:, d:] - upper[d:]).max(initial=-np.inf)
    if beyond > tol:
        failures.append(f"an attitude is {beyond:.2e} rad beyond its bound")
    limits = [
        (v[:, :d], bounds["speed"], "speed"),
        (v[:, d:], bounds["angular_rate"], "rate"),
        (u[:, :d], bounds["force"], "force"),
        (u[:, d:], bounds["torque"], "torque"),
    ]
    for values, limit, name in limits:
        if np.abs(values).max() > limit * (1 + tol) + tol:
            failures.append(f"{name} {np.abs(values).max():.6f} beyond its bound {limit}")
    lo, hi = bounds["duration"]
    if not lo - tol <= t[-1] <= hi + tol:
        failures.append(f"duration {t[-1]:.3f} s outside [{lo}, {hi}] s")
    return failures


def _cost_and_reward(scenario, leg, t, u) -> list[str]:
    failures = []
    h = np.diff(t)
    energy = float(np.sum(h / 3 * np.sum(u[:-1] ** 2 + u[:-1] * u[1:] + u[1:] ** 2, axis=1)))
    cost = energy + scenario["cost"]["time_weight"] * t[-1]
    if abs(cost - leg["cost"]) > 1e-6 * max(1.0, abs(cost)):
        failures.append(f"cost {leg['cost']:.8f} differs from the integral {cost:.8f}")
    if abs(leg["toa"] - t[-1]) > 1e-9:
        failures.append("TOA is not the last sample time")
    reward = scenario["reward"]["R"] * math.exp(-scenario["reward"]["alpha"] * leg["toa"])
    if leg.get("success", True) and abs(reward - leg["reward"]) > 1e-9 * reward:
        failures.append(f"reward {leg['reward']} is not R exp(-alpha TOA) = {reward}")
    return failures
