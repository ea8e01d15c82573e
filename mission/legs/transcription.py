"""Hermite-Simpson transcription of a free-duration leg, time-scaled, with two dynamics strategies.

With the duration T = s T0 free (T0 the initial guess's duration, so s starts at 1), Hermite-Simpson
with the step h = T / (N - 1) is bilinear in h. Scaling velocities, accelerations and inputs by s,
    V = s v,   A = s^2 a,   U = s^2 u,
turns it, exactly, into Hermite-Simpson with the FIXED step h0 = T0 / (N - 1) (every term of the
midpoint and Simpson defects carries one more factor s per time derivative, and the factors
cancel), so after unscaling the knot values are those of the plain transcription. What is left
nonlinear is small and well scaled, which is what a quasi-Newton IPOPT needs:
- |v| <= v_max becomes |V| <= v_max s (linear); |u| <= u_max becomes |U| <= u_max S with the one
  quadratic equality S = s^2;
- cost int (u'u + w_T) dt = (h0 / 3) sum_k (U_k'U_k + U_k'U_k+1 + U_k+1'U_k+1) / s^3 + w_T T0 s,
  exact for first-order-hold inputs (residuals.EnergyTimeCost);
- positions between knots follow the cubic Hermite of (q_k, h0 V_k, q_k+1, h0 V_k+1), linear in the
  variables, so obstacle clearance there is a convex quadratic form >= 1 (mission.legs.program).

The dynamics D(q) q'' + C(q, q') q' = u enter through a strategy object:
- `LinearDynamics` (the planar vehicle: a double integrator with a constant mass matrix,
  `mission.vehicles.double_integrator`): the defects are linear equalities in (x, U);
- `InverseDynamics` (the spatial vehicle, a rigid body in roll-pitch-yaw coordinates): the
  accelerations at the knots and midpoints are variables, the Hermite-Simpson defects of
  q' = V, V' = A are linear, and D(q) A + C(q, V) V = U holds at every knot and midpoint (the
  inverse dynamics is homogeneous of degree 2 in the time derivatives, so the scaling leaves it
  unchanged), as a few vectorised residual bindings with complex-step Jacobians.
`dynamics_strategy(model)` picks the strategy for the vehicle's transfer model.
"""

from __future__ import annotations

import functools

import numpy as np
from pydrake.solvers import MathematicalProgram, QuadraticConstraint

from mission.legs.residuals import InverseDynamicsResidual, hermite_basis
from mission.vehicles.double_integrator import DoubleIntegrator
from mission.vehicles.rigid_body import RigidBodyModel

PSD = QuadraticConstraint.HessianType.kPositiveSemidefinite


class LinearDynamics:
    """x' = A x + B u: the Hermite-Simpson defects are linear equalities in (x, U)."""

    def __init__(self, A, B):
        self.A, self.B = np.asarray(A, float), np.asarray(B, float)
        self.num_states, self.num_inputs = self.B.shape

    def add_defects(self, leg: HermiteSimpson) -> None:
        defect = self._defect_matrix(leg.h0)
        for k in range(leg.knots - 1):
            z = np.concatenate([leg.x[:, k], leg.u[:, k], leg.x[:, k + 1], leg.u[:, k + 1]])
            leg.prog.AddLinearEqualityConstraint(defect, np.zeros(leg.nx), z)

    def set_initial_guess(self, leg, t, x, u, accelerations) -> None:
        del leg, t, x, u, accelerations  # the states and inputs are all of it

    def accelerations(self, leg, result):
        return None

    def _defect_matrix(self, h: float) -> np.ndarray:
        """D with D [x_k, U_k, x_k+1, U_k+1] = Simpson defect, the midpoint state substituted:
        x_c = (x_k + x_k+1) / 2 + h0 / 8 (f_k - f_k+1), U_c = (U_k + U_k+1) / 2,
        x_k+1 - x_k - h0 / 6 (f_k + 4 f_c + f_k+1) = 0, with f = A x + B U."""
        A, B, nx, nu = self.A, self.B, self.num_states, self.num_inputs
        eye, zx, zu = np.eye(nx), np.zeros((nx, nx)), np.zeros((nx, nu))
        f_k = np.hstack([A, B, zx, zu])
        f_1 = np.hstack([zx, zu, A, B])
        x_c = np.hstack([0.5 * eye, zu, 0.5 * eye, zu]) + h / 8 * (f_k - f_1)
        u_c = np.hstack(
            [np.zeros((nu, nx)), 0.5 * np.eye(nu), np.zeros((nu, nx)), 0.5 * np.eye(nu)]
        )
        f_c = A @ x_c + B @ u_c
        return np.hstack([-eye, zu, eye, zu]) - h / 6 * (f_k + 4 * f_c + f_1)


class InverseDynamics:
    """D(q) a + C(q, v) v = u of a rigid body (mission.vehicles.rigid_body), with accelerations as variables.

    Variables added to the leg: A (n, N) at the knots and Am (n, N - 1) at the midpoints (scaled,
    A = s^2 a). Per interval, linear: q_k+1 - q_k = h0 / 6 (V_k + 4 Vm + V_k+1) and
    V_k+1 - V_k = h0 / 6 (A_k + 4 Am + A_k+1), with Vm = (V_k + V_k+1) / 2 + h0 / 8 (A_k - A_k+1).
    Nonlinear: the inverse dynamics at each knot and midpoint, INTERVALS_PER_BINDING intervals per
    binding (Drake hands a binding's variables to Python as dense AutoDiff, whose cost grows with
    the square of their number, and IPOPT evaluates bindings one by one: a few mid-sized ones are
    fastest).
    """

    INTERVALS_PER_BINDING = 4

    def __init__(self, model):
        self.model = model
        self.num_states, self.num_inputs = 12, 6

    def add_defects(self, leg: HermiteSimpson) -> None:
        n, h, prog = leg.nq, leg.h0, leg.prog
        leg.a = prog.NewContinuousVariables(n, leg.knots, "A")
        leg.a_mid = prog.NewContinuousVariables(n, leg.knots - 1, "Am")
        kinematics = self._kinematic_defects(n, h)
        for k in range(leg.knots - 1):
            z = np.concatenate(
                [
                    leg.x[:n, k],
                    leg.x[n:, k],
                    leg.x[:n, k + 1],
                    leg.x[n:, k + 1],
                    leg.a[:, k],
                    leg.a[:, k + 1],
                    leg.a_mid[:, k],
                ]
            )
            leg.prog.AddLinearEqualityConstraint(kinematics, np.zeros(2 * n), z)
        intervals = leg.knots - 1
        for first in range(0, intervals, self.INTERVALS_PER_BINDING):
            last = min(first + self.INTERVALS_PER_BINDING, intervals)
            residual = InverseDynamicsResidual(self.model, h, last - first, final=last == intervals)
            knots = range(first, last + 1)
            z = np.concatenate(
                [
                    np.concatenate([leg.x[:n, j], leg.x[n:, j], leg.a[:, j], leg.u[:, j]])
                    for j in knots
                ]
                + [leg.a_mid[:, j] for j in range(first, last)]
            )
            zeros = np.zeros(residual.num_values)
            binding = prog.AddConstraint(residual.autodiff, zeros, zeros, z)
            binding.evaluator().set_description(f"inverse dynamics, intervals {first}-{last - 1}")
            binding.evaluator().SetGradientSparsityPattern(residual.sparsity())

    @staticmethod
    def _kinematic_defects(n: int, h: float) -> np.ndarray:
        """Rows for [q_k, V_k, q_k+1, V_k+1, A_k, A_k+1, Am_k] (each n) of the two Simpson defects."""
        eye, zero = np.eye(n), np.zeros((n, n))
        # Vm = (V_k + V_k+1) / 2 + h / 8 (A_k - A_k+1), in the same column blocks
        v_mid = np.hstack([zero, 0.5 * eye, zero, 0.5 * eye, h / 8 * eye, -h / 8 * eye, zero])
        q_rows = np.hstack([-eye, zero, eye, zero, zero, zero, zero])
        q_rows -= h / 6 * (np.hstack([zero, eye, zero, eye, zero, zero, zero]) + 4 * v_mid)
        v_rows = np.hstack([zero, -eye, zero, eye, zero, zero, zero])
        v_rows -= h / 6 * np.hstack([zero, zero, zero, zero, eye, eye, 4 * eye])
        return np.vstack([q_rows, v_rows])

    def set_initial_guess(self, leg, t, x, u, accelerations) -> None:
        """Physical accelerations (knots, midpoints), or those of the guess's Hermite cubics."""
        if accelerations is None:
            accelerations = hermite_accelerations(t, x[: leg.nq], x[leg.nq :])
        knots, mids = accelerations
        s = (t[-1] - t[0]) / leg.T0
        leg.prog.SetInitialGuess(leg.a, s * s * np.asarray(knots, float))
        leg.prog.SetInitialGuess(leg.a_mid, s * s * np.asarray(mids, float))

    def accelerations(self, leg, result):
        """Physical accelerations (knots (n, N), midpoints (n, N - 1)) of a solution."""
        s2 = leg.scale(result) ** 2
        return result.GetSolution(leg.a) / s2, result.GetSolution(leg.a_mid) / s2


@functools.singledispatch
def dynamics_strategy(model):
    """The transcription's dynamics strategy for a vehicle's transfer model
    (`Vehicle.transfer_model`): linear defects for a double integrator, inverse dynamics with the
    accelerations as variables for a rigid body. A new kind of model registers its strategy here
    (`@dynamics_strategy.register`)."""
    raise TypeError(
        f"no transcription strategy for a transfer model of type {type(model).__name__}"
    )


@dynamics_strategy.register
def _(model: DoubleIntegrator):
    return LinearDynamics(model.A, model.B)


@dynamics_strategy.register
def _(model: RigidBodyModel):
    return InverseDynamics(model)


def hermite_accelerations(t, q, v):
    """q'' at the knots (the mean of the two adjacent Hermite cubics) and at the midpoints."""
    h = float(t[1] - t[0])
    slope = (q[:, 1:] - q[:, :-1]) / h
    left = (6 * slope - 4 * v[:, :-1] - 2 * v[:, 1:]) / h  # start of each interval's cubic
    right = (-6 * slope + 2 * v[:, :-1] + 4 * v[:, 1:]) / h  # its end
    knots = np.empty_like(q)
    knots[:, 0], knots[:, -1] = left[:, 0], right[:, -1]
    knots[:, 1:-1] = 0.5 * (right[:, :-1] + left[:, 1:])
    return knots, 0.5 * (left + right)


class HermiteSimpson:
    """Variables and dynamics of one leg: N knots, equal steps, duration T = s T0.

    Variables: s (duration scale), S (= s^2), x = [q; V] (nx, N), U (nu, N), and whatever the
    dynamics strategy adds. Accessors return the scaled variables; `states` / `inputs` return
    physical values of a solution.
    """

    def __init__(
        self,
        dynamics,
        knots: int,
        nominal_duration: float,
        duration_bounds,
        *,
        position_dims: int = 2,
    ):
        self.dynamics, self.knots = dynamics, knots
        self.nx, self.nu = dynamics.num_states, dynamics.num_inputs
        self.nq = self.nx // 2
        self.position_dims = position_dims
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
        dynamics.add_defects(self)

    # --- accessors ---------------------------------------------------------------------------
    def positions(self, k: int) -> np.ndarray:
        """q at knot k (not scaled)."""
        return self.x[: self.nq, k]

    def position_terms(self, k: int, tau: float):
        """(coefficients, variables) with p(tau) = coefficients @ variables on interval k, (d, 4d)."""
        H00, H10, H01, H11 = hermite_basis(np.array([tau]))[:, 0]
        nq, d = self.nq, self.position_dims
        variables = np.concatenate(
            [self.x[:d, k], self.x[nq : nq + d, k], self.x[:d, k + 1], self.x[nq : nq + d, k + 1]]
        )
        eye, h = np.eye(d), self.h0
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
    def set_initial_guess(self, t, x, u, accelerations=None) -> None:
        """Guess from physical knot samples t (N,), x (nx, N), u (nu, N) at equal steps, and the
        accelerations (knots, midpoints) where the dynamics strategy has them as variables."""
        self.dynamics.set_initial_guess(self, t, x, u, accelerations)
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

    def accelerations(self, result):
        """Physical accelerations (knots, midpoints) where the dynamics has them, else None."""
        return self.dynamics.accelerations(self, result)
