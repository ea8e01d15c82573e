"""A command's interrupt, as the long loops see it: `received` holds the signals (SIGINT,
SIGTERM) the entry point's handler took (mission/cli/interrupts.py), and `raise_if_received()`
raises the interrupt again.

The handler raises `Interrupted` where the main thread is. When that is inside a Python
callback that Drake's C++ calls (a LeafSystem's output, during `Simulator.AdvanceTo`), Drake can
catch and drop it, and the run would go on to its end. So a loop of C++ calls (the simulation's
chunks) calls `raise_if_received()` between them: a dropped interrupt stops the run at the next
chunk. Outside the `mission` command (a script, a notebook's "interrupt kernel", both under
Python's default SIGINT handler) such a loop runs inside `recording_interrupts()`, which records
the SIGINT as the command's handler does. Every IPOPT solve runs inside `sigterm_kept()`, which
raises again a SIGTERM that METIS, inside the solve, took for itself.
"""

from __future__ import annotations

import contextlib
import signal
import threading

received: list[int] = []  # the signals of the running command, first first


class Interrupted(KeyboardInterrupt):
    """The command received `signum` (SIGINT or SIGTERM)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def raise_if_received() -> None:
    """Raises Interrupted for the first signal received, if any."""
    if received:
        raise Interrupted(received[0])


@contextlib.contextmanager
def recording_interrupts():
    """Within the block, a SIGINT under Python's default handler still raises KeyboardInterrupt
    (as `Interrupted`) and is also recorded in `received`, for `raise_if_received`. Nothing
    changes under any other handler (the `mission` command's records already) or outside the
    main thread (which takes no signals)."""
    global received
    default = signal.getsignal(signal.SIGINT) is signal.default_int_handler
    if not default or threading.current_thread() is not threading.main_thread():
        yield
        return
    outer, received = received, []

    def handler(signum, frame):
        received.append(signum)
        raise Interrupted(signum)

    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        received = outer


@contextlib.contextmanager
def sigterm_kept():
    """Around an IPOPT solve: a SIGTERM that METIS took during it is raised again after it.

    IPOPT's linear solver (SPRAL) orders each program with METIS, and METIS's GKlib traps
    SIGTERM (and SIGABRT) with a handler of its own while it runs: the handler jumps out of
    METIS and leaves SIGTERM blocked in the thread, so the signal was lost, and every later one
    with it (1 in about 12 SIGTERMs sent to `mission leg` while it solved its legs). A SIGTERM
    still blocked here after the solve, and not before it, is that one: unblocked and raised
    again, it reaches the handler that was meant to see it (the command's, or the default one
    that ends a pool worker). Only the main thread is looked at: the one that takes signals."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, [])
    try:
        yield
    finally:
        if signal.SIGTERM not in before and signal.SIGTERM in signal.pthread_sigmask(
            signal.SIG_BLOCK, []
        ):
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})
            signal.raise_signal(signal.SIGTERM)
