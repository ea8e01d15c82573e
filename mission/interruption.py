"""A command's interrupt, as the long loops see it: `received` holds the signals (SIGINT,
SIGTERM) the entry point's handler took (mission/cli/interrupts.py), and `raise_if_received()`
raises the interrupt again.

The handler raises `Interrupted` where the main thread is. When that is inside a Python
callback that Drake's C++ calls (a LeafSystem's output, during `Simulator.AdvanceTo`), Drake can
catch and drop it, and the run would go on to its end. So a loop of C++ calls (the simulation's
chunks) calls `raise_if_received()` between them: a dropped interrupt stops the run at the next
chunk. Nothing here installs a handler: a library call outside the `mission` command sees an
empty `received` and Python's own KeyboardInterrupt.
"""

from __future__ import annotations

import signal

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
