"""Where independent work runs: in this process, in a local process pool, or on Dask distributed.

Every executor has the same two calls:

    executor.map(function, argument_tuples)  -> iterator of (index, result), in completion order
    executor.close()
    executor.workers, executor.remote (whether items run in other processes), executor.description

and is a context manager (`with make_executor(workers=2) as executor: ...` closes it).

`close()` after a `map` that was consumed to its end shuts the workers down; after one that was
left early (Ctrl-C, SIGTERM, an error in the caller), the items still queued are cancelled and the
workers still busy are terminated at once, not waited for: a campaign's layout may run for
minutes. The pool's and the LocalCluster's worker processes ignore SIGINT: Ctrl-C in a terminal
reaches the whole process group, and the process that started the workers stops them (no worker
prints a traceback, none is left behind).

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
import re
import signal
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from mission.number_kinds import is_integer
from mission.wording import counted

RETRIES = 2  # extra tries of an item whose worker died (pool) or whose task failed (Dask)
STOP_TIMEOUT = 5.0  # a terminated worker gets this long to exit before it is killed [s]
BUSY_TIMEOUT = 1.0  # a Dask worker still running a task we no longer want gets this long [s]


def check_workers(workers) -> None:
    """A count of worker processes: an integer >= 1 (ValueError naming `workers` otherwise)."""
    if not is_integer(workers) or workers < 1:
        raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")


class _Closing:
    """`with executor:` closes it on leaving the block."""

    def __enter__(self):
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


class SerialExecutor(_Closing):
    """Runs every item in this process, in order."""

    workers = 1
    remote = False  # LegCache solves its batches in its own solver
    description = "serial"

    def map(self, function: Callable, items: Iterable[tuple]) -> Iterator[tuple[int, object]]:
        for index, arguments in enumerate(items):
            yield index, function(*arguments)

    def close(self) -> None:
        pass


class PoolExecutor(_Closing):
    """A local pool of `workers` spawned processes, started on first use and kept until close.

    A worker that dies (killed, out of memory) breaks the pool; the pool is then restarted and
    every item not finished yet is submitted again, up to RETRIES times per break.
    """

    def __init__(self, workers: int):
        check_workers(workers)
        self.workers = workers
        self.remote = True
        self.description = f"{workers} local processes"
        self._pool: ProcessPoolExecutor | None = None
        self._futures: dict = {}  # of the running map: future -> index, until yielded
        self.restarts = 0  # pools replaced after a worker died

    def map(self, function: Callable, items: Iterable[tuple]) -> Iterator[tuple[int, object]]:
        if self._futures:  # a map left early (a notebook cell interrupted): its work goes first
            self._futures = {}
            self._terminate()
        pending = dict(enumerate(items))
        breaks = 0
        while pending:
            try:
                futures = self._futures = {}
                for i, args in pending.items():
                    futures[self._submit(function, args)] = i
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
        """Shuts the workers down; terminates them when a map was left with items unfinished."""
        if self._futures:
            self._futures = {}
            self._terminate()
        self._shutdown()

    def _terminate(self) -> None:
        pool, self._pool = self._pool, None
        if pool is not None:
            _terminate_pool(pool)


def _spawn_pool(workers: int) -> ProcessPoolExecutor:
    # spawn, not fork: IPOPT's linear solver uses OpenMP, whose runtime does not survive a fork.
    context = multiprocessing.get_context("spawn")
    # OMP_NUM_THREADS is read by each worker's OpenMP runtime at its start.
    with _environment(OMP_NUM_THREADS="1"), _children_ignore_sigint():
        pool = ProcessPoolExecutor(workers, mp_context=context)
        try:  # start the workers now, inside the environment (the pool starts them lazily)
            for future in [pool.submit(os.getpid) for _ in range(workers)]:
                future.result()
        except BaseException:  # interrupted while they start
            _terminate_pool(pool)
            raise
    return pool


def _terminate_pool(pool: ProcessPoolExecutor) -> None:
    """Stops the pool's workers now: SIGTERM, then SIGKILL after STOP_TIMEOUT."""
    # ProcessPoolExecutor has no public way to stop busy workers before Python 3.14.
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for process in processes:
        process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)  # its manager thread sees the workers gone
    for process in processes:
        process.join(STOP_TIMEOUT)
        if process.is_alive():
            process.kill()
            process.join()


@contextlib.contextmanager
def _children_ignore_sigint():
    """Processes started within the block ignore SIGINT (they inherit SIG_IGN); a SIGINT that
    arrives meanwhile waits, blocked, for this process's own handler after the block."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:  # (None: a handler installed outside Python; Python's own is the best guess)
        signal.signal(signal.SIGINT, signal.default_int_handler if handler is None else handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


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


class DaskExecutor(_Closing):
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
        self._scratch = None  # the LocalCluster's worker directories, removed on close
        self._futures: list = []  # of the running map, until yielded
        self.remote = True
        if address is None:
            # Dask leaves a worker's lock file behind when the worker is terminated (an
            # interrupt of a busy worker): a folder of this run's own, removed once they stop
            self._scratch = tempfile.TemporaryDirectory(prefix="mission-dask-")
            with _children_ignore_sigint():  # its worker processes: Ctrl-C is for this one
                self._cluster = LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",  # scheduler and workers on localhost only
                    dashboard_address="127.0.0.1:0",  # its HTTP server on a free local port
                    silence_logs=logging.ERROR,
                    local_directory=self._scratch.name,
                )
            try:
                self._client = Client(self._cluster)
                from mission.execution.dask_logs import QuietHeartbeats

                self._client.register_plugin(QuietHeartbeats())  # no traceback at shutdown
            except BaseException:  # interrupted, or the scheduler unreachable: no orphans
                self._cluster.close(timeout=STOP_TIMEOUT)
                self._scratch.cleanup()
                raise
            self.description = f"Dask LocalCluster, {counted(workers, 'worker')}"
        else:
            self._client = Client(address, timeout=10)
            self.description = f"Dask scheduler {address}"
        self.workers = max(1, len(self._client.scheduler_info(n_workers=-1)["workers"]))

    @property
    def client(self):
        return self._client

    def map(self, function: Callable, items: Iterable[tuple]) -> Iterator[tuple[int, object]]:
        from distributed import as_completed

        if self._futures:  # a map left early: its tasks are not wanted any more
            self._client.cancel(self._futures, force=True)
        items = list(items)
        if not items:
            return
        futures = self._futures = [
            self._client.submit(function, *arguments, pure=False, retries=RETRIES)
            for arguments in items
        ]
        index_of = {future.key: index for index, future in enumerate(futures)}
        for count, (future, result) in enumerate(as_completed(futures, with_results=True), 1):
            if count == len(futures):
                self._futures = []
            yield index_of[future.key], result

    def close(self) -> None:
        """Closes the client, and the LocalCluster this executor started (its workers stop, busy
        or not); the tasks of a map left early are cancelled first."""
        left_early, self._futures = self._futures, []
        if left_early:
            self._client.cancel(left_early, force=True)
            if self._cluster is not None:  # its busy workers: terminated after BUSY_TIMEOUT
                nannies = list(self._cluster.workers.values())
                self._cluster.sync(_close_nannies, nannies, BUSY_TIMEOUT)
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._scratch.cleanup()


async def _close_nannies(nannies, timeout: float) -> None:
    """Closes a LocalCluster's nannies, each terminating its worker process after `timeout`."""
    import asyncio

    await asyncio.gather(
        *(nanny.close(timeout=timeout) for nanny in nannies), return_exceptions=True
    )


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
    if spec.startswith("tcp://"):
        problem = _scheduler_address_problem(spec)
        if problem:
            raise ValueError(f"--dask {spec}: {problem}")
        return spec, 0
    raise ValueError(f"--dask {spec}: expected local, local:N or tcp://HOST:PORT")


def _scheduler_address_problem(spec: str) -> str | None:
    """What is wrong with a `tcp://HOST:PORT` spec, or None: a port out of 1..65535 was taken
    before, and the client then waited 10 s for a scheduler there."""
    host, colon, port = spec.removeprefix("tcp://").rpartition(":")
    if not colon or not port:
        return "expected tcp://HOST:PORT, the port is missing"
    if not host:
        return "expected tcp://HOST:PORT, the host is missing"
    if ":" in host:
        return "expected tcp://HOST:PORT, a single colon before the port"
    if not re.fullmatch(r"[0-9]+", port) or not 1 <= int(port) <= 65535:
        return f"the port must be a number in 1..65535, got {port}"
    return None


def usable_cpus() -> int:
    """The CPUs this process may run on: its affinity (taskset, a batch scheduler's cgroup
    share) where the system gives it, else the machine's count; the notebooks' worker count."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def make_executor(*, workers: int = 1, dask: str | None = None):
    """The executor for command-line flags `--workers N` and `--dask SPEC` (Dask wins).

    Raises:
        ValueError: workers not an integer >= 1, or a `dask` that is no such spec.
    """
    check_workers(workers)
    if dask is not None and not isinstance(dask, str):
        raise ValueError(f"dask: expected local, local:N or tcp://HOST:PORT, got {dask!r}")
    if dask is not None:
        address, count = parse_dask(dask)
        return DaskExecutor(address, count or workers)
    if workers > 1:
        return PoolExecutor(workers)
    return SerialExecutor()
