"""The benchmark scripts as a user runs them: a bad argument is one line and status 2, never a
traceback; an output that cannot be written is refused before anything runs; a missed target
is exit status 1; a campaign's --reference is read before any layout runs; an interrupted
table1.py leaves none of its memory runs behind."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mission.scenario.layouts import random_layout
from tests.cli_helpers import ROOT
from tests.processes import Running, alive


def _run(script: str, *args: str, cwd):
    return subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / script), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.parametrize(
    "script, args, message",
    [
        ("legs.py", ("--scenario", "nosuch"), "legs.py: error: nosuch: no such scenario file"),
        ("legs.py", ("--solver", "foo=1"), "argument --solver: 'foo' is no solver field"),
        ("legs.py", ("--solver", "warm_starts=ture"), "warm_starts: expected true or false"),
        ("sequencer.py", ("--sizes", "-5"), "argument --sizes: expected an integer >= 1, got -5"),
        ("evolution_sequencer.py", ("--tasks", "0"), "argument --tasks: expected an integer >= 1"),
        ("campaign.py", ("--count", "0", "--out", "c.json"), "argument --count: expected an integer"),
        ("campaign.py", ("--planner-workers", "0", "--out", "c.json"), "--planner-workers: expected"),
        ("campaign.py", ("--dask", "bogus", "--out", "c.json"), "argument --dask: expected local"),
        ("campaign.py", ("--set", "foo=1", "--out", "c.json"), "error: --set foo=1: expected"),
        ("campaign.py", ("--plot", "box", "--out", "c.json"), "--plot box: name a figure file"),
        ("scaling.py", ("--sizes", "0"), "argument --sizes: expected an integer >= 1, got 0"),
        ("scaling.py", ("--workers", "0"), "argument --workers: expected an integer >= 1, got 0"),
        ("scaling.py", ("--sizes", "--spatial-sizes"), "both empty: nothing to measure"),
        ("grasp_ik.py", ("--targets", "0"), "argument --targets: expected an integer >= 1, got 0"),
        ("grasp_ik.py", ("--spread", "nan"), "argument --spread: expected a finite number > 0"),
        ("grasp_ik.py", ("--scenario", "table1", "nosuch"), "nosuch: no such scenario file"),
        ("captures.py", ("--scenario", "table1", "nosuch"), "nosuch: no such scenario file"),
        ("disturbance.py", ("--sigma", "0", "100"), "--sigma (table1): 100 N is above the thrust"),
        ("disturbance.py", ("--sigma", "x"), "argument --sigma: invalid float value: 'x'"),
        ("table1.py", ("--tensor-only", "--json", "t.json"), "--tensor-only writes no report"),
        ("table1.py", ("--plot", "plan"), "--plot plan: name a figure file by its format's suffix"),
        ("generalisation.py", ("--out-dir", "g", "--planar-count", "0", "--spatial-count", "0"),
         "--planar-count and --spatial-count are both 0: nothing to run"),
        ("evolution_tuning.py", ("--store", "s", "--seeds", "5-3"), "the range 5-3 is empty"),
        ("evolution_tuning.py", ("--store", "s", "--seeds", "5-"), "--seeds 5-: expected seeds"),
        ("evolution_tuning.py", ("--store", "s", "--set", "bogus=1"), "--set bogus=1: expected"),
        ("evolution_tuning.py", ("--store", "s", "--set", "optimism=nan"), "--set optimism=nan:"),
        ("campaign.py", ("--set", "planner.batch_legs=5-3", "--out", "c.json"), "batch_legs=5-3:"),
        ("evolution_tuning.py", ("--store", "s", "--no-tensor", "--budgets", "4"),
         "--budgets compares with the tensor's rewards"),
        ("evolution_tuning.py", ("--store", "s", "--budgets", "-3"),
         "argument --budgets: expected a finite number > 0, got -3"),
        ("evolution_tuning.py", ("--store", "a-file"), "--store a-file: is a file, expected"),
        ("table1.py", ("--order", "9"), "the exhaustive tensor (M = 10, K = 9) needs 9864100"),
        ("table1.py", ("--tensor-only", "--skip-tensor"), "give one of them"),
        # the spatial layouts of 7 obstacles cannot be drawn: said before the planar part runs
        ("generalisation.py", ("--out-dir", "g", "--obstacles", "7", "--planar-count", "1",
                               "--planar-tasks", "2", "--spatial-count", "1", "--spatial-tasks", "2"),
         "layout 0 (seed 7101): --obstacles 7: no room for obstacle 6"),
    ],
)  # fmt: skip
def test_a_bad_argument_is_one_line(tmp_path, script, args, message):
    (tmp_path / "a-file").write_text("")
    result = _run(script, *args, cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr  # no usage block before it


def test_a_missing_reference_stops_the_campaign_benchmark_before_it_runs(tmp_path):
    out = tmp_path / "campaign.json"
    result = _run(
        "campaign.py", "--tasks", "2", "--obstacles", "1", "--count", "1",
        "--reference", "nosuch.json", "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert (
        result.stderr.strip()
        .splitlines()[-1]
        .startswith(
            "campaign.py: error: --reference nosuch.json: not a campaign with the tensor method"
        )
    )
    assert not out.exists()  # no layout was planned


@pytest.mark.parametrize(
    "script, args",
    [
        ("legs.py", ("--json", "{blocked}/legs.json")),
        ("table1.py", ("--json", "{blocked}/t.json")),
        ("captures.py", ("--json", "{blocked}/c.json")),
        ("scaling.py", ("--plot", "{blocked}/s.png")),
        ("campaign.py", ("--out", "{blocked}/c.json")),
        ("evolution_tuning.py", ("--store", "s", "--json", "{blocked}/e.json")),
        ("generalisation.py", ("--out-dir", "{blocked}/g")),
        ("evolution_sequencer.py", ("--store", "{blocked}/s")),
    ],
)
def test_an_output_that_cannot_be_written_is_refused_before_anything_runs(tmp_path, script, args):
    blocked = tmp_path / "a-file"  # a file where the output's folder should be
    blocked.write_text("")
    started = time.monotonic()
    result = _run(script, *(a.format(blocked=blocked) for a in args), cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    last = result.stderr.strip().splitlines()[-1]
    assert str(blocked) in last and ("cannot" in last), last
    assert time.monotonic() - started < 60  # refused up front, not after the run


def test_a_missed_target_is_exit_status_1(tmp_path):
    """A two-task layout misses table1.py's solves target (half the tensor's entries)."""
    (tmp_path / "m2.yaml").write_text(random_layout(tasks=2, obstacles=0, seed=0)[1])
    result = _run(
        "table1.py", "--scenario", "m2.yaml", "--skip-orders", "--skip-tensor", "--skip-workers",
        "--workers", "1", cwd=tmp_path,
    )  # fmt: skip
    assert "[MISS] evolution solves" in result.stdout, result.stdout
    assert result.returncode == 1 and "Traceback" not in result.stderr, result.stderr


def test_an_interrupted_table1_benchmark_ends_its_memory_runs(tmp_path):
    (tmp_path / "m10.yaml").write_text(random_layout(tasks=10, obstacles=3, seed=5)[1])
    run = Running(
        "--scenario", "m10.yaml", "--skip-tensor", "--skip-workers", "--workers", "1",
        cwd=tmp_path, script=ROOT / "benchmarks" / "table1.py",
    )  # fmt: skip
    run.wait_for(lambda: "running evolution" in run.stderr, "the evolution's start")
    started = _memory_runs(tmp_path)
    assert len(started) >= 2, started  # /usr/bin/time and the planner, K = 8 and 10
    run.interrupt(signal.SIGTERM, group=False)
    assert run.finish() == 143, run.stderr  # the whole stderr, should this ever fail again
    assert run.stderr.strip().splitlines()[-1] == "mission: interrupted", run.stderr
    deadline = time.monotonic() + 10
    while _memory_runs(tmp_path) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = _memory_runs(tmp_path)
    assert left == [], [_command_line(pid) for pid in left]


def _command_line(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:  # it ended since
        return b""


def _memory_runs(folder) -> list[int]:
    """The live `mission plan --order 8|10` processes of the scenario in `folder` (its path is
    in their command lines: this test's benchmark started them)."""
    found = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            words = cmdline.read_bytes().split(b"\0")
        except OSError:
            continue
        if str(folder).encode() in b" ".join(words) and b"--order" in words:
            found.append(int(cmdline.parent.name))
    return alive(found)


@pytest.mark.parametrize("script", ["legs.py", "captures.py", "table1.py"])
def test_a_json_over_the_scenario_read_is_refused_before_anything_runs(tmp_path, script):
    scenario = tmp_path / "mine.yaml"
    scenario.write_text((ROOT / "mission" / "scenario" / "builtin" / "table1.yaml").read_text())
    before = scenario.read_text()
    result = _run(script, "--scenario", "mine.yaml", "--json", "mine.yaml", cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    assert "--json mine.yaml: the same file as --scenario" in result.stderr.splitlines()[-1]
    assert scenario.read_text() == before
