"""The leg cache: every trajectory solve of a planning run goes through here, is counted, and is
never repeated for the same start state and target.

Behind `solve` and `solve_many` a leg comes from, in order: this cache (solved earlier in the
run), the persistent leg store (`mission.legs.store`, solved by an earlier run from the same
warm start), or a solve: here for a single leg, on the executor (`mission.execution.executor`: a
process pool or Dask) for a batch.

Warm starts (docs/method.md, section 14.3). Each new leg of a batch starts from the nearest
successful leg this cache held when the batch was submitted (`mission.legs.warm.nearest`, within
`solver.warm_radius`), never from a leg of the same batch, and the chosen leg travels with the job
as plain data. So a leg is a pure function of its start state, its target and the legs solved
before its batch, which are the same in every process and for every executor: results stay
bit-identical across worker counts. The leg store keys a leg by its warm start too (its content
hash), so a store hit is exactly the leg this run would have solved.

A stored leg is held to today's check: one whose figures come from an earlier revision of the
check (`mission.legs.check.CHECK_REVISION`) is checked again when read, and its entry rewritten
with the new figures; one that fails is reported in one warning and solved again. So a store kept
across a stronger check serves only legs that pass it, without solving again those that do.
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np

from mission.legs.check import CHECK_REVISION, check_revision
from mission.legs.result import ARRAY_FIELDS, LegResult
from mission.legs.solver import CHECK_FAILED, TransferSolver
from mission.legs.store import problem_hash
from mission.legs.warm import nearest, warm_distances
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
            It must be opened for this scenario's leg problem (ValueError otherwise).

    Attributes:
        solves: distinct legs this cache holds (the paper's "trajectory verifications"), whether
            solved now or read from the store.
        store_hits: how many of them were read from the store.
        store_rechecked: how many of those were checked again (their check of an earlier
            revision) and served: those that passed it, and failed legs that fail it still.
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
        self.store_rechecked = 0
        self.on_solve = None  # optional callback(leg) after each new leg (progress bars)
        self._problem = None  # leg-problem hash, for the executor's workers
        if store is not None:
            self._problem = problem_hash(scenario)
            if store.problem != self._problem:  # its legs were solved under other bounds, ...
                raise ValueError(
                    f"store: a LegStore opened for another leg problem ({store.problem[:16]}), "
                    f"not {scenario.name!r}'s ({self._problem[:16]}); open it with this scenario"
                )
        self._candidates: list[tuple[tuple[bytes, int], LegResult]] = []  # successful legs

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
        # Warm starts from the legs known now: before any leg of this batch is added.
        warm = {key: self.warm_start(*request) for key, request in missing.items()}
        if self.store is not None:
            for key in list(missing):
                leg = self._from_store(*missing[key], warm[key])
                if leg is not None:
                    self.store_hits += 1
                    self._add(key, leg, warm=warm[key])
                    del missing[key]
        jobs = [(key, request, warm[key]) for key, request in missing.items()]
        for key, leg in self._solve_new(jobs):
            self._add(key, leg, solved=True, warm=warm[key])
        return [self._legs[key] for key in keys]

    def warm_start(self, start_state, target_id: int) -> LegResult | None:
        """The successful leg held now that is nearest to the leg from `start_state` to the task
        (mission.legs.warm), within `solver.warm_radius`; None when warm starts are off."""
        settings = self.scenario.solver
        if not settings.warm_starts or not self._candidates:
            return None
        legs = [leg for _, leg in self._candidates]
        distances = warm_distances(
            self.solver.vehicle,
            np.array([leg.start_state for leg in legs]),
            np.array([leg.target for leg in legs]),
            start_state,
            self._target(target_id),
        )
        index = nearest(distances, [key for key, _ in self._candidates], settings.warm_radius)
        return None if index is None else legs[index]

    def add(self, start_state, target_id: int, leg: LegResult, warm_start=None) -> None:
        """Stores a leg solved elsewhere (from `warm_start`, a leg or None) as if solved here."""
        key = self.key(start_state, target_id)
        if key not in self._legs:
            self._add(key, leg, solved=True, warm=warm_start)

    # --- pieces ------------------------------------------------------------------------------
    def _target(self, target_id: int) -> np.ndarray:
        return np.asarray(self.scenario.task(target_id).position, float)

    def _store_key(self, start_state, target_id: int) -> tuple[list[float], list[float]]:
        rounded = np.round(np.asarray(start_state, float), STATE_DECIMALS) + 0.0
        return rounded.tolist(), self._target(target_id).tolist()

    def _from_store(self, start_state, target_id: int, warm) -> LegResult | None:
        start_key, target = self._store_key(start_state, target_id)
        warm_id = leg_id(warm)
        leg = self.store.load(start_key, target, warm=warm_id)
        if leg is None:
            return None
        reward = self.solver.reward(leg.toa) if leg.success else 0.0  # this scenario's R, alpha
        leg = dataclasses.replace(leg, reward=reward)
        if check_revision(leg.check) < CHECK_REVISION and (
            leg.success or leg.status.startswith(CHECK_FAILED)
        ):
            leg = self._checked_again(leg, start_key, target, warm_id)
        return leg

    def _checked_again(self, leg: LegResult, start_key, target, warm_id) -> LegResult | None:
        """A stored leg whose check is of an earlier revision, held to today's: the leg a solve
        now would give (a stronger check only adds failures, so a leg that passes it was
        accepted at the same attempt and refinement), its entry rewritten; None (reported, solved
        again) for a success that fails it. A leg that failed the check keeps failing it; its
        status names today's first failure, as a solve now would."""
        # From the leg's own first knot: the rewrite depends on the entry alone, not on a
        # reader's start state within the key's rounding.
        check = self.solver.checker.check(leg.to_dict(), leg.start_state, leg.target)
        if leg.success and not check.passed:
            reason = f"fails today's check ({check.failures[0]})"
            return self.store.reject(start_key, target, reason, warm=warm_id)
        changes = {"check": check.to_dict()}
        if not leg.success and check.failures:
            changes["status"] = f"{CHECK_FAILED}: {check.failures[0]}"
        leg = dataclasses.replace(leg, **changes)
        self.store.save(start_key, target, leg, warm=warm_id)
        self.store_rechecked += 1
        return leg

    def _solve_new(self, jobs):
        """Yields (key, leg) for [(key, (start, target id), warm start), ...], on the executor if
        a batch."""
        if len(jobs) <= 1 or not getattr(self.executor, "remote", False):
            for key, (start, target), warm in jobs:
                yield key, self.solver.solve(start, self._target(target), warm_start=warm)
            return
        if self._problem is None:
            self._problem = problem_hash(self.scenario)
        data = self.scenario.to_dict()
        arguments = [
            (data, self._problem, start, self._target(t), warm) for _, (start, t), warm in jobs
        ]
        for index, leg in self.executor.map(solve_leg, arguments):  # as they complete
            yield jobs[index][0], leg

    def _add(self, key, leg: LegResult, *, solved: bool = False, warm=None) -> None:
        self._legs[key] = leg
        if solved:
            self.solve_wall_s += leg.wall_s
            if self.store is not None:
                start = np.frombuffer(key[0], dtype=float)
                self.store.save(*self._store_key(start, key[1]), leg, warm=leg_id(warm))
        if leg.success:
            self._candidates.append((key, leg))
        else:
            self.failures.append(leg)
        if self.on_solve is not None:
            self.on_solve(leg)


def leg_id(leg: LegResult | None) -> str:
    """A content hash of a leg (its target and samples), "cold" for no leg: what a warm-started
    leg depends on besides its start state and target."""
    if leg is None:
        return "cold"
    digest = hashlib.sha256(np.asarray(leg.target, float).tobytes())
    for name in ARRAY_FIELDS:
        digest.update(np.ascontiguousarray(getattr(leg, name), dtype=float).tobytes())
    return digest.hexdigest()
