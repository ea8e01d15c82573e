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

    def sparsity(self) -> list[tuple[int, int]]:
        """(row, column) pairs of the Jacobian's structural nonzeros."""
        rows, cols = np.nonzero(self._pattern())
        return list(zip(rows.tolist(), cols.tolist()))

    def _pattern(self) -> np.ndarray:
        probe = np.random.default_rng(0).uniform(0.3, 0.7, self.num_variables)
        return self.values_and_jacobian(probe)[1] != 0


class CaptureResidual(_Residual):
    """||r_ct||^2 / d_cap^2 - 1 = 0 at the arrival pose q = [x, y, theta]."""

    num_variables = 3
    num_values = 1

    def __init__(self, vehicle, p_WT):
        self.p_WT = np.asarray(p_WT, float)
        self.r_c = vehicle.mount_offset
        self.d_sq = vehicle.capture_distance**2

    def values_and_jacobian(self, z):
        x, y, theta = z
        c, s = math.cos(theta), math.sin(theta)
        dx = self.p_WT[0] - x - self.r_c * c
        dy = self.p_WT[1] - y - self.r_c * s
        value = np.array([(dx * dx + dy * dy) / self.d_sq - 1.0])
        dtheta = 2 * self.r_c * (dx * s - dy * c)
        jacobian = np.array([[-2 * dx, -2 * dy, dtheta]]) / self.d_sq
        return value, jacobian


class ConeResidual(_Residual):
    """a tan(phi) -/+ b >= 0 at each of `count` poses q_k (z = [q_0, q_1, ...], 3 per pose).

    a, b: line of sight r_ct in body axes (along v_c, lateral); the pair says |b| <= a tan(phi),
    i.e. angle(v_c, r_ct) <= phi_max with a >= 0. Scaled by 1 / d_cap.
    """

    def __init__(self, vehicle, p_WT, count: int):
        self.p_WT = np.asarray(p_WT, float)
        self.r_c = vehicle.mount_offset
        self.tan_phi = math.tan(vehicle.cone_half_angle)
        self.scale = 1.0 / vehicle.capture_distance
        self.count = count
        self.num_variables = 3 * count
        self.num_values = 2 * count

    def values_and_jacobian(self, z):
        q = z.reshape(self.count, 3)
        c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
        dx, dy = self.p_WT[0] - q[:, 0], self.p_WT[1] - q[:, 1]
        a = c * dx + s * dy - self.r_c
        b = -s * dx + c * dy
        da = np.stack([-c, -s, b], axis=1)  # d a / d(x, y, theta)
        db = np.stack([s, -c, -(a + self.r_c)], axis=1)
        t = self.tan_phi
        values = np.stack([a * t - b, a * t + b], axis=1).ravel() * self.scale
        jacobian = np.zeros((self.num_values, self.num_variables))
        for k in range(self.count):
            jacobian[2 * k, 3 * k : 3 * k + 3] = t * da[k] - db[k]
            jacobian[2 * k + 1, 3 * k : 3 * k + 3] = t * da[k] + db[k]
        return values, jacobian * self.scale


def clearance_fractions(subsamples: int) -> np.ndarray:
    """Interval fractions tau checked for clearance: the knot (0), the midpoint, and subsamples."""
    taus = {0.0, 0.5} | {i / (subsamples + 1) for i in range(1, subsamples + 1)}
    return np.array(sorted(taus))


def hermite_basis(tau: np.ndarray) -> np.ndarray:
    """(4, J) cubic Hermite basis [H00, H10, H01, H11] at fractions tau."""
    t2, t3 = tau**2, tau**3
    return np.stack([2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + tau, -2 * t3 + 3 * t2, t3 - t2])


class ClearanceResidual(_Residual):
    """||p(tau) - c||^2 / R^2 - 1 >= 0 for every obstacle, along one interval between two knots.

    p(tau) is the cubic Hermite interpolant of the two knots' positions and velocities, the curve
    DirectCollocation's state trajectory follows (at tau = 1/2 it is the Hermite-Simpson collocation
    point). z = [h, x_k, x_k+1] with x = [q, v]. One object per interval keeps the AutoDiffXd
    conversions small (13 derivatives), which is what makes the Python callback cheap.
    """

    num_variables = 13

    def __init__(self, circles, taus: np.ndarray):
        self.centers = np.array([c for c, _ in circles], float).reshape(-1, 2)
        self.radii_sq = np.array([r for _, r in circles], float) ** 2
        self.taus = np.asarray(taus, float)
        self.basis = hermite_basis(self.taus)  # (4, J)
        self.num_values = len(self.centers) * len(self.taus)

    def points(self, z) -> np.ndarray:
        """(J, 2) positions at the interval fractions tau."""
        h, p0, v0, p1, v1 = self._split(np.asarray(z, float))
        H00, H10, H01, H11 = self.basis[:, :, None]
        return H00 * p0 + H10 * h * v0 + H01 * p1 + H11 * h * v1

    @staticmethod
    def _split(z):
        return z[0], z[1:3], z[4:6], z[7:9], z[10:12]

    def values_and_jacobian(self, z):
        h, _, v0, _, v1 = self._split(z)
        H00, H10, H01, H11 = self.basis[:, :, None]
        offset = self.points(z)[None, :, :] - self.centers[:, None, :]  # (O, J, 2)
        r_sq = self.radii_sq[:, None]
        values = ((offset**2).sum(2) / r_sq - 1.0).ravel()
        grad = 2 * offset / r_sq[:, :, None]  # d value / d p, (O, J, 2)
        jacobian = np.zeros((len(self.centers), len(self.taus), 13))
        jacobian[:, :, 0] = (grad * (H10 * v0 + H11 * v1)).sum(2)
        jacobian[:, :, 1:3] = grad * H00
        jacobian[:, :, 4:6] = grad * (H10 * h)
        jacobian[:, :, 7:9] = grad * H01
        jacobian[:, :, 10:12] = grad * (H11 * h)
        return values, jacobian.reshape(self.num_values, 13)
