"""Progress on long runs: a bar in a terminal, whole lines in a log, nothing when off
(mission/reporting/progress.py)."""

from __future__ import annotations

import io
import sys

import pytest

from mission.reporting import progress
from mission.reporting.progress import LogProgress, NoProgress, progress_bar


class _Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.fixture
def clock(monkeypatch):
    """A settable monotonic clock [s] for LogProgress."""
    now = [100.0]
    monkeypatch.setattr(progress.time, "monotonic", lambda: now[0])
    return now


def test_a_log_gets_whole_lines_at_the_interval_and_one_at_the_end(clock):
    log = io.StringIO()
    bar = LogProgress("exhaustive tensor", 827, "it", interval=30.0, stream=log)
    bar.update(5)
    clock[0] += 10.0
    bar.update(5)
    assert log.getvalue() == ""  # within the interval: quiet
    clock[0] += 25.0
    bar.set_postfix_str("iteration 3, 40 solves")
    bar.update(2)
    clock[0] += 65.0
    bar.close()
    lines = log.getvalue().splitlines()
    assert lines == [
        "exhaustive tensor: 12/827 it, 0:35, iteration 3, 40 solves",
        "exhaustive tensor: 12/827 it, 1:40, iteration 3, 40 solves, done",
    ]
    assert "\r" not in log.getvalue()


def test_a_short_run_writes_nothing_to_a_log(clock):
    log = io.StringIO()
    bar = LogProgress("evolution", None, "it", stream=log)
    for _ in range(20):
        clock[0] += 1.0
        bar.update(1)
    bar.close()
    assert log.getvalue() == ""


def test_a_simulation_line_names_its_fields(clock):
    log = io.StringIO()
    bar = LogProgress("simulating", 300, "s", interval=30.0, stream=log)
    bar.set_postfix(done=3, reward="120.5", replans=0)
    clock[0] += 31.0
    bar.update(42.5)
    assert log.getvalue() == "simulating: 42.5/300 s, 0:31, done=3, reward=120.5, replans=0\n"


def test_the_form_follows_where_stderr_goes(monkeypatch):
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert isinstance(progress_bar(False, "plan", 10), NoProgress)
    assert isinstance(progress_bar(True, "plan", 10), LogProgress)
    assert not progress.wants_progress()  # an API call's default in a log: off
    monkeypatch.setattr(sys, "stderr", _Terminal())
    bar = progress_bar(True, "plan", 10)
    try:
        assert type(bar).__module__.startswith("tqdm")
    finally:
        bar.close()
    assert progress.wants_progress()
