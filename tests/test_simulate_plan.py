"""`mission simulate --plan report.json`: a saved plan is flown as saved, without re-planning."""

import numpy as np
import pytest

from diagrams.simulate import load_plan, simulate_mission
from mission.cli import main
from mission.planner import MissionPlanner
from mission.report import make_report
from mission.report_io import write_json_atomic
from mission.scenario import ScenarioError, load_scenario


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
