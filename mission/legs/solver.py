"""One transfer ("leg"): collocation of the vehicle's MultibodyPlant, solved by IPOPT, verified
against the plant.

The problem is docs/method.md, section 2 (planar) and section 10 (spatial): from a given state to
zero velocity at the capture pose of a target, with the line-of-sight cone over the final
approach, obstacle clearance at the nodes and between them, input, velocity, workspace and
duration bounds, minimising J = int (u'u + w_T) dt.

Build, solve, verify and extract are kept apart: the program is assembled by
`mission.legs.program` on the scenario's transcription (`mission.legs.transcriptions`: Hermite-
Simpson or Radau, with the dynamics strategy of the vehicle's transfer model), its constraint
families are chosen and grown lazily by `mission.legs.active_set`, IPOPT runs through
`mission.legs.ipopt`, every solution is checked against the plant by `mission.legs.check` and
re-solved on a refined mesh where the plant misses it (section 14.2), and `_extract` makes the
`LegResult`. This module holds the retries: a warm start from a solved leg when one is given
(`mission.legs.warm`), then the initial guesses of RETRY_VARIANTS (`mission.legs.guess`).
Everything specific to a vehicle comes from the vehicle object (`mission.vehicles.base`).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import numpy as np

from mission.legs.active_set import ActiveSet, families
from mission.legs.check import LegCheck, LegChecker
from mission.legs.guess import Guess, make_guess
from mission.legs.ipopt import make_ipopt, run_ipopt, status_name
from mission.legs.program import LegProgramBuilder
from mission.legs.result import LegResult
from mission.legs.transcriptions import transcription_class
from mission.legs.warm import warm_guess
from mission.scenario.types import Scenario
from mission.vehicles.registry import make_vehicle

# Retry policy: (detour side, heading offset in 30-degree steps) for attempts 1, 2, 3, ...
RETRY_VARIANTS = [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1)]
MAX_ROUNDS = 6  # solves per attempt; each adds what the lazy active set found violated
CHECK_FAILED = "Independent_check_failed"  # the status prefix of a leg the plant keeps missing


class TransferSolver:
    """Solves legs of one scenario. Deterministic: the same start state, target and warm start
    give the same leg.

    Example:
        solver = TransferSolver(load_scenario("table1"))
        leg = solver.solve(solver.start_state(), target=scenario.task(5).position)
    """

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.vehicle = make_vehicle(scenario)
        self.plant, self.plant_context = self.vehicle.make_transfer_plant()
        self.model = self.vehicle.transfer_model(self.plant, self.plant_context)
        self.transcription = transcription_class(scenario.solver.transcription)
        self.dynamics = self.transcription.dynamics_strategy(self.model)
        self.circles = [
            (np.asarray(o.center, float), scenario.keep_out_radius(o)) for o in scenario.obstacles
        ]
        self.active_set = ActiveSet(self.vehicle, self.circles, scenario.solver)
        self.programs = LegProgramBuilder(
            scenario, self.vehicle, self.transcription, self.dynamics, self.circles
        )
        self.checker = LegChecker(scenario.to_dict())
        self.ipopt = make_ipopt()

    def start_state(self) -> np.ndarray:
        start = self.scenario.start
        return self.vehicle.rest_state(start.position, start.attitude)

    def reward(self, toa: float) -> float:
        return self.scenario.reward.R * math.exp(-self.scenario.reward.alpha * toa)

    def solve(self, x0, target, *, warm_start: LegResult | None = None) -> LegResult:
        """Solves the leg from state x0 to the capture of the target point p_WT, and verifies it.

        Tries `warm_start` (a solved leg, moved to x0 and p_WT by `mission.legs.warm`) when given,
        then the guesses of RETRY_VARIANTS, until one succeeds and passes the independent check
        or `scenario.solver.attempts` are spent. Never raises for an infeasible leg: the result
        has success = False and the solver's (or the check's) status.

        Raises:
            ValueError: x0 is not a finite state [q, v] of the vehicle, or the target not a
                finite point of its position dimensions (Drake would abort the process).
        """
        x0 = np.asarray(x0, float)
        p_WT = np.asarray(target, float)
        vehicle = self.vehicle
        if x0.shape != (2 * vehicle.num_positions,) or not np.all(np.isfinite(x0)):
            raise ValueError(
                f"x0: expected a finite state [q, v] of {2 * vehicle.num_positions} numbers, "
                f"got {x0.tolist()}"
            )
        if p_WT.shape != (vehicle.position_dims,) or not np.all(np.isfinite(p_WT)):
            raise ValueError(
                f"target: expected a finite point of {vehicle.position_dims} coordinates [m], "
                f"got {p_WT.tolist()}"
            )
        started = time.perf_counter()
        iterations, attempt, last = 0, 0, None
        for kind, guess in self._guesses(x0, p_WT, warm_start):
            attempt += 1
            outcome = self._solve_once(
                x0, p_WT, guess, self.transcription.initial_mesh(self.scenario.solver)
            )
            if outcome.success:
                outcome = self._verified(x0, p_WT, outcome)
            iterations += outcome.iterations
            last = outcome
            last.guess = kind
            if outcome.success:
                break
        wall = time.perf_counter() - started
        return self._extract(last, p_WT, iterations=iterations, wall_s=wall, attempts=attempt)

    # --- guesses -----------------------------------------------------------------------------
    def _guesses(self, x0, p_WT, warm_start):
        settings = self.scenario
        count = settings.solver.attempts
        if warm_start is not None and warm_start.success:
            yield "warm", warm_guess(self.vehicle, warm_start, x0, p_WT, settings.solver.knots)
            count -= 1
        for side, turn in RETRY_VARIANTS[: max(count, 0)]:
            yield (
                "cold",
                make_guess(
                    self.vehicle,
                    x0,
                    p_WT,
                    self.circles,
                    knots=settings.solver.knots,
                    time_weight=settings.cost.time_weight,
                    duration_bounds=settings.bounds.duration,
                    side=side,
                    turn=turn,
                ),
            )

    # --- build and solve ---------------------------------------------------------------------
    def _solve_once(self, x0, p_WT, guess: Guess, mesh, active=None):
        """Solves on `mesh` with the lazily grown constraint set until the solution satisfies all
        of it; the first program starts from the guess, each re-solve from the last solution."""
        active = self.active_set.initial(guess) if active is None else active
        iterations, previous = 0, None
        for _ in range(MAX_ROUNDS):
            leg = self.programs.build(x0, p_WT, guess.duration, active, mesh)
            if previous is None:
                leg.set_initial_guess(guess.t, guess.x, guess.u)
            else:  # same mesh and nominal duration: the same variables, in the same order
                leg.prog.SetInitialGuessForAllVariables(previous.get_x_val())
            result, count = run_ipopt(self.ipopt, leg.prog, self.scenario.solver)
            iterations += count
            outcome = _Outcome(leg, result, result.is_success(), status_name(result), iterations)
            outcome.mesh, outcome.active = mesh, active
            if not outcome.success:
                return outcome
            x = leg.states(result)
            states = functools.partial(leg.path_states, mesh, leg.sample_times(result), x)
            missing = self.active_set.violated(x, leg.inputs(result), active, states)
            if not missing:
                return outcome
            active, previous = active | missing, result
        outcome.success, outcome.status = False, "Constraints_still_violated_after_re-solves"
        return outcome

    # --- verify and refine -------------------------------------------------------------------
    def _verified(self, x0, p_WT, outcome):
        """Checks the solution against the plant; re-solves it on a refined mesh (from the last
        solution) while the plant misses it, at most `solver.refinements` times."""
        total = outcome.iterations
        for refinement in range(self.scenario.solver.refinements + 1):
            record = self._record(outcome)
            check = self.checker.check(record, x0, p_WT)
            outcome.check, outcome.refinements, outcome.iterations = check, refinement, total
            if check.passed:
                return outcome
            if refinement == self.scenario.solver.refinements:
                break
            defects = self.checker.local_defects(record["t"], record["q"], record["v"], record["u"])
            mesh = self.transcription.refined_mesh(outcome.mesh, defects)
            start = Guess(
                duration=record["toa"],
                t=record["t"],
                x=np.hstack([record["q"], record["v"]]).T,
                u=record["u"].T,
                heading=None,
            )
            again = self._solve_once(x0, p_WT, start, mesh, families(outcome.active))
            total += again.iterations
            again.check, again.refinements, again.iterations = check, refinement + 1, total
            if not again.success:
                return again
            outcome = again
        outcome.success = False
        outcome.status = f"{CHECK_FAILED}: {check.failures[0]}"
        return outcome

    def _record(self, outcome) -> dict:
        """The solution as a leg record (physical samples from t = 0), what the check reads."""
        leg, result = outcome.leg, outcome.result
        t = leg.sample_times(result)
        x, u = leg.states(result).T, leg.inputs(result).T
        toa, nq = float(t[-1]), self.vehicle.num_positions
        t = t - t[0]
        return {
            "t": t,
            "q": x[:, :nq].copy(),
            "v": x[:, nq:].copy(),
            "u": u.copy(),
            "toa": toa,
            "cost": leg.recorded_cost(result, t, u, self.scenario.cost.time_weight),
            "reward": self.reward(toa),
        }

    # --- extract -----------------------------------------------------------------------------
    def _extract(self, outcome, p_WT, *, iterations, wall_s, attempts) -> LegResult:
        record = self._record(outcome)
        check = outcome.check.to_dict() if outcome.check is not None else {}
        return LegResult(
            success=outcome.success,
            status=outcome.status,
            iterations=iterations,
            toa=record["toa"],
            cost=record["cost"],
            reward=record["reward"] if outcome.success else 0.0,
            t=record["t"],
            q=record["q"],
            v=record["v"],
            u=record["u"],
            wall_s=wall_s,
            attempts=attempts,
            target=p_WT,
            guess=outcome.guess,
            refinements=outcome.refinements,
            check=check,
        )


@dataclass
class _Outcome:
    leg: object  # the Transcription the result belongs to
    result: object
    success: bool
    status: str
    iterations: int
    mesh: object = None
    active: frozenset = frozenset()
    check: LegCheck | None = None
    refinements: int = 0
    guess: str = "cold"
