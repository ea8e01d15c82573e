"""A vehicle whose transfer dynamics are a double integrator with a constant mass matrix,
x' = A x + B u (the planar vehicle: D = diag(m, m, Izz), C = 0), read off its MultibodyPlant.
The leg transcription turns such a model into linear defects (`mission.legs.transcriptions`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DoubleIntegrator:
    """x' = A x + B u with x = [q, v] (2n) and u (n) the generalized forces of q."""

    A: np.ndarray  # (2n, 2n) = [[0, I], [0, 0]]
    B: np.ndarray  # (2n, n) = [[0], [D^-1]]

    @classmethod
    def from_plant(cls, plant, context, indices=None) -> DoubleIntegrator:
        """The plant's dynamics at the coordinates `indices` (see `plant_linear_dynamics`)."""
        return cls(*plant_linear_dynamics(plant, context, indices))


def plant_linear_dynamics(plant, context, indices=None, *, samples: int = 5, seed: int = 0):
    """(A, B) of x' = A x + B u for the plant's applied generalized forces u, read off the plant.

    Args:
        indices: the coordinates x = [q, v] and u are taken at, in the plant's positions (which
            must equal its velocities); all of them when None. The other coordinates keep their
            values in `context` (e.g. an arm locked stowed) and must not move.

    Raises:
        ValueError: if the plant is not a double integrator with a constant mass matrix (the
            time-scaled transcription needs q' = v, v' = M^-1 u exactly: no bias, damping or
            configuration-dependent inertia).
    """
    rng = np.random.default_rng(seed)
    context = context.Clone()
    nq, nv = plant.num_positions(), plant.num_velocities()
    if nq != nv:
        raise ValueError("linear transcription needs q' = v (num_positions == num_velocities)")
    index = np.arange(nq) if indices is None else np.asarray(indices, int)
    n = len(index)
    rows = np.concatenate([index, nq + index])  # the derivatives of [q, v] at `index`
    others = np.setdiff1d(np.arange(nq + nv), rows)
    port = plant.get_applied_generalized_force_input_port()
    q, v = plant.GetPositions(context).copy(), np.zeros(nv)

    def derivatives(force):
        full = np.zeros(nv)
        full[index] = force
        port.FixValue(context, full)
        xdot = plant.EvalTimeDerivatives(context).CopyToVector()
        if np.abs(xdot[others]).max(initial=0.0) > 0:
            raise ValueError("coordinates outside `indices` move; lock them")
        return xdot[rows]

    B_ref = None
    for _ in range(samples):
        q[index], v[index] = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        drift = derivatives(np.zeros(n))
        columns = [derivatives(np.eye(n)[j]) - drift for j in range(n)]
        B = np.array(columns).T
        B[np.abs(B) < 1e-12 * np.abs(B).max()] = 0.0  # round-off of the O(n) articulated-body solve
        if not np.allclose(drift, np.concatenate([v[index], np.zeros(n)]), rtol=0, atol=1e-12):
            raise ValueError("plant has bias or damping terms: x' = [v, 0] fails at u = 0")
        if B_ref is not None and not np.allclose(B, B_ref, rtol=1e-9, atol=0):
            raise ValueError("plant mass matrix varies with the configuration; not linear")
        B_ref = B
    if np.abs(B_ref[:n]).max() > 0:
        raise ValueError("inputs act on q' directly; not a double integrator")
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    return A, B_ref
