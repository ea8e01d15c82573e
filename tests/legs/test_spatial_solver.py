"""Spatial legs (docs/method.md, section 10): solved through the same TransferSolver API in both
transcriptions and re-checked by mission.legs.check, which shares no constraint code with the
solver (the plant's own dynamics integrated under the planned inputs, kinematics from the plant,
spheres between knots, bounds, cost); and the planner on a small 3-D scenario."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mission.cli.main import main
from mission.legs.check import LegChecker, check_leg
from mission.legs.solver import TransferSolver
from mission.planning.planner import MissionPlanner
from mission.scenario.loading import load_scenario
from mission.vehicles.models import model_url


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("debris3d")


@pytest.fixture(scope="module")
def solver(scenario):
    return TransferSolver(scenario)


@pytest.fixture(scope="module")
def checker(scenario):
    return LegChecker(scenario.to_dict())


@pytest.fixture(scope="module")
def legs(scenario, solver):
    """Start -> 6 (passes by obstacle 0's side), start -> 3 (long, climbing), and 6 -> 1 chained
    from the first leg's arrival (the start is a turned attitude, not the origin)."""
    x0 = solver.start_state()
    first = solver.solve(x0, scenario.task(6).position)
    return {
        (0, 6): first,
        (0, 3): solver.solve(x0, scenario.task(3).position),
        (6, 1): solver.solve(first.arrival_state, scenario.task(1).position),
    }


def test_legs_solve_with_six_columns(legs):
    for key, leg in legs.items():
        assert leg.success, f"{key}: {leg.status}"
        assert leg.q.shape[1] == leg.v.shape[1] == leg.u.shape[1] == 6
        assert 1.0 <= leg.toa <= 120.0


def test_legs_pass_the_independent_check(scenario, solver, legs, checker):
    """Checked from the states they were asked from (the start, and 6 -> 1 from start -> 6's
    arrival), not from their own first samples: a leg that ignored its x0 would fail."""
    plain = scenario.to_dict()
    starts = {0: solver.start_state(), 6: legs[(0, 6)].arrival_state}
    for (a, b), leg in legs.items():
        failures = check_leg(plain, leg.to_dict(), starts[a], scenario.task(b).position, checker)
        assert failures == [], f"{a} -> {b}: {failures}"


def test_leg_json_is_enough_to_recheck(tmp_path, capsys):
    """`mission leg --json` names the model and the stowed arm: the file alone re-checks the leg."""
    path = tmp_path / "legs.json"
    assert main(["leg", "--scenario", "debris3d", "--chain", "10", "--json", str(path)]) == 0
    report = json.loads(path.read_text())
    assert report["scenario"]["spacecraft"]["model"] == model_url("spatial_spacecraft.sdf")
    assert report["scenario"]["spacecraft"]["stowed_joints_deg"] == [0.0, -80.0, 170.0]
    (leg,) = report["legs"]
    start = np.concatenate(
        [
            report["scenario"]["start"]["position"],
            report["scenario"]["start"]["attitude"],
            np.zeros(6),
        ]
    )
    target = next(t["position"] for t in report["scenario"]["tasks"] if t["id"] == 10)
    assert check_leg(report["scenario"], leg, start, target) == []
    assert "1/1 legs solved" in capsys.readouterr().out


def test_planner_on_a_small_spatial_scenario(scenario):
    """Four tasks, evolution at K = 2: a complete plan whose legs chain, each passing the check."""
    small = scenario.replace(
        tasks=[scenario.task(i) for i in (6, 1, 4, 10)],
        planner=scenario.planner.__class__(**{**scenario.planner.__dict__, "order": 2}),
    )
    plan = MissionPlanner(small, method="evolution", progress=False).plan()
    assert sorted(plan.sequence) == [1, 4, 6, 10]
    assert plan.success
    plain, checker = small.to_dict(), LegChecker(small.to_dict())
    state = TransferSolver(small).start_state()
    for task_id, leg in zip(plan.sequence, plan.legs):
        assert np.allclose(leg.start_state, state, atol=1e-9)
        assert check_leg(plain, leg.to_dict(), state, small.task(task_id).position, checker) == []
        state = leg.arrival_state
    assert plan.fine_reward == pytest.approx(sum(leg.reward for leg in plan.legs))
    # It stopped because its last plan's predictions were all within xi, not at the cap.
    assert plan.iterations < small.planner.max_iterations
    assert plan.history[-1].beyond_xi == 0
    assert plan.history[-1].cumulative_solves == plan.solves


def test_a_leg_is_the_same_whatever_this_process_solved_before(scenario, solver, legs):
    """The determinism contract (docs/method.md 9): a leg depends on its start and target only,
    not on which legs its process (a pool worker) solved first. start -> 3 after start -> 2 took
    57 IPOPT iterations to another optimum (TOA 5e-3 s off) when the inverse dynamics' sparsity
    was probed on the first leg's weights."""
    from mission.legs.residuals import InverseDynamicsResidual

    x0 = solver.start_state()
    InverseDynamicsResidual._patterns.clear()
    fresh = TransferSolver(scenario)
    fresh.solve(x0, scenario.task(2).position)
    after_another = fresh.solve(x0, scenario.task(3).position)
    np.testing.assert_array_equal(after_another.q, legs[(0, 3)].q)
    assert after_another.toa == legs[(0, 3)].toa
