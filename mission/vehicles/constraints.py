"""The vehicles' capture constraints over the final approach, as residuals the leg solver binds
(`Vehicle.arrival_residual`): the capture distance at arrival and the line-of-sight cone at every
pose of the final approach (docs/method.md, sections 2 and 10.3).
"""

from __future__ import annotations

import math

import numpy as np

from mission.autodiff import Residual
from mission.vehicles.rigid_body import COMPLEX_STEP


class ArrivalResidual(Residual):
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
        # Each pose's two cone rows hold its own three variables: the Jacobian's block diagonal.
        poses = np.arange(count)[:, None]
        self._cone_rows = 1 + 2 * poses  # then + 1 for the second row
        self._cone_columns = 3 * poses + np.arange(3)

    def _terms(self, z):
        """(a, b, cos, sin) of every pose: r_ct in body axes, along v_c and lateral."""
        q = z.reshape(self.count, 3)
        c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
        dx, dy = self.p_WT[0] - q[:, 0], self.p_WT[1] - q[:, 1]
        return c * dx + s * dy - self.r_c, -s * dx + c * dy, c, s

    def _fill_values(self, values, a, b) -> None:
        values[0] = (a[-1] ** 2 + b[-1] ** 2) / self.d_cap**2 - 1.0  # ||r_ct||^2 at arrival
        scale = 1.0 / self.d_cap
        values[1::2] = (a * self.tan_phi - b) * scale
        values[2::2] = (a * self.tan_phi + b) * scale

    def values(self, z) -> np.ndarray:
        """The values alone (solvers ask for them in line searches): no Jacobian."""
        values = np.empty(self.num_values)
        self._fill_values(values, *self._terms(np.asarray(z, float))[:2])
        return values

    def values_and_jacobian(self, z):
        a, b, c, s = self._terms(z)
        da = np.stack([-c, -s, b], axis=1)  # d a / d(x, y, theta)
        db = np.stack([s, -c, -(a + self.r_c)], axis=1)
        t, scale = self.tan_phi, 1.0 / self.d_cap
        values = np.empty(self.num_values)
        self._fill_values(values, a, b)
        jacobian = np.zeros((self.num_values, self.num_variables))
        jacobian[0, -3:] = 2 * (a[-1] * da[-1] + b[-1] * db[-1]) / self.d_cap**2
        jacobian[self._cone_rows, self._cone_columns] = (t * da - db) * scale
        jacobian[self._cone_rows + 1, self._cone_columns] = (t * da + db) * scale
        return values, jacobian


class SpatialArrivalResidual(Residual):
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

    def values(self, z) -> np.ndarray:
        """The values alone (solvers ask for them in line searches): no complex step."""
        return self._values(np.asarray(z, float).reshape(self.count, 6))

    def values_and_jacobian(self, z):
        q = z.reshape(self.count, 6)
        values = self._values(q)
        # One complex-step direction per variable, all evaluated at once.
        n = self.num_variables
        probes = np.broadcast_to(z, (n, n)).astype(complex) + 1j * COMPLEX_STEP * np.eye(n)
        jacobian = (self._values(probes.reshape(n, self.count, 6)).imag / COMPLEX_STEP).T
        return values, jacobian
