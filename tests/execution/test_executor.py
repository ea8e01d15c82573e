"""Executors: a process pool and a Dask LocalCluster give the same tensors and plans as solving in
this process, the legs of a worker that dies are not lost, and closing an executor whose results
are no longer read (an interrupt) stops its busy workers at once."""

import os
import time
from pathlib import Path

import numpy as np
import pytest

from mission.errors import MissionError
from mission.execution.executor import (
    DaskExecutor,
    PoolExecutor,
    SerialExecutor,
    make_executor,
    parse_dask,
)
from mission.legs.cache import LegCache
from mission.legs.store import problem_hash
from mission.legs.worker import solve_leg
from mission.planning.planner import MissionPlanner
from mission.scenario.layouts import random_layout
from tests.processes import alive, descendants


@pytest.fixture(scope="module")
def scenario():
    return random_layout(tasks=3, obstacles=1, seed=3)[0]


@pytest.fixture(scope="module")
def serial(scenario):
    planner = MissionPlanner(scenario, method="tensor", progress=False)
    plan = planner.plan()
    return plan, planner.tensors


def check_same_as_serial(serial, planner, plan):
    serial_plan, serial_tensors = serial
    assert plan.sequence == serial_plan.sequence
    assert plan.fine_reward == serial_plan.fine_reward  # bit for bit
    assert plan.solves == serial_plan.solves
    assert np.array_equal(planner.tensors.reward_tensor(), serial_tensors.reward_tensor())
    assert np.array_equal(planner.tensors.state_tensor(), serial_tensors.state_tensor())
    for leg, expected in zip(plan.legs, serial_plan.legs):
        assert np.array_equal(leg.u, expected.u)


def test_pool_gives_the_serial_tensors_and_plan(scenario, serial):
    executor = PoolExecutor(2)
    try:
        planner = MissionPlanner(scenario, method="tensor", progress=False, executor=executor)
        check_same_as_serial(serial, planner, planner.plan())
    finally:
        executor.close()


def test_dask_local_cluster_gives_the_serial_tensors_and_plan(scenario, serial):
    executor = DaskExecutor(None, 2)
    try:
        assert executor.workers == 2
        planner = MissionPlanner(scenario, method="tensor", progress=False, executor=executor)
        check_same_as_serial(serial, planner, planner.plan())
    finally:
        executor.close()


def test_a_batch_is_solved_once_per_distinct_leg(scenario):
    class Counting(SerialExecutor):
        remote = True  # batches go through map
        items = 0

        def map(self, function, items):
            items = list(items)
            Counting.items += len(items)
            return super().map(function, items)

    cache = LegCache(scenario, executor=Counting())
    start = cache.solver.start_state()
    legs = cache.solve_many([(start, 1), (start, 2), (start, 1)])
    assert Counting.items == 2 and cache.solves == 2
    assert legs[0] is legs[2]
    assert cache.solve_many([(start, 2)])[0] is legs[1] and Counting.items == 2


def _die_once(marker: str, value: int) -> int:
    """Kills its worker process the first time any worker runs it (marker file absent)."""
    path = Path(marker)
    if not path.exists():
        path.write_text("died")
        os._exit(1)
    return value * value


def test_pool_resubmits_the_items_of_a_worker_that_died(tmp_path):
    executor = PoolExecutor(2)
    try:
        marker = str(tmp_path / "died")
        results = dict(executor.map(_die_once, [(marker, i) for i in range(6)]))
        assert results == {i: i * i for i in range(6)}
        assert executor.restarts >= 1
    finally:
        executor.close()


def test_workers_rebuild_their_solver_from_plain_data(scenario):
    start = LegCache(scenario).solver.start_state()
    target = scenario.task(1).position
    here = LegCache(scenario).solve(start, 1)
    there = solve_leg(scenario.to_dict(), problem_hash(scenario), start, target)
    assert np.array_equal(here.q, there.q) and here.toa == there.toa


def test_a_worker_whose_leg_problem_is_not_the_clients_refuses_to_solve(scenario, monkeypatch):
    """A Dask worker with another drake release would solve other legs under the client's key."""
    import mission.legs.store
    import mission.legs.worker

    start = LegCache(scenario).solver.start_state()
    client = problem_hash(scenario)
    monkeypatch.setattr(mission.legs.store, "drake_version", lambda: "0.0.1")
    monkeypatch.setattr(mission.legs.worker, "drake_version", lambda: "0.0.1")
    monkeypatch.setattr(mission.legs.worker, "_solvers", type(mission.legs.worker._solvers)())
    with pytest.raises(MissionError, match=r"its leg problem is not the client's \(drake 0.0.1 "):
        solve_leg(scenario.to_dict(), client, start, scenario.task(1).position)


@pytest.mark.parametrize(
    "spec, expected",
    [
        ("local", (None, 2)),
        ("local:3", (None, 3)),
        ("tcp://10.0.0.1:8786", ("tcp://10.0.0.1:8786", 0)),
    ],
)
def test_parse_dask(spec, expected):
    assert parse_dask(spec) == expected


@pytest.mark.parametrize("spec", ["local:0", "local:x", "tcp://host", "10.0.0.1:8786", "remote"])
def test_parse_dask_rejects_bad_specs(spec):
    with pytest.raises(ValueError, match="--dask"):
        parse_dask(spec)


@pytest.mark.parametrize(
    "spec, problem",
    [
        ("tcp://127.0.0.1:99999", "the port must be a number in 1..65535, got 99999"),
        ("tcp://127.0.0.1:0", "the port must be a number in 1..65535, got 0"),
        ("tcp://host:x", "the port must be a number in 1..65535, got x"),
        ("tcp://:8786", "expected tcp://HOST:PORT, the host is missing"),
        ("tcp://host:", "expected tcp://HOST:PORT, the port is missing"),
        ("tcp://a:b:8786", "expected tcp://HOST:PORT, a single colon before the port"),
    ],
)
def test_a_scheduler_address_without_a_host_or_a_port_in_range_is_refused(spec, problem):
    """Before the client waits 10 s for a scheduler at an address that cannot be one."""
    with pytest.raises(ValueError) as raised:
        parse_dask(spec)
    assert str(raised.value) == f"--dask {spec}: {problem}"


def test_make_executor_defaults_to_serial():
    assert isinstance(make_executor(), SerialExecutor)
    assert isinstance(make_executor(workers=2), PoolExecutor)


def test_dask_reschedules_the_tasks_of_a_worker_that_died(tmp_path):
    executor = DaskExecutor(None, 2)
    try:
        marker = str(tmp_path / "died")
        results = dict(executor.map(_die_once, [(marker, i) for i in range(6)]))
        assert results == {i: i * i for i in range(6)}
        assert Path(marker).exists()  # a worker did die
    finally:
        executor.close()


def _resource_tracker() -> int | None:
    """multiprocessing's resource tracker: a helper process that lives as long as this one."""
    from multiprocessing import resource_tracker

    return getattr(resource_tracker._resource_tracker, "_pid", None)


def _sleep(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


@pytest.mark.parametrize("make", [lambda: PoolExecutor(2), lambda: DaskExecutor(None, 2)])
def test_closing_after_a_map_left_early_stops_the_busy_workers_at_once(make):
    """As after Ctrl-C: the caller stops reading results while the workers are busy."""
    with make() as executor:
        results = executor.map(_sleep, [(0.0,), (600.0,), (600.0,)])
        assert next(results) == (0, 0.0)
        workers = descendants(os.getpid()) - {_resource_tracker()}
        assert workers
        started = time.monotonic()
    assert time.monotonic() - started < 30  # not the 600 s the busy workers had left
    assert not alive(workers)


def _log_on_worker(messages: list[str]) -> str:
    """Logs each message at ERROR on the worker's `distributed.worker` logger; returns what a
    handler there received."""
    import io
    import logging

    logger, stream = logging.getLogger("distributed.worker"), io.StringIO()
    handler = logging.StreamHandler(stream)
    logger.addHandler(handler)
    try:
        for message in messages:
            logger.error(message)
    finally:
        logger.removeHandler(handler)
    return stream.getvalue()


def test_local_cluster_workers_drop_only_the_shutdown_heartbeat_failure():
    """The heartbeat race of a shutdown logs no traceback after `mission: interrupted`
    (mission/execution/dask_logs.py); every other worker error is still logged."""
    heartbeat = "Failed to communicate with scheduler during heartbeat."
    with DaskExecutor(None, 2) as executor:
        received = executor.client.run(_log_on_worker, [heartbeat, "a task failed"])
    assert len(received) == 2
    for text in received.values():
        assert text.splitlines() == ["a task failed"]


def test_the_notebooks_worker_count_is_the_cpus_this_process_may_use(monkeypatch):
    """Under `taskset -c 0` (or a batch scheduler's share) one worker, not the machine's count."""
    import os

    from mission.execution.executor import usable_cpus

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0}, raising=False)
    assert usable_cpus() == 1
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    assert usable_cpus() == (os.cpu_count() or 1)


def test_make_executor_refuses_a_worker_count_that_is_no_count():
    for workers in (0, -2, 2.5, "2", True):
        with pytest.raises(ValueError, match="workers: must be an integer >= 1"):
            make_executor(workers=workers)
    with pytest.raises(ValueError, match="dask: expected local"):
        make_executor(dask=5)
