"""Tensors, Lambda semantics, the evolution loop and the report, on a stub leg solver.

The stub is a deterministic, coupled leg model: a leg's TOA grows with the distance to the target
and with how far the arrival attitude must turn from the start attitude, and its arrival state
depends on where it came from. That is enough to make order matter and to exercise every rule
of docs/method.md sections 4-5 without trajectory optimisation (the real solver is tested elsewhere).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import itertools
import math

import numpy as np
import pytest

from mission.legs.cache import LegCache
from mission.legs.result import LegResult
from mission.planning.exact import brute_force
from mission.planning.planner import MissionPlanner
from mission.planning.tensors import EffectivenessTensors
from mission.reporting.report import make_report
from mission.scenario.loading import load_scenario
from mission.vehicles.models import MODELS_DIR
from mission.vehicles.registry import make_vehicle


class StubSolver:
    """Stands in for TransferSolver: same interface, closed-form legs, every call recorded."""

    def __init__(self, scenario):
        self.scenario = scenario
        self.vehicle = make_vehicle(scenario)
        self.calls: list[tuple[bytes, tuple[float, float]]] = []

    def start_state(self):
        return self.vehicle.rest_state(self.scenario.start.position, self.scenario.start.attitude)

    def reward(self, toa):
        return self.scenario.reward.R * math.exp(-self.scenario.reward.alpha * toa)

    def solve(self, x0, target, warm_start=None):  # closed form: a warm start changes nothing
        x0, target = np.asarray(x0, float), np.asarray(target, float)
        self.calls.append((np.round(x0, 9).tobytes(), tuple(target)))
        heading = math.atan2(target[1] - x0[1], target[0] - x0[0])
        turn = abs(math.remainder(heading - x0[2], 2 * math.pi))
        toa = 5.0 + 20.0 * float(np.linalg.norm(target - x0[:2])) + 8.0 * turn
        # Arrival offset along the approach heading depends on the turn: coupling to the past.
        q_end = self.vehicle.capture_pose(target, heading + 0.3 * turn)
        t = np.linspace(0.0, toa, 5)
        q = np.linspace(x0[:3], q_end, 5)
        v = np.zeros((5, 3))
        return LegResult(
            True,
            "Stub",
            1,
            toa,
            0.01 * toa,
            self.reward(toa),
            t,
            q,
            v,
            np.zeros((5, 3)),
            0.0,
            1,
            target,
        )


def small_scenario(num_tasks: int = 4, **planner):
    scenario = load_scenario("table1")
    changes = {"tasks": scenario.tasks[:num_tasks]}
    if planner:
        import dataclasses

        changes["planner"] = dataclasses.replace(scenario.planner, **planner)
    return scenario.replace(**changes)


def make_cache(scenario):
    return LegCache(scenario, solver=StubSolver(scenario))


def test_chain_entries_are_arrivals_of_the_whole_chain_from_the_start():
    scenario = small_scenario(4)
    cache = make_cache(scenario)
    tensors = EffectivenessTensors(cache, order=2)
    entry = tensors.compute((2, 1, 3))
    # U_2(2, 1, 3): fly 0 -> 2 -> 1 -> 3 by hand and compare.
    solver = cache.solver
    x = solver.start_state()
    for task in (2, 1, 3):
        x = solver.solve(x, scenario.task(task).position).arrival_state
    np.testing.assert_allclose(entry.arrival_state, x)
    # The chain's prefixes are entries too, and were solved once each.
    assert {(2,), (2, 1), (2, 1, 3)} <= set(tensors.entries)
    assert cache.solves == 3


def test_dense_cells_map_to_chains_with_zero_padding():
    tensors = EffectivenessTensors(make_cache(small_scenario(4)), order=2)
    assert tensors.chain_of_cell((0, 0, 3)) == (3,)  # leg X0 -> 3
    assert tensors.chain_of_cell((0, 2, 3)) == (2, 3)  # chain 0 -> 2 -> 3
    assert tensors.chain_of_cell((1, 2, 3)) == (1, 2, 3)
    assert tensors.cell_of_chain((2, 3)) == (0, 2, 3)
    cells = list(tensors.valid_cells())
    # M + M(M-1) + M(M-1)(M-2) cells for K = 2: the exhaustive tensor's entries.
    assert len(cells) == 4 + 12 + 24
    assert all(len(set(tensors.chain_of_cell(c))) == len(tensors.chain_of_cell(c)) for c in cells)


def test_lambda_ones_computes_every_entry_and_zeros_computes_none():
    scenario = small_scenario(4)
    cache = make_cache(scenario)
    tensors = EffectivenessTensors(cache, order=2)
    assert not tensors.computed_table().any()
    tensors.reward_tensor()  # estimates only: no solve
    assert cache.solves == 0
    tensors.mark_all()
    for chain in tensors.marked_chains():
        tensors.compute(chain)
    computed = tensors.computed_table()
    for cell in tensors.valid_cells():
        assert computed[cell]
    assert cache.solves == 40  # one solve per distinct (start state, target)


def test_predictions_fall_back_from_computed_to_lower_order_to_geometric():
    tensors = EffectivenessTensors(make_cache(small_scenario(4)), order=2)
    assert tensors.predict((1, 2, 3)).source == "geometric"
    tensors.compute((2, 3))
    lower = tensors.predict((1, 2, 3))
    assert lower.source == "lower" and lower.chain == (2, 3)
    tensors.compute((4, 1, 2, 3))
    deeper = tensors.predict((1, 2, 3))
    assert deeper.source == "deeper" and deeper.chain == (4, 1, 2, 3)
    exact = tensors.compute((1, 2, 3))
    assert tensors.predict((1, 2, 3)).source == "computed"
    assert tensors.predict((1, 2, 3)).reward == exact.reward


def test_reward_tensor_gives_brute_force_the_true_optimum_when_order_covers_all_tasks():
    scenario = small_scenario(3)
    cache = make_cache(scenario)
    tensors = EffectivenessTensors(cache, order=3)
    tensors.mark_all()
    for chain in tensors.marked_chains():
        tensors.compute(chain)
    best = brute_force(tensors.reward_tensor())
    # With K = M every prediction is exact: brute force on W equals brute force on fine rewards.
    fine = {
        seq: sum(tensors.compute(seq[: j + 1]).reward for j in range(3))
        for seq in itertools.permutations((1, 2, 3))
    }
    assert best.reward == pytest.approx(max(fine.values()))


@pytest.mark.parametrize("method", ["nontensor", "tensor", "evolution"])
def test_methods_report_chained_legs_with_consistent_rewards_and_solve_counts(method):
    scenario = small_scenario(5)
    cache = make_cache(scenario)
    plan = MissionPlanner(scenario, method=method, progress=False, cache=cache).plan()
    assert sorted(plan.sequence) == sorted(scenario.task_ids)
    # Legs chain: each starts at the previous arrival, the first at the start state.
    np.testing.assert_allclose(plan.legs[0].start_state, cache.solver.start_state())
    for before, after in zip(plan.legs[:-1], plan.legs[1:]):
        np.testing.assert_allclose(after.start_state, before.arrival_state)
    # Fine reward is R exp(-alpha TOA) summed over the legs.
    R, alpha = scenario.reward.R, scenario.reward.alpha
    assert plan.fine_reward == pytest.approx(
        sum(R * math.exp(-alpha * leg.toa) for leg in plan.legs)
    )
    # Solves counted = distinct (start state, target) pairs the solver was actually called with.
    calls = cache.solver.calls
    assert len(calls) == len(set(calls)) == plan.solves


def test_solve_counts_of_the_methods_are_ordered_as_in_the_paper():
    scenario = small_scenario(5)
    solves = {
        method: MissionPlanner(scenario, method=method, progress=False, cache=make_cache(scenario))
        .plan()
        .solves
        for method in ("nontensor", "tensor", "evolution")
    }
    assert solves["nontensor"] == 5  # fine planning only
    assert solves["tensor"] >= 5 + 20 + 60  # every order-2 entry
    assert solves["nontensor"] <= solves["evolution"] < solves["tensor"]


def test_evolution_stops_with_predictions_within_xi_or_at_the_cap():
    scenario = small_scenario(5, max_iterations=30, estimate="geometric")
    plan = MissionPlanner(
        scenario, method="evolution", progress=False, cache=make_cache(scenario)
    ).plan()
    assert plan.iterations == len(plan.history) < 30
    last = plan.history[-1]  # the loop stopped on a fully fine-planned plan within xi
    assert last.beyond_xi == 0 and last.fine_legs == len(plan.sequence)
    # The plan returned is the best fully fine-planned one seen, the last one included.
    fine = [r.fine_reward for r in plan.history if r.fine_reward is not None]
    assert plan.fine_reward == max(fine) >= last.fine_reward
    capped = small_scenario(5, max_iterations=1, estimate="geometric")
    plan = MissionPlanner(
        capped, method="evolution", progress=False, cache=make_cache(capped)
    ).plan()
    assert plan.iterations == 1


def test_evolution_matches_exhaustive_tensor_reward_with_fewer_solves():
    scenario = small_scenario(6)
    tensor = MissionPlanner(
        scenario, method="tensor", progress=False, cache=make_cache(scenario)
    ).plan()
    evolution = MissionPlanner(
        scenario, method="evolution", progress=False, cache=make_cache(scenario)
    ).plan()
    assert evolution.fine_reward >= 0.99 * tensor.fine_reward
    assert evolution.solves < 0.5 * tensor.solves


def test_replan_from_a_new_state_reuses_legs_and_plans_only_the_remaining_tasks():
    scenario = small_scenario(4)
    cache = make_cache(scenario)
    planner = MissionPlanner(scenario, method="evolution", progress=False, cache=cache)
    first = planner.plan()
    done = first.sequence[:1]
    state = first.legs[0].arrival_state
    replanned = planner.replan(state, [t for t in scenario.task_ids if t not in done])
    assert sorted(replanned.sequence) == sorted(set(scenario.task_ids) - set(done))
    np.testing.assert_allclose(replanned.legs[0].start_state, state)
    calls = cache.solver.calls
    assert len(calls) == len(set(calls)) == planner.solves


def test_report_has_the_documented_shape():
    scenario = small_scenario(3)
    plans = {
        m: MissionPlanner(scenario, method=m, progress=False, cache=make_cache(scenario)).plan()
        for m in ("nontensor", "tensor", "evolution")
    }
    report = make_report(scenario, plans)
    assert report["scenario"]["name"] == "table1"
    assert len(report["scenario"]["tasks"]) == 3
    assert set(report) == {"scenario", "model_sha256", "software", "methods", "comparison"}
    assert report["software"]["drake"] == importlib.metadata.version("drake")
    assert set(report["software"]) == {"spacecraft-missions", "drake", "numpy", "python"}
    model = MODELS_DIR / "planar_spacecraft.sdf"  # the content the legs were solved for
    assert report["model_sha256"] == hashlib.sha256(model.read_bytes()).hexdigest()
    for data in report["methods"].values():
        legs = data["legs"]
        assert [leg["to"] for leg in legs] == data["sequence"]
        assert legs[0]["from"] == 0
        assert [leg["from"] for leg in legs[1:]] == data["sequence"][:-1]
        assert data["fine_reward"] == pytest.approx(sum(leg["reward"] for leg in legs))
        for leg in legs:
            assert leg["t"][0] == 0.0
            assert all(len(row) == 3 for row in leg["q"] + leg["v"] + leg["u"])
    assert 0 < report["comparison"]["evolution_solves_fraction"] < 1


@pytest.mark.parametrize(
    "arguments, message",
    [
        ({"order": "2"}, r"order: must be in \[1, 10\], got '2'"),
        ({"order": 11}, r"order: must be in \[1, 10\], got 11"),
        ({"workers": 0}, "workers: must be an integer >= 1, got 0"),
        ({"method": "foo"}, "method: unknown 'foo'"),
    ],
)
def test_a_planner_with_a_bad_argument_is_refused_naming_it(arguments, message):
    with pytest.raises(ValueError, match=message):
        MissionPlanner(load_scenario("table1"), progress=False, **arguments)


@pytest.mark.parametrize("remaining", [[1, 1], [], [99]])
def test_a_replan_of_tasks_that_are_not_the_scenario_s_is_refused(remaining):
    planner = MissionPlanner(load_scenario("table1"), method="nontensor", progress=False)
    with pytest.raises(ValueError, match="remaining: expected distinct task ids of the scenario"):
        planner.replan(planner.cache.solver.start_state(), remaining)
    assert planner.cache.solves == 0  # refused before any leg


def test_a_cache_of_another_leg_problem_or_beside_a_store_is_refused(tmp_path):
    """A LegCache of debris3d would plan debris3d's mission under table1's name."""
    from mission.legs.store import LegStore

    table1, debris3d = load_scenario("table1"), load_scenario("debris3d")
    with pytest.raises(ValueError, match="cache: a LegCache of another leg problem"):
        MissionPlanner(table1, method="nontensor", progress=False, cache=LegCache(debris3d))
    with pytest.raises(ValueError, match="brings its own executor and store"):
        MissionPlanner(table1, progress=False, cache=LegCache(table1), store=tmp_path)
    with pytest.raises(TypeError, match="scenario: expected a Scenario"):
        MissionPlanner("table1")
    planner = MissionPlanner(table1, progress=False, store=tmp_path / "legs")  # a folder
    assert isinstance(planner.cache.store, LegStore)
    assert planner.cache.store.root == tmp_path / "legs"


def test_replan_refuses_a_state_or_tasks_it_cannot_plan_from():
    planner = MissionPlanner(load_scenario("table1"), method="nontensor", progress=False)
    for state in ("abc", [0.0] * 5, [float("nan")] * 6):
        with pytest.raises(ValueError, match=r"state: expected the vehicle's \[q, v\], 6 finite"):
            planner.replan(state, [1])
    with pytest.raises(ValueError, match=r"remaining: expected distinct task ids"):
        planner.replan([0.0] * 6, [1.0])
