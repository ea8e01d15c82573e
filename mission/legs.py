"""The leg cache: every trajectory solve of a planning run goes through here, is counted, and is
never repeated for the same start state and target."""

from __future__ import annotations

import numpy as np

from mission.scenario import Scenario
from mission.transfer import LegResult, TransferSolver

STATE_DECIMALS = 9  # start states equal to 1e-9 are the same start state


class LegCache:
    """Solves legs through a TransferSolver, once per (start state, target id).

    Attributes:
        solves: distinct legs solved (the paper's "trajectory verifications").
        failures: the legs that did not succeed, with their solver status.
    """

    def __init__(self, scenario: Scenario, solver: TransferSolver | None = None):
        self.scenario = scenario
        self.solver = solver or TransferSolver(scenario)
        self._legs: dict[tuple[bytes, int], LegResult] = {}
        self.failures: list[LegResult] = []
        self.solve_wall_s = 0.0
        self.on_solve = None  # optional callback(leg) after each new solve (progress bars)

    @property
    def solves(self) -> int:
        return len(self._legs)

    @staticmethod
    def key(start_state, target_id: int) -> tuple[bytes, int]:
        rounded = np.round(np.asarray(start_state, float), STATE_DECIMALS) + 0.0  # no -0.0
        return rounded.tobytes(), int(target_id)

    def contains(self, start_state, target_id: int) -> bool:
        return self.key(start_state, target_id) in self._legs

    def solve(self, start_state, target_id: int) -> LegResult:
        key = self.key(start_state, target_id)
        if key not in self._legs:
            target = self.scenario.task(target_id).position
            self._store(key, self.solver.solve(start_state, target))
        return self._legs[key]

    def solve_many(self, requests) -> list[LegResult]:
        """Solves independent legs [(start state, target id), ...]; returns them in order.

        The seam for parallel execution: the requests of one batch do not depend on each other,
        so an executor may solve the new ones anywhere. Here they are solved one after another.
        Requests already solved (or repeated within the batch) are not solved again.
        """
        return [self.solve(start, target) for start, target in requests]

    def add(self, start_state, target_id: int, leg: LegResult) -> None:
        """Stores a leg solved elsewhere (a worker process) as if solved here."""
        key = self.key(start_state, target_id)
        if key not in self._legs:
            self._store(key, leg)

    def _store(self, key, leg: LegResult) -> None:
        self._legs[key] = leg
        self.solve_wall_s += leg.wall_s
        if not leg.success:
            self.failures.append(leg)
        if self.on_solve is not None:
            self.on_solve(leg)
