"""Hermite-Simpson transcription of a free-duration leg, written so that its dynamics are linear.

The planar air-bearing vehicle's MultibodyPlant is a double integrator with a constant mass matrix,
q' = v, M v' = u (`plant_linear_dynamics` reads A and B off the plant and checks this). With the
duration T = s T0 free (T0 the initial guess's duration, so s starts at 1), Hermite-Simpson with the
step h = T / (N - 1) is bilinear in h. Scaling velocities and inputs by s,
    V = s v,   U = s^2 u,
turns it, exactly, into Hermite-Simpson with the FIXED step h0 = T0 / (N - 1) of the same system
    q' = V,   M V' = U,
(every term of the midpoint and Simpson defects carries one more factor s per derivative, and the
factors cancel), so after unscaling the knot values are those of the plain transcription. What
is left nonlinear is small and well scaled, which is what a quasi-Newton IPOPT needs (DRAKE-NOTES):
- dynamics defects: linear equalities;
- |v| <= v_max becomes |V| <= v_max s (linear); |u| <= u_max becomes |U| <= u_max S with the one
  quadratic equality S = s^2;
- cost int (u'u + w_T) dt = (h0 / 3) sum_k (U_k'U_k + U_k'U_k+1 + U_k+1'U_k+1) / s^3 + w_T T0 s,
  exact for first-order-hold inputs (residuals.EnergyTimeCost);
- positions between knots follow the cubic Hermite of (q_k, h0 V_k, q_k+1, h0 V_k+1), linear in the
  variables, so obstacle clearance there is a convex quadratic form >= 1 (transfer._add_clearance).
"""

from __future__ import annotations

import numpy as np
from pydrake.solvers import MathematicalProgram, QuadraticConstraint

from mission.residuals import hermite_basis

PSD = QuadraticConstraint.HessianType.kPositiveSemidefinite


def plant_linear_dynamics(plant, context, *, samples: int = 5, seed: int = 0):
    """(A, B) of x' = A x + B u for the plant's applied generalized forces u, read off the plant.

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
    port = plant.get_applied_generalized_force_input_port()
    B_ref = None
    for _ in range(samples):
        q, v = rng.uniform(-1, 1, nq), rng.uniform(-1, 1, nv)
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        port.FixValue(context, np.zeros(nv))
        drift = plant.EvalTimeDerivatives(context).CopyToVector()
        columns = []
        for j in range(nv):
            port.FixValue(context, np.eye(nv)[j])
            columns.append(plant.EvalTimeDerivatives(context).CopyToVector() - drift)
        B = np.array(columns).T
        B[np.abs(B) < 1e-12 * np.abs(B).max()] = 0.0  # round-off of the O(n) articulated-body solve
        if not np.allclose(drift, np.concatenate([v, np.zeros(nv)]), rtol=0, atol=1e-12):
            raise ValueError("plant has bias or damping terms: x' = [v, 0] fails at u = 0")
        if B_ref is not None and not np.allclose(B, B_ref, rtol=1e-9, atol=0):
            raise ValueError("plant mass matrix varies with the configuration; not linear")
        B_ref = B
    if np.abs(B_ref[:nq]).max() > 0:
        raise ValueError("inputs act on q' directly; not a double integrator")
    A = np.zeros((nq + nv, nq + nv))
    A[:nq, nq:] = np.eye(nv)
    return A, B_ref


class HermiteSimpson:
    """Variables and dynamics of one leg: N knots, equal steps, duration T = s T0.

    Variables: s (duration scale), S (= s^2), x = [q; V] (nx, N), U (nu, N). Accessors return the
    scaled variables; `states` / `inputs` return physical values of a solution.
    """

    def __init__(self, A, B, knots: int, nominal_duration: float, duration_bounds):
        self.A, self.B, self.knots = np.asarray(A, float), np.asarray(B, float), knots
        self.nx, self.nu = self.B.shape
        self.nq = self.nx // 2
        self.T0 = float(nominal_duration)
        self.h0 = self.T0 / (knots - 1)  # step in nominal time [s]
        self.prog = prog = MathematicalProgram()
        self.s = prog.NewContinuousVariables(1, "s")
        self.S = prog.NewContinuousVariables(1, "S")
        self.x = prog.NewContinuousVariables(self.nx, knots, "x")
        self.u = prog.NewContinuousVariables(self.nu, knots, "U")
        s_lo, s_hi = duration_bounds[0] / self.T0, duration_bounds[1] / self.T0
        prog.AddBoundingBoxConstraint(s_lo, s_hi, self.s)
        prog.AddBoundingBoxConstraint(s_lo**2, s_hi**2, self.S)
        # S = s^2: 0.5 z'Qz + b'z = s^2 - S = 0 on z = [s, S]
        prog.AddQuadraticConstraint(
            np.diag([2.0, 0.0]), [0.0, -1.0], 0.0, 0.0, [self.s[0], self.S[0]], PSD
        )
        defect = self._defect_matrix()
        for k in range(knots - 1):
            z = np.concatenate([self.x[:, k], self.u[:, k], self.x[:, k + 1], self.u[:, k + 1]])
            prog.AddLinearEqualityConstraint(defect, np.zeros(self.nx), z)

    def _defect_matrix(self) -> np.ndarray:
        """D with D [x_k, U_k, x_k+1, U_k+1] = Simpson defect, the midpoint state substituted:
        x_c = (x_k + x_k+1) / 2 + h0 / 8 (f_k - f_k+1), U_c = (U_k + U_k+1) / 2,
        x_k+1 - x_k - h0 / 6 (f_k + 4 f_c + f_k+1) = 0, with f = A x + B U."""
        A, B, h, nx, nu = self.A, self.B, self.h0, self.nx, self.nu
        eye, zx, zu = np.eye(nx), np.zeros((nx, nx)), np.zeros((nx, nu))
        f_k = np.hstack([A, B, zx, zu])
        f_1 = np.hstack([zx, zu, A, B])
        x_c = np.hstack([0.5 * eye, zu, 0.5 * eye, zu]) + h / 8 * (f_k - f_1)
        u_c = np.hstack(
            [np.zeros((nu, nx)), 0.5 * np.eye(nu), np.zeros((nu, nx)), 0.5 * np.eye(nu)]
        )
        f_c = A @ x_c + B @ u_c
        return np.hstack([-eye, zu, eye, zu]) - h / 6 * (f_k + 4 * f_c + f_1)

    # --- accessors ---------------------------------------------------------------------------
    def positions(self, k: int) -> np.ndarray:
        """q at knot k (not scaled)."""
        return self.x[: self.nq, k]

    def position_terms(self, k: int, tau: float):
        """(coefficients, variables) with p(tau) = coefficients @ variables on interval k, (2, 8)."""
        H00, H10, H01, H11 = hermite_basis(np.array([tau]))[:, 0]
        nq = self.nq
        variables = np.concatenate(
            [self.x[:2, k], self.x[nq : nq + 2, k], self.x[:2, k + 1], self.x[nq : nq + 2, k + 1]]
        )
        eye, h = np.eye(2), self.h0
        return np.hstack([H00 * eye, H10 * h * eye, H01 * eye, H11 * h * eye]), variables

    # --- boundary conditions and bounds -------------------------------------------------------
    def add_initial_state(self, x0) -> None:
        """q(0) = q0 and v(0) = v0, i.e. V_0 = s v0 (fixed at exactly 0 where v0 is 0, so a leg
        that starts at rest starts exactly at x0)."""
        nq, prog = self.nq, self.prog
        x0 = np.asarray(x0, float)
        prog.AddBoundingBoxConstraint(x0[:nq], x0[:nq], self.x[:nq, 0])
        for i in range(nq):
            V = self.x[nq + i, 0]
            if x0[nq + i] == 0.0:
                prog.AddBoundingBoxConstraint(0.0, 0.0, V)
            else:
                prog.AddLinearEqualityConstraint([[1.0, -x0[nq + i]]], [0.0], [V, self.s[0]])

    def add_final_rest(self) -> None:
        self.prog.AddBoundingBoxConstraint(0, 0, self.x[self.nq :, -1])

    def add_position_bounds(self, lower, upper) -> None:
        lo, hi = (np.tile(np.reshape(b, (-1, 1)), (1, self.knots)) for b in (lower, upper))
        self.prog.AddBoundingBoxConstraint(lo, hi, self.x[: self.nq])

    def add_velocity_bound(self, k: int, i: int, limit: float) -> None:
        """|v_i(t_k)| <= limit, i.e. -limit s <= V_ik <= limit s."""
        self._add_scaled_bound(self.x[self.nq + i, k], self.s[0], limit)

    def add_input_bound(self, k: int, i: int, limit: float) -> None:
        """|u_i(t_k)| <= limit, i.e. -limit S <= U_ik <= limit S."""
        self._add_scaled_bound(self.u[i, k], self.S[0], limit)

    def _add_scaled_bound(self, value, scale, limit: float) -> None:
        rows = np.array([[1.0, -limit], [1.0, limit]])
        self.prog.AddLinearConstraint(rows, [-np.inf, 0.0], [0.0, np.inf], [value, scale])

    # --- guesses and extraction --------------------------------------------------------------
    def set_initial_guess(self, t, x, u) -> None:
        """Guess from physical knot samples t (N,), x (nx, N), u (nu, N) at equal steps."""
        s = (t[-1] - t[0]) / self.T0
        x = np.array(x, float)
        x[self.nq :] *= s
        self.prog.SetInitialGuess(self.s, [s])
        self.prog.SetInitialGuess(self.S, [s * s])
        self.prog.SetInitialGuess(self.x, x)
        self.prog.SetInitialGuess(self.u, s * s * np.asarray(u, float))

    def scale(self, result) -> float:
        return float(result.GetSolution(self.s)[0])

    def sample_times(self, result) -> np.ndarray:
        return self.scale(result) * self.h0 * np.arange(self.knots)

    def states(self, result) -> np.ndarray:
        """Physical states (nx, N): velocities unscaled."""
        x = result.GetSolution(self.x).copy()
        x[self.nq :] /= self.scale(result)
        return x

    def inputs(self, result) -> np.ndarray:
        """Physical inputs (nu, N)."""
        return result.GetSolution(self.u) / self.scale(result) ** 2
