"""Constraint residuals of the transfer problem, vectorised, with analytic Jacobians.

Each residual class maps a flat vector z of decision variables to values that must be >= 0 (or = 0
for capture) and gives the Jacobian d(values)/dz with its sparsity pattern. `autodiff` is the
callback handed to MathematicalProgram: IPOPT calls it with AutoDiffXd inputs, and one numpy
evaluation per family replaces hundreds of per-knot Python calls.

Values are scaled to be dimensionless and O(1) near activity (distances over their limit), so one
constraint tolerance means the same for every family.
"""

from __future__ import annotations

import abc
import math

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

from mission.vehicles.rigid_body import COMPLEX_STEP


class _Residual(abc.ABC):
    num_values: int
    num_variables: int

    @abc.abstractmethod
    def values_and_jacobian(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Values (num_values,) and Jacobian (num_values, num_variables) at z."""

    def values(self, z) -> np.ndarray:
        return self.values_and_jacobian(np.asarray(z, float))[0]

    def autodiff(self, z):
        if z.dtype != object:
            return self.values(z)
        value, jacobian = self.values_and_jacobian(ExtractValue(z).ravel())
        gradient = ExtractGradient(z)
        # Solvers seed a binding's variables with the identity: then the chain rule is a no-op
        # (and a BLAS product of this size, threaded, costs more than the residual itself).
        if not _is_identity(gradient):
            jacobian = jacobian @ gradient
        return InitializeAutoDiff(value, jacobian).ravel()

    def scalar_autodiff(self, z):
        """`autodiff` for a one-value family used as a cost (MathematicalProgram wants a scalar)."""
        return self.autodiff(z)[0]

    def sparsity(self) -> list[tuple[int, int]]:
        """(row, column) pairs of the Jacobian's structural nonzeros."""
        rows, cols = np.nonzero(self._pattern())
        return list(zip(rows.tolist(), cols.tolist()))

    def _pattern(self) -> np.ndarray:
        probe = np.random.default_rng(0).uniform(0.3, 0.7, self.num_variables)
        return self.values_and_jacobian(probe)[1] != 0


def _is_identity(matrix: np.ndarray) -> bool:
    n = matrix.shape[0]
    return matrix.shape == (n, n) and np.array_equal(matrix, np.eye(n))


class ArrivalResidual(_Residual):
    """Capture and line-of-sight cone over the final approach, on poses z = [q_0, q_1, ...].

    values[0] = ||r_ct||^2 / d_cap^2 - 1 at the last pose (= 0, capture distance);
    then for every pose a tan(phi) - b >= 0 and a tan(phi) + b >= 0, scaled by 1 / d_cap, where
    a, b are r_ct in body axes (along v_c, lateral): |b| <= a tan(phi) is angle(v_c, r_ct) <= phi
    with a >= 0.
    """

    def __init__(self, vehicle, p_WT, count: int):
        self.p_WT = np.asarray(p_WT, float)
        self.r_c = vehicle.mount_offset
        self.d_cap = vehicle.capture_distance
        self.tan_phi = math.tan(vehicle.cone_half_angle)
        self.count = count
        self.num_variables = 3 * count
        self.num_values = 1 + 2 * count

    def values_and_jacobian(self, z):
        q = z.reshape(self.count, 3)
        c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
        dx, dy = self.p_WT[0] - q[:, 0], self.p_WT[1] - q[:, 1]
        a = c * dx + s * dy - self.r_c
        b = -s * dx + c * dy
        da = np.stack([-c, -s, b], axis=1)  # d a / d(x, y, theta)
        db = np.stack([s, -c, -(a + self.r_c)], axis=1)
        t, scale = self.tan_phi, 1.0 / self.d_cap
        values = np.empty(self.num_values)
        jacobian = np.zeros((self.num_values, self.num_variables))
        # Capture: ||r_ct||^2 = a^2 + b^2 at the last pose.
        values[0] = (a[-1] ** 2 + b[-1] ** 2) / self.d_cap**2 - 1.0
        jacobian[0, -3:] = 2 * (a[-1] * da[-1] + b[-1] * db[-1]) / self.d_cap**2
        values[1::2] = (a * t - b) * scale
        values[2::2] = (a * t + b) * scale
        for k in range(self.count):
            jacobian[1 + 2 * k, 3 * k : 3 * k + 3] = (t * da[k] - db[k]) * scale
            jacobian[2 + 2 * k, 3 * k : 3 * k + 3] = (t * da[k] + db[k]) * scale
        return values, jacobian


class SpatialArrivalResidual(_Residual):
    """Capture and line-of-sight cone of the spatial vehicle, on poses z = [q_0, q_1, ...] (6 each).

    With r = r_ct in body axes (a along v_c, b = the two lateral components):
    values[0] = ||r||^2 / d_cap^2 - 1 at the last pose (= 0, capture distance);
    then for every pose a / d_cap >= 0 and (a^2 tan^2(phi) - |b|^2) / d_cap^2 >= 0, which together
    are angle(v_c, r_ct) <= phi. Jacobians by the complex step (mission.vehicles.rigid_body), exact to rounding.
    """

    def __init__(self, vehicle, p_WT, count: int):
        self.vehicle = vehicle
        self.p_WT = np.asarray(p_WT, float)
        self.d_cap = vehicle.capture_distance
        self.tan_phi = math.tan(vehicle.cone_half_angle)
        self.count = count
        self.num_variables = 6 * count
        self.num_values = 1 + 2 * count

    def _values(self, q):
        """Values (..., num_values) for poses q (..., count, 6) (complex-safe)."""
        r = self.vehicle.line_of_sight_in_body(q, self.p_WT)
        a, b1, b2 = r[..., 0], r[..., 1], r[..., 2]
        d2 = self.d_cap**2
        capture = (a[..., -1] ** 2 + b1[..., -1] ** 2 + b2[..., -1] ** 2) / d2 - 1.0
        cone = (a**2 * self.tan_phi**2 - b1**2 - b2**2) / d2
        pairs = np.stack([a / self.d_cap, cone], -1).reshape(*a.shape[:-1], 2 * self.count)
        return np.concatenate([capture[..., None], pairs], -1)

    def values_and_jacobian(self, z):
        q = z.reshape(self.count, 6)
        values = self._values(q)
        # One complex-step direction per variable, all evaluated at once.
        n = self.num_variables
        probes = np.broadcast_to(z, (n, n)).astype(complex) + 1j * COMPLEX_STEP * np.eye(n)
        jacobian = (self._values(probes.reshape(n, self.count, 6)).imag / COMPLEX_STEP).T
        return values, jacobian


class InverseDynamicsResidual(_Residual):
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
        n, K, h = self.n, self.K, self.h
        knots = z[: 4 * n * self.num_knots].reshape(self.num_knots, 4, n)
        q, V, A, U = knots[:, 0], knots[:, 1], knots[:, 2], knots[:, 3]
        Am = z[4 * n * self.num_knots :].reshape(K, n)
        qm = 0.5 * (q[:-1] + q[1:]) + h / 8 * (V[:-1] - V[1:])
        Vm = 0.5 * (V[:-1] + V[1:]) + h / 8 * (A[:-1] - A[1:])
        Um = 0.5 * (U[:-1] + U[1:])
        P = self.knot_points
        u, Jq, Jv, Ja = self.jacobians(
            np.concatenate([q[:P], qm]), np.concatenate([V[:P], Vm]), np.concatenate([A[:P], Am])
        )
        values = (u - np.concatenate([U[:P], Um])).ravel()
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


class EnergyTimeCost(_Residual):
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
