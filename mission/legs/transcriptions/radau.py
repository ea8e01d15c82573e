"""Legendre-Gauss-Radau collocation of a time-scaled leg (mission.legs.transcriptions.base), in
segments of one degree (the hp form of the Radau pseudospectral method).

Each segment [b_k, b_k+1] of nominal length h_k (T0 x its fraction of T) carries d LGR points
tau_0 = -1 < tau_1 < ... < tau_d-1 < 1 (the roots of P_d-1 + P_d; `lgr_points`), where the
dynamics are collocated, and shares its end tau = 1 with the next segment's first point (the last
segment's end is the arrival, not collocated). The state on a segment is the polynomial of degree
d through its d + 1 points; with D the differentiation matrix of that polynomial at the
collocation points (`differentiation_matrix`), the defects are
    sum_j D_ij X_j = h_k / 2 f(X_i, U_i),   i = 0 .. d - 1,
of order 2 d - 1 at the segment ends. Positions between nodes are that polynomial (linear in the
segment's node positions), so obstacle clearance is sampled on the collocation polynomial.

The input is continuous and linear on each segment (`_add_linear_inputs`): its values at the
collocation points lie on the line from the segment's first node to the next segment's. That is a
choice, and the reason is the leg's contract: a leg is recorded and flown as its samples with
inputs first-order hold between them, and the hold between the nodes of a segment is exactly its
line. With the degree-(d - 1) input polynomial the collocation admits instead, the hold flies
another input than the one planned: measured on table1, the plant then missed the planned samples
by 2e-3 to 1e-2 m (1.6e-2 rad), even with two samples per node interval. With the linear input
and d >= 3 the planar double integrator's path (cubic on each segment) is represented exactly,
as by Hermite-Simpson, and the spatial legs miss the plant by at most about 2e-4 m and 1e-3 rad
(docs/method.md, 14.5).
The samples are the nodes; the cost is the exact integral of the hold.

Dynamics strategies, as for Hermite-Simpson:
- `LinearDynamics` (planar double integrator): the defects are linear equalities, one binding per
  segment;
- `InverseDynamics` (spatial rigid body): the accelerations at the collocation points are
  variables, the defects of q' = V and V' = A are linear, and D(q) A + C(q, V) V = U holds at every
  collocation point, NODES_PER_BINDING points per residual binding.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.polynomial import legendre

from mission.legs.residuals import InverseDynamicsResidual
from mission.legs.transcriptions.base import (
    Transcription,
    foh_energy_weights,
    strategy_dispatch,
)
from mission.legs.transcriptions.mesh import Mesh


@functools.cache
def lgr_points(degree: int) -> np.ndarray:
    """The d Legendre-Gauss-Radau points on [-1, 1), -1 included: the roots of P_d-1 + P_d."""
    if degree == 1:
        return np.array([-1.0])
    points = np.sort(legendre.legroots([0.0] * (degree - 1) + [1.0, 1.0]).real)
    points[0] = -1.0
    return points


@functools.cache
def support_points(degree: int) -> np.ndarray:
    """The segment's d + 1 interpolation points: the LGR points and the segment end, 1."""
    return np.append(lgr_points(degree), 1.0)


def lagrange_basis(points, tau) -> np.ndarray:
    """L (J, m): the Lagrange polynomials of `points` (m,) at tau (J,)."""
    points, tau = np.asarray(points, float), np.atleast_1d(np.asarray(tau, float))
    basis = np.ones((len(tau), len(points)))
    for j, p in enumerate(points):
        for m, other in enumerate(points):
            if m != j:
                basis[:, j] *= (tau - other) / (p - other)
    return basis


@functools.cache
def differentiation_matrix(degree: int) -> np.ndarray:
    """D (d, d + 1): D_ij = L_j'(tau_i), the derivative of the segment polynomial at the d
    collocation points from its values at the d + 1 support points (barycentric form)."""
    x = support_points(degree)
    differences = x[:, None] - x[None, :]
    np.fill_diagonal(differences, 1.0)
    weights = 1.0 / differences.prod(axis=1)
    D = (weights[None, :] / weights[:, None]) / differences
    np.fill_diagonal(D, 0.0)
    np.fill_diagonal(D, -D.sum(axis=1))
    return D[:degree]


class Radau(Transcription):
    """LGR collocation on the mesh's segments, `mesh.degree` points each; see the module docstring."""

    name = "radau"

    def __init__(self, dynamics, mesh: Mesh, nominal_duration, duration_bounds, *, position_dims=2):
        if not mesh.degree or mesh.degree < 1:
            raise ValueError(f"a Radau mesh needs a degree >= 1, got {mesh.degree}")
        super().__init__(
            dynamics, mesh, nominal_duration, duration_bounds, position_dims=position_dims
        )
        self._add_linear_inputs()

    @classmethod
    def initial_mesh(cls, solver) -> Mesh:
        return Mesh.uniform(solver.segments, solver.degree)

    @classmethod
    def refined_mesh(cls, mesh: Mesh, defects) -> Mesh:
        """Halves the segments with the largest defects (a segment's: its node intervals' largest),
        keeping the degree."""
        per_segment = np.asarray(defects, float).reshape(mesh.intervals, -1).max(axis=1)
        return mesh.refined(per_segment)

    @property
    def degree(self) -> int:
        return self.mesh.degree

    @property
    def segment_steps(self) -> np.ndarray:
        """Nominal segment lengths h_k [s] (K,)."""
        return self.T0 * self.mesh.lengths

    def segment_nodes(self, k: int) -> np.ndarray:
        """The node indices of segment k's d + 1 support points (the last one the next segment's)."""
        return k * self.degree + np.arange(self.degree + 1)

    @classmethod
    def node_fractions(cls, mesh: Mesh) -> np.ndarray:
        breaks = np.asarray(mesh.breaks, float)
        inner = (
            breaks[:-1, None]
            + 0.5 * (lgr_points(mesh.degree)[None, :] + 1.0) * np.diff(breaks)[:, None]
        )
        return np.append(inner.ravel(), 1.0)

    def position_terms(self, k: int, tau: float):
        """(coefficients (dims, dims (d + 1)), variables): the segment polynomial between nodes k
        and k + 1 at fraction tau."""
        basis, nodes = self._segment_basis(k, tau)
        dims = self.position_dims
        variables = np.concatenate([self.x[:dims, j] for j in nodes])
        return np.kron(basis[None, :], np.eye(dims)), variables

    def state_terms(self, k: int, tau: float, row: int):
        """(coefficients (d + 1,), variables): state row `row`'s segment polynomial (scaled
        velocities: s v) between nodes k and k + 1 at fraction tau."""
        basis, nodes = self._segment_basis(k, tau)
        return basis, self.x[row, nodes]

    def _segment_basis(self, k: int, tau: float):
        """The Lagrange basis (d + 1,) at fraction tau between nodes k and k + 1, and its
        segment's node indices."""
        d = self.degree
        segment = min(k // d, self.mesh.intervals - 1)
        local = k - segment * d
        x = support_points(d)
        basis = lagrange_basis(x, x[local] + tau * (x[local + 1] - x[local]))[0]
        return basis, self.segment_nodes(segment)

    @classmethod
    def path_states(cls, mesh, t, x, taus) -> np.ndarray:
        """Every state on its segment polynomial."""
        d, K = mesh.degree, mesh.intervals
        support = support_points(d)
        taus = np.asarray(taus, float)
        bases = np.stack(
            [
                lagrange_basis(support, support[j] + taus * (support[j + 1] - support[j]))
                for j in range(d)
            ]
        )  # (d, J, d + 1)
        index = np.arange(K)[:, None] * d + np.arange(d + 1)[None, :]
        nodes = np.asarray(x, float)[:, index]  # (nx, K, d + 1)
        path = np.einsum("jtm,ckm->kjtc", bases, nodes)
        return path.reshape(K * d, len(taus), len(x))

    def energy_weights(self) -> np.ndarray:
        """The exact integral of u'u: the input is linear between the nodes."""
        return foh_energy_weights(self.T0 * np.diff(self.fractions))

    def _add_linear_inputs(self) -> None:
        """On each segment the input is linear between its first node and the next segment's
        (the arrival's for the last segment): U_i = (1 - l_i) U_0 + l_i U_end at the interior
        collocation points, l_i = (tau_i + 1) / 2. So the first-order hold between the nodes IS
        the input the collocation flies, and the leg's samples can be its nodes."""
        d, nu = self.degree, self.nu
        for k in range(self.mesh.intervals):
            nodes = self.segment_nodes(k)
            for i in range(1, d):
                share = 0.5 * (lgr_points(d)[i] + 1.0)
                rows = np.hstack([np.eye(nu), -(1.0 - share) * np.eye(nu), -share * np.eye(nu)])
                variables = np.concatenate(
                    [self.u[:, nodes[i]], self.u[:, nodes[0]], self.u[:, nodes[-1]]]
                )
                self.add_linear_equalities(rows, variables)


class LinearDynamics:
    """x' = A x + B u: the LGR defects are linear equalities, one binding per segment."""

    def __init__(self, A, B):
        self.A, self.B = np.asarray(A, float), np.asarray(B, float)
        self.num_states, self.num_inputs = self.B.shape

    def add_defects(self, leg: Radau) -> None:
        matrices: dict[float, np.ndarray] = {}
        for k, h in enumerate(leg.segment_steps):
            defect = matrices.get(h)
            if defect is None:
                defect = matrices[h] = self._defect_matrix(leg.degree, h)
            nodes = leg.segment_nodes(k)
            z = np.concatenate([leg.x[:, j] for j in nodes] + [leg.u[:, j] for j in nodes[:-1]])
            leg.add_linear_equalities(defect, z)

    def _defect_matrix(self, d: int, h: float) -> np.ndarray:
        """Rows of sum_j D_ij x_j - h / 2 (A x_i + B U_i) on [x_0 .. x_d, U_0 .. U_d-1]."""
        nx = self.num_states
        D = differentiation_matrix(d)
        states = np.kron(D, np.eye(nx))
        states[:, : d * nx] -= h / 2 * np.kron(np.eye(d), self.A)
        return np.hstack([states, -h / 2 * np.kron(np.eye(d), self.B)])

    def set_initial_guess(self, leg, samples, s) -> None:
        del leg, samples, s  # the states and inputs are all of it


class InverseDynamics:
    """D(q) a + C(q, v) v = u of a rigid body at the collocation points, accelerations as variables.

    Variables added to the leg: A (n, K d) at the collocation points (scaled, A = s^2 a; the
    collocation point of column c is node c). Per segment, linear: sum_j D_ij q_j = h / 2 V_i and
    sum_j D_ij V_j = h / 2 A_i. Nonlinear: the inverse dynamics at each collocation point,
    NODES_PER_BINDING points per binding (each point's residual depends on its own q, V, A, U only).
    """

    NODES_PER_BINDING = 8

    def __init__(self, model):
        self.model = model
        self.num_states, self.num_inputs = 12, 6

    def add_defects(self, leg: Radau) -> None:
        n, d, prog = leg.nq, leg.degree, leg.prog
        collocation = leg.num_nodes - 1
        leg.a = prog.NewContinuousVariables(n, collocation, "A")
        for k, h in enumerate(leg.segment_steps):
            nodes = leg.segment_nodes(k)
            z = np.concatenate(
                [leg.x[:n, j] for j in nodes]
                + [leg.x[n:, j] for j in nodes]
                + [leg.a[:, j] for j in nodes[:-1]]
            )
            leg.add_linear_equalities(self._kinematic_defects(n, d, h), z)
        for first in range(0, collocation, self.NODES_PER_BINDING):
            nodes = range(first, min(first + self.NODES_PER_BINDING, collocation))
            residual = InverseDynamicsResidual(self.model, np.eye(4 * len(nodes)))
            z = np.concatenate(
                [
                    np.concatenate([leg.x[:n, j], leg.x[n:, j], leg.a[:, j], leg.u[:, j]])
                    for j in nodes
                ]
            )
            zeros = np.zeros(residual.num_values)
            binding = prog.AddConstraint(residual.autodiff, zeros, zeros, z)
            binding.evaluator().set_description(f"inverse dynamics, nodes {first}-{nodes[-1]}")
            binding.evaluator().SetGradientSparsityPattern(residual.sparsity())

    @staticmethod
    def _kinematic_defects(n: int, d: int, h: float) -> np.ndarray:
        """Rows on [q_0 .. q_d, V_0 .. V_d, A_0 .. A_d-1] of D q - h/2 V and D V - h/2 A."""
        D = np.kron(differentiation_matrix(d), np.eye(n))  # (d n, (d + 1) n)
        pick = np.kron(np.eye(d, d + 1), np.eye(n))  # the collocation points' values
        zero_q, zero_a = np.zeros_like(D), np.zeros((d * n, d * n))
        q_rows = np.hstack([D, -h / 2 * pick, zero_a])
        v_rows = np.hstack([zero_q, D, -h / 2 * np.eye(d * n)])
        return np.vstack([q_rows, v_rows])

    def set_initial_guess(self, leg, samples, s) -> None:
        """Accelerations at the collocation points from the samples, scaled (A = s^2 a)."""
        times = leg.fractions[:-1] * samples.t[-1]
        leg.prog.SetInitialGuess(leg.a, s * s * samples.accelerations(times))


# Linear defects for a double integrator; inverse dynamics with the accelerations as variables
# for a rigid body (mission.legs.transcriptions.base.strategy_dispatch).
dynamics_strategy = strategy_dispatch("Radau", LinearDynamics, InverseDynamics)
Radau.dynamics_strategy = staticmethod(dynamics_strategy)
