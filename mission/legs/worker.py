"""Solving legs in a worker process (a process pool's or Dask's): the function an executor runs
for a leg, with plain data in and out, and one solver kept per leg problem in each process."""

from __future__ import annotations

import socket
from collections import OrderedDict

from mission.errors import MissionError
from mission.legs.solver import TransferSolver
from mission.legs.store import problem_hash
from mission.reporting.versions import drake_version
from mission.scenario.types import Scenario

SOLVERS_PER_WORKER = 4  # leg problems a worker keeps a solver for (a campaign has many)

_solvers: OrderedDict = OrderedDict()  # problem hash -> TransferSolver, in each worker process


def solve_leg(scenario_data: dict, problem: str, start_state, target, warm_start=None):
    """Solves one leg in this process with its cached solver for the scenario's leg problem.

    Args:
        scenario_data: `Scenario.to_dict()` of the scenario (plain data).
        problem: the scenario's leg-problem hash (`mission.legs.store.problem_hash`), the solver's key.
        start_state: x0 (2n,), the vehicle's [q, v].
        target: p_WT [m].
        warm_start: the solved LegResult to start from (chosen by the cache), or None.

    Returns:
        The LegResult (a dataclass of NumPy arrays and numbers: plain data to pickle).
    """
    solver = _solvers.get(problem)
    if solver is None:
        scenario = Scenario.from_dict(scenario_data)
        _require_the_clients_problem(scenario, problem)
        solver = TransferSolver(scenario)
        _solvers[problem] = solver
        while len(_solvers) > SOLVERS_PER_WORKER:
            _solvers.popitem(last=False)
    _solvers.move_to_end(problem)
    return solver.solve(start_state, target, warm_start=warm_start)


def _require_the_clients_problem(scenario: Scenario, problem: str) -> None:
    """A worker on another machine (Dask) with another drake release or another copy of the
    model file would solve other legs under the client's key: refused, in one line."""
    if problem_hash(scenario) != problem:
        raise MissionError(
            f"worker on {socket.gethostname()}: its leg problem is not the client's (drake "
            f"{drake_version()} here, or another {scenario.spacecraft.model} file); its legs "
            "would differ: give the workers the client's drake release and model files"
        )
