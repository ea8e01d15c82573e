"""The notebooks run top to bottom (small configuration), show what they promise, and are stored
without outputs.

A cell that raises fails the test with the notebook, the cell's index, its source and the
traceback. Then each notebook's printed lines are read back and checked against what the user is
told to look for: the leg is solved and meets its capture, cone and clearance; the three methods
each produce a plan over the same tasks; the evolution plan is flown to the end with every grasp
within the grasp distance and the rewards adding up (table1's also under a disturbance, the held
base without a regrasp); momentum is conserved while the base floats
free; the own-spacecraft notebook's legs pass the check against its model file and its
campaign on layouts drawn for it plans every layout; every figure cell draws its figure
(matplotlib's inline backend, as in Jupyter); and the cells that plan, simulate or run a campaign
show a progress bar (tqdm's widget, or its text bar).
"""

import math
import os
import re
import shutil
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

from mission.scenario.loading import load_scenario
from mission.vehicles.registry import make_vehicle

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
NAMES = [
    "leg_solver.ipynb",
    "table1_mission.ipynb",
    "debris3d_mission.ipynb",
    "own_spacecraft.ipynb",
]
ANSI = re.compile(r"\x1b\[[0-9;]*m")
NUMBER = r"[-+]?\d+(?:\.\d*)?(?:e[-+]?\d+)?"
MOMENTUM_NAMES = ("h_x", "h_y", "h_z", "l_x", "l_y", "l_z")


def run(name: str, monkeypatch) -> nbformat.NotebookNode:
    """The executed notebook; a cell that raises fails the test, saying where and why."""
    monkeypatch.setenv("MISSION_NOTEBOOK_SMALL", "1")
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    notebook = nbformat.read(NOTEBOOKS / name, as_version=4)
    client = NotebookClient(
        notebook,
        kernel_name="python3",
        timeout=600,
        resources={"metadata": {"path": str(NOTEBOOKS)}},
    )
    try:
        client.execute(env=dict(os.environ))
    except CellExecutionError as error:
        failure = describe_failure(name, notebook, error)
    else:
        return notebook
    pytest.fail(failure, pytrace=False)  # outside the handler: no chained nbclient dump


def describe_failure(name: str, notebook, error: CellExecutionError) -> str:
    for index, cell in enumerate(notebook.cells):
        for output in cell.get("outputs", []):
            if output.output_type == "error":
                traceback = ANSI.sub("", "\n".join(output.traceback))
                return (
                    f"{name}: cell {index} raised {output.ename}: {output.evalue}\n"
                    f"--- cell {index} source:\n{cell.source}\n--- traceback:\n{traceback}"
                )
    return f"{name}: {ANSI.sub('', str(error))}"


def printed(notebook) -> str:
    """Everything the code cells printed to stdout, in order."""
    return "".join(
        output.text
        for cell in notebook.cells
        for output in cell.get("outputs", [])
        if output.output_type == "stream" and output.name == "stdout"
    )


def figures(notebook) -> list[int]:
    """The indices of the cells that displayed a PNG figure, one entry per figure."""
    return [
        index
        for index, cell in enumerate(notebook.cells)
        for output in cell.get("outputs", [])
        if output.output_type == "display_data" and "image/png" in output.get("data", {})
    ]


def shows_progress(cell) -> bool:
    """Whether a cell's outputs hold a progress bar: tqdm's widget, or its text bar on stderr."""
    for output in cell.get("outputs", []):
        if "application/vnd.jupyter.widget-view+json" in output.get("data", {}):
            return True
        if output.output_type == "stream" and output.name == "stderr" and "/s" in output.text:
            return True  # a rate: "3.2it/s", "15.6s/s" (simulated seconds per second)
    return False


def long_cells(notebook) -> list[int]:
    """The code cells that plan or simulate a mission or run a campaign (MissionPlanner(...).plan,
    simulate_mission, run_campaign)."""
    return [
        index
        for index, cell in enumerate(notebook.cells)
        if cell.cell_type == "code"
        and re.search(r"\.plan\(\)|simulate_mission\(|run_campaign\(", cell.source)
    ]


def figure_cells(notebook) -> list[int]:
    """The code cells that create a figure (plt.subplots or plot_capture)."""
    return [
        index
        for index, cell in enumerate(notebook.cells)
        if cell.cell_type == "code" and re.search(r"plt\.subplots|plot_capture\(", cell.source)
    ]


def find(pattern: str, text: str, what: str) -> re.Match:
    match = re.search(pattern, text, flags=re.MULTILINE)
    assert match, f"the notebook did not print {what}; it printed:\n{text}"
    return match


def check_leg_solver(notebook) -> None:
    scenario = load_scenario("table1")
    text = printed(notebook)
    leg = find(rf"^0 -> \d+: success (\w+) \((\S+)\), TOA ({NUMBER}) s", text, "the leg")
    assert leg[1] == "True", f"the leg failed: {leg[2]}"
    lower, upper = scenario.bounds.duration
    assert lower <= float(leg[3]) <= upper
    arrival = find(
        rf"capture distance at arrival ({NUMBER}) m \(d_cap ({NUMBER}) m\), angle ({NUMBER}) deg"
        rf" \(final approach at most ({NUMBER}) deg\); min clearance ({NUMBER}) m",
        text,
        "the arrival check",
    )
    distance, d_cap, angle, approach, clearance = (float(arrival[i]) for i in range(1, 6))
    assert d_cap == scenario.capture.distance
    assert abs(distance - d_cap) <= 5e-4  # printed to 0.1 mm
    # the cone holds at every knot of the final approach, not only at the arrival
    assert angle <= approach <= scenario.capture.cone_half_angle_deg + 5e-4  # printed to 1e-3
    assert clearance >= 0.0


def check_mission(notebook, scenario) -> int:
    """Checks a mission notebook's tables, plans, captures and momentum; returns the number of
    tasks it flew."""
    text = printed(notebook)
    header = find(rf"^{scenario.name}: (\d+) tasks, (\d+) obstacles", text, "the scenario")
    num_tasks = int(header[1])
    assert 1 <= num_tasks <= len(scenario.tasks)
    assert int(header[2]) == len(scenario.obstacles)

    rows = re.findall(
        rf"^(nontensor|tensor|evolution)\s+({NUMBER})\s+{NUMBER}\s+(\d+)\s+\d+\s+{NUMBER}\s+([\d ]+)$",
        text,
        flags=re.MULTILINE,
    )
    plans = {
        method: (float(fine), int(solves), [int(t) for t in sequence.split()])
        for method, fine, solves, sequence in rows
    }
    assert set(plans) == {"nontensor", "tensor", "evolution"}, f"method table:\n{text}"
    tasks = set(plans["evolution"][2])
    assert len(tasks) == num_tasks and tasks <= set(scenario.task_ids)
    for method, (fine, solves, sequence) in plans.items():
        assert sorted(sequence) == sorted(tasks), f"{method} does not visit every task once"
        assert fine > 0 and solves >= num_tasks  # at least fine planning's legs

    assert find(r"^complete: (\w+)", text, "whether the mission completed")[1] == "True"
    captures = re.findall(
        rf"^\s*(\d+)\s+({NUMBER})\s+({NUMBER})\s+({NUMBER})\s+({NUMBER})\s+{NUMBER}\s+{NUMBER}$",
        text,
        flags=re.MULTILINE,
    )
    total = find(
        rf"^total reward ({NUMBER}) \(fine plan ({NUMBER})\), replans (\d+)", text, "the total"
    )
    captured = [int(task) for task, *_ in captures]
    if int(total[3]) == 0:  # flown as planned
        assert captured == plans["evolution"][2]
    assert sorted(captured) == sorted(tasks)
    times = [float(time) for _, time, *_ in captures]
    assert times == sorted(times) and times[0] > 0
    grasp_mm = 1e3 * scenario.arm.grasp_distance
    for task, _, reward, reach, grasp in captures:
        assert float(reward) > 0 and float(reach) > 0
        assert float(grasp) <= grasp_mm, f"task {task} grasped {grasp} mm off the target"
    rewards = sum(float(reward) for _, _, reward, *_ in captures)
    assert math.isclose(float(total[1]), rewards, abs_tol=1e-3 * (len(captures) + 1))
    assert float(total[2]) == pytest.approx(plans["evolution"][0], abs=1e-3)

    momentum = re.findall(
        rf"^(\w+) \[[^\]]+\]: ({NUMBER}) at the reach start, largest change ({NUMBER})$",
        text,
        flags=re.MULTILINE,
    )
    # the components of Drake's spatial momentum [h, l] that the free-floating base conserves
    conserved = make_vehicle(scenario).free_momentum_indices
    assert [name for name, *_ in momentum] == [MOMENTUM_NAMES[i] for i in conserved]
    for name, _, change in momentum:
        assert float(change) < 1e-6, f"{name} changed by {change} while the base floated free"
    return num_tasks


def check_own_spacecraft(notebook) -> None:
    text = printed(notebook)
    # the scenario the notebook wrote, with the model file beside it (its working folder remains)
    path = Path(find(r"^scenario file: (\S+)$", text, "its scenario file")[1])
    assert path.parent.name.startswith("own-spacecraft-")  # the notebook's temporary folder
    try:
        check_own_spacecraft_results(text, notebook, load_scenario(path))
    finally:
        shutil.rmtree(path.parent)  # its recording alone is a few MB


def check_own_spacecraft_results(text: str, notebook, scenario) -> None:
    assert scenario.spacecraft.model.endswith("my_spacecraft.urdf")
    tasks = check_mission(notebook, scenario)
    checks = re.findall(
        rf"^(\w+): (\d+) legs, all passing the check: (\w+); worst knot error ({NUMBER}) m, "
        rf"({NUMBER}) rad$",
        text,
        flags=re.MULTILINE,
    )
    assert [method for method, *_ in checks] == ["nontensor", "tensor", "evolution"]
    for method, legs, passed, metres, radians in checks:
        assert int(legs) == tasks, f"{method} flies {legs} legs for {tasks} tasks"
        assert passed == "True" and float(metres) <= 1e-3 and float(radians) <= 1e-3, method
    header = find(
        rf"^(\d+) layouts? \(spatial, base {scenario.name}, (\d+) tasks?, (\d+) obstacles?\)",
        text,
        "the campaign's table",
    )
    layouts = re.findall(rf"^{scenario.name}-m(\d+)-o(\d+)-s(\d+): evolution / tensor", text, re.M)
    assert len(layouts) == int(header[1]) >= 1
    table = text[header.end() :]  # the campaign's rows, after the plans' tables
    rows = re.findall(r"^(nontensor|tensor|evolution)\s+.*\s(\d+)$", table, flags=re.MULTILINE)
    assert sorted(method for method, _ in rows) == ["evolution", "nontensor", "tensor"]
    assert all(failed == "0" for _, failed in rows), "a campaign layout failed to plan"


def check_table1(notebook) -> None:
    """The mission, and the same plan flown under a disturbance with the base floating and held:
    the held base captures every task at its first attempt (no regrasp), within the grasp
    distance."""
    scenario = load_scenario("table1")
    check_mission(notebook, scenario)
    windy = re.findall(
        rf"^(floating|held) base: (\d+)/(\d+) captures, reward ({NUMBER}), (\d+) replans "
        rf"\((\d+) regrasps\), worst grasp ({NUMBER}) mm",
        printed(notebook),
        flags=re.MULTILINE,
    )
    assert [base for base, *_ in windy] == ["floating", "held"], "the disturbance's two flights"
    _, captured, tasks, reward, _, regrasps, grasp = windy[1]
    assert captured == tasks and regrasps == "0" and float(reward) > 0
    assert float(grasp) <= 1e3 * scenario.arm.grasp_distance


CHECKS = {
    "leg_solver.ipynb": check_leg_solver,
    "table1_mission.ipynb": check_table1,
    "debris3d_mission.ipynb": lambda notebook: check_mission(notebook, load_scenario("debris3d")),
    "own_spacecraft.ipynb": check_own_spacecraft,
}
# the planning and simulation cells; and the campaign's, or the flights under a disturbance
LONG_CELLS = {"own_spacecraft.ipynb": 3, "table1_mission.ipynb": 3}


@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs_and_shows_its_results(name, monkeypatch):
    notebook = run(name, monkeypatch)
    CHECKS[name](notebook)
    expected = figure_cells(notebook)
    assert expected, "every notebook draws something"
    assert figures(notebook) == expected, "a figure cell displayed no figure (or more than one)"
    if name != "leg_solver.ipynb":  # one leg: no bar
        cells = long_cells(notebook)
        assert len(cells) == LONG_CELLS.get(name, 2), "the planning and simulation cells (campaign)"
        silent = [index for index in cells if not shows_progress(notebook.cells[index])]
        assert not silent, f"cells {silent} plan or simulate without a progress bar"


@pytest.mark.parametrize("name", NAMES)
def test_notebook_is_stored_without_outputs(name):
    notebook = nbformat.read(NOTEBOOKS / name, as_version=4)
    for cell in notebook.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None
    source = notebook.cells[1].source
    assert 'SMALL = os.environ.get("MISSION_NOTEBOOK_SMALL") == "1"' in source
