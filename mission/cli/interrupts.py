"""Ctrl-C and SIGTERM for every subcommand: one line `mission: interrupted`, exit 130 or 143.

`signals_as_interrupts()` turns the first SIGINT or SIGTERM into an `Interrupted` exception (a
KeyboardInterrupt, so no `except Exception` in the library swallows it) raised where the main
thread is (and that a simulation loop raises again between its chunks, should Drake's C++ drop
it from a callback: `mission.interruption`). The exception unwinds through the subcommand's
`finally` blocks, which close the executor (terminating the pool or Dask workers still busy,
`mission.execution.executor`); every leg solved before it is already in the leg store, and every
output is written atomically, so a file is either its previous version or complete. The clean-up is bounded (workers are terminated,
not waited for); a second signal during it is ignored (Ctrl-C pressed twice), a third exits at
once, without it.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading

from mission import interruption
from mission.errors import MissionError
from mission.interruption import Interrupted

SIGNALS = (signal.SIGINT, signal.SIGTERM)
MESSAGE = "mission: interrupted"
_deferring: list[bool] = []  # non-empty inside `interrupts_deferred()`


def interrupt_status(error: BaseException | None, received: list[int]) -> int | None:
    """The exit status of a command that ended with `error` (None: it returned) after the signals
    `received`: 128 + the first signal's number (130 SIGINT, 143 SIGTERM), or None when it was
    not interrupted.

    Once a signal has arrived, whatever exception ends the command counts as the interrupt: the
    exception raised in the handler can reach the command changed (pybind11 turns one raised while
    it converts a call's arguments into a TypeError), and a command that finished regardless was
    still asked to stop."""
    if received:
        return 128 + received[0]
    if isinstance(error, KeyboardInterrupt):  # not through the handler (e.g. raised by hand)
        return 128 + getattr(error, "signum", signal.SIGINT)
    return None


@contextlib.contextmanager
def signals_as_interrupts():
    """Within the block the first SIGINT or SIGTERM raises Interrupted, a second is ignored and a
    third exits at once (status 128 + its number). Yields the list of the signals received; the
    previous handlers are restored on leaving."""
    received: list[int] = []

    def handler(signum, frame):
        received.append(signum)
        if len(received) == 1:
            if _deferring:
                return  # raised when the deferring block ends
            raise Interrupted(signum)
        if len(received) == 2:
            return  # the clean-up of the first one is running
        os.write(sys.stderr.fileno(), f"{MESSAGE} (again: stopped without cleaning up)\n".encode())
        os._exit(128 + signum)

    if threading.current_thread() is not threading.main_thread():  # only it can take signals
        yield received
        return
    previous = {signum: signal.signal(signum, handler) for signum in SIGNALS}
    interruption.received = received  # for the loops whose callbacks Drake's C++ makes
    try:
        yield received
    finally:
        interruption.received = []
        for signum, old in previous.items():
            signal.signal(signum, old)


@contextlib.contextmanager
def interrupts_deferred():
    """Within the block a first SIGINT or SIGTERM (under `signals_as_interrupts`) is recorded, not
    raised; Interrupted is raised when the block ends. For code that must not be cut: pydrake's
    C++ start-up, cut by a signal, logs its whole stack before the one line."""
    _deferring.append(True)
    try:
        yield
    finally:
        _deferring.pop()
    interruption.raise_if_received()


def run_interruptibly(main, *args, on_error=None) -> int:
    """`main(*args)`'s exit status with SIGINT and SIGTERM handled as every entry point handles
    them (the `mission` command, the benchmarks): the one line `mission: interrupted` and 130 or
    143, after `main`'s `finally` blocks have closed its executors, so nothing it started is left
    running. Once a signal has arrived, whatever ends `main` counts as the interrupt
    (`interrupt_status`); any other exception goes to `on_error(error)`, which returns an exit
    status or None to let it propagate."""
    with signals_as_interrupts() as received:
        try:
            status = main(*args)
        except BaseException as error:
            interrupted = interrupt_status(error, received)
            if interrupted is not None:
                return report_interrupted(interrupted)
            handled = on_error(error) if on_error is not None else None
            if handled is None:
                raise
            return handled
        interrupted = interrupt_status(None, received)
        return int(status or 0) if interrupted is None else report_interrupted(interrupted)


def user_errors(prog: str):
    """An `on_error` for `run_interruptibly`: a `MissionError` (the user's: a bad file, field,
    argument or path) as the one line `<prog>: error: ...` and status 2, after the clean-up of
    the entry point's `finally` blocks; anything else propagates."""

    def on_error(error: BaseException) -> int | None:
        if not isinstance(error, MissionError):
            return None
        print(f"{prog}: error: {' '.join(str(error).split())}", file=sys.stderr)
        return 2

    return on_error


def run_script(main, *args) -> int:
    """A benchmark script's entry point: `run_interruptibly` with `user_errors`, as the `mission`
    command runs (an unknown --scenario, a layout that cannot be drawn: one line, status 2)."""
    return run_interruptibly(main, *args, on_error=user_errors(os.path.basename(sys.argv[0])))


def report_interrupted(status: int) -> int:
    """Closes the progress bars, prints the one line; returns `status`."""
    from mission.reporting.progress import close_bars

    close_bars()
    print(MESSAGE, file=sys.stderr, flush=True)
    return status
