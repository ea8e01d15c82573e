"""Dynamics of one rigid body in roll-pitch-yaw coordinates: the spatial vehicle with its arm stowed.

Coordinates q = [x, y, z, roll, pitch, yaw] of the base frame B in the world W, v = q' (the rates),
R_WB = Rz(yaw) Ry(pitch) Rx(roll) (docs/method.md, section 10). The composite body (base and
stowed arm) has mass m, centre of mass p_BBcm = c and rotational inertia I about Bcm, expressed in B;
`RigidBodyModel.from_plant` reads them off the MultibodyPlant, never from hand-copied numbers.

With phi = [roll, pitch, yaw], the body-frame angular velocity is w_B = E(phi) phi' and
    a_B = E phi'' + E'(phi, phi') phi'                       (angular acceleration, in B)
    a_Bcm = p'' + R (a_B x c + w_B x (w_B x c))               (centre-of-mass acceleration, in W)
The generalized forces that produce a motion (Kane: u = J' [force; torque], J the Jacobian of the
centre-of-mass velocity and of w_B with respect to q') are the inverse dynamics
    f_B   = m R' a_Bcm,   n_B = I a_B + w_B x I w_B
    u_p   = R f_B,        u_phi = E' (c x f_B + n_B),
which is D(q) q'' + C(q, q') q' = u of the plant (tests/vehicles/test_rigid_body.py checks this
against Drake's CalcMassMatrix and CalcBiasTerm to 1e-9). Everything here is written with
elementary operations that accept complex arrays, so Jacobians come from the complex step
    df/dx_j = Im f(x + i h e_j) / h,   h = 1e-30,
which is exact to rounding (no subtractive cancellation) and vectorised over all points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

COMPLEX_STEP = 1e-30


def rotation(phi: np.ndarray) -> np.ndarray:
    """R_WB (..., 3, 3) for phi = [roll, pitch, yaw] (..., 3): Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = phi[..., 0], phi[..., 1], phi[..., 2]
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.stack(
        [
            np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], -1),
            np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], -1),
            np.stack([-sp, cp * sr, cp * cr], -1),
        ],
        -2,
    )


def rate_matrix(phi: np.ndarray) -> np.ndarray:
    """E (..., 3, 3) with w_B = E phi'; singular at pitch = +-90 deg."""
    r, p = phi[..., 0], phi[..., 1]
    cr, sr, cp, sp = np.cos(r), np.sin(r), np.cos(p), np.sin(p)
    zero, one = np.zeros_like(r), np.ones_like(r)
    return np.stack(
        [
            np.stack([one, zero, -sp], -1),
            np.stack([zero, cr, sr * cp], -1),
            np.stack([zero, -sr, cr * cp], -1),
        ],
        -2,
    )


@dataclass(frozen=True)
class RigidBodyModel:
    """Mass properties of the composite body, about its centre of mass, in the base frame B."""

    mass: float  # m [kg]
    com: np.ndarray  # p_BBcm, c [m], (3,)
    inertia: np.ndarray  # I_Bcm_B [kg m^2], (3, 3)

    @classmethod
    def from_plant(cls, plant, context, frame_B, bodies) -> RigidBodyModel:
        """The composite of `bodies` (their configuration as in `context`) seen from frame B."""
        M_BBo_B = plant.CalcSpatialInertia(context, frame_B, list(bodies))
        mass = M_BBo_B.get_mass()
        com = np.array(M_BBo_B.get_com())
        M_BBcm_B = M_BBo_B.Shift(com)
        inertia = M_BBcm_B.CalcRotationalInertia().CopyToFullMatrix3()
        return cls(mass=float(mass), com=com, inertia=np.array(inertia))

    # --- dynamics ----------------------------------------------------------------------------
    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """u = D(q) a + C(q, v) v for q, v, a of shape (..., 6) (complex-safe).

        Written out in components (about 150 elementwise operations): the solver evaluates it
        at every knot and midpoint several times per IPOPT iteration, and small matrix products
        cost numpy more in call overhead than in arithmetic.
        """
        r, p, y = q[..., 3], q[..., 4], q[..., 5]
        dr, dp, dy = v[..., 3], v[..., 4], v[..., 5]
        cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
        # w_B = E phi', a_B = E phi'' + E' phi'
        wx, wy, wz = dr - sp * dy, cr * dp + sr * cp * dy, -sr * dp + cr * cp * dy
        ar = a[..., 3] - sp * a[..., 5] - cp * dp * dy
        ap = cr * a[..., 4] + sr * cp * a[..., 5] + dr * wz - sr * sp * dp * dy
        ay = -sr * a[..., 4] + cr * cp * a[..., 5] - dr * wy - cr * sp * dp * dy
        # R' p'' with R' = Rx' Ry' Rz'
        ax, ay_, az = a[..., 0], a[..., 1], a[..., 2]
        t1x, t1y = cy * ax + sy * ay_, -sy * ax + cy * ay_
        t2x, t2z = cp * t1x - sp * az, sp * t1x + cp * az
        bx, by, bz = t2x, cr * t1y + sr * t2z, -sr * t1y + cr * t2z
        # centre-of-mass acceleration in B: R' p'' + a_B x c + w x (w x c)
        cx, cy_, cz = self.com
        vx, vy, vz = wy * cz - wz * cy_, wz * cx - wx * cz, wx * cy_ - wy * cx  # w x c
        fx = self.mass * (bx + ap * cz - ay * cy_ + wy * vz - wz * vy)
        fy = self.mass * (by + ay * cx - ar * cz + wz * vx - wx * vz)
        fz = self.mass * (bz + ar * cy_ - ap * cx + wx * vy - wy * vx)
        # torque about Bcm in B: I a_B + w x I w
        J = self.inertia  # I_Bcm_B
        Iw = [J[i, 0] * wx + J[i, 1] * wy + J[i, 2] * wz for i in range(3)]
        Ia = [J[i, 0] * ar + J[i, 1] * ap + J[i, 2] * ay for i in range(3)]
        nx = Ia[0] + wy * Iw[2] - wz * Iw[1] + cy_ * fz - cz * fy  # + c x f_B
        ny = Ia[1] + wz * Iw[0] - wx * Iw[2] + cz * fx - cx * fz
        nz = Ia[2] + wx * Iw[1] - wy * Iw[0] + cx * fy - cy_ * fx
        # u_p = R f_B with R = Rz Ry Rx; u_phi = E' (c x f_B + n_B)
        s1y, s1z = cr * fy - sr * fz, sr * fy + cr * fz
        s2x, s2z = cp * fx + sp * s1z, -sp * fx + cp * s1z
        u = [
            cy * s2x - sy * s1y,
            sy * s2x + cy * s1y,
            s2z,
            nx,
            cr * ny - sr * nz,
            -sp * nx + sr * cp * ny + cr * cp * nz,
        ]
        return np.stack(u, -1)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """D(q) (6, 6) at one configuration q (6,)."""
        zero = np.zeros(6)
        bias = self.inverse_dynamics(q, zero, zero)
        return np.stack([self.inverse_dynamics(q, zero, e) - bias for e in np.eye(6)], -1)

    def bias(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(q, v) v (6,)."""
        return self.inverse_dynamics(q, v, np.zeros(6))

    def inverse_dynamics_jacobians(self, q, v, a):
        """u (P, 6) and its Jacobians d u / d(q, v, a), each (P, 6, 6), at P points (P, 6).

        u does not depend on the position p or its rate (translation invariance), so the complex
        step runs along 12 directions (attitude, attitude rates, the 6 accelerations), all in one
        batched evaluation with the unperturbed point; exact to rounding.
        """
        q, v, a = (np.asarray(x, float) for x in (q, v, a))
        points = q.shape[0]
        h = COMPLEX_STEP
        Q, V, A = (np.array(np.broadcast_to(x, (13, points, 6)), complex) for x in (q, v, a))
        for i in range(3):
            Q[1 + i, :, 3 + i] += 1j * h
            V[4 + i, :, 3 + i] += 1j * h
        for i in range(6):
            A[7 + i, :, i] += 1j * h
        out = self.inverse_dynamics(Q, V, A)
        derivatives = np.transpose(out[1:].imag / h, (1, 2, 0))  # (P, 6, 12)
        Jq, Jv = np.zeros((points, 6, 6)), np.zeros((points, 6, 6))
        Jq[:, :, 3:6] = derivatives[:, :, 0:3]
        Jv[:, :, 3:6] = derivatives[:, :, 3:6]
        return out[0].real, Jq, Jv, derivatives[:, :, 6:12]

    # --- energy and momentum (checks) --------------------------------------------------------
    def kinetic_energy(self, q: np.ndarray, v: np.ndarray) -> float:
        R, E = rotation(q[3:6]), rate_matrix(q[3:6])
        w = E @ v[3:6]
        v_cm = v[0:3] + R @ np.cross(w, self.com)
        return 0.5 * self.mass * float(v_cm @ v_cm) + 0.5 * float(w @ self.inertia @ w)

    def momentum(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Linear momentum and angular momentum about the world origin, both in W."""
        R, E = rotation(q[3:6]), rate_matrix(q[3:6])
        w = E @ v[3:6]
        p_cm = q[0:3] + R @ self.com
        v_cm = v[0:3] + R @ np.cross(w, self.com)
        linear = self.mass * v_cm
        angular = R @ (self.inertia @ w) + np.cross(p_cm, linear)
        return linear, angular
