"""A command whose output is piped into a reader that leaves early (`| head -1`), or whose
output encoding cannot show a character, still does all its work: no traceback, the files it
was asked for written whole, its own exit status."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from tests.cli_helpers import ROOT, run_mission


def _run_with_the_reader_gone(*args: str, cwd) -> tuple[int, str]:
    """Runs `mission ARGS` with its stdout a pipe whose reading end is closed at once (the
    reader left before the first line); returns the exit status and stderr."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    child = subprocess.Popen(
        [sys.executable, "-m", "mission", *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    child.stdout.close()
    try:
        stderr = child.communicate(timeout=300)[1]
    finally:
        child.kill()
    return child.returncode, stderr


def test_a_leg_piped_into_a_reader_that_left_still_writes_its_json(tmp_path):
    status, stderr = _run_with_the_reader_gone(
        "leg",
        "--scenario",
        "table1",
        "--chain",
        "5",
        "--json",
        "legs.json",
        "--no-store",
        cwd=tmp_path,
    )
    assert (status, stderr) == (0, "")
    data = json.loads((tmp_path / "legs.json").read_text())
    assert [leg["to"] for leg in data["legs"]] == [5] and data["legs"][0]["success"]


def test_store_info_piped_into_a_reader_that_left_ends_quietly(tmp_path):
    status, stderr = _run_with_the_reader_gone("store", "info", "--store", "s", cwd=tmp_path)
    assert (status, stderr) == (0, "")


def test_a_name_the_output_encoding_cannot_show_is_written_escaped(tmp_path, monkeypatch):
    scenario = tmp_path / "greek.yaml"
    scenario.write_text(
        "name: δοκιμή\nvehicle: planar\nstart: {position: [-1.8, 0.0], attitude: 0.0}\n"
        "tasks:\n  - {id: 1, position: [1.11, 0.65]}\n",
        encoding="utf-8",
    )
    monkeypatch.setenv("PYTHONIOENCODING", "ascii")
    result = run_mission(
        "leg", "--scenario", str(scenario), "--chain", "1", "--no-store", cwd=tmp_path
    )
    assert (result.returncode, result.stderr) == (0, "")
    assert result.stdout.startswith("scenario \\u03b4\\u03bf\\u03ba\\u03b9\\u03bc\\u03ae: chain")
