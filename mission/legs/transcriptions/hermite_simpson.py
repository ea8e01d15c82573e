"""Hermite-Simpson collocation of a time-scaled leg (mission.legs.transcriptions.base), on knots
at the mesh's breaks (equal steps, or finer where a refinement split intervals).

On each interval k of nominal length h_k (h_k = T0 x the interval's fraction of T) the state is
the cubic Hermite of its two knots, the inputs are first-order hold, and the dynamics hold at both
knots and at the midpoint (Simpson's rule): fourth order at the knots. Positions between knots
follow the cubic Hermite of (q_k, h_k V_k, q_k+1, h_k V_k+1), linear in the variables.

The dynamics D(q) q'' + C(q, q') q' = u enter through a strategy object:
- `LinearDynamics` (the planar vehicle: a double integrator with a constant mass matrix,
  `mission.vehicles.double_integrator`): the defects are linear equalities in (x, U), and exact
  for first-order-hold inputs;
- `InverseDynamics` (the spatial vehicle, a rigid body in roll-pitch-yaw coordinates): the
  accelerations at the knots and midpoints are variables, the Hermite-Simpson defects of
  q' = V, V' = A are linear, and D(q) A + C(q, V) V = U holds at every knot and midpoint, as a few
  vectorised residual bindings with complex-step Jacobians.
`dynamics_strategy(model)` picks the strategy for the vehicle's transfer model.
"""

from __future__ import annotations

import functools

import numpy as np

from mission.legs.residuals import (
    InverseDynamicsResidual,
    hermite_basis,
    hermite_positions,
    hermite_rate_basis,
)
from mission.legs.transcriptions.base import (
    Transcription,
    foh_energy_weights,
    strategy_dispatch,
)
from mission.legs.transcriptions.mesh import Mesh


class HermiteSimpson(Transcription):
    """Knots at the mesh's breaks; see the module docstring."""

    name = "hermite_simpson"

    @classmethod
    def initial_mesh(cls, solver) -> Mesh:
        return Mesh.uniform(solver.knots - 1)

    @classmethod
    def refined_mesh(cls, mesh: Mesh, defects) -> Mesh:
        """Halves the intervals with the largest defects: a knot at each one's middle."""
        return mesh.refined(defects)

    @classmethod
    def node_fractions(cls, mesh: Mesh) -> np.ndarray:
        return np.asarray(mesh.breaks, float)

    @functools.cached_property
    def steps(self) -> np.ndarray:
        """Nominal interval lengths h_k [s] (N - 1,); the mesh and T0 are fixed per leg."""
        return self.T0 * self.mesh.lengths

    def position_terms(self, k: int, tau: float):
        """(coefficients (d, 4d), variables) of the cubic Hermite on interval k at fraction tau."""
        nq, d = self.nq, self.position_dims
        variables = np.concatenate(
            [self.x[:d, k], self.x[nq : nq + d, k], self.x[:d, k + 1], self.x[nq : nq + d, k + 1]]
        )
        return np.kron(self._knot_coefficients(k, tau)[None, :], np.eye(d)), variables

    def state_terms(self, k: int, tau: float, row: int):
        """(coefficients (4,), variables) of state row `row` at fraction tau of interval k: a
        coordinate on the cubic Hermite, a scaled velocity (s v) its time derivative."""
        nq = self.nq
        i = row % nq
        variables = np.array(
            [self.x[i, k], self.x[nq + i, k], self.x[i, k + 1], self.x[nq + i, k + 1]]
        )
        return self._knot_coefficients(k, tau, rate=row >= nq), variables

    def _knot_coefficients(self, k: int, tau: float, *, rate: bool = False) -> np.ndarray:
        """The weights of [q_k, V_k, q_k+1, V_k+1] of one coordinate in its value on the cubic
        Hermite at fraction tau of interval k, or (rate) in its scaled velocity s v there: the
        time derivative s dq/dt = (dq/dtau) / h, the knots' V = s v entering as they are."""
        h = self.steps[k]
        if not rate:
            H00, H10, H01, H11 = hermite_basis(np.array([tau]))[:, 0]
            return np.array([H00, H10 * h, H01, H11 * h])
        R00, R10, R01, R11 = hermite_rate_basis(np.array([tau]))[:, 0]
        return np.array([R00 / h, R10, R01 / h, R11])

    @classmethod
    def path_states(cls, mesh, t, x, taus) -> np.ndarray:
        nq = x.shape[0] // 2
        q, v, steps = x[:nq].T, x[nq:].T, np.diff(t)
        positions = hermite_positions(q, v, steps, taus, dims=nq)
        h = steps[:, None, None]
        R00, R10, R01, R11 = (b[None, :, None] for b in hermite_rate_basis(np.asarray(taus)))
        rates = (
            (R00 * q[:-1, None] + R01 * q[1:, None]) / h + R10 * v[:-1, None] + R11 * v[1:, None]
        )
        return np.concatenate([positions, rates], axis=-1)

    def energy_weights(self) -> np.ndarray:
        return foh_energy_weights(self.steps)


class LinearDynamics:
    """x' = A x + B u: the Hermite-Simpson defects are linear equalities in (x, U)."""

    def __init__(self, A, B):
        self.A, self.B = np.asarray(A, float), np.asarray(B, float)
        self.num_states, self.num_inputs = self.B.shape

    def add_defects(self, leg: HermiteSimpson) -> None:
        matrices: dict[float, np.ndarray] = {}  # one defect matrix per distinct step
        for k, h in enumerate(leg.steps):
            defect = matrices.get(h)
            if defect is None:
                defect = matrices[h] = self._defect_matrix(h)
            z = np.concatenate([leg.x[:, k], leg.u[:, k], leg.x[:, k + 1], leg.u[:, k + 1]])
            leg.add_linear_equalities(defect, z)

    def set_initial_guess(self, leg, samples, s) -> None:
        del leg, samples, s  # the states and inputs are all of it

    def _defect_matrix(self, h: float) -> np.ndarray:
        """D with D [x_k, U_k, x_k+1, U_k+1] = Simpson defect, the midpoint state substituted:
        x_c = (x_k + x_k+1) / 2 + h / 8 (f_k - f_k+1), U_c = (U_k + U_k+1) / 2,
        x_k+1 - x_k - h / 6 (f_k + 4 f_c + f_k+1) = 0, with f = A x + B U."""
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
    """D(q) a + C(q, v) v = u of a rigid body (mission.vehicles.rigid_body), with accelerations as
    variables.

    Variables added to the leg: A (n, N) at the knots and Am (n, N - 1) at the midpoints (scaled,
    A = s^2 a). Per interval of step h, linear: q_k+1 - q_k = h / 6 (V_k + 4 Vm + V_k+1) and
    V_k+1 - V_k = h / 6 (A_k + 4 Am + A_k+1), with Vm = (V_k + V_k+1) / 2 + h / 8 (A_k - A_k+1).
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
        n, prog = leg.nq, leg.prog
        leg.a = prog.NewContinuousVariables(n, leg.num_nodes, "A")
        leg.a_mid = prog.NewContinuousVariables(n, leg.num_nodes - 1, "Am")
        for k, h in enumerate(leg.steps):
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
            leg.add_linear_equalities(self._kinematic_defects(n, h), z)
        intervals = leg.num_nodes - 1
        for first in range(0, intervals, self.INTERVALS_PER_BINDING):
            last = min(first + self.INTERVALS_PER_BINDING, intervals)
            weights = midpoint_weights(leg.steps[first:last], final=last == intervals)
            residual = InverseDynamicsResidual(self.model, weights)
            z = np.concatenate(
                [
                    np.concatenate([leg.x[:n, j], leg.x[n:, j], leg.a[:, j], leg.u[:, j]])
                    for j in range(first, last + 1)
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

    def set_initial_guess(self, leg, samples, s) -> None:
        """Accelerations at the knots and midpoints from the samples, scaled (A = s^2 a)."""
        times = leg.fractions * samples.t[-1]
        leg.prog.SetInitialGuess(leg.a, s * s * samples.accelerations(times))
        middle = 0.5 * (times[:-1] + times[1:])
        leg.prog.SetInitialGuess(leg.a_mid, s * s * samples.accelerations(middle))


def midpoint_weights(steps, *, final: bool) -> np.ndarray:
    """The points of an inverse-dynamics binding of K consecutive intervals as maps of its slots.

    Slots (n-vectors): [q_j, V_j, A_j, U_j] for its K + 1 knots, then Am_j per interval. Points:
    its knots (the last one only when `final`: otherwise the next binding owns it), then the
    midpoints, whose state is the Hermite midpoint qm = (q_j + q_j+1) / 2 + h / 8 (V_j - V_j+1),
    Vm = (V_j + V_j+1) / 2 + h / 8 (A_j - A_j+1), Um = (U_j + U_j+1) / 2 (first-order hold).
    Returns W (4 x points, slots): row 4 p + {0: q, 1: V, 2: A, 3: U} of point p.
    """
    K = len(steps)
    knots = K + 1 if final else K
    slots = 4 * (K + 1) + K
    W = np.zeros((4 * (knots + K), slots))
    for j in range(knots):
        W[4 * j : 4 * j + 4, 4 * j : 4 * j + 4] = np.eye(4)
    for j, h in enumerate(steps):
        rows, left, right = 4 * (knots + j), 4 * j, 4 * (j + 1)
        W[rows, [left, right]] = 0.5  # q
        W[rows, [left + 1, right + 1]] = h / 8, -h / 8
        W[rows + 1, [left + 1, right + 1]] = 0.5  # V
        W[rows + 1, [left + 2, right + 2]] = h / 8, -h / 8
        W[rows + 2, 4 * (K + 1) + j] = 1.0  # A: the midpoint's own variable
        W[rows + 3, [left + 3, right + 3]] = 0.5  # U
    return W


# Linear defects for a double integrator; inverse dynamics with the accelerations as variables
# for a rigid body (mission.legs.transcriptions.base.strategy_dispatch).
dynamics_strategy = strategy_dispatch("Hermite-Simpson", LinearDynamics, InverseDynamics)
HermiteSimpson.dynamics_strategy = staticmethod(dynamics_strategy)
