"""The persistent leg store: a second run solves nothing and gives the same plan; bad entries are
reported on stderr and ignored; the key holds the leg problem only."""

import dataclasses
import json

import numpy as np
import pytest

from mission.cli.main import main
from mission.legs.cache import LegCache
from mission.legs.store import FORMAT, LegStore, default_store_path, problem_hash
from mission.planning.planner import MissionPlanner
from mission.scenario.layouts import random_layout


@pytest.fixture(scope="module")
def scenario():
    return random_layout(tasks=3, obstacles=1, seed=3)[0]


def _plan(scenario, root, *, forbid_solves=False):
    cache = LegCache(scenario, store=LegStore(root, scenario))
    if forbid_solves:

        def refuse(*args, **kwargs):
            raise AssertionError("a leg was solved although it is in the store")

        cache.solver.solve = refuse
    plan = MissionPlanner(scenario, method="evolution", progress=False, cache=cache).plan()
    return plan, cache


def _entries(root):
    return sorted(root.rglob("*.json"))


def test_a_second_plan_against_the_store_solves_no_leg(scenario, tmp_path):
    first, cache = _plan(scenario, tmp_path)
    assert first.store_hits == 0 and first.solves > 0
    assert len(_entries(tmp_path)) == first.solves
    second, cache = _plan(scenario, tmp_path, forbid_solves=True)
    assert second.solves == first.solves  # the verifications the method needed
    assert second.store_hits == second.solves and cache.solve_wall_s == 0
    assert second.sequence == first.sequence
    assert second.fine_reward == first.fine_reward  # bit for bit
    for leg, expected in zip(second.legs, first.legs):
        assert np.array_equal(leg.q, expected.q) and np.array_equal(leg.u, expected.u)
        assert leg.status == expected.status and leg.toa == expected.toa


def test_a_truncated_entry_is_reported_once_and_solved_again(scenario, tmp_path, capsys):
    first, _ = _plan(scenario, tmp_path)
    victim = _entries(tmp_path)[0]
    victim.write_text(victim.read_text()[:100])
    capsys.readouterr()
    second, cache = _plan(scenario, tmp_path)
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(warnings) == 1
    assert str(victim) in warnings[0] and "truncated" in warnings[0]
    assert cache.store.ignored == [victim]
    assert second.store_hits == second.solves - 1
    assert second.fine_reward == first.fine_reward
    json.loads(victim.read_text())  # rewritten whole


@pytest.mark.parametrize(
    "change, reason",
    [
        (lambda data: data.update(format=FORMAT + 1), "format version"),
        (lambda data: data.update(problem="0" * 64), "foreign"),
        (lambda data: data.update(target=[9.0, 9.0]), "foreign"),
        (lambda data: data["leg"].update(q=[[0.0, 0.0]]), "corrupt"),
        (lambda data: data["leg"].pop("status"), "corrupt"),
    ],
)
def test_foreign_and_corrupt_entries_are_ignored(scenario, tmp_path, capsys, change, reason):
    cache = LegCache(scenario, store=LegStore(tmp_path, scenario))
    start = cache.solver.start_state()
    leg = cache.solve(start, 1)
    (path,) = _entries(tmp_path)
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))
    again = LegCache(scenario, store=LegStore(tmp_path, scenario))
    capsys.readouterr()
    assert np.array_equal(again.solve(start, 1).q, leg.q)
    assert again.store_hits == 0
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("mission: warning: leg store:") and reason in line


def test_the_key_is_the_leg_problem_only(scenario):
    planner = dataclasses.replace(scenario.planner, seed=7, xi=0.2)
    simulation = dataclasses.replace(scenario.simulation, disturbance=0.1)
    same = scenario.replace(planner=planner, simulation=simulation, name="other")
    assert problem_hash(same) == problem_hash(scenario)
    other = scenario.replace(bounds=dataclasses.replace(scenario.bounds, force=0.4))
    assert problem_hash(other) != problem_hash(scenario)
    knots = scenario.replace(solver=dataclasses.replace(scenario.solver, knots=21))
    assert problem_hash(knots) != problem_hash(scenario)


def test_a_stored_leg_takes_the_reading_scenarios_reward(scenario, tmp_path):
    cache = LegCache(scenario, store=LegStore(tmp_path, scenario))
    leg = cache.solve(cache.solver.start_state(), 1)
    richer = scenario.replace(reward=dataclasses.replace(scenario.reward, R=200.0))
    again = LegCache(richer, store=LegStore(tmp_path, richer))
    read = again.solve(again.solver.start_state(), 1)
    assert again.store_hits == 1
    assert read.reward == pytest.approx(2 * leg.reward, rel=1e-12)


def test_default_store_is_under_the_cache_directory(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_store_path() == tmp_path / "spacecraft-missions" / "legs"


def test_cli_leg_reads_its_second_run_from_the_store(scenario, tmp_path, capsys):
    path = tmp_path / "layout.yaml"
    path.write_text(random_layout(tasks=3, obstacles=1, seed=3)[1])
    argv = ["leg", "--scenario", str(path), "--chain", "1", "2", "--store", str(tmp_path / "s")]
    assert main(argv) == 0
    assert "0 of 2 legs read, 2 solved" in capsys.readouterr().out
    assert main(argv) == 0
    assert "2 of 2 legs read, 0 solved" in capsys.readouterr().out
    assert main([*argv, "--no-store"]) == 2
    assert "--store and --no-store" in capsys.readouterr().err


def test_cli_plan_reruns_from_the_store(tmp_path):
    path = tmp_path / "layout.yaml"
    path.write_text(random_layout(tasks=3, obstacles=1, seed=3)[1])
    argv = [
        "plan",
        "--scenario",
        str(path),
        "--method",
        "evolution",
        "--no-progress",
        "--store",
        str(tmp_path / "s"),
        "--report",
    ]
    reports = []
    for run in ("first", "second"):
        assert main([*argv, str(tmp_path / f"{run}.json")]) == 0
        reports.append(json.loads((tmp_path / f"{run}.json").read_text())["methods"]["evolution"])
    first, second = reports
    assert first["store_hits"] == 0 and second["store_hits"] == second["solves"] == first["solves"]
    assert second["fine_reward"] == first["fine_reward"]
