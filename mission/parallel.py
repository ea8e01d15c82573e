"""Tensor entries solved in a process pool: the chains of one length are independent given the
chains one shorter, so they are solved level by level, each level spread over the workers."""

from __future__ import annotations

import multiprocessing
import sys
from concurrent.futures import ProcessPoolExecutor

from mission.scenario import Scenario
from mission.transfer import TransferSolver

_solver: TransferSolver | None = None  # one per worker process


def _start_worker(scenario: Scenario) -> None:
    global _solver
    _solver = TransferSolver(scenario)


def _solve(job):
    start_state, target_id = job
    return _solver.solve(start_state, _solver.scenario.task(target_id).position)


def compute_chains_in_parallel(tensors, chains, workers: int, *, progress: bool = False) -> None:
    """Computes `chains` (and their prefixes) into `tensors` with `workers` processes."""
    from mission.planner import _progress

    cache = tensors.cache
    bar = _progress(progress, "tensor (parallel)", total=len(chains))
    # spawn, not fork: IPOPT's linear solver uses OpenMP, whose runtime does not survive a fork.
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_start_worker,
                             initargs=(cache.scenario,)) as pool:
        for length in sorted({len(c) for c in chains}):
            level = [c for c in chains if len(c) == length]
            jobs, seen = [], set()
            for chain in level:
                start = tensors.state_of(chain[:-1])
                target = tensors.task_ids[chain[-1] - 1]
                key = cache.key(start, target)
                if not cache.contains(start, target) and key not in seen:
                    seen.add(key)
                    jobs.append((start, target))
            for (start, target), leg in zip(jobs, pool.map(_solve, jobs)):
                cache.add(start, target, leg)
            for chain in level:
                tensors.compute(chain)  # all cache hits now
                bar.update(1)
    bar.close()
    sys.stderr.flush()
