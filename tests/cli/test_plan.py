"""`mission plan` as a user runs it: the refused exhaustive tensor, several methods, the evolution's
history, one-line argument errors, and bit-identical reports from two separate processes (the determinism contract, docs/method.md 9)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tests.cli_helpers import ROOT, run_mission

TABLE1 = ROOT / "mission" / "scenario" / "builtin" / "table1.yaml"


def _three_tasks(folder: Path) -> Path:
    """table1 with its first three tasks only (a few dozen solves for all three methods)."""
    text = TABLE1.read_text()
    text = re.sub(r"^  - \{id: (?:[4-9]|10), position: .*\n", "", text, flags=re.MULTILINE)
    path = folder / "three.yaml"
    path.write_text(text)
    return path


def _plan_to_report(folder: Path, scenario: str, *flags: str):
    """`mission plan --scenario S FLAGS --report folder/report.json`, without progress bars or the
    leg store; returns the finished process and the report's path."""
    report = folder / "report.json"
    result = run_mission(
        "plan", "--scenario", scenario, *flags, "--report", str(report), "--no-progress",
        "--no-store", cwd=folder,
    )  # fmt: skip
    return result, report


WALL_TIMED = ("wall_s", "evolution_time_ratio_to_nontensor")


def _without_wall_times(data):
    if isinstance(data, dict):
        return {k: _without_wall_times(v) for k, v in data.items() if k not in WALL_TIMED}
    if isinstance(data, list):
        return [_without_wall_times(v) for v in data]
    return data


def test_exhaustive_tensor_states_and_refuses_a_count_above_max_solves(tmp_path):
    result = run_mission(
        "plan",
        "--scenario",
        "table1",
        "--method",
        "tensor",
        "--order",
        "4",
        "--no-progress",
        cwd=tmp_path,
    )
    assert result.returncode == 2
    assert "tensor: 36100 entries to solve up front (max_solves 10000)" in result.stdout
    assert result.stderr.strip().splitlines() == [
        "mission: error: planner.max_solves: the exhaustive tensor (M = 10, K = 4) needs 36100 "
        "solves, above max_solves = 10000; lower the order or raise --max-solves"
    ]


def test_a_tensor_of_one_entry_says_entry(tmp_path):
    """A one-task scenario of order 1: "tensor: 1 entry", not "1 entries"."""
    text = _three_tasks(tmp_path).read_text()
    text = re.sub(r"^  - \{id: [23], position: .*\n", "", text, flags=re.MULTILINE)
    (tmp_path / "one.yaml").write_text(re.sub(r"order: \d+", "order: 1", text))
    result = run_mission(
        "plan", "--scenario", "one.yaml", "--method", "tensor", "--max-solves", "1", "--no-store",
        "--no-progress", cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("tensor: 1 entry to solve up front (max_solves 1)\n")


def test_several_methods_run_in_the_papers_order_without_the_others(tmp_path):
    """`--method evolution nontensor`: the comparison without the exhaustive tensor's solves."""
    result, report = _plan_to_report(
        tmp_path, str(_three_tasks(tmp_path)), "--method", "evolution", "nontensor", "evolution"
    )
    assert result.returncode == 0, result.stderr
    assert list(json.loads(report.read_text())["methods"]) == ["nontensor", "evolution"]
    assert not re.search(r"^\s*tensor\b", result.stdout, re.MULTILINE)  # no tensor row or count
    assert "evolution / tensor" not in result.stdout
    assert "evolution / nontensor wall time:" in result.stdout


def test_an_unknown_method_is_one_line_naming_the_choices(tmp_path):
    result = run_mission(
        "plan", "--scenario", "table1", "--method", "evolution", "ga", cwd=tmp_path
    )
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "argument --method: invalid choice: 'ga'" in result.stderr.strip().splitlines()[-1]


@pytest.mark.parametrize(
    "args, message",
    [
        (("plan", "--workers", "x"), "mission plan: error: argument --workers: invalid int value"),
        (("plan", "--bogus"), "mission plan: error: unrecognized arguments: --bogus"),
        (("store", "info", "--bogus"), "mission store info: error: unrecognized arguments"),
        (
            ("scenario", "random", "-o", "r.yaml", "--bogus"),
            "mission scenario random: error: unrecognized arguments: --bogus (see mission "
            "scenario random --help)",
        ),
        (("frob",), "mission: error: argument COMMAND: invalid choice: 'frob'"),
        ((), "mission: error: the following arguments are required: COMMAND"),
        (("--bogus",), "mission: error: unrecognized arguments before the command: --bogus"),
        (
            ("--scenario", "table1", "plan"),
            "mission: error: unrecognized arguments before the command: --scenario",
        ),
    ],
)
def test_a_flag_argparse_refuses_is_one_line_without_the_usage_block(tmp_path, args, message):
    result = run_mission(*args, cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.startswith(message) and result.stderr.count("\n") == 1, result.stderr
    assert "--help" in result.stderr  # where the usage is


@pytest.mark.parametrize("args", [("--help",), ("-h", "plan"), ("--he",), ("--hel", "plan")])
def test_help_before_the_command_is_help(tmp_path, args):
    result = run_mission(*args, cwd=tmp_path)
    assert result.returncode == 0 and result.stdout.startswith("usage: mission"), result.stderr


def test_bad_max_solves_is_one_line_naming_the_field(tmp_path):
    result = run_mission("plan", "--scenario", "table1", "--max-solves", "0", cwd=tmp_path)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert result.stderr == (
        "mission: error: --max-solves 0: planner.max_solves: must be an integer >= 1, got 0\n"
    )  # named by the flag the user gave


def test_two_processes_write_bit_identical_reports_and_the_history(tmp_path, monkeypatch):
    """Different hash seeds, OpenMP thread counts and worker counts: the same report (the
    scenario block included: the workers are an execution setting), whose plan then flies."""
    scenario = _three_tasks(tmp_path)
    reports = []
    for run, (hash_seed, threads, workers) in enumerate((("0", "1", "1"), ("4711", "2", "2"))):
        report = tmp_path / f"report{run}.json"
        monkeypatch.setenv("PYTHONHASHSEED", hash_seed)  # run_mission passes os.environ on
        monkeypatch.setenv("OMP_NUM_THREADS", threads)
        args = [
            "plan",
            "--scenario",
            str(scenario),
            "--method",
            "all",
            "--workers",
            workers,
            "--report",
            str(report),
            "--no-progress",
            "--no-store",  # both processes solve every leg: the determinism of the solves
        ]
        if run == 0:
            args += ["-v", "--plot", str(tmp_path / "plan.png")]
        result = run_mission(*args, cwd=tmp_path)
        assert result.returncode == 0, result.stderr
        reports.append(json.loads(report.read_text()))
        if run == 0:
            assert "evolution history (K = 2, xi = 0.1 m):" in result.stdout
            assert (tmp_path / "plan_convergence.png").stat().st_size > 10_000
    history = reports[0]["methods"]["evolution"]["history"]
    assert (
        history and history[-1]["cumulative_solves"] == reports[0]["methods"]["evolution"]["solves"]
    )
    assert sum(r["new_solves"] for r in history) == history[-1]["cumulative_solves"]
    assert all(r["new_solves"] == r["request_solves"] + r["fine_solves"] for r in history)
    assert _without_wall_times(reports[0]) == _without_wall_times(reports[1])
    # As `make demo` then `mission simulate --scenario table1 --plan out/report.json`: the plan
    # made on 2 workers is the scenario's plan.
    flown = run_mission(
        "simulate",
        "--scenario",
        str(scenario),
        "--plan",
        str(tmp_path / "report1.json"),
        "--capture",
        "pose",
        "--no-store",
        cwd=tmp_path,
    )
    assert flown.returncode == 0, flown.stderr
    assert "trajectory solves 0" in flown.stdout


def test_the_exact_sequencer_runs_with_the_geometric_estimate_and_is_refused_without(tmp_path):
    """`--sequencer dp` needs `--estimate geometric`; with it the paper's loop plans on the DP."""
    scenario = str(_three_tasks(tmp_path))
    refused = run_mission(
        "plan", "--scenario", scenario, "--sequencer", "dp", "--no-store", cwd=tmp_path
    )
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert "'dp' needs planner.estimate: geometric (`mission plan --estimate geometric`" in (
        refused.stderr
    )
    result, report = _plan_to_report(
        tmp_path, scenario, "--sequencer", "dp", "--estimate", "geometric", "--method", "evolution"
    )
    assert result.returncode == 0, result.stderr
    planner = json.loads(report.read_text())["scenario"]["planner"]
    assert (planner["sequencer"], planner["estimate"]) == ("dp", "geometric")
    assert "sequencer dp" in result.stdout


def test_workers_and_dask_together_are_one_line_asking_for_one(tmp_path):
    result = run_mission(
        "plan", "--scenario", "table1", "--workers", "2", "--dask", "local:1", cwd=tmp_path
    )
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == [
        "mission: error: --workers and --dask: give one of them (--dask local:N for N Dask workers)"
    ]


def test_a_scheduler_port_out_of_range_is_one_line_at_once(tmp_path):
    """Not a 10 s wait for a scheduler at tcp://127.0.0.1:99999."""
    result = run_mission(
        "plan", "--method", "nontensor", "--no-store", "--dask", "tcp://127.0.0.1:99999",
        cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.splitlines() == [
        "mission: error: --dask tcp://127.0.0.1:99999: the port must be a number in 1..65535, "
        "got 99999"
    ]


@pytest.mark.parametrize("command", ["plan", "campaign"])
def test_plot_help_names_formats_the_plot_is_written_in(tmp_path, command):
    """Not "(PNG)": every suffix --plot's help names is one the figure is written in."""
    from mission.reporting.files import figure_format

    result = run_mission(command, "--help", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    plot = " ".join(result.stdout.split("--plot PATH ")[-1].split("\n  -")[0].split())
    suffixes = re.findall(r"\.([a-z]+)\b", plot)
    assert {"png", "pdf", "svg"} <= set(suffixes) and "PNG" not in plot, plot
    assert all(figure_format(f"x.{suffix}") == suffix for suffix in suffixes)


def test_plot_writes_any_format_matplotlib_writes_and_refuses_others_up_front(tmp_path):
    scenario = str(_three_tasks(tmp_path))
    figure = tmp_path / "plan.jpg"
    result, _ = _plan_to_report(tmp_path, scenario, "--method", "nontensor", "--plot", str(figure))
    assert result.returncode == 0, result.stderr
    assert figure.read_bytes()[:2] == b"\xff\xd8"  # a JPEG
    for name in ("plan.txt", "plan.pgf"):  # pgf: matplotlib writes it through LaTeX only
        result, report = _plan_to_report(
            tmp_path, scenario, "--method", "nontensor", "--plot", str(tmp_path / name)
        )
        assert result.returncode == 2, result.stderr
        [line] = result.stderr.splitlines()
        assert line.startswith(f"mission: error: --plot {tmp_path / name}: name a figure file")
        assert "jpg" in line and "pgf" not in line.split(":")[-1], line
        assert not (tmp_path / name).exists()
