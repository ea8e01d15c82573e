"""One transfer ("leg"): Hermite-Simpson collocation of the vehicle's MultibodyPlant, solved by IPOPT.

The problem is METHOD.md 1.1: from a given state to zero velocity at the capture pose of a target,
with the line-of-sight cone over the final approach, obstacle clearance at knots and between them,
input, velocity, workspace and duration bounds, minimising J = int (u'u + w_T) dt.

Build, solve and extract are kept apart (`_build`, `_solve_once`, `_extract`); the constraint
residuals live in `mission.residuals` and are evaluated by IPOPT through one vectorised callback per
family with analytic Jacobians (a Python callback per knot would cost more than IPOPT itself).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import IpoptSolver, SolverOptions

from mission import residuals
from mission.guess import Guess, make_guess
from mission.scenario import Scenario
from mission.transcription import HermiteSimpson, plant_linear_dynamics
from mission.vehicle import make_vehicle

# Retry policy: (detour side, heading offset in 30-degree steps) for attempts 1, 2, 3, ...
RETRY_VARIANTS = [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1)]


@dataclass(frozen=True)
class LegResult:
    """A solved (or failed) transfer. Times [s], q [m, m, rad], v [m/s, m/s, rad/s], u [N, N, N m]."""

    success: bool
    status: str  # the solver's status of the last attempt, e.g. "Solve_Succeeded"
    iterations: int  # IPOPT iterations, summed over attempts
    toa: float  # time of arrival = duration of the leg
    cost: float  # J = int (u'u + w_T) dt
    reward: float  # R exp(-alpha TOA); 0 when the leg failed
    t: np.ndarray  # (N,) knot times from 0
    q: np.ndarray  # (N, 3)
    v: np.ndarray  # (N, 3)
    u: np.ndarray  # (N, 3), first-order hold between knots
    wall_s: float  # wall time of all attempts
    attempts: int
    target: np.ndarray = field(repr=False)  # p_WT [m]

    @property
    def start_state(self) -> np.ndarray:
        return np.concatenate([self.q[0], self.v[0]])

    @property
    def arrival_state(self) -> np.ndarray:
        return np.concatenate([self.q[-1], self.v[-1]])

    def to_dict(self) -> dict:
        return {
            "toa": self.toa,
            "cost": self.cost,
            "reward": self.reward,
            "status": self.status,
            "iterations": self.iterations,
            "wall_s": self.wall_s,
            "t": self.t.tolist(),
            "q": self.q.tolist(),
            "v": self.v.tolist(),
            "u": self.u.tolist(),
        }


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
        self.A, self.B = plant_linear_dynamics(self.plant, self.plant_context)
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

        Tries the guesses of RETRY_VARIANTS (and first `warm_start`, if given) until one succeeds or
        `scenario.solver.attempts` are spent. Never raises for an infeasible leg: the result has
        success = False and the solver's status.
        """
        x0 = np.asarray(x0, float)
        p_WT = np.asarray(target, float)
        started = time.perf_counter()
        iterations, last = 0, None
        guesses = self._guesses(x0, p_WT, warm_start)
        for attempt, guess in enumerate(guesses, start=1):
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
        if warm_start is not None and warm_start.success:
            yield self._shifted_guess(warm_start, x0)
            count -= 1
        for side, turn in RETRY_VARIANTS[: max(count, 0)]:
            yield make_guess(
                self.vehicle, x0, p_WT, self.circles,
                knots=settings.solver.knots,
                time_weight=settings.cost.time_weight,
                duration_bounds=settings.bounds.duration,
                side=side, turn=turn,
            )

    def _shifted_guess(self, leg: LegResult, x0) -> Guess:
        """A solved leg to the same target, its start blended towards x0 (warm start)."""
        x = np.hstack([leg.q, leg.v]).T.copy()
        n = x.shape[1]
        weight = np.linspace(1.0, 0.0, n)
        x += np.outer(x0 - x[:, 0], weight)
        return Guess(duration=leg.toa, t=leg.t, x=x, u=leg.u.T.copy(), heading=float(leg.q[-1, 2]))

    # --- build and solve ---------------------------------------------------------------------
    def _solve_once(self, x0, p_WT, guess: Guess):
        leg = self._build(x0, p_WT)
        leg.set_initial_guess(guess.t, guess.x, guess.u)
        iterations = [0]

        def count(_):
            iterations[0] += 1

        leg.prog.AddVisualizationCallback(count, leg.h)
        result = self.ipopt.Solve(leg.prog, None, self._options())
        return _Outcome(leg, result, result.is_success(), _status_name(result), iterations[0])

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
        options.SetOption(ipopt, "mu_strategy", "adaptive")
        options.SetOption(ipopt, "print_level", 0)
        return options

    def _build(self, x0, p_WT) -> HermiteSimpson:
        s, vehicle = self.scenario, self.vehicle
        knots = s.solver.knots
        t_lo, t_hi = s.bounds.duration
        leg = HermiteSimpson(self.A, self.B, knots, (t_lo / (knots - 1), t_hi / (knots - 1)))
        prog = leg.prog
        prog.AddBoundingBoxConstraint(x0, x0, leg.initial_state())
        prog.AddBoundingBoxConstraint(0, 0, leg.final_state()[3:])
        x_lo, x_hi = vehicle.state_bounds()
        u_lo, u_hi = vehicle.input_bounds()
        prog.AddBoundingBoxConstraint(np.tile(x_lo, (knots, 1)).T, np.tile(x_hi, (knots, 1)).T, leg.x)
        prog.AddBoundingBoxConstraint(np.tile(u_lo, (knots, 1)).T, np.tile(u_hi, (knots, 1)).T, leg.u)
        cost = residuals.EnergyTimeCost(knots, s.cost.time_weight)
        prog.AddCost(cost.scalar_autodiff, np.concatenate([leg.h, leg.u.T.ravel()])).evaluator().set_description(
            "energy-time cost"
        )
        self._add_capture(leg, p_WT)
        self._add_clearance(leg)
        return leg

    def _add_capture(self, leg, p_WT) -> None:
        s, knots = self.scenario, self.scenario.solver.knots
        first = cone_first_knot(knots, s.capture.final_approach_fraction)
        poses = np.concatenate([leg.state(k)[:3] for k in range(first, knots)])
        arrival = residuals.ArrivalResidual(self.vehicle, p_WT, knots - first)
        lower = np.zeros(arrival.num_values)
        upper = np.full(arrival.num_values, np.inf)
        upper[0] = 0.0  # capture distance is an equality
        binding = leg.prog.AddConstraint(arrival.autodiff, lower, upper, poses)
        binding.evaluator().set_description("capture distance and line-of-sight cone")
        binding.evaluator().SetGradientSparsityPattern(arrival.sparsity())

    def _add_clearance(self, leg) -> None:
        knots = self.scenario.solver.knots
        taus = residuals.clearance_fractions(self.scenario.solver.subsamples)
        for k in range(knots - 1):
            for tau in (np.append(taus, 1.0) if k == knots - 2 else taus):
                P, z = leg.position_terms(k, tau)
                keep = np.flatnonzero(np.abs(P).sum(0) > 0)
                P, z = P[:, keep], z[keep]
                for center, radius in self.circles:
                    # ||P z - c||^2 / R^2 >= 1  as  0.5 z'Qz + b'z >= 1 - c'c / R^2
                    Q = 2 * P.T @ P / radius**2
                    b = -2 * P.T @ center / radius**2
                    leg.prog.AddQuadraticConstraint(Q, b, 1 - center @ center / radius**2, np.inf, z)

    # --- extract -----------------------------------------------------------------------------
    def _extract(self, outcome, p_WT, *, iterations, wall_s, attempts) -> LegResult:
        leg, result = outcome.leg, outcome.result
        t = leg.sample_times(result)
        x = leg.states(result).T
        u = leg.inputs(result).T
        toa = float(t[-1])
        return LegResult(
            success=outcome.success,
            status=outcome.status,
            iterations=iterations,
            toa=toa,
            cost=float(result.get_optimal_cost()),
            reward=self.reward(toa) if outcome.success else 0.0,
            t=t - t[0],
            q=x[:, :3].copy(),
            v=x[:, 3:].copy(),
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


def _status_name(result) -> str:
    name = result.get_solver_details().ConvertStatusToString()
    return name.replace(" ", "_") if name else result.get_solution_result().name
