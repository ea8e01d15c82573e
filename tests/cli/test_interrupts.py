"""Ctrl-C and SIGTERM during `leg`, `plan`, `simulate` and `campaign`, sent to a real subprocess
once it has solved a leg or two: one line `mission: interrupted`, exit status 130 (SIGINT) or 143
(SIGTERM), no traceback, no pool or Dask worker left running, nothing left in the temporary
folder, every leg solved so far in the store (whole), every output file its previous version or
complete, and the same command, run again, resumes from the store (a campaign from its output).

Ctrl-C is sent as a terminal sends it, to the whole process group (the workers get it too);
SIGTERM to the command's process only, as `kill PID` does.
"""

from __future__ import annotations

import json
import signal
import threading
import time
from pathlib import Path

import pytest

from mission.legs.store import entry_leg, read_entry
from mission.planning.planner import MissionPlanner
from mission.reporting.files import write_json_atomic
from mission.reporting.report import make_report
from mission.scenario.loading import load_scenario
from tests.cli_helpers import ROOT, run_mission
from tests.processes import Running, alive, descendants, in_session

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")

# table1's start, three of its tasks and one obstacle, 15 knots: legs of a fraction of a second.
SMALL_YAML = """
name: small
vehicle: planar
start: {position: [-1.80, 0.00], attitude: 0.0}
tasks:
  - {id: 5, position: [-1.76, -0.14]}
  - {id: 7, position: [-1.53, -0.79]}
  - {id: 6, position: [-0.65, 0.39]}
obstacles:
  - {center: [-1.05, -0.25], radius: 0.15}
solver: {knots: 15}
"""
PREVIOUS = '{"previous": "version"}\n'
CTRL_C = (signal.SIGINT, True, 130)  # (signal, to the whole group, exit status)
SIGTERM = (signal.SIGTERM, False, 143)
# Dask's shared workspace of its local workers' folders: its locks stay after every run
DASK_WORKSPACE = {
    "dask-scratch-space",
    *(f"dask-scratch-space/{n}.lock" for n in ("global", "purge")),
}


@pytest.fixture
def small(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(SMALL_YAML)
    return path


def entries(store) -> list:
    """The store's entries (not the temporary files an entry is written to before its rename)."""
    return sorted(p for p in store.rglob("[!.]*.json")) if store.exists() else []


def assert_whole_entries(store, *, killed_writers: bool = False) -> None:
    """Every entry is whole and usable. No other file is left, except, after worker processes
    were killed while writing (a campaign's), the temporary they wrote to (never read)."""
    others = sorted(p for p in store.rglob("*") if p.is_file() and p not in entries(store))
    if killed_writers:
        others = [p for p in others if not p.name.startswith(".")]
    assert not others, f"stray files in the store: {others}"
    for path in entries(store):
        data = read_entry(path)
        entry_leg(data, data["start"], data["target"])


def interrupted(run: Running, signum: int, group: bool) -> int:
    """Sends the signal; returns the exit status once the command has ended, after checking that
    nothing it started is still running."""
    started = descendants(run.process.pid)
    run.interrupt(signum, group=group)
    status = run.finish()
    deadline = time.monotonic() + 10  # helpers (multiprocessing's resource tracker) exit last
    while (left := alive(started) + in_session(run.process.pid)) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not left, f"processes the command started still run: {left}"
    left_behind = [
        name
        for path in sorted(run.tmpdir.rglob("*"))
        if (name := str(path.relative_to(run.tmpdir))) not in DASK_WORKSPACE
    ]
    assert not left_behind, f"temporary files left behind: {left_behind}"
    assert run.stderr.splitlines()[-1:] == ["mission: interrupted"], run.stderr
    assert "Traceback" not in run.stderr, run.stderr
    return status


@pytest.mark.parametrize("signum, group, status", [CTRL_C, SIGTERM])
def test_leg_keeps_the_legs_solved_and_resumes(small, tmp_path, signum, group, status):
    # 61 knots: the two legs after the first take about 0.5 s, so that the signal arrives before
    # the chain ends (at 15 knots it once came too late on a loaded machine, at 31 on a fast one,
    # where those legs took 0.25 s)
    small.write_text(SMALL_YAML.replace("knots: 15", "knots: 61"))
    store, out = tmp_path / "store", tmp_path / "legs.json"
    out.write_text(PREVIOUS)
    args = ["leg", "--scenario", str(small), "--chain", "5", "7", "6"]
    args += ["--store", str(store), "--json", str(out)]
    run = Running(*args, cwd=tmp_path)
    run.wait_for(lambda: entries(store), "a stored leg")
    assert interrupted(run, signum, group) == status
    assert run.stderr == "mission: interrupted\n"
    assert out.read_text() == PREVIOUS  # not half-written
    assert sorted(p.name for p in tmp_path.iterdir()) == ["legs.json", "small.yaml", "store"]
    assert_whole_entries(store)
    kept = len(entries(store))
    assert 1 <= kept <= 3
    again = run_mission(*args, cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert f"{kept} of 3 legs read, {3 - kept} solved" in again.stdout
    assert len(json.loads(out.read_text())["legs"]) == 3


@pytest.mark.parametrize("signum, group, status", [CTRL_C, SIGTERM])
def test_plan_on_a_pool_stops_its_workers_and_resumes(small, tmp_path, signum, group, status):
    store, report = tmp_path / "store", tmp_path / "report.json"
    report.write_text(PREVIOUS)
    args = ["plan", "--scenario", str(small), "--method", "tensor", "--workers", "2"]
    args += ["--store", str(store), "--report", str(report), "--no-progress"]
    run = Running(*args, cwd=tmp_path)
    run.wait_for(lambda: len(entries(store)) >= 2, "two stored legs")
    assert len(descendants(run.process.pid)) >= 2  # the pool's workers
    assert interrupted(run, signum, group) == status
    assert report.read_text() == PREVIOUS
    assert_whole_entries(store)
    kept = len(entries(store))
    again = run_mission(*args, cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    tensor = json.loads(report.read_text())["methods"]["tensor"]
    assert tensor["store_hits"] >= kept and tensor["solves"] == len(entries(store))


@pytest.fixture
def saved_plan(small, tmp_path):
    scenario = load_scenario(str(small))
    plan = MissionPlanner(scenario, method="evolution", progress=False).plan()
    return write_json_atomic(tmp_path / "plan.json", make_report(scenario, {"evolution": plan}))


def test_simulate_stops_in_the_closed_loop_and_runs_again(small, saved_plan, tmp_path):
    report = tmp_path / "sim.json"
    report.write_text(PREVIOUS)
    args = ["simulate", "--scenario", str(small), "--plan", str(saved_plan), "--no-store"]
    args += ["--report", str(report)]
    run = Running(*args, cwd=tmp_path, tty_stderr=True)  # a terminal: the progress bar shows
    run.wait_for(lambda: "simulating" in run.stderr, "the simulation's progress bar")
    assert interrupted(run, *SIGTERM[:2]) == SIGTERM[2]
    assert report.read_text() == PREVIOUS
    again = run_mission(*args, cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert json.loads(report.read_text())["totals"]["complete"]


def test_simulate_stops_while_planning_on_a_pool(small, tmp_path):
    store = tmp_path / "store"
    args = ["simulate", "--scenario", str(small), "--method", "tensor", "--workers", "2"]
    args += ["--store", str(store), "--capture", "pose"]
    run = Running(*args, cwd=tmp_path)
    run.wait_for(lambda: len(entries(store)) >= 2, "two stored legs")
    assert interrupted(run, *CTRL_C[:2]) == CTRL_C[2]
    assert_whole_entries(store)
    # Run again, it resumes: the legs kept are read back (store hits), not solved and written
    # again (the same files: an entry is rewritten by a rename, a new inode).
    kept = {path: path.stat().st_ino for path in entries(store)}
    report = tmp_path / "sim.json"
    again = run_mission(*args, "--report", str(report), cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert {path: path.stat().st_ino for path in kept} == kept
    plan = json.loads(report.read_text())["plan"]
    assert plan["store_hits"] >= len(kept) and plan["solves"] == len(entries(store))


@pytest.mark.parametrize(
    "signum, group, status, executor",
    [(*CTRL_C, ["--dask", "local:2"]), (*SIGTERM, ["--workers", "2"])],
)
def test_campaign_stops_its_workers_and_resumes_from_its_output(
    tmp_path, signum, group, status, executor
):
    store, out = tmp_path / "store", tmp_path / "campaign.json"
    args = ["campaign", "--tasks", "3", "--obstacles", "1", "--count", "4", "--seed", "5"]
    args += ["--methods", "nontensor", "evolution", "--out", str(out), "--store", str(store)]
    args += ["--no-progress", *executor]

    def layouts() -> list:
        return json.loads(out.read_text())["layouts"] if out.exists() else []

    run = Running(*args, cwd=tmp_path)
    run.wait_for(lambda: layouts(), "a finished layout")
    assert interrupted(run, signum, group) == status
    finished = layouts()  # whole JSON, the layouts done before the signal
    assert 1 <= len(finished) <= 4
    assert_whole_entries(store, killed_writers=True)
    again = run_mission(*args, cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    resumed = layouts()
    assert [layout["index"] for layout in resumed] == [0, 1, 2, 3]
    for layout in finished:  # not run again: the same record, wall times included
        assert resumed[layout["index"]] == layout


def test_a_benchmark_stops_its_planner_workers(tmp_path):
    """benchmarks/campaign.py on two planner workers, as the generalisation benchmark runs it:
    SIGTERM gives the one line and 143 and leaves no pool worker behind (before, the default
    SIGTERM ended the main process without its clean-up and orphaned the pool)."""
    out = tmp_path / "campaign.json"
    args = ["--tasks", "3", "--obstacles", "1", "--count", "4", "--seed", "5"]
    args += ["--planner-workers", "2", "--out", str(out)]
    run = Running(*args, cwd=tmp_path, script=ROOT / "benchmarks" / "campaign.py")
    run.wait_for(lambda: out.exists(), "a finished layout")
    assert interrupted(run, *SIGTERM[:2]) == SIGTERM[2]
    assert 1 <= len(json.loads(out.read_text())["layouts"]) <= 4  # whole, as written last


@pytest.mark.skipif(
    threading.current_thread() is not threading.main_thread(),
    reason="only the main thread takes signals (the handler is not installed elsewhere)",
)
def test_a_signal_while_pydrake_starts_waits_for_it_then_interrupts():
    """pydrake's C++ start-up, cut by Ctrl-C, logs its whole stack before the one line: the
    command imports it in a block that takes the signal when it ends (mission.cli.main)."""
    import os

    from mission.cli.interrupts import interrupts_deferred, signals_as_interrupts
    from mission.interruption import Interrupted

    finished = []
    with signals_as_interrupts() as received:
        with pytest.raises(Interrupted):
            with interrupts_deferred():
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)  # the handler has run by now, and returned
                finished.append("block")
        assert finished == ["block"] and received == [signal.SIGINT]
        with pytest.raises(Interrupted):  # outside the block: at once, as before
            received.clear()
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            finished.append("not reached")
    assert finished == ["block"]


@pytest.mark.skipif(
    threading.current_thread() is not threading.main_thread(),
    reason="only the main thread takes signals (the handler is not installed elsewhere)",
)
def test_a_sigterm_that_metis_took_during_a_solve_reaches_the_command_after_it():
    """METIS, inside every IPOPT solve, traps SIGTERM with a handler that jumps out and leaves
    the signal blocked: lost, and every later one with it (5 of 60 SIGTERMs sent to `mission leg`
    ended it with status 0). Around a solve, `sigterm_kept` raises such a signal again. Here the
    trap is played by hand: the signal taken, SIGTERM left blocked."""
    from mission.cli.interrupts import signals_as_interrupts
    from mission.interruption import Interrupted, sigterm_kept

    with signals_as_interrupts() as received:
        with pytest.raises(Interrupted):
            with sigterm_kept():
                signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})  # as METIS leaves it
        assert received == [signal.SIGTERM]
        assert signal.SIGTERM not in signal.pthread_sigmask(signal.SIG_BLOCK, [])  # unblocked
    blocked_by_caller = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
    try:  # a SIGTERM the caller blocked on purpose stays blocked, and nothing is raised
        with sigterm_kept():
            pass
        assert signal.SIGTERM in signal.pthread_sigmask(signal.SIG_BLOCK, [])
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked_by_caller)
