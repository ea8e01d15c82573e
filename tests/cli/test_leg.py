"""`mission leg`: the printed table, the JSON leg format, exit statuses, subcommand registration."""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import math
import subprocess
import sys
import types

import pytest
import yaml

from mission.cli import common
from mission.cli import main as cli
from mission.legs.check import check_leg
from mission.scenario.loading import load_scenario
from mission.vehicles.models import MODELS_DIR
from tests.cli_helpers import ROOT, run_mission  # noqa: E402

LEG_KEYS = {
    "from",
    "to",
    "toa",
    "cost",
    "reward",
    "status",
    "iterations",
    "wall_s",
    "t",
    "q",
    "v",
    "u",
}


def assert_user_error(completed: subprocess.CompletedProcess, *fragments: str) -> None:
    assert completed.returncode == 2, completed.stdout + completed.stderr
    lines = completed.stderr.splitlines()
    assert len(lines) == 1, completed.stderr
    assert lines[0].startswith("mission: error: ")
    for fragment in fragments:
        assert fragment in lines[0]
    assert "Traceback" not in completed.stdout + completed.stderr


@pytest.fixture(scope="module")
def solved_leg(tmp_path_factory):
    folder = tmp_path_factory.mktemp("leg")
    completed = run_mission(
        "leg", "--scenario", "table1", "--chain", "5", "--json", "out/out.json", cwd=folder
    )
    return completed, folder / "out" / "out.json"


def test_leg_exits_0_and_prints_a_table(solved_leg):
    completed, _ = solved_leg
    assert completed.returncode == 0, completed.stderr
    lines = completed.stdout.splitlines()
    assert lines[0].startswith("scenario table1: chain 0 -> 5")
    assert lines[1].split()[:2] == ["from", "to"]
    row = lines[2].split()
    assert row[:2] == ["0", "5"]
    assert float(row[2]) > 0  # TOA [s]
    assert any(line.startswith("total: 1/1 legs solved") for line in lines)


def test_leg_json_has_the_issue_shape(solved_leg):
    _, path = solved_leg
    data = json.loads(path.read_text())
    scenario = load_scenario("table1")
    assert data["scenario"] == json.loads(json.dumps(scenario.to_dict()))  # every parameter
    (leg,) = data["legs"]
    assert LEG_KEYS <= set(leg)
    assert (leg["from"], leg["to"]) == (0, 5)
    assert leg["status"] and isinstance(leg["iterations"], int) and leg["wall_s"] > 0
    t, q, v, u = (leg[key] for key in "tqvu")
    assert t[0] == 0.0
    assert all(b > a for a, b in zip(t, t[1:]))
    assert leg["toa"] == pytest.approx(t[-1])
    assert len(q) == len(v) == len(u) == len(t)
    assert all(len(row) == 3 for rows in (q, v, u) for row in rows)
    assert q[0] == pytest.approx([*scenario.start.position, scenario.start.attitude])
    assert v[-1] == pytest.approx([0.0, 0.0, 0.0], abs=1e-6)  # soft capture: at rest
    R, alpha = scenario.reward.R, scenario.reward.alpha
    assert leg["reward"] == pytest.approx(R * math.exp(-alpha * leg["toa"]))
    assert not list(path.parent.glob(".*.tmp")), "the temporary file was left behind"
    model = MODELS_DIR / "planar_spacecraft.sdf"
    assert data["model_sha256"] == hashlib.sha256(model.read_bytes()).hexdigest()
    assert data["software"]["drake"] == importlib.metadata.version("drake")  # what solved them


def test_the_json_alone_rechecks_its_leg_and_a_wrong_argument_is_named(solved_leg):
    _, path = solved_leg
    data = json.loads(path.read_text())
    (leg,) = data["legs"]
    start = [*leg["q"][0], *leg["v"][0]]
    target = load_scenario("table1").task(5).position
    assert check_leg(data["scenario"], leg, start, target) == []
    with pytest.raises(ValueError, match="target: expected the task's position, 2 coordinates"):
        check_leg(data["scenario"], leg, start, 5)
    with pytest.raises(ValueError, match=r"start_state: expected \[q, v\] of 6 numbers"):
        check_leg(data["scenario"], leg, leg["q"][0], target)


def test_the_readmes_model_digest_call_gives_the_jsons_model_sha256(solved_leg):
    """The README's recipe for checking a leg JSON's model, run as written."""
    import re

    from mission.vehicles import models

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    call = re.search(r"`(model_digest\([^`]*\))` of `mission\.vehicles\.models`", readme)
    craft = re.search(r"`craft = ([^`]*)`", readme)
    assert call and craft, "the README's model_digest recipe"
    report = json.loads(solved_leg[1].read_text())
    names = {"report": report, "model_digest": models.model_digest}
    names["craft"] = eval(craft.group(1), names)
    assert eval(call.group(1), names) == report["model_sha256"]


def test_unknown_task_id_exits_2_with_one_line(tmp_path):
    completed = run_mission("leg", "--scenario", "table1", "--chain", "5", "42", cwd=tmp_path)
    assert_user_error(completed, "--chain", "42")


def test_repeated_task_id_exits_2_with_one_line(tmp_path):
    completed = run_mission("leg", "--chain", "5", "3", "5", cwd=tmp_path)
    assert_user_error(completed, "--chain", "repeated")


def test_unwritable_json_path_exits_2_before_solving(tmp_path):
    (tmp_path / "a_file").write_text("")
    completed = run_mission("leg", "--chain", "5", "--json", "a_file/legs.json", cwd=tmp_path)
    assert_user_error(completed, "a_file/legs.json")
    assert completed.stdout == ""  # nothing was solved


def test_a_store_that_cannot_be_created_exits_2_before_solving(tmp_path):
    """A --store under a file would warn at every leg, keep nothing and exit 0."""
    (tmp_path / "a_file").write_text("")
    completed = run_mission("leg", "--chain", "5", "--store", "a_file/legs", cwd=tmp_path)
    assert completed.returncode == 2 and completed.stdout == ""
    assert completed.stderr.strip().splitlines() == [
        "mission: error: --store a_file/legs: cannot create it (Not a directory); or give "
        "--no-store"
    ]


def test_a_store_that_is_a_loop_of_symbolic_links_says_so(tmp_path):
    (tmp_path / "a").symlink_to("b")
    (tmp_path / "b").symlink_to("a")
    completed = run_mission("leg", "--chain", "5", "--store", "a", cwd=tmp_path)
    assert completed.returncode == 2 and completed.stdout == ""
    assert completed.stderr.splitlines() == [
        "mission: error: --store a: cannot create it (Too many levels of symbolic links); or "
        "give --no-store"
    ]


def test_a_default_store_that_cannot_be_created_is_named_as_the_default(tmp_path, monkeypatch):
    """No --store was given: the message names the default and where it comes from."""
    (tmp_path / "a_file").write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "a_file"))
    store = tmp_path / "a_file" / "spacecraft-missions" / "legs"
    named = f"leg store {store} (the default, from XDG_CACHE_HOME)"
    for command, problem in (
        (("leg", "--chain", "5"), "cannot create it (Not a directory); or give --no-store"),
        (("store", "prune", "--keep", "table1"), "no such folder, so no leg store to prune"),
    ):
        completed = run_mission(*command, cwd=tmp_path)
        assert completed.returncode == 2 and completed.stdout == ""
        assert completed.stderr.splitlines() == [f"mission: error: {named}: {problem}"]


WEDGED_YAML = """
name: wedge
vehicle: planar
start: {position: [-1.80, 0.00], attitude: 0.0}
tasks:
  - {id: 1, position: [0.0, 0.0]}
  - {id: 2, position: [-1.0, 0.8]}
obstacles:
  - {center: [0.3, 0.0], radius: 0.05}
  - {center: [-0.3, 0.0], radius: 0.05}
  - {center: [0.0, 0.3], radius: 0.05}
  - {center: [0.0, -0.3], radius: 0.05}
"""


def test_a_task_without_room_for_a_capture_pose_exits_2_before_solving(tmp_path):
    """Four keep-outs around task 1 leave no pose 0.25 m from it: every leg there would fail
    after all its attempts; the command says so at once."""
    (tmp_path / "wedge.yaml").write_text(WEDGED_YAML)
    for command, args in (("leg", ["--chain", "2", "1"]), ("plan", ["--method", "nontensor"])):
        completed = run_mission(
            command, "--scenario", "wedge.yaml", "--no-store", *args, cwd=tmp_path
        )
        assert completed.returncode == 2 and completed.stdout == ""
        assert completed.stderr.startswith(
            "mission: error: wedge.yaml: tasks[0].position [0.0, 0.0] (task 1) has no room for a "
            "capture pose"
        )
        assert len(completed.stderr.splitlines()) == 1
    # a chain that leaves task 1 out is solved
    completed = run_mission(
        "leg", "--scenario", "wedge.yaml", "--no-store", "--chain", "2", cwd=tmp_path
    )
    assert completed.returncode == 0, completed.stderr


def test_failed_leg_exits_1_and_still_writes_the_json(tmp_path):
    scenario = load_scenario("table1").to_dict()
    scenario["tasks"] = [{"id": 1, "position": [1.80, 0.0]}, {"id": 2, "position": [0.0, 1.0]}]
    scenario["obstacles"] = []
    scenario["planner"]["order"] = 1
    scenario["bounds"]["duration"] = [1.0, 3.0]  # 3.6 m in 3 s at 0.2 m/s: unreachable
    scenario["solver"].update(max_iter=50, attempts=1)
    (tmp_path / "unreachable.yaml").write_text(yaml.safe_dump(scenario))
    completed = run_mission(
        "leg",
        "--scenario",
        "unreachable.yaml",
        "--chain",
        "1",
        "2",
        "--json",
        "legs.json",
        cwd=tmp_path,
    )
    assert completed.returncode == 1, completed.stdout + completed.stderr
    assert "Traceback" not in completed.stderr
    assert "leg 0 -> 1 failed" in completed.stdout
    data = json.loads((tmp_path / "legs.json").read_text())
    (leg,) = data["legs"]  # the chain stops at the failed leg
    assert (leg["from"], leg["to"], leg["success"]) == (0, 1, False)
    assert leg["status"] and leg["reward"] == 0.0


def test_subcommands_run_from_their_modules_and_user_errors_are_one_line(monkeypatch, capsys):
    calls = []
    plugin = types.ModuleType("mission.cli.plan")
    plugin.add_arguments = lambda parser: parser.add_argument("--method", default="all")
    plugin.run = lambda args: calls.append(args.method) or 0
    failing = types.ModuleType("mission.cli.simulate")
    failing.add_arguments = lambda parser: None
    failing.run = lambda args: common.fail("--record: cannot write there")
    monkeypatch.setitem(sys.modules, "mission.cli.plan", plugin)
    monkeypatch.setitem(sys.modules, "mission.cli.simulate", failing)
    assert cli.main(["plan", "--method", "tensor"]) == 0
    assert calls == ["tensor"]
    assert cli.main(["simulate"]) == 2
    assert capsys.readouterr().err == "mission: error: --record: cannot write there\n"


@pytest.mark.parametrize(
    "spacecraft, field",
    [("{inertia: 0.001}", "spacecraft.inertia: 0.001 kg m^2 is not above"),
     ("{mass: 0.01}", "spacecraft.mass: 0.01 kg is not above the 0.32 kg that the base")],
)  # fmt: skip
def test_a_composite_lighter_than_its_arm_is_one_line(tmp_path, spacecraft, field):
    (tmp_path / "lite.yaml").write_text(
        "name: lite\nvehicle: planar\nstart: {position: [-1.80, 0.00], attitude: 0.0}\n"
        f"tasks:\n  - {{id: 1, position: [1.11, 0.65]}}\nspacecraft: {spacecraft}\n"
    )
    completed = run_mission("leg", "--scenario", "lite.yaml", "--chain", "1", cwd=tmp_path)
    assert_user_error(completed, field)
