"""Tensor entries solved in a process pool: the chains of one length are independent given the
chains one shorter, so they are solved level by level, each level spread over the workers."""

from __future__ import annotations

import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor

from mission.progress import progress_bar
from mission.scenario import Scenario
from mission.transfer import TransferSolver

_solver: TransferSolver | None = None  # one per worker process


def _start_worker(scenario: Scenario) -> None:
    global _solver
    _solver = TransferSolver(scenario)


def _solve(job):
    start_state, target_id = job
    return _solver.solve(start_state, _solver.scenario.task(target_id).position)


def _compute_level(tensors, level, pool, bar) -> None:
    """Solves the distinct legs of one chain length in the pool, then stores them as entries."""
    cache = tensors.cache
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


def compute_chains_in_parallel(tensors, chains, workers: int, *, progress: bool = False) -> None:
    """Computes `chains` (and their prefixes) into `tensors` with `workers` processes."""
    cache = tensors.cache
    bar = progress_bar(progress, "tensor (parallel)", total=len(chains))
    # spawn, not fork: IPOPT's linear solver uses OpenMP, whose runtime does not survive a fork.
    # One OpenMP thread per worker: N workers x N spinning OpenMP threads on N cores ran no faster
    # than one process (measured: 2 workers, 1.03x).
    context = multiprocessing.get_context("spawn")
    saved = os.environ.get("OMP_NUM_THREADS")
    os.environ["OMP_NUM_THREADS"] = "1"  # read by each worker's OpenMP runtime when it starts
    try:
        with ProcessPoolExecutor(workers, mp_context=context, initializer=_start_worker,
                                 initargs=(cache.scenario,)) as pool:
            for length in sorted({len(c) for c in chains}):
                _compute_level(tensors, [c for c in chains if len(c) == length], pool, bar)
    finally:
        if saved is None:
            os.environ.pop("OMP_NUM_THREADS", None)
        else:
            os.environ["OMP_NUM_THREADS"] = saved
    bar.close()
    sys.stderr.flush()
