"""The files a user asks for (mission/reporting/files.py): written through a symbolic link, never
over a FIFO or device, and never over another output or an input of the same command."""

from __future__ import annotations

import os

import pytest

from mission.errors import OutputError
from mission.reporting.files import ensure_distinct, ensure_writable, write_json_atomic
from tests.cli_helpers import ROOT, run_mission

TABLE1 = ROOT / "mission" / "scenario" / "builtin" / "table1.yaml"


def test_a_symbolic_link_is_written_through(tmp_path):
    target = tmp_path / "kept" / "legs.json"
    target.parent.mkdir()
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    ensure_writable(link)
    write_json_atomic(link, {"a": 1})
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text() == '{\n  "a": 1\n}\n'


def test_a_fifo_is_refused_and_left_alone(tmp_path):
    fifo = tmp_path / "out.json"
    os.mkfifo(fifo)
    for call in (ensure_writable, lambda p: write_json_atomic(p, {})):
        with pytest.raises(OutputError, match="exists and is not a regular file"):
            call(fifo)
    assert not fifo.is_file() and fifo.exists()


def test_two_outputs_or_an_output_over_an_input_are_refused(tmp_path):
    report = tmp_path / "r.png"
    with pytest.raises(OutputError) as raised:
        ensure_distinct({"--report": str(report), "--plot": f"{tmp_path}/./r.png"})
    assert str(raised.value) == (
        f"--plot {tmp_path}/./r.png: the same file as --report (written); give another path"
    )
    with pytest.raises(OutputError, match=r"the same file as --scenario \(an input"):
        ensure_distinct({"--json": "s.yaml"}, {"--scenario": "./s.yaml"})
    ensure_distinct({"--report": "a.json", "--plot": None}, {"--scenario": "b.yaml"})
    # two inputs may be one file (a report read as --scenario and --plan)
    ensure_distinct({"--record": "m.html"}, {"--scenario": "r.json", "--plan": "./r.json"})


def test_leg_json_over_its_own_scenario_is_refused_before_solving(tmp_path):
    scenario = tmp_path / "mine.yaml"
    scenario.write_text(TABLE1.read_text())
    result = run_mission(
        "leg", "--scenario", "mine.yaml", "--chain", "5", "--json", "mine.yaml", cwd=tmp_path
    )
    assert result.returncode == 2 and result.stdout == ""
    assert "--json mine.yaml: the same file as --scenario" in result.stderr
    assert scenario.read_text() == TABLE1.read_text()


def test_an_output_over_a_built_in_scenarios_own_file_is_refused(tmp_path):
    """`--scenario table1` reads the package's table1.yaml (an editable install's source): an
    output there would overwrite the built-in."""
    before = TABLE1.read_text()
    try:
        for command in (
            ("leg", "--scenario", "table1", "--chain", "5", "--no-store", "--json", str(TABLE1)),
            ("scenario", "random", "--base", "table1", "--tasks", "3", "-o", str(TABLE1)),
        ):
            result = run_mission(*command, cwd=tmp_path)
            assert result.returncode == 2 and "Traceback" not in result.stderr
            assert f"{TABLE1}: the same file as --" in result.stderr
            assert TABLE1.read_text() == before
    finally:  # a failure here must not leave the checkout's built-in overwritten
        if TABLE1.read_text() != before:
            TABLE1.write_text(before)


def test_plan_report_over_the_convergence_figure_is_refused_before_planning(tmp_path):
    result = run_mission(
        "plan", "--scenario", "table1", "--report", "q_convergence.png", "--plot", "q.png",
        cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == [
        "mission: error: --plot's convergence figure q_convergence.png: the same file as "
        "--report (written); give another path"
    ]


def test_without_the_evolution_no_convergence_figure_is_in_the_way(tmp_path):
    """--plot q.png writes q_convergence.png only when the evolution runs."""
    result = run_mission(
        "plan", "--scenario", "table1", "--method", "nontensor", "--report", "q_convergence.png",
        "--plot", "q.png", "--max-solves", "0", cwd=tmp_path,
    )  # fmt: skip
    assert "same file" not in result.stderr and "--max-solves 0" in result.stderr


def _link_loop(folder, suffix=".json"):
    """loop1 -> loop2 -> loop1 in `folder`; returns loop1."""
    first, second = folder / f"loop1{suffix}", folder / f"loop2{suffix}"
    first.symlink_to(second.name)
    second.symlink_to(first.name)
    return first


def test_a_loop_of_symbolic_links_is_refused_naming_the_flag(tmp_path):
    loop = _link_loop(tmp_path)
    message = f"--json {loop}: cannot write (Too many levels of symbolic links)"
    with pytest.raises(OutputError) as raised:
        ensure_distinct({"--json": str(loop)})
    assert str(raised.value) == message
    inside = loop / "legs.json"  # a folder of the path that is the loop
    for call in (ensure_writable, lambda p: write_json_atomic(p, {})):
        for path in (loop, inside):
            with pytest.raises(OutputError, match="cannot write .Too many levels of symbolic"):
                call(path)
    assert os.readlink(loop) == "loop2.json"  # the links left as they were


@pytest.mark.parametrize(
    "command, flag, suffix",
    [
        (("leg", "--chain", "1", "--no-store", "--json"), "--json", ".json"),
        (("plan", "--method", "nontensor", "--no-store", "--report"), "--report", ".json"),
        (("plan", "--method", "nontensor", "--no-store", "--plot"), "--plot", ".png"),
        (("simulate", "--no-store", "--record"), "--record", ".html"),
        (("campaign", "--tasks", "3", "--count", "1", "--no-store", "--out"), "--out", ".json"),
        (("scenario", "random", "--tasks", "3", "-o"), "-o", ".yaml"),
    ],
)
def test_an_output_that_is_a_loop_of_symbolic_links_is_one_line(tmp_path, command, flag, suffix):
    loop = _link_loop(tmp_path, suffix)
    result = run_mission(*command, loop.name, cwd=tmp_path)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.splitlines() == [
        f"mission: error: {flag} {loop.name}: cannot write (Too many levels of symbolic links)"
    ]
