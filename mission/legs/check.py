"""An independent re-check of spatial legs against the MultibodyPlant, from plain data only.

Given the `scenario` block and one `legs[i]` record of a leg JSON (`mission leg --json`), this
rebuilds the plant from the model file, base body, arm joints and stowed angles the scenario names
(`load_model`), and checks the
leg with nothing from the solver (no mission.legs.solver, .transcription, .residuals, .guess or the
vehicle classes): the plant's own time derivatives integrated by RK4 under the first-order-hold
inputs, the mount frame and base orientation from the plant's kinematics, the keep-out spheres on
the knots' cubic Hermite path and on the integrated path, every bound, the cost and the reward
(docs/method.md, section 10). `check_spatial_leg` returns the violated requirements as
messages; an empty list means the leg passes.

Tolerances and why. Hermite-Simpson is exact for the planar double integrator but not for the
rigid body's nonlinear dynamics; its error with 25 knots is far below 1e-3 m and 1e-3 rad, which
are what the comparison of integrated and knot states uses. Bounds and clearance are checked to
the scenario's own `solver.constraint_tol` (the violation the solver accepts, 1e-5 for the spatial
vehicle), clearance between knots on 50 points per interval; capture distance to 1e-4 m and the
cone to 1e-3 deg beyond phi_max.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from mission.vehicles.spacecraft_model import ModelSpec, add_spacecraft_model

SUBSTEPS = 20  # RK4 steps per knot interval
FINE = 50  # clearance points per interval
TOL_POSITION = 1e-3  # [m] integrated vs knot positions
TOL_ATTITUDE = 1e-3  # [rad] integrated vs knot attitudes
TOL_CAPTURE = 1e-4  # [m] on ||r_ct|| - d_cap
TOL_CONE_DEG = 1e-3


class SpatialPlant:
    """The spacecraft's continuous plant with the arm locked at its stowed angles."""

    def __init__(self, scenario: dict):
        craft = scenario["spacecraft"]
        self.plant, self.context, self.base, self.index = load_model(scenario)
        self.port = self.plant.get_applied_generalized_force_input_port()
        self.mount = craft["mount_offset"]

    def derivatives(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x' for the base state x = [q, v] (12) under generalized forces u (6)."""
        nq, nv = self.plant.num_positions(), self.plant.num_velocities()
        q, v, force = self.plant.GetPositions(self.context), np.zeros(nv), np.zeros(nv)
        q[self.index], v[self.index], force[self.index] = x[:6], x[6:], u
        self.plant.SetPositions(self.context, q)
        self.plant.SetVelocities(self.context, v)
        self.port.FixValue(self.context, force)
        derivative = self.plant.EvalTimeDerivatives(self.context).CopyToVector()
        return np.concatenate([derivative[:nq][self.index], derivative[nq:][self.index]])

    def base_pose(self, q: np.ndarray):
        """(p_WB, R_WB, p_WM) at base configuration q, from the plant's kinematics."""
        positions = self.plant.GetPositions(self.context)
        positions[self.index] = q
        self.plant.SetPositions(self.context, positions)
        X_WB = self.plant.EvalBodyPoseInWorld(self.context, self.base)
        R = X_WB.rotation().matrix()
        return X_WB.translation(), R, X_WB.translation() + R @ np.array([self.mount, 0.0, 0.0])


def load_model(scenario: dict):
    """The continuous plant of the spacecraft the scenario block names (its model file, base body
    and arm joints; the base joints added where the base floats free), without gravity, and its
    context with the arm locked at the stowed angles: (plant, context, base body, the base
    coordinates' indices in the plant's positions, in q order)."""
    craft = scenario["spacecraft"]
    plant = MultibodyPlant(time_step=0.0)
    model = add_spacecraft_model(plant, ModelSpec.from_plain(scenario["vehicle"], craft))
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))  # free space
    plant.Finalize()
    context = plant.CreateDefaultContext()
    for name, angle in zip(craft["arm_joints"], craft["stowed_joints_deg"], strict=True):
        joint = plant.GetJointByName(name, model.instance)
        joint.set_angle(context, math.radians(angle))
        joint.Lock(context)
    index = np.array([plant.GetJointByName(name).position_start() for name in model.base_joints])
    base = plant.GetBodyByName(craft["base_body"], model.instance)
    return plant, context, base, index


def integrate_foh(derivatives, t, x0, u, substeps: int = SUBSTEPS):
    """RK4 of x' = derivatives(x, u(t)) with u linear between knots (e.g. SpatialPlant.derivatives):
    knot states (N, n) and the states at every substep (N-1, substeps + 1, n)."""
    x = np.array(x0, float)
    knots, path = [x.copy()], []
    for k in range(len(t) - 1):
        h = (t[k + 1] - t[k]) / substeps
        segment = [x.copy()]
        for j in range(substeps):

            def force(fraction, k=k):
                return u[k] + (u[k + 1] - u[k]) * fraction

            a, mid, b = j / substeps, (j + 0.5) / substeps, (j + 1) / substeps
            k1 = derivatives(x, force(a))
            k2 = derivatives(x + h / 2 * k1, force(mid))
            k3 = derivatives(x + h / 2 * k2, force(mid))
            k4 = derivatives(x + h * k3, force(b))
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            segment.append(x.copy())
        knots.append(x.copy())
        path.append(segment)
    return np.array(knots), np.array(path)


def hermite_path(t, p, w, points: int = FINE) -> np.ndarray:
    """Positions (N-1, points + 1, 3) on the cubic Hermite of positions p and rates w."""
    s = np.linspace(0.0, 1.0, points + 1)[:, None]
    h00, h10, h01, h11 = (
        2 * s**3 - 3 * s**2 + 1,
        s**3 - 2 * s**2 + s,
        -2 * s**3 + 3 * s**2,
        s**3 - s**2,
    )
    segments = []
    for k in range(len(t) - 1):
        h = t[k + 1] - t[k]
        segments.append(h00 * p[k] + h10 * h * w[k] + h01 * p[k + 1] + h11 * h * w[k + 1])
    return np.array(segments)


def check_spatial_leg(scenario: dict, leg: dict, start_state, target, plant=None) -> list[str]:
    """Violated requirements of a spatial leg (empty: it passes). `scenario` and `leg` are the
    plain records of a leg JSON; `plant` a SpatialPlant to reuse across legs."""
    plant = plant or SpatialPlant(scenario)
    t, q, v, u = (np.asarray(leg[key], float) for key in ("t", "q", "v", "u"))
    target = np.asarray(target, float)
    failures = []
    # One integration from the start state serves the knot comparison and the flown clearance.
    knots, flown = integrate_foh(plant.derivatives, t, np.asarray(start_state, float), u)
    failures += _check_dynamics(knots, q, v, start_state)
    failures += _check_capture(scenario, plant, t, q, v, target)
    failures += _check_clearance(scenario, t, q, v, flown)
    failures += _check_bounds(scenario, t, q, v, u)
    failures += _check_cost_and_reward(scenario, leg, t, u)
    return failures


def _check_dynamics(knots, q, v, start_state) -> list[str]:
    failures = []
    start = np.asarray(start_state, float)
    if np.abs(np.concatenate([q[0], v[0]]) - start).max() > 1e-9:
        failures.append("the first knot is not the start state")
    position_error = float(np.abs(knots[:, :3] - q[:, :3]).max())
    attitude_error = float(np.abs(knots[:, 3:6] - q[:, 3:6]).max())
    if position_error > TOL_POSITION:
        failures.append(f"integrated positions differ from the knots by {position_error:.2e} m")
    if attitude_error > TOL_ATTITUDE:
        failures.append(f"integrated attitudes differ from the knots by {attitude_error:.2e} rad")
    return failures


def _check_capture(scenario, plant, t, q, v, target) -> list[str]:
    failures = []
    capture = scenario["capture"]
    _, R, p_WM = plant.base_pose(q[-1])
    distance = float(np.linalg.norm(target - p_WM))
    if abs(distance - capture["distance"]) > TOL_CAPTURE:
        failures.append(f"capture distance {distance:.5f} m, expected {capture['distance']} m")
    if np.abs(v[-1]).max() > 1e-9:
        failures.append(f"arrival velocity {np.abs(v[-1]).max():.2e}, expected rest")
    limit = capture["cone_half_angle_deg"] + TOL_CONE_DEG
    approach = t >= (1.0 - capture["final_approach_fraction"]) * t[-1] - 1e-9
    for k in np.flatnonzero(approach):
        _, R, p_WM = plant.base_pose(q[k])
        sight = target - p_WM
        cosine = float(R[:, 0] @ sight / np.linalg.norm(sight))
        angle = math.degrees(math.acos(min(1.0, cosine)))
        if angle > limit:
            failures.append(f"line of sight {angle:.3f} deg off v_c at knot {k} (t = {t[k]:.2f} s)")
    return failures


def _check_clearance(scenario, t, q, v, flown) -> list[str]:
    failures = []
    craft = scenario["spacecraft"]
    spheres = [
        (np.asarray(o["center"]), o["radius"] + craft["body_radius"] + craft["margin"])
        for o in scenario["obstacles"]
    ]
    path = hermite_path(t, q[:, :3], v[:, :3]).reshape(-1, 3)
    flown = flown[..., :3].reshape(-1, 3)
    tol = scenario["solver"]["constraint_tol"]
    for j, (center, radius) in enumerate(spheres):
        gap = float(np.linalg.norm(path - center, axis=1).min() - radius)
        if gap < -tol:
            failures.append(f"Hermite path enters obstacle {j} keep-out by {-gap:.2e} m")
        flown_gap = float(np.linalg.norm(flown - center, axis=1).min() - radius)
        if flown_gap < -TOL_POSITION:
            failures.append(f"integrated path enters obstacle {j} keep-out by {-flown_gap:.2e} m")
    return failures


def _check_bounds(scenario, t, q, v, u) -> list[str]:
    failures = []
    bounds, workspace = scenario["bounds"], scenario["workspace"]
    r = scenario["spacecraft"]["body_radius"]
    tol = scenario["solver"]["constraint_tol"]
    for axis, name in enumerate("xyz"):
        lo, hi = workspace[name]
        if q[:, axis].min() < lo + r - tol or q[:, axis].max() > hi - r + tol:
            failures.append(f"{name} leaves the workspace less the body radius")
    tilt = math.radians(bounds["tilt_deg"])
    if np.abs(q[:, 3:5]).max() > tilt + tol:
        failures.append(
            f"roll or pitch {math.degrees(np.abs(q[:, 3:5]).max()):.2f} deg beyond the tilt bound"
        )
    if np.abs(q[:, 5]).max() > 2 * math.pi + tol:
        failures.append("yaw outside [-2 pi, 2 pi]")
    limits = [
        (v[:, :3], bounds["speed"], "speed"),
        (v[:, 3:], bounds["angular_rate"], "rate"),
        (u[:, :3], bounds["force"], "force"),
        (u[:, 3:], bounds["torque"], "torque"),
    ]
    for values, limit, name in limits:
        if np.abs(values).max() > limit * (1 + tol) + tol:
            failures.append(f"{name} {np.abs(values).max():.6f} beyond its bound {limit}")
    lo, hi = bounds["duration"]
    if not lo - tol <= t[-1] <= hi + tol:
        failures.append(f"duration {t[-1]:.3f} s outside [{lo}, {hi}] s")
    return failures


def _check_cost_and_reward(scenario, leg, t, u) -> list[str]:
    failures = []
    h = np.diff(t)
    energy = float(np.sum(h / 3 * np.sum(u[:-1] ** 2 + u[:-1] * u[1:] + u[1:] ** 2, axis=1)))
    cost = energy + scenario["cost"]["time_weight"] * t[-1]
    if abs(cost - leg["cost"]) > 1e-6 * max(1.0, abs(cost)):
        failures.append(f"cost {leg['cost']:.8f} differs from the integral {cost:.8f}")
    if abs(leg["toa"] - t[-1]) > 1e-9:
        failures.append("TOA is not the last knot time")
    reward = scenario["reward"]["R"] * math.exp(-scenario["reward"]["alpha"] * leg["toa"])
    if abs(reward - leg["reward"]) > 1e-9 * reward:
        failures.append(f"reward {leg['reward']} is not R exp(-alpha TOA) = {reward}")
    return failures
