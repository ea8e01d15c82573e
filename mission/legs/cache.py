"""The leg cache: every trajectory solve of a planning run goes through here, is counted, and is
never repeated for the same start state and target.

Behind `solve` and `solve_many` a leg comes from, in order: this cache (solved earlier in the
run), the persistent leg store (`mission.legs.store`, solved by an earlier run), or a solve: here for
a single leg, on the executor (`mission.execution.executor`: a process pool or Dask) for a batch.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mission.legs.result import LegResult
from mission.legs.solver import TransferSolver
from mission.legs.store import problem_hash
from mission.legs.worker import solve_leg
from mission.scenario.types import Scenario

STATE_DECIMALS = 9  # start states equal to 1e-9 are the same start state


class LegCache:
    """Solves legs through a TransferSolver, once per (start state, target id).

    Args:
        scenario: the mission whose legs are solved.
        solver: the in-process solver (a new TransferSolver(scenario) when None).
        executor: where batches of new legs are solved (`mission.execution.executor`); in this process,
            one after another, when None.
        store: the persistent LegStore to read legs from and write new ones to; none when None.

    Attributes:
        solves: distinct legs this cache holds (the paper's "trajectory verifications"), whether
            solved now or read from the store.
        store_hits: how many of them were read from the store.
        failures: the legs that did not succeed, with their solver status.
        solve_wall_s: wall time of the legs solved now (the store's legs cost nothing) [s].
    """

    def __init__(
        self, scenario: Scenario, solver: TransferSolver | None = None, *, executor=None, store=None
    ):
        self.scenario = scenario
        self.solver = solver or TransferSolver(scenario)
        self.executor = executor
        self.store = store
        self._legs: dict[tuple[bytes, int], LegResult] = {}
        self.failures: list[LegResult] = []
        self.solve_wall_s = 0.0
        self.store_hits = 0
        self.on_solve = None  # optional callback(leg) after each new leg (progress bars)
        self._problem = None  # leg-problem hash, for the executor's workers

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
        """The leg from `start_state` to the capture of task `target_id`."""
        return self.solve_many([(start_state, target_id)])[0]

    def solve_many(self, requests) -> list[LegResult]:
        """Solves independent legs [(start state, target id), ...]; returns them in order.

        The requests of one batch do not depend on each other, so the new ones are solved on the
        executor, anywhere. Requests already held, in the store, or repeated within the batch are
        not solved again.
        """
        requests = [(np.asarray(start, float), int(target)) for start, target in requests]
        keys = [self.key(start, target) for start, target in requests]
        missing: dict[tuple[bytes, int], tuple[np.ndarray, int]] = {}
        for key, request in zip(keys, requests):
            if key not in self._legs and key not in missing:
                missing[key] = request
        if self.store is not None:
            for key in list(missing):
                leg = self._from_store(*missing[key])
                if leg is not None:
                    self.store_hits += 1
                    self._add(key, leg)
                    del missing[key]
        for key, leg in self._solve_new(list(missing.items())):
            self._add(key, leg, solved=True)
        return [self._legs[key] for key in keys]

    def add(self, start_state, target_id: int, leg: LegResult) -> None:
        """Stores a leg solved elsewhere as if solved here."""
        key = self.key(start_state, target_id)
        if key not in self._legs:
            self._add(key, leg, solved=True)

    # --- pieces ------------------------------------------------------------------------------
    def _target(self, target_id: int) -> np.ndarray:
        return np.asarray(self.scenario.task(target_id).position, float)

    def _store_key(self, start_state, target_id: int) -> tuple[list[float], list[float]]:
        rounded = np.round(np.asarray(start_state, float), STATE_DECIMALS) + 0.0
        return rounded.tolist(), self._target(target_id).tolist()

    def _from_store(self, start_state, target_id: int) -> LegResult | None:
        leg = self.store.load(*self._store_key(start_state, target_id))
        if leg is None:
            return None
        reward = self.solver.reward(leg.toa) if leg.success else 0.0  # this scenario's R, alpha
        return dataclasses.replace(leg, reward=reward)

    def _solve_new(self, jobs):
        """Yields (key, leg) for [(key, (start, target id)), ...], on the executor if a batch."""
        if len(jobs) <= 1 or not getattr(self.executor, "remote", False):
            for key, (start, target) in jobs:
                yield key, self.solver.solve(start, self._target(target))
            return
        if self._problem is None:
            self._problem = problem_hash(self.scenario)
        data = self.scenario.to_dict()
        arguments = [(data, self._problem, start, self._target(t)) for _, (start, t) in jobs]
        for index, leg in self.executor.map(solve_leg, arguments):  # as they complete
            yield jobs[index][0], leg

    def _add(self, key, leg: LegResult, *, solved: bool = False) -> None:
        self._legs[key] = leg
        if solved:
            self.solve_wall_s += leg.wall_s
            if self.store is not None:
                start = np.frombuffer(key[0], dtype=float)
                self.store.save(*self._store_key(start, key[1]), leg)
        if not leg.success:
            self.failures.append(leg)
        if self.on_solve is not None:
            self.on_solve(leg)
