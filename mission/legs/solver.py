"""One transfer ("leg"): Hermite-Simpson collocation of the vehicle's MultibodyPlant, solved by IPOPT.

The problem is docs/method.md, section 2 (planar) and section 10 (spatial): from a given state to
zero velocity at the capture pose of a target, with the line-of-sight cone over the final approach, obstacle clearance at knots and between them,
input, velocity, workspace and duration bounds, minimising J = int (u'u + w_T) dt.

Build, solve and extract are kept apart (`_build`, `_solve_once`, `_extract`); the transcription
(time-scaled Hermite-Simpson, with the vehicle's dynamics strategy: linear for the planar vehicle,
inverse dynamics of the rigid body for the spatial one) is `mission.legs.transcription`, the nonlinear
residuals with analytic or complex-step Jacobians are `mission.legs.residuals`. Everything specific to
a vehicle comes from the vehicle object (`mission.vehicles.base`).

Lazy constraints. IPOPT's time per iteration grows with the number of constraint rows, and most
rows of a leg are far from active: velocity and input bounds bind in about 2 legs of 100, and a leg
passes near one obstacle or none. So a solve starts with the constraint families that the initial
guess comes near (`_initial_active`), then checks the solution against EVERY constraint
(`_missing`): a violated family is added and the leg re-solved from the violating solution, until
nothing is violated. The answer therefore satisfies every constraint whether or not it was in the
program; pruning only decides how fast it gets there. The same check samples the path between
the clearance samples (FINE_SAMPLES per interval) and adds a clearance sample where it dips.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from dataclasses import dataclass

import numpy as np
from pydrake.solvers import IpoptSolver, SolverOptions

from mission.legs import residuals
from mission.legs.guess import Guess, consistent_trajectory, make_guess
from mission.legs.result import LegResult
from mission.legs.transcription import PSD, HermiteSimpson, dynamics_strategy
from mission.scenario.types import Scenario
from mission.vehicles.base import wrap_angle
from mission.vehicles.registry import make_vehicle

# Retry policy: (detour side, heading offset in 30-degree steps) for attempts 1, 2, 3, ...
RETRY_VARIANTS = [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1)]
# Lazy constraint set (see the module docstring).
PRUNE_BAND = 0.3  # [m] obstacles whose keep-out circle the guess path passes within this are in
BOUND_SHARE = 0.8  # bound families the guess uses more than this share of are in
MAX_ROUNDS = 6  # solves per attempt; each adds what the previous solution violated
FINE_SAMPLES = 50  # path samples per interval for the clearance check between the samples
FINE_TAUS = np.linspace(0.0, 1.0, FINE_SAMPLES + 1)
# Warm starts are used only from a solved leg whose start is this close to the new one.
WARM_RADIUS = 0.1  # [m]
WARM_TURN = 0.35  # [rad], about 20 degrees


class TransferSolver:
    """Solves legs of one scenario. Deterministic: the same start state and target give the same leg.

    Example:
        solver = TransferSolver(load_scenario("table1"))
        leg = solver.solve(solver.start_state(), target=scenario.task(5).position)
    """

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.vehicle = make_vehicle(scenario)
        self.plant, self.plant_context = self.vehicle.make_transfer_plant()
        self.model = self.vehicle.transfer_model(self.plant, self.plant_context)
        self.dynamics = dynamics_strategy(self.model)
        self.circles = [
            (np.asarray(o.center, float), scenario.keep_out_radius(o)) for o in scenario.obstacles
        ]
        self.ipopt = IpoptSolver()
        if not self.ipopt.available() or not self.ipopt.enabled():
            raise RuntimeError("IPOPT is not available in this Drake build; it is required")

    def start_state(self) -> np.ndarray:
        start = self.scenario.start
        return self.vehicle.rest_state(start.position, start.attitude)

    def reward(self, toa: float) -> float:
        return self.scenario.reward.R * math.exp(-self.scenario.reward.alpha * toa)

    def solve(self, x0, target, *, warm_start: LegResult | None = None) -> LegResult:
        """Solves the leg from state x0 to the capture of the target point p_WT.

        Tries `warm_start` (a solved leg to the same target; used only when it starts within
        WARM_RADIUS and WARM_TURN of x0), then the guesses of RETRY_VARIANTS, until one succeeds or
        `scenario.solver.attempts` are spent. Never raises for an infeasible leg: the result has
        success = False and the solver's status.
        """
        x0 = np.asarray(x0, float)
        p_WT = np.asarray(target, float)
        started = time.perf_counter()
        iterations, attempt, last = 0, 0, None
        for guess in self._guesses(x0, p_WT, warm_start):
            attempt += 1
            outcome = self._solve_once(x0, p_WT, guess)
            iterations += outcome.iterations
            last = outcome
            if outcome.success:
                break
        wall = time.perf_counter() - started
        return self._extract(last, p_WT, iterations=iterations, wall_s=wall, attempts=attempt)

    # --- guesses -----------------------------------------------------------------------------
    def _guesses(self, x0, p_WT, warm_start):
        settings = self.scenario
        count = settings.solver.attempts
        if self._warm_startable(warm_start, x0):
            yield self._shifted_guess(warm_start, x0)
            count -= 1
        for side, turn in RETRY_VARIANTS[: max(count, 0)]:
            yield make_guess(
                self.vehicle,
                x0,
                p_WT,
                self.circles,
                knots=settings.solver.knots,
                time_weight=settings.cost.time_weight,
                duration_bounds=settings.bounds.duration,
                side=side,
                turn=turn,
            )

    def _warm_startable(self, leg: LegResult | None, x0) -> bool:
        """Only a leg that starts close to x0 is a better guess than a fresh route (measured: from
        farther, warm starts took more iterations and sometimes found a worse local optimum)."""
        if leg is None or not leg.success or len(leg.t) != self.scenario.solver.knots:
            return False
        vehicle = self.vehicle
        offset = float(np.linalg.norm(vehicle.position(leg.q[0]) - vehicle.position(x0)))
        turns = [abs(wrap_angle(leg.q[0, i] - x0[i])) for i in vehicle.attitude_indices]
        return offset <= WARM_RADIUS and max(turns) <= WARM_TURN

    def _shifted_guess(self, leg: LegResult, x0) -> Guess:
        """A solved leg to the same target, its start blended towards x0, made consistent again."""
        nq = self.vehicle.num_positions
        q = leg.q.T.copy()
        q += np.outer(x0[:nq] - q[:, 0], np.linspace(1.0, 0.0, q.shape[1]))
        x, u = consistent_trajectory(leg.t, q, x0[nq:], np.zeros(nq), self.vehicle.inverse_dynamics)
        return Guess(duration=leg.toa, t=leg.t, x=x, u=u, heading=None)

    # --- build and solve ---------------------------------------------------------------------
    def _solve_once(self, x0, p_WT, guess: Guess):
        """Solves with the lazily grown constraint set until the solution satisfies all of it."""
        active = self._initial_active(guess)
        start, iterations = (guess.t, guess.x, guess.u, None), 0
        for _ in range(MAX_ROUNDS):
            leg = self._build(x0, p_WT, guess.duration, active)
            leg.set_initial_guess(*start)
            result, count = self._run_ipopt(leg)
            iterations += count
            status = _status_name(result)
            if not result.is_success():
                return _Outcome(leg, result, False, status, iterations)
            start = (
                leg.sample_times(result),
                leg.states(result),
                leg.inputs(result),
                leg.accelerations(result),
            )
            missing = self._missing(*start[:3], active)
            if not missing:
                return _Outcome(leg, result, True, status, iterations)
            active = active | missing
        return _Outcome(
            leg, result, False, "Constraints_still_violated_after_re-solves", iterations
        )

    def _run_ipopt(self, leg):
        """IPOPT's result and iteration count (which reaches Python only through its output file)."""
        with tempfile.TemporaryDirectory(prefix="ipopt-") as folder:
            log = os.path.join(folder, "ipopt.out")
            options = self._options()
            options.SetOption(self.ipopt.solver_id(), "output_file", log)
            options.SetOption(self.ipopt.solver_id(), "file_print_level", 3)
            result = self.ipopt.Solve(leg.prog, None, options)
            return result, _read_iterations(log)

    def _options(self) -> SolverOptions:
        solver = self.scenario.solver
        options = SolverOptions()
        ipopt = self.ipopt.solver_id()
        options.SetOption(ipopt, "tol", solver.tol)
        options.SetOption(ipopt, "acceptable_tol", solver.acceptable_tol)
        options.SetOption(ipopt, "acceptable_iter", solver.acceptable_iter)
        options.SetOption(ipopt, "max_iter", solver.max_iter)
        options.SetOption(ipopt, "constr_viol_tol", solver.constraint_tol)
        options.SetOption(ipopt, "acceptable_constr_viol_tol", solver.constraint_tol)
        options.SetOption(ipopt, "mu_strategy", solver.mu_strategy)
        options.SetOption(ipopt, "mu_init", solver.mu_init)
        # SPRAL's default "matching" scaling is a matching-based ORDERING that depends on the
        # matrix values, so SPRAL re-ran its symbolic analysis at every iteration (about 40 % of
        # the linear-algebra time). A METIS ordering of the structure is analysed once; unscaled,
        # this well-scaled system factorises as accurately.
        options.SetOption(ipopt, "spral_order", "metis")
        options.SetOption(ipopt, "spral_scaling", "none")
        options.SetOption(ipopt, "spral_nemin", solver.spral_nemin)
        options.SetOption(ipopt, "print_level", 0)
        return options

    # --- lazy constraint set -----------------------------------------------------------------
    def _initial_active(self, guess: Guess) -> frozenset:
        """The families the guess comes near: obstacles within PRUNE_BAND of its path, bounds above
        BOUND_SHARE of their limit. Items: ("obstacle", j), ("v", i), ("u", i), ("sample", k, tau, j)."""
        step, nq = guess.t[1] - guess.t[0], self.vehicle.num_positions
        path = self._hermite_positions(guess.x, step, FINE_TAUS)
        active = set()
        if self.circles:
            gaps = self._gaps(path)
            active |= _over(-gaps.min(axis=(0, 1)), -PRUNE_BAND, "obstacle")
        v_limit, u_limit = self._limits()
        active |= _over(np.abs(guess.x[nq:]).max(1), BOUND_SHARE * v_limit, "v")
        active |= _over(np.abs(guess.u).max(1), BOUND_SHARE * u_limit, "u")
        return frozenset(active)

    def _missing(self, t, x, u, active) -> frozenset:
        """Items to add because the solution (t, x, u) violates a constraint they would enforce."""
        tol, nq = self.scenario.solver.constraint_tol, self.vehicle.num_positions
        v_limit, u_limit = self._limits()
        missing = _over(np.abs(x[nq:]).max(1), v_limit + tol, "v")
        missing |= _over(np.abs(u).max(1), u_limit + tol, "u")
        if not self.circles:
            return frozenset(missing - active)
        step = t[1] - t[0]
        taus = residuals.clearance_fractions(self.scenario.solver.subsamples)
        samples = self._gaps(self._hermite_positions(x, step, taus))
        fine = self._gaps(self._hermite_positions(x, step, FINE_TAUS))
        for j in range(len(self.circles)):
            if ("obstacle", j) not in active:
                if min(samples[..., j].min(), fine[..., j].min()) < -tol:
                    missing.add(("obstacle", j))
                continue
            # An enforced obstacle: where the path dips between its samples, the lowest point of
            # that interval becomes a sample too.
            for k in np.flatnonzero(fine[:, :, j].min(axis=1) < -tol):
                missing.add(("sample", int(k), float(FINE_TAUS[np.argmin(fine[k, :, j])]), j))
        return frozenset(missing - active)

    def _hermite_positions(self, x, step, taus) -> np.ndarray:
        """Body positions (N - 1, J, d) between the knots of states x (2n, N)."""
        nq = self.vehicle.num_positions
        return residuals.hermite_positions(
            x[:nq].T, x[nq:].T, step, taus, dims=self.vehicle.position_dims
        )

    def _gaps(self, positions) -> np.ndarray:
        """Distance beyond each keep-out radius [m], (..., obstacles); negative inside."""
        radii = np.array([r for _, r in self.circles])
        return (residuals.clearance_ratios(positions, self.circles) - 1.0) * radii

    def _limits(self):
        nq = self.vehicle.num_positions
        return self.vehicle.state_bounds()[1][nq:], self.vehicle.input_bounds()[1]

    # --- program -----------------------------------------------------------------------------
    def _build(self, x0, p_WT, nominal_duration: float, active=None) -> HermiteSimpson:
        """The leg's program with the constraint items `active` (None: every constraint)."""
        s, vehicle = self.scenario, self.vehicle
        knots = s.solver.knots
        if active is None:
            active = self._everything()
        leg = HermiteSimpson(
            self.dynamics,
            knots,
            nominal_duration,
            s.bounds.duration,
            position_dims=vehicle.position_dims,
        )
        leg.add_initial_state(x0)
        leg.add_final_rest()
        nq = vehicle.num_positions
        x_lo, x_hi = vehicle.state_bounds()
        leg.add_position_bounds(x_lo[:nq], x_hi[:nq])
        v_limit, u_limit = self._limits()  # symmetric bounds
        for kind, add, limits in (
            ("v", leg.add_velocity_bound, v_limit),
            ("u", leg.add_input_bound, u_limit),
        ):
            for i in range(len(limits)):
                if (kind, i) in active:
                    for k in range(knots):
                        add(k, i, limits[i])
        cost = residuals.EnergyTimeCost(
            knots, nominal_duration, s.cost.time_weight, num_inputs=vehicle.num_inputs
        )
        binding = leg.prog.AddCost(cost.scalar_autodiff, np.concatenate([leg.s, leg.u.T.ravel()]))
        binding.evaluator().set_description("energy-time cost")
        self._add_capture(leg, p_WT)
        self._add_clearance(leg, active)
        return leg

    def _everything(self) -> frozenset:
        v_limit, u_limit = self._limits()
        return frozenset(
            [("obstacle", j) for j in range(len(self.circles))]
            + [("v", i) for i in range(len(v_limit))]
            + [("u", i) for i in range(len(u_limit))]
        )

    def _add_capture(self, leg, p_WT) -> None:
        s, knots = self.scenario, self.scenario.solver.knots
        first = cone_first_knot(knots, s.capture.final_approach_fraction)
        poses = np.concatenate([leg.positions(k) for k in range(first, knots)])
        arrival = self.vehicle.arrival_residual(p_WT, knots - first)
        lower = np.zeros(arrival.num_values)
        upper = np.full(arrival.num_values, np.inf)
        upper[0] = 0.0  # capture distance is an equality
        binding = leg.prog.AddConstraint(arrival.autodiff, lower, upper, poses)
        binding.evaluator().set_description("capture distance and line-of-sight cone")
        binding.evaluator().SetGradientSparsityPattern(arrival.sparsity())

    def _add_clearance(self, leg, active) -> None:
        """Clearance at the sampled fractions of every interval for the active obstacles, and at
        the single samples added where the path dipped between them."""
        knots = self.scenario.solver.knots
        taus = residuals.clearance_fractions(self.scenario.solver.subsamples)
        obstacles = sorted(j for kind, j, *_ in active if kind == "obstacle")
        for k in range(knots - 1):
            for tau in np.append(taus, 1.0) if k == knots - 2 else taus:
                for j in obstacles:
                    self._add_clearance_sample(leg, k, tau, j)
        for item in sorted(a for a in active if a[0] == "sample"):
            self._add_clearance_sample(leg, *item[1:])

    def _add_clearance_sample(self, leg, k: int, tau: float, j: int) -> None:
        """||p(tau) - c|| >= R + inflation on interval k, as the convex form 0.5 z'Qz + b'z >= lb.

        The inflation keeps the path between samples clear of R itself (checked in `_missing`)."""
        center, radius = self.circles[j]
        radius = radius + self.scenario.solver.clearance_inflation
        P, z = leg.position_terms(k, tau)
        keep = np.flatnonzero(np.abs(P).sum(0) > 0)
        P, z = P[:, keep], z[keep]
        Q = 2 * P.T @ P / radius**2
        b = -2 * P.T @ center / radius**2
        leg.prog.AddQuadraticConstraint(Q, b, 1 - center @ center / radius**2, np.inf, z, PSD)

    # --- extract -----------------------------------------------------------------------------
    def _extract(self, outcome, p_WT, *, iterations, wall_s, attempts) -> LegResult:
        leg, result = outcome.leg, outcome.result
        t = leg.sample_times(result)
        x = leg.states(result).T
        u = leg.inputs(result).T
        toa = float(t[-1])
        nq = self.vehicle.num_positions
        return LegResult(
            success=outcome.success,
            status=outcome.status,
            iterations=iterations,
            toa=toa,
            cost=float(result.get_optimal_cost()),
            reward=self.reward(toa) if outcome.success else 0.0,
            t=t - t[0],
            q=x[:, :nq].copy(),
            v=x[:, nq:].copy(),
            u=u.copy(),
            wall_s=wall_s,
            attempts=attempts,
            target=p_WT,
        )


@dataclass
class _Outcome:
    leg: HermiteSimpson
    result: object
    success: bool
    status: str
    iterations: int


def cone_first_knot(knots: int, fraction: float) -> int:
    """First knot of the final approach: with equal steps, every knot at t >= (1 - f) T is covered."""
    return int(math.floor((1.0 - fraction) * (knots - 1)))


def _over(values, limits, kind: str) -> set:
    """{(kind, i)} for the indices i where values exceed limits."""
    return {(kind, int(i)) for i in np.flatnonzero(np.asarray(values) > limits)}


def _read_iterations(log: str) -> int:
    """IPOPT's "Number of Iterations" from its output file (0 when it stopped before iterating)."""
    try:
        with open(log) as lines:
            for line in lines:
                if line.startswith("Number of Iterations"):
                    return int(line.split(":")[1])
    except OSError:
        pass
    return 0


def _status_name(result) -> str:
    name = result.get_solver_details().ConvertStatusToString()
    return name.replace(" ", "_") if name else result.get_solution_result().name
