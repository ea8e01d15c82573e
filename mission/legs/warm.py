"""Warm starts (docs/method.md, section 14.3): a new leg's initial guess from the nearest leg
already solved, moved to the new start and target.

The distance between a solved leg (start x_c, target T_c) and a new one (x0, T) is
    ||p0 - p_c|| + ||T - T_c|| + reach |wrap(attitude0 - attitude_c)| + VELOCITY_TIME ||v0 - v_c||
in metres: reach = mount offset + capture distance turns an attitude difference into how far the
line of sight's end moves, VELOCITY_TIME a velocity difference into the distance it carries the
vehicle. A leg within the scenario's `solver.warm_radius` of the new one is moved onto it
(`warm_guess`): its path is resampled on the guess's equal-step knots, the start offset is blended
out and the target offset blended in along the rest-to-rest smoothstep 3 tau^2 - 2 tau^3, and
velocities and inputs are made consistent again (the C2 spline of mission.legs.guess). The
duration is the solved leg's.

`nearest` is a pure function of the candidates, whatever order they come in: the smallest
distance, ties broken by the candidates' keys. The leg cache calls it with the legs known when a
batch is submitted (mission.legs.cache), so a leg's guess never depends on which legs of its own
batch finished first.
"""

from __future__ import annotations

import numpy as np

from mission.legs.guess import Guess, consistent_trajectory
from mission.legs.transcriptions.base import HermiteSamples
from mission.vehicles.base import wrap_angle

VELOCITY_TIME = 10.0  # [s] a velocity difference of 1 m/s counts as 10 m


def warm_distances(vehicle, starts, targets, x0, p_WT) -> np.ndarray:
    """Distances [m] of candidate legs (start states (M, 2n), targets (M, d)) to the leg from x0
    to p_WT."""
    starts, targets = np.atleast_2d(starts), np.atleast_2d(targets)
    d, nq = vehicle.position_dims, vehicle.num_positions
    attitude = list(vehicle.attitude_indices)
    reach = vehicle.capture_reach
    turn = wrap_angle(np.asarray(x0)[attitude] - starts[:, attitude])
    return (
        np.linalg.norm(starts[:, :d] - np.asarray(x0)[:d], axis=1)
        + np.linalg.norm(targets - np.asarray(p_WT), axis=1)
        + reach * np.linalg.norm(turn, axis=1)
        + VELOCITY_TIME * np.linalg.norm(starts[:, nq:] - np.asarray(x0)[nq:], axis=1)
    )


def nearest(distances, keys, radius: float) -> int | None:
    """The index of the smallest distance within `radius` (ties: the smallest key), or None."""
    distances = np.asarray(distances, float)
    if distances.size == 0:
        return None
    best = float(distances.min())
    if best > radius:
        return None
    tied = np.flatnonzero(distances == best)
    return int(min(tied, key=lambda i: keys[i]))


def warm_guess(vehicle, leg, x0, p_WT, knots: int) -> Guess:
    """The solved `leg` moved to start at state x0 and capture p_WT, on `knots` equal steps."""
    d, nq = vehicle.position_dims, vehicle.num_positions
    x0 = np.asarray(x0, float)
    t = np.linspace(0.0, leg.toa, knots)
    samples = HermiteSamples(leg.t, np.hstack([leg.q, leg.v]).T, leg.u.T)
    q = samples.at(t)[0][:nq]
    tau = t / leg.toa
    arrive = 3 * tau**2 - 2 * tau**3  # 0 at the start, 1 at the arrival
    offset = x0[:nq] - leg.q[0]
    q[:d] += np.outer(offset[:d], 1.0 - arrive)
    q[:d] += np.outer(np.asarray(p_WT, float) - leg.target, arrive)
    lower, upper = vehicle.state_bounds()
    for i in vehicle.attitude_indices:
        # Turn by the wrapped difference only; the rest of it (whole turns) shifts the leg.
        turn = float(wrap_angle(offset[i]))
        shifted = q[i] + (offset[i] - turn)
        if shifted.min() < lower[i] or shifted.max() > upper[i]:
            shifted, turn = q[i], offset[i]
        q[i] = shifted + turn * (1.0 - arrive)
    x, u = consistent_trajectory(t, q, x0[nq:], np.zeros(nq), vehicle.inverse_dynamics)
    return Guess(duration=float(leg.toa), t=t, x=x, u=u, heading=None)
