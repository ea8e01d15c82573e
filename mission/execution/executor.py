"""Where independent work runs: in this process, in a local process pool, or on Dask distributed.

Every executor has the same two calls:

    executor.map(function, argument_tuples)  -> iterator of (index, result), in completion order
    executor.close()
    executor.workers, executor.remote (whether items run in other processes), executor.description

`function` must be a module-level function (it is sent by reference) and its arguments and result
plain, picklable data. Drake objects never cross a process boundary (a MathematicalProgram cannot
be pickled): a leg is sent as the scenario's plain data and the leg's (start state, target), and
each worker process rebuilds and keeps one TransferSolver per leg problem
(`mission.legs.worker.solve_leg`).

    SerialExecutor()                 in this process, one item after another
    PoolExecutor(workers)            a spawn-context process pool; a worker that dies is replaced
                                     and its unfinished items are resubmitted
    DaskExecutor(address, workers)   a Dask LocalCluster (address None) or a running scheduler
                                     (tcp://HOST:PORT); Dask reschedules the tasks of a worker that
                                     dies on another one (`retries` more times if they fail)

Worker processes run IPOPT's OpenMP runtime with one thread (OMP_NUM_THREADS=1, Dask's nanny does
the same by default): N workers with N spinning OpenMP threads each ran no faster than one process.
The results do not depend on it: a leg solved here and in a worker is bit-identical (tested).

A LocalCluster started from a script needs the script's work under `if __name__ == "__main__":`
(its worker processes are spawned and re-import the main module).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

RETRIES = 2  # extra tries of an item whose worker died (pool) or whose task failed (Dask)


class SerialExecutor:
    """Runs every item in this process, in order."""

    workers = 1
    remote = False  # LegCache solves its batches in its own solver
    description = "serial"

    def map(self, function: Callable, items: Iterable[tuple]) -> Iterator[tuple[int, object]]:
        for index, arguments in enumerate(items):
            yield index, function(*arguments)

    def close(self) -> None:
        pass


class PoolExecutor:
    """A local pool of `workers` spawned processes, started on first use and kept until close.

    A worker that dies (killed, out of memory) breaks the pool; the pool is then restarted and
    every item not finished yet is submitted again, up to RETRIES times per break.
    """

    def __init__(self, workers: int):
        if workers < 1:
            raise ValueError(f"workers: must be >= 1, got {workers}")
        self.workers = workers
        self.remote = True
        self.description = f"{workers} local processes"
        self._pool: ProcessPoolExecutor | None = None
        self.restarts = 0  # pools replaced after a worker died

    def map(self, function: Callable, items: Iterable[tuple]) -> Iterator[tuple[int, object]]:
        pending = dict(enumerate(items))
        breaks = 0
        while pending:
            try:
                futures = {self._submit(function, args): i for i, args in pending.items()}
                while futures:
                    done, _ = wait(futures, return_when=FIRST_COMPLETED)
                    for future in done:
                        index = futures.pop(future)
                        result = future.result()
                        del pending[index]
                        yield index, result
            except BrokenProcessPool:  # a worker died: new pool, the unfinished items again
                breaks += 1
                self._shutdown()
                self.restarts += 1
                if breaks > RETRIES:
                    raise

    def _submit(self, function, arguments):
        if self._pool is None:
            self._pool = _spawn_pool(self.workers)
        return self._pool.submit(function, *arguments)

    def _shutdown(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def close(self) -> None:
        self._shutdown()


def _spawn_pool(workers: int) -> ProcessPoolExecutor:
    # spawn, not fork: IPOPT's linear solver uses OpenMP, whose runtime does not survive a fork.
    context = multiprocessing.get_context("spawn")
    with _environment(OMP_NUM_THREADS="1"):  # read by each worker's OpenMP runtime at start
        pool = ProcessPoolExecutor(workers, mp_context=context)
        # Start the workers now, inside the environment (the pool spawns them lazily otherwise).
        for future in [pool.submit(os.getpid) for _ in range(workers)]:
            future.result()
    return pool


@contextlib.contextmanager
def _environment(**values: str):
    saved = {key: os.environ.get(key) for key in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


class DaskExecutor:
    """Dask distributed: a LocalCluster of `workers` processes, or a running scheduler's workers.

    Args:
        address: "tcp://HOST:PORT" of a running scheduler, or None for a new LocalCluster. The
            scheduler's workers must have this project installed (they import mission.execution.executor).
        workers: LocalCluster worker processes (one thread each); ignored with an address.
    """

    def __init__(self, address: str | None = None, workers: int = 2):
        import logging

        from distributed import Client, LocalCluster

        self._cluster = None
        self.remote = True
        if address is None:
            self._cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",  # scheduler and workers on localhost only
                dashboard_address="127.0.0.1:0",  # its HTTP server on a free local port
                silence_logs=logging.ERROR,
            )
            self._client = Client(self._cluster)
            self.description = f"Dask LocalCluster, {workers} workers"
        else:
            self._client = Client(address, timeout=10)
            self.description = f"Dask scheduler {address}"
        self.workers = max(1, len(self._client.scheduler_info(n_workers=-1)["workers"]))

    @property
    def client(self):
        return self._client

    def map(self, function: Callable, items: Iterable[tuple]) -> Iterator[tuple[int, object]]:
        from distributed import as_completed

        items = list(items)
        if not items:
            return
        futures = [
            self._client.submit(function, *arguments, pure=False, retries=RETRIES)
            for arguments in items
        ]
        index_of = {future.key: index for index, future in enumerate(futures)}
        for future, result in as_completed(futures, with_results=True):
            yield index_of[future.key], result

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def parse_dask(spec: str) -> tuple[str | None, int]:
    """`local`, `local:N` or `tcp://HOST:PORT` -> (address or None, LocalCluster workers).

    Raises:
        ValueError: naming the spec, when it is none of these.
    """
    if spec == "local":
        return None, 2
    if spec.startswith("local:"):
        count = spec[len("local:") :]
        if not count.isdigit() or int(count) < 1:
            raise ValueError(f"--dask {spec}: expected local:N with N >= 1 workers")
        return None, int(count)
    if spec.startswith("tcp://") and spec.rpartition(":")[2].isdigit() and spec.count(":") == 2:
        return spec, 0
    raise ValueError(f"--dask {spec}: expected local, local:N or tcp://HOST:PORT")


def make_executor(*, workers: int = 1, dask: str | None = None):
    """The executor for command-line flags `--workers N` and `--dask SPEC` (Dask wins)."""
    if dask is not None:
        address, count = parse_dask(dask)
        return DaskExecutor(address, count or workers)
    if workers > 1:
        return PoolExecutor(workers)
    return SerialExecutor()
