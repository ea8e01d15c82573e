"""What the workers of a LocalCluster this project starts (`executor.DaskExecutor`) log.

When a run stops early (Ctrl-C, SIGTERM), the scheduler closes its streams while a worker's
heartbeat may be in flight: distributed logs that OSError with its traceback ("Failed to
communicate with scheduler during heartbeat.") and retries at the next beat. It is a benign race
of the shutdown, and its traceback would follow `mission: interrupted`. `QuietHeartbeats` drops
that one message in each worker process; every other log of the workers passes. It is
registered only on clusters this project starts, never on a user's running scheduler.
"""

from __future__ import annotations

import logging

from distributed.diagnostics.plugin import WorkerPlugin

HEARTBEAT_FAILURE = "Failed to communicate with scheduler during heartbeat"


class _DropHeartbeatFailures(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith(HEARTBEAT_FAILURE)


class QuietHeartbeats(WorkerPlugin):
    """Adds the filter to each worker's `distributed.worker` logger (workers started later too)."""

    idempotent = True

    def setup(self, worker) -> None:  # once per worker process (`idempotent`: registered once)
        logging.getLogger("distributed.worker").addFilter(_DropHeartbeatFailures())
