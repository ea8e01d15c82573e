"""What every transcription of a free-duration leg shares: the time scaling, the variables at the
nodes, the boundary conditions and bounds, the guess and the extraction.

With the duration T = s T0 free (T0 the initial guess's duration, so s starts at 1), a collocation
scheme with steps proportional to T is bilinear in T. Scaling velocities, accelerations and inputs
by s,
    V = s v,   A = s^2 a,   U = s^2 u,
turns it, exactly, into the same scheme on the FIXED nominal mesh t0 = T0 x fractions (every time
derivative carries one more factor s, and the factors cancel; the rigid body's inverse dynamics
is homogeneous of degree 2 in the time derivatives, so D(q) A + C(q, V) V = U), so after
unscaling the node values are those of the plain transcription. What is left nonlinear is small
and well scaled, which is what a quasi-Newton IPOPT needs:
- |v| <= v_max becomes |V| <= v_max s (linear); |u| <= u_max becomes |U| <= u_max S with the one
  quadratic equality S = s^2;
- the cost int (u'u + w_T) dt = U' G U / s^3 + w_T T0 s, G the exact first-order-hold integral
  over the nodes (residuals.EnergyTimeCost, `energy_weights`);
- positions between nodes are linear in the node variables (`position_terms`), so obstacle
  clearance there is a convex quadratic form >= 1 (mission.legs.program).

Nodes are where states and inputs are variables, in fractions of T (`fractions`). They are the
leg's samples (t, q, v, u): what is recorded, flown and checked, inputs first-order hold between
them. Every transcription here flies exactly that hold (Hermite-Simpson by construction, Radau by
keeping its input linear on each segment), so the samples need nothing between them. Bounds and
the cone hold at every node; clearance is sampled on the intervals between consecutive nodes,
and a bound where the path between two nodes crosses it (the lazy active set's bound samples). A
transcription subclass fixes the nodes of its mesh, the path between them and the dynamics
strategies it has for each transfer model.
"""

from __future__ import annotations

import abc
import functools

import numpy as np
from pydrake.solvers import MathematicalProgram, QuadraticConstraint

from mission.legs.transcriptions.mesh import Mesh
from mission.vehicles.double_integrator import DoubleIntegrator
from mission.vehicles.rigid_body import RigidBodyModel

PSD = QuadraticConstraint.HessianType.kPositiveSemidefinite


class Transcription(abc.ABC):
    """Variables and dynamics of one leg on a mesh, time-scaled (T = s T0).

    Variables: s (duration scale), S (= s^2), x = [q; V] (nx, P) and U (nu, P) at the P nodes,
    and whatever the dynamics strategy adds. Accessors return the scaled variables; `states` /
    `inputs` return physical values of a solution.

    Args:
        dynamics: the strategy for the vehicle's transfer model (its `add_defects(leg)` adds the
            collocation constraints).
        mesh: the intervals or segments, in fractions of T.
        nominal_duration: T0 [s].
        duration_bounds: (T_min, T_max) [s].
        position_dims: 2 (planar) or 3: p_WB = q[:position_dims].
    """

    name: str  # the scenario's `solver.transcription`

    def __init__(self, dynamics, mesh: Mesh, nominal_duration, duration_bounds, *, position_dims=2):
        self.dynamics, self.mesh = dynamics, mesh
        self.nx, self.nu = dynamics.num_states, dynamics.num_inputs
        self.nq = self.nx // 2
        self.position_dims = position_dims
        self.T0 = float(nominal_duration)
        self.fractions = self.node_fractions(mesh)
        self.num_nodes = len(self.fractions)
        self.prog = prog = MathematicalProgram()
        self.s = prog.NewContinuousVariables(1, "s")
        self.S = prog.NewContinuousVariables(1, "S")
        self.x = prog.NewContinuousVariables(self.nx, self.num_nodes, "x")
        self.u = prog.NewContinuousVariables(self.nu, self.num_nodes, "U")
        s_lo, s_hi = duration_bounds[0] / self.T0, duration_bounds[1] / self.T0
        prog.AddBoundingBoxConstraint(s_lo, s_hi, self.s)
        prog.AddBoundingBoxConstraint(s_lo**2, s_hi**2, self.S)
        # S = s^2: 0.5 z'Qz + b'z = s^2 - S = 0 on z = [s, S]
        prog.AddQuadraticConstraint(
            column_major(np.diag([2.0, 0.0])), [0.0, -1.0], 0.0, 0.0, [self.s[0], self.S[0]], PSD
        )
        dynamics.add_defects(self)

    # --- what a transcription defines ---------------------------------------------------------
    @classmethod
    @abc.abstractmethod
    def initial_mesh(cls, solver) -> Mesh:
        """The mesh a leg is first solved on, from the scenario's `solver` block."""

    @classmethod
    @abc.abstractmethod
    def refined_mesh(cls, mesh: Mesh, defects) -> Mesh:
        """The mesh refined where `defects` (one per node interval, mission.legs.check's
        `local_defects`) are largest."""

    @classmethod
    @abc.abstractmethod
    def node_fractions(cls, mesh: Mesh) -> np.ndarray:
        """The nodes' t / T (P,), from 0 to 1."""

    @abc.abstractmethod
    def position_terms(self, k: int, tau: float):
        """(coefficients, variables) with p = coefficients @ variables at fraction tau of the
        interval between nodes k and k + 1 (scaled variables; linear)."""

    @abc.abstractmethod
    def state_terms(self, k: int, tau: float, row: int):
        """(coefficients, variables) with x_row = coefficients @ variables at fraction tau of the
        interval between nodes k and k + 1 (scaled variables, so a velocity row is s v; linear):
        how the bounds hold between the nodes."""

    @classmethod
    @abc.abstractmethod
    def path_states(cls, mesh: Mesh, t, x, taus) -> np.ndarray:
        """Physical states [q, v] (P - 1, J, nx) at fractions taus of every node interval of a
        solution's physical node states x (nx, P) at times t (P,): the path `state_terms` binds,
        and whose body positions `position_terms` bind."""

    @abc.abstractmethod
    def energy_weights(self) -> np.ndarray:
        """W (P, P) with int u'u dt = (U' kron(W, I) U) / s^3 for the node inputs U, nominal time."""

    # --- accessors -----------------------------------------------------------------------------
    def positions(self, k: int) -> np.ndarray:
        """q at node k (not scaled)."""
        return self.x[: self.nq, k]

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
                self.add_linear_equalities([[1.0, -x0[nq + i]]], [V, self.s[0]])

    def add_linear_equalities(self, matrix, variables) -> None:
        """matrix @ variables = 0, one binding: how the transcriptions and their dynamics
        strategies add every linear equality (in the layout pydrake takes as it is,
        `column_major`)."""
        self.prog.AddLinearEqualityConstraint(
            column_major(matrix), np.zeros(len(matrix)), variables
        )

    def add_final_rest(self) -> None:
        self.prog.AddBoundingBoxConstraint(0, 0, self.x[self.nq :, -1])

    def add_position_bounds(self, lower, upper) -> None:
        """lower <= q <= upper at every node (variable bounds)."""
        lo, hi = (np.tile(np.reshape(b, (-1, 1)), (1, self.num_nodes)) for b in (lower, upper))
        self.prog.AddBoundingBoxConstraint(lo, hi, self.x[: self.nq])

    def add_velocity_bounds(self, i: int, limit: float) -> None:
        """|v_i| <= limit at every node, i.e. -limit s <= V_ik <= limit s."""
        values = self.x[self.nq + i]
        self._add_scaled_bounds(np.eye(len(values)), values, self.s[0], limit)

    def add_input_bounds(self, i: int, limit: float) -> None:
        """|u_i| <= limit at every node, i.e. -limit S <= U_ik <= limit S."""
        self._add_scaled_bounds(np.eye(len(self.u[i])), self.u[i], self.S[0], limit)

    def add_bound_sample(self, k: int, tau: float, row: int, lower: float, upper: float) -> None:
        """State row `row` within [lower, upper] at fraction tau of interval k (a bound sample of
        the lazy active set, `state_terms`): a position row as it is, a velocity row (scaled, s v)
        within +-upper s (the velocity bounds are symmetric)."""
        coefficients, variables = self.state_terms(k, tau, row)
        if row < self.nq:
            self.prog.AddLinearConstraint(
                column_major(coefficients[None, :]), [lower], [upper], variables
            )
        else:
            self._add_scaled_bounds(coefficients[None, :], variables, self.s[0], upper)

    def _add_scaled_bounds(self, coefficients, variables, scale, limit: float) -> None:
        """-limit scale <= c_j' z <= limit scale for each row c_j of `coefficients` (m, len z),
        z the variables: one binding of 2 m rows."""
        count, width = np.shape(coefficients)
        rows = np.zeros((2 * count, width + 1))
        rows[:count, :width] = rows[count:, :width] = coefficients
        rows[:count, -1], rows[count:, -1] = -limit, limit
        lower = np.r_[np.full(count, -np.inf), np.zeros(count)]
        upper = np.r_[np.zeros(count), np.full(count, np.inf)]
        self.prog.AddLinearConstraint(column_major(rows), lower, upper, np.append(variables, scale))

    # --- guesses and extraction --------------------------------------------------------------
    def set_initial_guess(self, t, x, u, accelerations=None) -> None:
        """Guess from physical samples t (M,), x (nx, M), u (nu, M) at any times (a guess's
        knots, a solved leg's samples); `accelerations` (nq, M) at the samples where known (they
        come from the samples' cubic Hermite otherwise). Interpolated onto the nodes of the same
        duration t[-1] - t[0]: cubic Hermite for q and v, linear for u."""
        t = np.asarray(t, float)
        duration = t[-1] - t[0]
        s = duration / self.T0
        samples = HermiteSamples(t - t[0], x, u, accelerations)
        x_nodes, u_nodes = samples.at(self.fractions * duration)
        self.dynamics.set_initial_guess(self, samples, s)
        x_nodes[self.nq :] *= s
        self.prog.SetInitialGuess(self.s, [s])
        self.prog.SetInitialGuess(self.S, [s * s])
        self.prog.SetInitialGuess(self.x, x_nodes)
        self.prog.SetInitialGuess(self.u, s * s * u_nodes)

    def recorded_cost(self, result, t, u, time_weight: float) -> float:
        """J of the solution as recorded (samples t (P,), u (P, nu), first-order hold): the
        optimal cost where the objective is that integral (`energy_weights` of the hold)."""
        del t, u, time_weight
        return float(result.get_optimal_cost())

    def scale(self, result) -> float:
        return float(result.GetSolution(self.s)[0])

    def sample_times(self, result) -> np.ndarray:
        """The nodes' times (P,) [s]."""
        return self.scale(result) * self.T0 * self.fractions

    def states(self, result) -> np.ndarray:
        """Physical states (nx, P): velocities unscaled."""
        x = result.GetSolution(self.x).copy()
        x[self.nq :] /= self.scale(result)
        return x

    def inputs(self, result) -> np.ndarray:
        """Physical inputs (nu, P)."""
        return result.GetSolution(self.u) / self.scale(result) ** 2


class HermiteSamples:
    """Physical samples t (M,), x = [q; v] (nx, M), u (nu, M) read between them: q and v on the
    cubic Hermite of (q, v), u linear, q'' the cubic's second derivative (the mean of the two
    cubics at a sample) or linear between given sample accelerations."""

    def __init__(self, t, x, u, accelerations=None):
        self.t = np.asarray(t, float)
        x = np.asarray(x, float)
        self.nq = x.shape[0] // 2
        self.q, self.v = x[: self.nq], x[self.nq :]
        self.u = np.asarray(u, float)
        self.a = None if accelerations is None else np.asarray(accelerations, float)

    def at(self, times) -> tuple[np.ndarray, np.ndarray]:
        """x (nx, J) and u (nu, J) at `times` (within [t_0, t_-1])."""
        q, v, _ = self._cubic(times)
        u = np.stack([np.interp(times, self.t, row) for row in self.u])
        return np.vstack([q, v]), u

    def accelerations(self, times) -> np.ndarray:
        """q'' (nq, J) at `times`."""
        if self.a is not None:
            return np.stack([np.interp(times, self.t, row) for row in self.a])
        return self._cubic(times)[2]

    def _cubic(self, times):
        t, q, v = self.t, self.q, self.v
        times = np.asarray(times, float)
        k = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 2)
        h = t[k + 1] - t[k]
        tau = (times - t[k]) / h
        q0, q1, w0, w1 = q[:, k], q[:, k + 1], h * v[:, k], h * v[:, k + 1]
        t2, t3 = tau**2, tau**3
        position = (
            (2 * t3 - 3 * t2 + 1) * q0 + (t3 - 2 * t2 + tau) * w0 + (3 * t2 - 2 * t3) * q1
        ) + (t3 - t2) * w1
        rate = ((6 * t2 - 6 * tau) * (q0 - q1) + (3 * t2 - 4 * tau + 1) * w0) / h + (
            3 * t2 - 2 * tau
        ) * w1 / h
        curvature = ((12 * tau - 6) * (q0 - q1) + (6 * tau - 4) * w0 + (6 * tau - 2) * w1) / h**2
        # At a sample the two adjacent cubics' curvatures differ: take their mean there, and the
        # samples' own q and v exactly.
        tol = 1e-12 * max(1.0, abs(t[-1]))
        end = np.abs(times - t[-1]) <= tol
        position[:, end], rate[:, end] = q[:, -1:], v[:, -1:]
        exact = np.abs(times - t[k]) <= tol
        position[:, exact], rate[:, exact] = q[:, k[exact]], v[:, k[exact]]
        at_sample = np.flatnonzero(exact)
        for j in at_sample[(k[at_sample] > 0)]:
            curvature[:, j] = 0.5 * (curvature[:, j] + self._end_curvature(k[j] - 1))
        return position, rate, curvature

    def _end_curvature(self, k: int) -> np.ndarray:
        """q'' at the end of the cubic on interval k."""
        h = self.t[k + 1] - self.t[k]
        slope = (self.q[:, k + 1] - self.q[:, k]) / h
        return (-6 * slope + 2 * self.v[:, k] + 4 * self.v[:, k + 1]) / h


def recorded_cost(t, u, time_weight: float) -> float:
    """int (u'u + w_T) dt of samples t (P,), u (P, nu) under first-order hold, exactly."""
    t, u = np.asarray(t, float), np.asarray(u, float)
    h = np.diff(t)
    energy = np.sum(h / 3 * np.sum(u[:-1] ** 2 + u[:-1] * u[1:] + u[1:] ** 2, axis=1))
    return float(energy + time_weight * (t[-1] - t[0]))


def column_major(matrix) -> np.ndarray:
    """The float64 column-major copy (or the matrix itself) that pydrake's dense overloads of
    AddLinear*Constraint and AddQuadraticConstraint take as they are. Any other layout fails
    pybind11's first, no-conversion pass, which then tries the sparse overload and imports
    scipy.sparse for it: this project has no scipy, so every such call searched the import path
    (about 25 calls per leg program; docs/method.md, section 14.4)."""
    return np.asfortranarray(matrix, dtype=float)


def foh_energy_weights(steps) -> np.ndarray:
    """W (P, P) with sum over intervals of h_k / 3 (U_k'U_k + U_k'U_k+1 + U_k+1'U_k+1) = U' kron(W,
    I) U: the exact integral of u'u for inputs first-order hold between nodes `steps` apart."""
    steps = np.asarray(steps, float)
    W = np.zeros((len(steps) + 1,) * 2)
    k = np.arange(len(steps))
    np.add.at(W, (k, k), steps / 3)
    np.add.at(W, (k + 1, k + 1), steps / 3)
    W[k, k + 1] += steps / 6
    W[k + 1, k] += steps / 6
    return W


def strategy_dispatch(transcription: str, linear, inverse):
    """A transcription's `dynamics_strategy(model)` for a vehicle's transfer model
    (`Vehicle.transfer_model`): `linear(A, B)` for a double integrator, `inverse(model)` for a
    rigid body. A `functools.singledispatch`: a new kind of model registers its strategy on it
    (`@dynamics_strategy.register`)."""

    @functools.singledispatch
    def dynamics_strategy(model):
        raise TypeError(
            f"no {transcription} strategy for a transfer model of type {type(model).__name__}"
        )

    dynamics_strategy.register(DoubleIntegrator, lambda model: linear(model.A, model.B))
    dynamics_strategy.register(RigidBodyModel, inverse)
    return dynamics_strategy
