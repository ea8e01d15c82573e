"""Initial guesses for a transfer: a collision-free path, a rest-to-rest time law, a duration.

IPOPT with a quasi-Newton Hessian converges in about a second from a dynamically consistent guess
and can wander for a minute from a poor one (DRAKE-NOTES.md), so the guess matters:
- the path goes around the obstacles' keep-out circles or spheres (one detour waypoint per blocking
  one, on the side chosen by `side`), and ends with a straight final approach along the line of sight,
  so the guess already satisfies capture and, on its final segment, the cone;
- the time law is the rest-to-rest minimum-energy cubic s(tau) = L (3 tau^2 - 2 tau^3), its duration
  the optimum of J(T) = E / T^3 + w_T T (E the cubic's energy constant), within the bounds;
- velocities and inputs come from the C2 cubic spline through the knot positions, which satisfies
  the Hermite-Simpson defects exactly (`consistent_trajectory`): the guess has no dynamics error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

DETOUR_INFLATION = 1.25  # detour waypoint radius / keep-out radius
DETOUR_EXTRA = 0.05  # [m] added to the detour radius
MAX_DETOURS = 6


@dataclass(frozen=True)
class Guess:
    duration: float  # T [s]
    t: np.ndarray  # (N,) knot times [s]
    x: np.ndarray  # (2n, N) states at the knots
    u: np.ndarray  # (n, N) inputs at the knots
    heading: object  # arrival heading (vehicle.capture_pose's)


def route(start, goal, circles, *, side: int = 0, depth: int = 0) -> list[np.ndarray]:
    """Waypoints from start to goal (both included) around circles [(center, radius), ...] (2-D)
    or spheres (3-D).

    side = 0 detours on the side away from each centre's offset from the straight line; +1 / -1
    forces left / right (in 3-D: of the horizontal normal).
    """
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    blocking = _first_blocking(start, goal, circles)
    if blocking is None or depth >= MAX_DETOURS:
        return [start, goal]
    center, radius = blocking
    normal, chosen = _detour_direction(goal - start, center - start, side)
    waypoint = center + chosen * normal * (radius * DETOUR_INFLATION + DETOUR_EXTRA)
    first = route(start, waypoint, circles, side=side, depth=depth + 1)
    second = route(waypoint, goal, circles, side=side, depth=depth + 1)
    return first[:-1] + second


def _detour_direction(direction, offset, side: int):
    """(unit normal to `direction`, sign) of the detour; `offset` is the centre from the start."""
    if len(direction) == 2:
        normal = np.array([-direction[1], direction[0]]) / (np.linalg.norm(direction) + 1e-12)
        chosen = side if side != 0 else (-1 if float(offset @ normal) > 0 else 1)
        return normal, chosen
    unit = direction / (np.linalg.norm(direction) + 1e-12)
    if side == 0:
        across = offset - (offset @ unit) * unit  # the centre's offset from the line
        if np.linalg.norm(across) > 1e-6:
            return across / np.linalg.norm(across), -1
    horizontal = np.cross(unit, [0.0, 0.0, 1.0])
    if np.linalg.norm(horizontal) < 1e-6:
        horizontal = np.cross(unit, [1.0, 0.0, 0.0])
    return horizontal / np.linalg.norm(horizontal), side if side != 0 else 1


def _first_blocking(a, b, circles):
    """The circle that the segment a-b enters first, or None."""
    best, best_s = None, math.inf
    d = b - a
    length_sq = float(d @ d)
    for center, radius in circles:
        s = 0.0 if length_sq == 0 else float(np.clip((center - a) @ d / length_sq, 0, 1))
        if np.linalg.norm(a + s * d - center) < radius and s < best_s:
            best, best_s = (np.asarray(center, float), radius), s
    return best


def _polyline_point(waypoints, s):
    """Point and unit tangent at arc length s along the polyline."""
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        seg = float(np.linalg.norm(b - a))
        if s <= seg or b is waypoints[-1]:
            tangent = (b - a) / seg if seg > 0 else np.zeros(len(a))
            return a + min(s, seg) * tangent, tangent
        s -= seg
    return waypoints[-1], np.zeros(len(waypoints[-1]))


def choose_heading(vehicle, p_WT, approach_from, circles, *, turn: int = 0):
    """Arrival heading: the line of sight from `approach_from` to the target, turned by the
    vehicle's alternatives when the capture pose would be outside the workspace or in a keep-out
    zone; None when every alternative is blocked."""
    lower, upper = vehicle.state_bounds()
    d = vehicle.position_dims
    for heading in vehicle.candidate_headings(approach_from, p_WT, turn):
        p = vehicle.capture_pose(p_WT, heading)[:d]
        inside = np.all(p >= lower[:d]) and np.all(p <= upper[:d])
        clear = all(np.linalg.norm(p - c) >= r for c, r in circles)
        if inside and clear:
            return heading
    return None


def make_guess(
    vehicle, x0, p_WT, circles, *, knots, time_weight, duration_bounds, side: int = 0, turn: int = 0
) -> Guess:
    """A rest-to-rest guess from state x0 to a capture pose at target p_WT.

    Args:
        circles: [(center, keep-out radius)] of the obstacles [m].
        side, turn: alternatives for retries (detour side, arrival heading offset in 30 deg steps).
    """
    d, nq = vehicle.position_dims, vehicle.num_positions
    p0 = np.asarray(x0[:d], float)
    p_WT = np.asarray(p_WT, float)
    path_to_target = route(p0, p_WT, circles, side=side)
    heading = choose_heading(vehicle, p_WT, path_to_target[-2], circles, turn=turn)
    if heading is None:  # no clear capture pose: aim straight, let the solver report it
        heading = vehicle.heading_towards(p0, p_WT)
    q_final = vehicle.capture_pose(p_WT, heading)
    waypoints = route(p0, q_final[:d], circles, side=side)
    lengths = [float(np.linalg.norm(b - a)) for a, b in zip(waypoints[:-1], waypoints[1:])]
    length = sum(lengths)
    turn_angles = vehicle.attitude_change(x0[:nq], heading)
    turn_angle = float(np.abs(turn_angles).max())
    duration = _duration(vehicle, length, turn_angle, time_weight, duration_bounds)

    # Positions at the knots from the rest-to-rest time law along the route; the spline through
    # them gives velocities and inputs consistent with the transcription.
    tau = np.linspace(0.0, 1.0, knots)
    s = length * (3 * tau**2 - 2 * tau**3)
    q = np.zeros((nq, knots))
    for k in range(knots):
        q[0:d, k] = _polyline_point(waypoints, s[k])[0]
    # Turn in the first half so the attitude is settled for the final approach.
    sigma = np.clip(tau / 0.5, 0, 1)
    attitude = list(vehicle.attitude_indices)
    q[attitude] = x0[attitude][:, None] + turn_angles[:, None] * (3 * sigma**2 - 2 * sigma**3)
    t = tau * duration
    x, u = consistent_trajectory(t, q, x0[nq:], np.zeros(nq), vehicle.inverse_dynamics)
    return Guess(duration=duration, t=t, x=x, u=u, heading=heading)


def consistent_trajectory(t, q, v_start, v_end, inverse_dynamics):
    """States and inputs at equal-step knots t that satisfy Hermite-Simpson exactly, through q.

    The C2 cubic spline through the knot positions q (n, N) with end velocities v_start, v_end is a
    cubic on each interval with a second derivative linear in time; Hermite-Simpson is exact for
    such a trajectory when v = q' and u = D q'' at the knots (first-order hold) of a constant-D
    plant, so the planar guess starts with zero dynamics defects (for a nonlinear plant, with
    small ones at the midpoints). Returns x = [q; v] (2n, N) and u (n, N),
    u = inverse_dynamics(q, v, q'').
    """
    q = np.asarray(q, float)
    n, knots = q.shape
    h = float(t[1] - t[0])
    # v_k-1 + 4 v_k + v_k+1 = 3 (q_k+1 - q_k-1) / h: continuity of q'' at interior knots.
    system = np.zeros((knots, knots))
    rhs = np.zeros((knots, n))
    system[0, 0] = system[-1, -1] = 1.0
    rhs[0], rhs[-1] = v_start, v_end
    for k in range(1, knots - 1):
        system[k, k - 1 : k + 2] = [1.0, 4.0, 1.0]
        rhs[k] = 3.0 * (q[:, k + 1] - q[:, k - 1]) / h
    v = np.linalg.solve(system, rhs).T
    slope = (q[:, 1:] - q[:, :-1]) / h
    a = np.empty_like(q)
    a[:, :-1] = (6 * slope - 4 * v[:, :-1] - 2 * v[:, 1:]) / h  # q'' at the left end of each cubic
    a[:, -1] = (-6 * slope[:, -1] + 2 * v[:, -2] + 4 * v[:, -1]) / h
    return np.vstack([q, v]), inverse_dynamics(q, v, a)


def _duration(vehicle, length, turn_angle, time_weight, bounds) -> float:
    """Energy-time optimum of the rest-to-rest cubic, kept within speed, input and duration bounds."""
    energy = 12 * (vehicle.mass * length) ** 2 + 96 * (vehicle.guess_inertia * turn_angle) ** 2
    optimum = (3 * energy / max(time_weight, 1e-9)) ** 0.25
    feasible = max(
        1.5 * length / vehicle.max_speed,
        math.sqrt(6 * vehicle.mass * length / vehicle.max_force),
        2 * 1.5 * abs(turn_angle) / vehicle.max_angular_rate,
        2 * math.sqrt(6 * vehicle.guess_inertia * abs(turn_angle) / vehicle.max_torque),
    )
    return float(np.clip(max(optimum, 1.1 * feasible), bounds[0], bounds[1]))
