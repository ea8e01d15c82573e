"""`mission simulate --plan report.json`: a saved plan is flown as saved, without re-planning."""

import dataclasses
import json
import math
import re

import numpy as np
import pytest

from diagrams.simulate import simulate_mission
from mission.cli.main import main
from mission.errors import ScenarioError
from mission.planning.plan_identity import plan_difference
from mission.planning.planner import MissionPlanner
from mission.reporting.files import write_json_atomic
from mission.reporting.report import make_report
from mission.reporting.saved_plan import load_plan
from mission.scenario.loading import load_scenario


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    table1 = load_scenario("table1")
    scenario = table1.replace(tasks=[table1.task(i) for i in (5, 3)])
    plan = MissionPlanner(scenario, method="evolution", progress=False).plan()
    path = tmp_path_factory.mktemp("report") / "report.json"
    write_json_atomic(path, make_report(scenario, {"evolution": plan}))
    return scenario, plan, path


def test_the_saved_plan_is_flown_without_solving(saved):
    scenario, plan, path = saved
    loaded_scenario, loaded = load_plan(path, "evolution")
    assert loaded_scenario.to_dict() == scenario.to_dict()
    assert loaded.sequence == plan.sequence and loaded.fine_reward == plan.fine_reward
    for leg, expected in zip(loaded.legs, plan.legs):
        assert np.array_equal(leg.u, expected.u) and np.array_equal(leg.q, expected.q)
    planner = MissionPlanner(scenario, method="evolution", progress=False)
    planner.cache.solver.solve = None  # any solve would fail
    result = simulate_mission(scenario, planner=planner, plan=loaded, progress=False)
    assert result.complete, result.failure
    assert result.sequence == plan.sequence and result.solves == 0


def test_a_report_without_the_method_or_of_another_scenario_is_refused(saved, tmp_path, capsys):
    _, _, path = saved
    with pytest.raises(ScenarioError, match="has no 'tensor' plan"):
        load_plan(path, "tensor")
    with pytest.raises(ScenarioError, match="planned for another scenario"):
        load_plan(path, "evolution", scenario=load_scenario("table1"))
    bad = tmp_path / "bad.json"
    bad.write_text('{"scenario": ')
    assert main(["simulate", "--plan", str(bad), "--no-store"]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"mission: error: --plan {bad}: not a `mission plan --report` file")
    moved = tmp_path / "moved.json"  # a report whose scenario names a model no longer there
    report = json.loads(path.read_text())
    report["scenario"]["spacecraft"]["model"] = str(tmp_path / "gone.sdf")
    moved.write_text(json.dumps(report))
    with pytest.raises(ScenarioError) as raised:
        load_plan(moved, "evolution")
    assert str(raised.value).startswith(f"--plan {moved}: scenario: spacecraft.model: no such file")


def _broken_report(path, tmp_path, edit):
    report = json.loads(path.read_text())
    edit(report["methods"]["evolution"])
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps(report))
    return broken


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda e: e.update(sequence=["a", 3]), "sequence: expected a list of task ids"),
        (lambda e: e["legs"][1].update(to=99), r"legs\[1\]: expected a leg to one of the"),
        (lambda e: e["legs"][0].pop("u"), r"legs\[0\]: no field 'u'"),
        (
            lambda e: [
                e["legs"][0].update({k: [row[:2] for row in e["legs"][0][k]]}) for k in "qvu"
            ],
            r"legs\[0\]: q has 2 columns, the planar vehicle's coordinates 3",
        ),
        (lambda e: e.pop("solves"), "no field 'solves'"),
        (lambda e: e.update(solves="a"), "solves must be an integer >= 0, got 'a'"),
        (lambda e: e["legs"].reverse(), r"legs fly to \[3, 5\], its sequence is \[5, 3\]"),
    ],
)
def test_a_broken_saved_plan_is_one_line_naming_the_leg_and_field(saved, tmp_path, edit, message):
    _, _, path = saved
    broken = _broken_report(path, tmp_path, edit)
    with pytest.raises(ScenarioError, match=message) as raised:
        load_plan(broken, "evolution")
    assert str(raised.value).startswith(f"--plan {broken}: methods.evolution: ")
    with pytest.raises(ScenarioError, match="no such file"):
        load_plan(tmp_path / "absent.json", "evolution")


def _edited_scenario(path, tmp_path, edit):
    report = json.loads(path.read_text())
    edit(report["scenario"])
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(report))
    return edited


@pytest.mark.parametrize(
    "edit, failure",
    [
        (lambda s: s["tasks"][0].update(position=[1.0, 0.6]), r"legs\[0\] \(to task 5\)"),
        (lambda s: s["bounds"].update(force=0.05), r"force"),
    ],
    ids=["a task moved", "a force bound lowered"],
)
def test_a_report_whose_own_scenario_was_edited_is_refused_not_flown(
    saved, tmp_path, edit, failure
):
    """Its legs no longer fly that scenario: the check against the plant says which and why,
    before a simulation would end in a failed capture."""
    _, _, path = saved
    edited = _edited_scenario(path, tmp_path, edit)
    with pytest.raises(ScenarioError, match="fails the check against the plant") as raised:
        load_plan(edited, "evolution")
    assert re.search(failure, str(raised.value)), raised.value


def test_a_plan_path_that_is_no_file_says_what_it_is(tmp_path, capsys):
    (tmp_path / "loop1.json").symlink_to("loop2.json")
    (tmp_path / "loop2.json").symlink_to("loop1.json")
    cases = {
        str(tmp_path): "cannot read (Is a directory)",
        "/dev/zero": "not a regular file",  # not read without end
        str(tmp_path / "loop1.json"): "cannot read (Too many levels of symbolic links)",
        str(tmp_path / "absent.json"): "no such file",
    }
    for plan, reason in cases.items():
        assert main(["simulate", "--plan", plan, "--no-store"]) == 2
        (line,) = capsys.readouterr().err.splitlines()
        assert line.startswith(f"mission: error: --plan {plan}: {reason}"), line


def test_a_plan_made_on_another_version_of_the_model_file_is_refused(saved, tmp_path):
    scenario, _, path = saved
    report = json.loads(path.read_text())
    assert len(report["model_sha256"]) == 64  # the model file's, when the plan was made
    report["model_sha256"] = "0" * 64  # as if the file had been edited since
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(report))
    with pytest.raises(ScenarioError, match="planned for another version of the spacecraft model"):
        load_plan(edited, "evolution", scenario=scenario)


def test_the_saved_plan_keeps_its_store_hits(saved, tmp_path):
    _, plan, path = saved
    report = _broken_report(path, tmp_path, lambda e: e.update(store_hits=2))
    assert load_plan(report, "evolution")[1].store_hits == 2


def test_execution_settings_do_not_make_another_plan(saved):
    scenario, plan, path = saved
    execution = dataclasses.replace(scenario.planner, workers=2, max_solves=50)
    same, loaded = load_plan(path, "evolution", scenario=scenario.replace(planner=execution))
    assert loaded.sequence == plan.sequence and same.planner.workers == 2
    # the arm block is the closed loop's, not the plan's
    capture = dataclasses.replace(scenario.arm, grasp_timeout=5.0)
    same, loaded = load_plan(path, "evolution", scenario=scenario.replace(arm=capture))
    assert loaded.sequence == plan.sequence and same.arm.grasp_timeout == 5.0
    other = dataclasses.replace(scenario.planner, order=1)
    with pytest.raises(ScenarioError, match=r"planner\.order is 2 there, 1 in --scenario's"):
        load_plan(path, "evolution", scenario=scenario.replace(planner=other))


# --- the command line -----------------------------------------------------------------------------
ONE_TASK_YAML = """
name: one_task
vehicle: planar
start: {position: [-1.80, 0.00], attitude: 0.0}
tasks:
  - {id: 5, position: [-1.76, -0.14]}
obstacles:
  - {center: [-1.05, -0.25], radius: 0.15}
planner: {order: 1, xi: 0.1, seed: 0}
"""


def run_cli(argv):
    return main(["simulate", *argv])


def test_cli_prints_the_captures_and_writes_the_recording(tmp_path, capsys):
    scenario_file = tmp_path / "one_task.yaml"
    scenario_file.write_text(ONE_TASK_YAML)
    record = tmp_path / "out" / "mission.html"
    assert run_cli(["--scenario", str(scenario_file), "--record", str(record)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    header = lines.index(next(line for line in lines if line.split()[:2] == ["task", "time"]))
    task, time_s, _, reward, reach, grasp_mm = lines[header + 1].split()[:6]
    assert task == "5" and float(time_s) > 0 and 0 < float(reward) <= 100
    assert float(reach) >= 5.0 and 0 <= float(grasp_mm) <= 20.0  # the arm captured it
    assert "total reward" in out and f"recording: {record}" in out
    assert record.exists() and record.stat().st_size > 100_000


def test_cli_writes_the_simulation_report(tmp_path, capsys):
    scenario_file = tmp_path / "one_task.yaml"
    scenario_file.write_text(ONE_TASK_YAML)
    paths = {capture: tmp_path / f"{capture}.json" for capture in ("arm", "pose")}
    printed = []
    for capture, path in paths.items():
        argv = ["--scenario", str(scenario_file), "--capture", capture, "--report", str(path)]
        assert run_cli(argv) == 0
        printed.append(capsys.readouterr().out)
        assert f"report: {path}" in printed[-1]
    assert "trajectory solves 1 (1 from the leg store)" in printed[1]  # the arm run's leg
    arm, pose = (json.loads(path.read_text()) for path in paths.values())
    assert set(arm) == {
        "scenario",
        "capture",
        "method",
        "plan",
        "captures",
        "replans",
        "arm_aborts",
        "totals",
    }
    assert arm["scenario"]["name"] == "one_task" and arm["capture"] == "arm"
    (capture,) = arm["captures"]
    assert capture["task"] == 5 and capture["replanned"] is False
    assert 0 <= capture["grasp_error"] <= 0.02 and capture["reach_s"] >= 5.0
    # the floating base reacts to the arm: it moves and turns, by millimetres and a few degrees
    assert 0 < capture["drift_position"] < 0.02
    assert 0 < capture["drift_attitude"] < math.radians(5)
    assert arm["totals"]["complete"] and arm["totals"]["captures"] == 1
    assert arm["totals"]["capture_phase_time"] >= 10.0  # reach and stow
    (pose_capture,) = pose["captures"]
    assert pose_capture["reach_s"] is None and pose_capture["grasp_error"] is None
    # The same plan flown from the same start: the capture is detected at the same supervisor
    # check, or the next (the arm is free and held in one run, locked in the other), and the
    # reward is that capture time's.
    period = arm["scenario"]["simulation"]["supervisor_period"]
    assert abs(capture["leg_time"] - pose_capture["leg_time"]) <= period + 1e-9
    alpha = arm["scenario"]["reward"]["alpha"]
    # R exp(-alpha t) one check apart, either way: at most exp(alpha period) - 1 of the other's
    tolerance = math.expm1(alpha * period) + 1e-9
    assert capture["reward"] == pytest.approx(pose_capture["reward"], rel=tolerance)


def test_arm_base_held_keeps_the_base_still_and_is_in_the_report(tmp_path, capsys):
    """--arm-base held: the same leg from the store, the base held while the arm reaches (it
    moves by micrometres where a floating one recoils by millimetres), and the report's scenario
    says so."""
    scenario_file = tmp_path / "one_task.yaml"
    scenario_file.write_text(ONE_TASK_YAML)
    path = tmp_path / "held.json"
    argv = ["--scenario", str(scenario_file), "--arm-base", "held", "--report", str(path)]
    assert run_cli(argv) == 0
    assert re.search(r"^simulated .* s, the base held\) in ", capsys.readouterr().out, re.M)
    report = json.loads(path.read_text())
    assert report["scenario"]["arm"]["base"] == "held"
    (capture,) = report["captures"]
    assert capture["grasp_error"] < 1e-3 and capture["drift_position"] < 2e-4, capture
    assert report["totals"]["complete"]


def test_an_unknown_arm_base_is_argparses_one_line(capsys):
    with pytest.raises(SystemExit) as refused:
        run_cli(["--arm-base", "magnetic"])
    assert refused.value.code == 2
    err = capsys.readouterr().err
    assert "argument --arm-base: invalid choice: 'magnetic'" in err and err.count("\n") == 1


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--scenario", "no_such_scenario"], "no_such_scenario"),
        (["--disturbance", "-0.1"], "--disturbance"),
        # above table1's 0.5 N thrust bound: refused before anything is planned
        (["--disturbance", "100"], "--disturbance: 100 N is above the thrusters' force bound"),
        (["--record", "/proc/no/such/folder/mission.html"], "/proc/no/such/folder/mission.html"),
        (["--report", "/proc/no/such/folder/sim.json"], "/proc/no/such/folder/sim.json"),
        (["--record", "mission.txt"], "--record mission.txt: a Meshcat recording is an HTML page"),
        (["--capture", "pose", "--arm-base", "held"], "--arm-base held: only with --capture arm"),
    ],
)
def test_cli_user_errors_are_one_line_and_status_2(argv, message, capsys):
    assert run_cli(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("mission: error: ") and message in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_a_planner_or_plan_of_another_scenario_is_refused_naming_it(saved):
    scenario, plan, _ = saved
    other = load_scenario("table1")
    with pytest.raises(ValueError, match=r"^plan: visits tasks \[3, 5\], the scenario has \["):
        simulate_mission(other, plan=plan, capture="pose", progress=False)
    planner = MissionPlanner(scenario, method="evolution", progress=False)
    with pytest.raises(
        ValueError, match=r"another scenario \('table1': tasks\[0\]\.id is 5 there, 1"
    ):
        simulate_mission(other, planner=planner, capture="pose", progress=False)
    # a shorter list is named by its length when its common part is the same
    assert plan_difference(other.replace(tasks=other.tasks[:3]), other) == ("len(tasks)", 3, 10)
    # another vehicle's scenario is named by its vehicle, not by the bounds that differ with it
    assert plan_difference(other, load_scenario("debris3d")) == ("vehicle", "planar", "spatial")
    for bad in ("x", True, -1.0):
        with pytest.raises(ScenarioError, match="disturbance: must be a finite force >= 0"):
            simulate_mission(scenario, plan=plan, planner=planner, disturbance=bad, progress=False)
    above = scenario.bounds.force * 1.01
    with pytest.raises(ScenarioError, match=r"above the thrusters' force bound \(bounds.force"):
        simulate_mission(scenario, plan=plan, planner=planner, disturbance=above, progress=False)


def test_the_replans_and_the_arms_aborts_are_printed_in_the_order_they_happened():
    """A regrasp's abort and its replan read together (they were printed in two blocks)."""
    from types import SimpleNamespace

    from mission.cli.simulate import event_lines

    def replan(time):
        return SimpleNamespace(
            time=time, reason="regrasp", deviation=0.0, succeeded=True, sequence=[2, 3]
        )

    def abort(time):
        return SimpleNamespace(time=time, reason="task 2: no grasp")

    result = SimpleNamespace(  # the second abort asks for its replan at the same time
        replans=[replan(10.1), replan(20.0)], arm_aborts=[abort(10.0), abort(20.0)]
    )
    kinds = [line.split(" s  ")[1].split()[0] for line in event_lines(result)]
    assert kinds == ["arm", "regrasp", "arm", "regrasp"]
