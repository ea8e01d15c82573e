"""The benchmark scripts as a user runs them: a bad argument is one line and status 2, never a
traceback, and a campaign's --reference is read before any layout runs."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.cli_helpers import ROOT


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
        ("evolution_sequencer.py", ("--tasks", "0"), "error: --tasks: must be >= 1, got 0"),
    ],
)
def test_a_bad_argument_is_one_line(tmp_path, script, args, message):
    result = _run(script, *args, cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    assert message in result.stderr.strip().splitlines()[-1]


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
