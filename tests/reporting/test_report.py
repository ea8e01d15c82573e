"""The plan report's comparison block (mission/reporting/report.py): ratios only where their
divisor is not 0."""

import pytest

from mission.reporting.report import comparison
from mission.scenario.loading import load_scenario
from tests.fake_legs import FakePlanner


def test_a_non_tensor_plan_of_no_measurable_wall_time_gives_no_ratio():
    """All its legs read from the store in no time: no ZeroDivisionError, and no ratio."""
    scenario = load_scenario("table1")
    plans = {}
    for method, sequence, wall in (("nontensor", [5, 3], 0.0), ("evolution", [3, 5], 1.2)):
        plan = FakePlanner(scenario, sequence).plan()
        plan.method, plan.wall_s, plan.solves, plan.order = method, wall, 2, 1
        plans[method] = plan
    assert "evolution_time_ratio_to_nontensor" not in comparison(plans)
    plans["nontensor"].wall_s = 0.4
    assert comparison(plans)["evolution_time_ratio_to_nontensor"] == pytest.approx(3.0)
