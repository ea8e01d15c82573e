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
        return InitializeAutoDiff(value, jacobian @ ExtractGradient(z)).ravel()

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


def hermite_positions(q: np.ndarray, v: np.ndarray, step: float, taus: np.ndarray) -> np.ndarray:
    """Planar positions (N - 1, J, 2) at fractions taus of every interval of knots q, v (N, >= 2).

    The transcription's path between knots: the cubic Hermite of (p_k, h v_k, p_k+1, h v_k+1).
    """
    H00, H10, H01, H11 = (b[None, :, None] for b in hermite_basis(np.asarray(taus, float)))
    p, w = q[:, None, :2], step * v[:, None, :2]
    return H00 * p[:-1] + H10 * w[:-1] + H01 * p[1:] + H11 * w[1:]


def clearance_ratios(positions: np.ndarray, circles) -> np.ndarray:
    """||p - c|| / R (..., number of circles) for positions (..., 2): >= 1 is clear."""
    centers = np.array([c for c, _ in circles], float).reshape(-1, 2)
    radii = np.array([r for _, r in circles], float)
    return np.linalg.norm(positions[..., None, :] - centers, axis=-1) / radii
