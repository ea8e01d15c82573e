"""A simulation's report and capture figures are of the run's own scenario."""

from types import SimpleNamespace

import pytest

from diagrams.capture_plots import capture_signals
from diagrams.sim_report import simulation_report
from mission.scenario.loading import load_scenario


@pytest.mark.parametrize("read", [simulation_report, capture_signals])
def test_a_result_read_under_another_scenario_is_refused(read):
    """A table1 run reported or drawn as debris3d would carry debris3d's name and model (the
    figure stopped Python in a Drake assertion)."""
    result = SimpleNamespace(scenario="table1", arm_captures=[], captures=[], plan=None)
    with pytest.raises(
        ValueError, match="result: a simulation of 'table1', not of the scenario 'debris3d'"
    ):
        read(result, load_scenario("debris3d"))
    table1 = load_scenario("table1")
    result.plan = SimpleNamespace(sequence=table1.task_ids)  # flown on all ten tasks
    shrunk = table1.replace(tasks=table1.tasks[:3])  # the same name
    with pytest.raises(ValueError, match=r"result: a simulation of tasks \[1, 2, 3, 4"):
        read(result, shrunk)
