"""Hermite-Simpson transcription on a MathematicalProgram, for plants whose dynamics are linear.

The planar air-bearing vehicle's MultibodyPlant has a constant mass matrix and no bias term
(D = diag(m, m, Izz), C = 0), so x' = A x + B u exactly, with A and B read off the plant. Written
in separated form, with midpoint states as variables and w_k = h v_k as auxiliaries, every
constraint is linear or quadratic in the decision variables and IPOPT evaluates them in C++:
    x_c = (x_k + x_k+1) / 2 + h / 8 (f_k - f_k+1),   f = A x + B u, u_c = (u_k + u_k+1) / 2
    x_k+1 = x_k + h / 6 (f_k + 4 f_c + f_k+1)
This is the same discretisation as Drake's DirectCollocation (compressed Hermite-Simpson, first-order
hold on u), solved about ten times faster; `tests/test_transfer.py` checks that both agree.
Positions between knots follow the cubic Hermite of (p_k, v_k, p_k+1, v_k+1), linear in (p, w).
"""

from __future__ import annotations

import numpy as np
from pydrake.solvers import MathematicalProgram

from mission.residuals import hermite_basis


def plant_linear_dynamics(plant, context, *, samples: int = 5, seed: int = 0):
    """(A, B) with x' = A x + B u for the plant's applied generalized forces u.

    Raises:
        ValueError: if the mass matrix varies with q or the bias term is not zero, i.e. the plant is
            not linear and needs the general DirectCollocation transcription.
    """
    rng = np.random.default_rng(seed)
    context = context.Clone()
    nq, nv = plant.num_positions(), plant.num_velocities()
    if nq != nv:
        raise ValueError("linear transcription needs q' = v (num_positions == num_velocities)")
    masses = []
    for _ in range(samples):
        plant.SetPositions(context, rng.uniform(-1, 1, nq))
        plant.SetVelocities(context, rng.uniform(-1, 1, nv))
        masses.append(plant.CalcMassMatrix(context))
        if np.abs(plant.CalcBiasTerm(context)).max() > 1e-9:
            raise ValueError("plant has Coriolis/centripetal terms; its dynamics are not linear")
    M = masses[0]
    if any(np.abs(m - M).max() > 1e-9 * np.abs(M).max() for m in masses):
        raise ValueError("plant mass matrix varies with the configuration; not linear")
    A = np.zeros((nq + nv, nq + nv))
    A[:nq, nq:] = np.eye(nv)
    B = np.vstack([np.zeros((nq, nv)), np.linalg.inv(M)])
    return A, B


class HermiteSimpson:
    """Variables and dynamics constraints of one leg with N knots and equal steps h."""

    def __init__(self, A, B, knots: int, step_bounds: tuple[float, float]):
        self.A, self.B, self.knots = np.asarray(A), np.asarray(B), knots
        nx, nu = self.B.shape
        self.nx, self.nu = nx, nu
        self.prog = prog = MathematicalProgram()
        self.h = prog.NewContinuousVariables(1, "h")
        self.x = prog.NewContinuousVariables(nx, knots, "x")
        self.u = prog.NewContinuousVariables(nu, knots, "u")
        self.xc = prog.NewContinuousVariables(nx, knots - 1, "xc")
        self.w = prog.NewContinuousVariables(2, knots, "w")  # h * planar velocity
        prog.AddBoundingBoxConstraint(step_bounds[0], step_bounds[1], self.h)
        for k in range(knots - 1):
            self._add_interval(k)
        for k in range(knots):
            self._add_product(self.w[:, k], self.x[nx // 2 : nx // 2 + 2, k])

    # --- accessors (the same names as DirectCollocation's) -----------------------------------
    def state(self, k: int) -> np.ndarray:
        return self.x[:, k]

    def input(self, k: int) -> np.ndarray:
        return self.u[:, k]

    def time_step(self, k: int) -> np.ndarray:
        return self.h

    def initial_state(self):
        return self.x[:, 0]

    def final_state(self):
        return self.x[:, -1]

    def position_terms(self, k: int, tau: float):
        """(coefficients, variables) with p(tau) = coefficients @ variables on interval k, (2, 8)."""
        H00, H10, H01, H11 = hermite_basis(np.array([tau]))[:, 0]
        variables = np.concatenate([self.x[:2, k], self.w[:, k], self.x[:2, k + 1], self.w[:, k + 1]])
        eye = np.eye(2)
        return np.hstack([H00 * eye, H10 * eye, H01 * eye, H11 * eye]), variables

    # --- dynamics ----------------------------------------------------------------------------
    def _add_product(self, w, v) -> None:
        """w_i = h v_i, as quadratic equalities."""
        for i in range(len(w)):
            # z = [h, v_i, w_i]; 0.5 z'Qz + b'z = h v_i - w_i
            Q = np.array([[0, 1, 0], [1, 0, 0], [0, 0, 0]], float)
            self.prog.AddQuadraticConstraint(Q, [0, 0, -1], 0, 0, [self.h[0], v[i], w[i]])

    def _add_interval(self, k: int) -> None:
        """Midpoint and Simpson defects of interval k: bilinear in h, linear in the rest."""
        A, B, nx, nu = self.A, self.B, self.nx, self.nu
        # z = [h, x_k, u_k, x_k+1, u_k+1, x_c]
        z = np.concatenate([self.h, self.x[:, k], self.u[:, k], self.x[:, k + 1], self.u[:, k + 1],
                            self.xc[:, k]])
        n = len(z)
        i_xk, i_uk = 1, 1 + nx
        i_x1, i_u1 = 1 + nx + nu, 1 + 2 * nx + nu
        i_xc = 1 + 2 * nx + 2 * nu

        def f_rows(i_x, i_u, weight):
            """Rows (nx, n) of weight * f(x, u) in z."""
            rows = np.zeros((nx, n))
            rows[:, i_x : i_x + nx] = weight * A
            rows[:, i_u : i_u + nu] = weight * B
            return rows

        # Midpoint: x_c - (x_k + x_k+1)/2 - h/8 (f_k - f_k+1) = 0
        lin_mid = np.zeros((nx, n))
        lin_mid[:, i_xc : i_xc + nx] = np.eye(nx)
        lin_mid[:, i_xk : i_xk + nx] -= 0.5 * np.eye(nx)
        lin_mid[:, i_x1 : i_x1 + nx] -= 0.5 * np.eye(nx)
        h_mid = -(f_rows(i_xk, i_uk, 1 / 8) + f_rows(i_x1, i_u1, -1 / 8))
        # Simpson: x_k+1 - x_k - h/6 (f_k + 4 f_c + f_k+1) = 0, u_c = (u_k + u_k+1)/2
        lin_sim = np.zeros((nx, n))
        lin_sim[:, i_x1 : i_x1 + nx] = np.eye(nx)
        lin_sim[:, i_xk : i_xk + nx] -= np.eye(nx)
        f_c = np.zeros((nx, n))
        f_c[:, i_xc : i_xc + nx] = A
        f_c[:, i_uk : i_uk + nu] = 0.5 * B
        f_c[:, i_u1 : i_u1 + nu] = 0.5 * B
        h_sim = -(f_rows(i_xk, i_uk, 1 / 6) + 4 / 6 * f_c + f_rows(i_x1, i_u1, 1 / 6))
        for lin, h_row in ((lin_mid, h_mid), (lin_sim, h_sim)):
            for r in range(nx):
                self._add_bilinear_row(lin[r], h_row[r], z)

    def _add_bilinear_row(self, linear, h_times, z) -> None:
        """linear @ z + h * (h_times @ z) = 0 as a quadratic constraint; z[0] is h."""
        keep = np.flatnonzero((linear != 0) | (h_times != 0) | (np.arange(len(z)) == 0))
        lin, hq = linear[keep], h_times[keep]
        Q = np.zeros((len(keep), len(keep)))
        Q[0, :] += hq
        Q[:, 0] += hq
        if np.all(hq == 0):
            self.prog.AddLinearEqualityConstraint(lin.reshape(1, -1), [0.0], z[keep])
            return
        self.prog.AddQuadraticConstraint(Q, lin, 0.0, 0.0, z[keep])

    # --- guesses and extraction --------------------------------------------------------------
    def set_initial_guess(self, t, x, u) -> None:
        """Guess from knot samples t (N,), x (nx, N), u (nu, N)."""
        prog = self.prog
        h = (t[-1] - t[0]) / (self.knots - 1)
        prog.SetInitialGuess(self.h, [h])
        prog.SetInitialGuess(self.x, x)
        prog.SetInitialGuess(self.u, u)
        f = self.A @ x + self.B @ u
        prog.SetInitialGuess(self.xc, 0.5 * (x[:, :-1] + x[:, 1:]) + h / 8 * (f[:, :-1] - f[:, 1:]))
        prog.SetInitialGuess(self.w, h * x[self.nx // 2 : self.nx // 2 + 2])

    def sample_times(self, result) -> np.ndarray:
        return result.GetSolution(self.h)[0] * np.arange(self.knots)

    def states(self, result) -> np.ndarray:
        return result.GetSolution(self.x)

    def inputs(self, result) -> np.ndarray:
        return result.GetSolution(self.u)
