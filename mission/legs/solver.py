"""One transfer ("leg"): Hermite-Simpson collocation of the vehicle's MultibodyPlant, solved by IPOPT.

The problem is docs/method.md, section 2 (planar) and section 10 (spatial): from a given state to
zero velocity at the capture pose of a target, with the line-of-sight cone over the final approach, obstacle clearance at knots and between them,
input, velocity, workspace and duration bounds, minimising J = int (u'u + w_T) dt.

Build, solve and extract are kept apart: the program is assembled by `mission.legs.program`
(the transcription, time-scaled Hermite-Simpson with the dynamics strategy of the vehicle's
transfer model, is `mission.legs.transcription`), its constraint families are chosen and grown
lazily by `mission.legs.active_set`, IPOPT runs through `mission.legs.ipopt`, and `_extract` makes
the `LegResult`. This module holds the retries: the initial guesses tried in turn
(`mission.legs.guess`, RETRY_VARIANTS), a warm start from a nearby solved leg, and the re-solves
of the lazy active set. Everything specific to a vehicle comes from the vehicle object
(`mission.vehicles.base`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from mission.legs.active_set import ActiveSet
from mission.legs.guess import Guess, consistent_trajectory, make_guess
from mission.legs.ipopt import make_ipopt, run_ipopt, status_name
from mission.legs.program import LegProgramBuilder
from mission.legs.result import LegResult
from mission.legs.transcription import HermiteSimpson, dynamics_strategy
from mission.scenario.types import Scenario
from mission.vehicles.base import wrap_angle
from mission.vehicles.registry import make_vehicle

# Retry policy: (detour side, heading offset in 30-degree steps) for attempts 1, 2, 3, ...
RETRY_VARIANTS = [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1)]
MAX_ROUNDS = 6  # solves per attempt; each adds what the lazy active set found violated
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
        self.active_set = ActiveSet(self.vehicle, self.circles, scenario.solver)
        self.programs = LegProgramBuilder(scenario, self.vehicle, self.dynamics, self.circles)
        self.ipopt = make_ipopt()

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
        active = self.active_set.initial(guess)
        start, iterations = (guess.t, guess.x, guess.u, None), 0
        for _ in range(MAX_ROUNDS):
            leg = self.programs.build(x0, p_WT, guess.duration, active)
            leg.set_initial_guess(*start)
            result, count = run_ipopt(self.ipopt, leg.prog, self.scenario.solver)
            iterations += count
            status = status_name(result)
            if not result.is_success():
                return _Outcome(leg, result, False, status, iterations)
            start = (
                leg.sample_times(result),
                leg.states(result),
                leg.inputs(result),
                leg.accelerations(result),
            )
            missing = self.active_set.violated(*start[:3], active)
            if not missing:
                return _Outcome(leg, result, True, status, iterations)
            active = active | missing
        return _Outcome(
            leg, result, False, "Constraints_still_violated_after_re-solves", iterations
        )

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
