"""The leg transcriptions' residuals (`mission.autodiff.Residual`s, vectorised, with analytic or
complex-step Jacobians): the rigid body's inverse dynamics at collocation points, the energy-time
cost, and the cubic Hermite path between knots that Hermite-Simpson's clearance constraints and
checks sample. The vehicles' own capture constraints are `mission.vehicles.constraints`.
"""

from __future__ import annotations

import numpy as np

from mission.autodiff import Residual


class InverseDynamicsResidual(Residual):
    """D(q) A + C(q, V) V - U = 0 at P points, each point's (q, V, A, U) a linear map of the
    binding's variables.

    z holds S slots of n values each (e.g. a knot's q, V, A or U, or a midpoint's A), slot-major;
    `weights` W (4 P, S) gives point p's q, V, A and U (rows 4 p .. 4 p + 3) as combinations of the
    slots, e.g. the identity for the collocation points' own variables or the Hermite-Simpson
    midpoint maps (mission.legs.transcriptions.hermite_simpson.midpoint_weights). `model` is a
    RigidBodyModel (its inverse dynamics and their Jacobians at P points). The Jacobian is one
    contraction of the per-point Jacobians with W.
    """

    _patterns: dict = {}  # sparsity patterns by (model, the structure of W): computed once

    def __init__(self, model, weights, n: int = 6):
        self.model = model
        self.inverse_dynamics = model.inverse_dynamics
        self.jacobians = model.inverse_dynamics_jacobians
        self.W = np.asarray(weights, float)
        self.points, self.slots, self.n = self.W.shape[0] // 4, self.W.shape[1], n
        self.W3 = self.W.reshape(self.points, 4, self.slots)
        self.num_variables = n * self.slots
        self.num_values = n * self.points
        self._minus_eye = np.broadcast_to(-np.eye(n), (self.points, n, n))

    def _points(self, z):
        """(q, V, A, U) at the points, each (P, n)."""
        values = (self.W @ np.asarray(z, float).reshape(self.slots, self.n)).reshape(
            self.points, 4, self.n
        )
        return values[:, 0], values[:, 1], values[:, 2], values[:, 3]

    def values(self, z) -> np.ndarray:
        """The residual alone (solvers ask for it without the Jacobian in line searches)."""
        q, V, A, U = self._points(z)
        return (self.inverse_dynamics(q, V, A) - U).ravel()

    def values_and_jacobian(self, z):
        q, V, A, U = self._points(z)
        u, Jq, Jv, Ja = self.jacobians(q, V, A)
        per_point = np.stack([Jq, Jv, Ja, self._minus_eye], axis=1)  # (P, 4, n, n)
        jacobian = np.einsum("pks,pkij->pisj", self.W3, per_point, optimize=False)
        return (u - U).ravel(), jacobian.reshape(self.num_values, self.num_variables)

    def sparsity(self) -> list[tuple[int, int]]:
        """The Jacobian's structural nonzeros: point p's row block meets slot s's column block
        where W weighs the slot into one of the point's q, V, A or U, in the pattern of that
        argument's per-point Jacobian. A function of W's nonzeros and the model only, so every
        leg of a process gets the same pattern whichever leg asked first (a pattern probed on
        the first leg's W values made the later legs depend on it)."""
        model = self.model
        key = (
            self.W.shape,
            (self.W != 0).tobytes(),
            model.mass,
            np.asarray(model.com).tobytes(),
            np.asarray(model.inertia).tobytes(),
        )
        pattern = self._patterns.get(key)
        if pattern is None:
            blocks = self._block_patterns().astype(float)  # (4, n, n): of q, V, A and U
            weighs = (self.W3 != 0).astype(float)  # (P, 4, S)
            touched = np.einsum("pks,kij->pisj", weighs, blocks) > 0
            rows, cols = np.nonzero(touched.reshape(self.num_values, self.num_variables))
            pattern = self._patterns[key] = list(zip(rows.tolist(), cols.tolist()))
        return pattern

    def _block_patterns(self) -> np.ndarray:
        """(4, n, n) booleans: the nonzeros of du/dq, du/dV, du/dA (the model's, at three seeded
        probes, each entry above 1e-12 of its probe's largest: the complex step leaves ~1e-16 at
        structural zeros) and du/dU = -I."""
        rng = np.random.default_rng(0)
        found = np.zeros((3, self.n, self.n), bool)
        for low, high in ((0.3, 0.7), (-1.0, 1.0), (-1.0, 1.0)):
            q, v, a = (rng.uniform(low, high, (1, self.n)) for _ in range(3))
            blocks = np.abs(np.stack(self.jacobians(q, v, a)[1:])[:, 0])
            found |= blocks > 1e-12 * max(1.0, float(blocks.max()))
        return np.concatenate([found, np.eye(self.n, dtype=bool)[None]])


class EnergyTimeCost(Residual):
    """J = int (u'u + w_T) dt of a time-scaled leg (mission.legs.transcriptions.base),
    z = [s, U_0, ..., U_P-1] (the node inputs, node-major).

    With T = s T0 and u = U / s^2, J = U' G U / s^3 + w_T T0 s, where G = kron(W, I) and W (P, P)
    is the transcription's `energy_weights` (the exact integral of the first-order hold between
    the nodes, in nominal time).
    """

    num_values = 1

    def __init__(self, weights, nominal_duration: float, time_weight: float, num_inputs: int = 3):
        weights = np.asarray(weights, float)
        self.T0, self.time_weight, self.nu = nominal_duration, time_weight, num_inputs
        self.num_variables = 1 + weights.shape[0] * num_inputs
        self.G = np.kron(weights, np.eye(num_inputs))

    def values_and_jacobian(self, z):
        s, u = z[0], z[1:]
        Gu = self.G @ u
        energy = float(u @ Gu)
        value = np.array([energy / s**3 + self.time_weight * self.T0 * s])
        jacobian = np.empty((1, self.num_variables))
        jacobian[0, 0] = -3 * energy / s**4 + self.time_weight * self.T0
        jacobian[0, 1:] = 2 * Gu / s**3
        return value, jacobian


def clearance_fractions(subsamples: int) -> np.ndarray:
    """Interval fractions tau checked for clearance: the knot (0), the midpoint, and subsamples."""
    taus = {0.0, 0.5} | {i / (subsamples + 1) for i in range(1, subsamples + 1)}
    return np.array(sorted(taus))


def hermite_basis(tau: np.ndarray) -> np.ndarray:
    """(4, J) cubic Hermite basis [H00, H10, H01, H11] at fractions tau."""
    t2, t3 = tau**2, tau**3
    return np.stack([2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + tau, -2 * t3 + 3 * t2, t3 - t2])


def hermite_rate_basis(tau: np.ndarray) -> np.ndarray:
    """(4, J) d/dtau of the cubic Hermite basis (`hermite_basis`) at fractions tau."""
    t2 = tau**2
    return np.stack([6 * t2 - 6 * tau, 3 * t2 - 4 * tau + 1, 6 * tau - 6 * t2, 3 * t2 - 2 * tau])


def hermite_positions(q: np.ndarray, v: np.ndarray, step, taus: np.ndarray, *, dims: int = 2):
    """Positions (N - 1, J, dims) at fractions taus of every interval of knots q, v (N, >= dims).

    The Hermite-Simpson path between knots: the cubic Hermite of (p_k, h_k v_k, p_k+1, h_k v_k+1);
    `step` is h, one for every interval or (N - 1,) of them (np.diff(t)).
    """
    H00, H10, H01, H11 = (b[None, :, None] for b in hermite_basis(np.asarray(taus, float)))
    h = np.broadcast_to(np.asarray(step, float), (len(q) - 1,))[:, None, None]
    p, v = q[:, None, :dims], v[:, None, :dims]
    return H00 * p[:-1] + H10 * (h * v[:-1]) + H01 * p[1:] + H11 * (h * v[1:])


def clearance_ratios(positions: np.ndarray, circles) -> np.ndarray:
    """||p - c|| / R (..., number of circles or spheres) for positions (..., d): >= 1 is clear."""
    centers = np.array([c for c, _ in circles], float).reshape(-1, positions.shape[-1])
    radii = np.array([r for _, r in circles], float)
    return np.linalg.norm(positions[..., None, :] - centers, axis=-1) / radii
