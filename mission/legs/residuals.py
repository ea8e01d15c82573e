"""The leg transcription's residuals (`mission.autodiff.Residual`s, vectorised, with analytic or
complex-step Jacobians): the rigid body's inverse dynamics at the knots and midpoints, the
energy-time cost, and the cubic Hermite path between knots that the clearance constraints and
checks sample. The vehicles' own capture constraints are `mission.vehicles.constraints`.
"""

from __future__ import annotations

import numpy as np

from mission.autodiff import Residual


class InverseDynamicsResidual(Residual):
    """D(q) A + C(q, V) V - U = 0 at the knots and midpoints of `intervals` consecutive intervals.

    z = [q_j, V_j, A_j, U_j for the intervals' knots j (n each, 4n per knot)] + [Am_j per interval].
    The midpoint state is the transcription's Hermite midpoint, a linear map of the knot values:
    qm = (q_j + q_j+1) / 2 + h0 / 8 (V_j - V_j+1), Vm = (V_j + V_j+1) / 2 + h0 / 8 (A_j - A_j+1),
    Um = (U_j + U_j+1) / 2 (first-order hold). The last knot's residual is included only when
    `final` (otherwise the next binding owns that knot). `model` is a RigidBodyModel (its
    inverse dynamics and their Jacobians at P points).
    """

    def __init__(self, model, step: float, intervals: int, *, final: bool, n: int = 6):
        self.inverse_dynamics = model.inverse_dynamics
        self.jacobians = model.inverse_dynamics_jacobians
        self.h, self.K, self.final, self.n = step, intervals, final, n
        self.num_knots = intervals + 1
        self.knot_points = self.num_knots if final else intervals
        self.num_variables = 4 * n * self.num_knots + n * intervals
        self.num_values = n * (self.knot_points + intervals)

    def values(self, z) -> np.ndarray:
        """The residual alone (solvers ask for it without the Jacobian in line searches)."""
        points = self._points(np.asarray(z, float))
        return (self.inverse_dynamics(*points[:3]) - points[3]).ravel()

    def _points(self, z):
        """(q, V, A, U) at the residual's knots then midpoints, each (points, n)."""
        n, K, h, P = self.n, self.K, self.h, self.knot_points
        knots = z[: 4 * n * self.num_knots].reshape(self.num_knots, 4, n)
        q, V, A, U = knots[:, 0], knots[:, 1], knots[:, 2], knots[:, 3]
        Am = z[4 * n * self.num_knots :].reshape(K, n)
        qm = 0.5 * (q[:-1] + q[1:]) + h / 8 * (V[:-1] - V[1:])
        Vm = 0.5 * (V[:-1] + V[1:]) + h / 8 * (A[:-1] - A[1:])
        Um = 0.5 * (U[:-1] + U[1:])
        return (
            np.concatenate([q[:P], qm]),
            np.concatenate([V[:P], Vm]),
            np.concatenate([A[:P], Am]),
            np.concatenate([U[:P], Um]),
        )

    def values_and_jacobian(self, z):
        n, K, h, P = self.n, self.K, self.h, self.knot_points
        q, V, A, U = self._points(np.asarray(z, float))
        u, Jq, Jv, Ja = self.jacobians(q, V, A)
        values = (u - U).ravel()
        jacobian = np.zeros((self.num_values, self.num_variables))
        eye = np.eye(n)

        def block(row_point, knot, which):  # the columns of knot `knot`'s q, V, A or U
            rows = slice(n * row_point, n * row_point + n)
            start = 4 * n * knot + n * which
            return rows, slice(start, start + n)

        for j in range(P):  # knot residuals
            for which, J in enumerate((Jq[j], Jv[j], Ja[j], -eye)):
                jacobian[block(j, j, which)] = J
        for j in range(K):  # midpoint residuals, through the linear midpoint maps
            p = P + j
            for knot, sign in ((j, 1.0), (j + 1, -1.0)):
                rows, cols = block(p, knot, 0)
                jacobian[rows, cols] += 0.5 * Jq[p]
                jacobian[block(p, knot, 1)] += sign * h / 8 * Jq[p] + 0.5 * Jv[p]
                jacobian[block(p, knot, 2)] += sign * h / 8 * Jv[p]
                jacobian[block(p, knot, 3)] += -0.5 * eye
            start = 4 * n * self.num_knots + n * j
            jacobian[n * p : n * p + n, start : start + n] = Ja[p]
        return values, jacobian


class EnergyTimeCost(Residual):
    """J = int (u'u + w_T) dt of a time-scaled leg (transcription.py), z = [s, U_0, ..., U_N-1].

    With T = s T0, u = U / s^2 and first-order hold, on each interval
    int u'u dt = h0 / (3 s^3) (U_k'U_k + U_k'U_k+1 + U_k+1'U_k+1), exactly; h0 = T0 / (N - 1).
    """

    num_values = 1

    def __init__(
        self, knots: int, nominal_duration: float, time_weight: float, num_inputs: int = 3
    ):
        self.knots, self.T0, self.time_weight, self.nu = (
            knots,
            nominal_duration,
            time_weight,
            num_inputs,
        )
        self.num_variables = 1 + knots * num_inputs
        # G with U'GU = h0 / 3 sum over intervals of (U_k'U_k + U_k'U_k+1 + U_k+1'U_k+1).
        weights = np.zeros((knots, knots))
        for k in range(knots - 1):
            weights[k, k] += 1
            weights[k + 1, k + 1] += 1
            weights[k, k + 1] += 0.5
            weights[k + 1, k] += 0.5
        self.G = np.kron(weights, np.eye(num_inputs)) * nominal_duration / (3 * (knots - 1))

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


def hermite_positions(
    q: np.ndarray, v: np.ndarray, step: float, taus: np.ndarray, *, dims: int = 2
) -> np.ndarray:
    """Positions (N - 1, J, dims) at fractions taus of every interval of knots q, v (N, >= dims).

    The transcription's path between knots: the cubic Hermite of (p_k, h v_k, p_k+1, h v_k+1).
    """
    H00, H10, H01, H11 = (b[None, :, None] for b in hermite_basis(np.asarray(taus, float)))
    p, w = q[:, None, :dims], step * v[:, None, :dims]
    return H00 * p[:-1] + H10 * w[:-1] + H01 * p[1:] + H11 * w[1:]


def clearance_ratios(positions: np.ndarray, circles) -> np.ndarray:
    """||p - c|| / R (..., number of circles or spheres) for positions (..., d): >= 1 is clear."""
    centers = np.array([c for c, _ in circles], float).reshape(-1, positions.shape[-1])
    radii = np.array([r for _, r in circles], float)
    return np.linalg.norm(positions[..., None, :] - centers, axis=-1) / radii
