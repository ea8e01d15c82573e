"""An arm that cannot grasp where a capture leaves the target is refused when the flight is set up,
before anything is planned, with one line naming the scenario file and the fields
(docs/method.md, section 12.3): not after the planning's wait, and not by twenty regrasps.

The probe of tests/vehicles/user_models.py has a yaw and a pitch joint and links of 0.2 + 0.2 m:
straight ahead of its mount it reaches 0.4 m, at full stretch, and no other distance.
"""

from __future__ import annotations

import pytest

from diagrams import simulate
from mission.errors import ScenarioError
from mission.scenario.loading import load_scenario
from mission.vehicles.grasp import grasp_planner_for
from mission.vehicles.registry import make_vehicle
from tests.cli_helpers import run_mission
from tests.vehicles.user_models import PROBE_URDF, spatial_scenario, write_model, write_scenario


def probe_scenario(folder, distance: float, name: str = "probe_arm.yaml"):
    write_model(folder, "probe.urdf", PROBE_URDF)
    data = spatial_scenario()
    data["capture"] = {"distance": distance}
    return write_scenario(folder, data, name)


def test_an_arm_at_full_stretch_is_refused_for_the_captures_distance_tolerance(tmp_path):
    scenario = load_scenario(probe_scenario(tmp_path, 0.4))
    vehicle = make_vehicle(scenario)
    with pytest.raises(ScenarioError) as raised:
        grasp_planner_for(scenario, vehicle)
    message = str(raised.value)
    assert message.startswith("capture.distance: the arm of probe.urdf grasps the point 0.4 m"), (
        message
    )
    assert "not 0.41 m" in message and "simulation.capture_distance_tol" in message, message


def test_an_arm_with_room_beyond_the_tolerance_is_accepted(tmp_path):
    """The same arm and distance, with a capture that leaves the target where the arm reaches:
    hardly farther out and hardly off the axis (stretched, its elbow cannot lift the tool off
    the yaw joint's plane)."""
    path = probe_scenario(tmp_path, 0.4)
    text = path.read_text().replace(
        "capture:\n  distance: 0.4\n", "capture:\n  distance: 0.4\n  cone_half_angle_deg: 0.01\n"
    )
    text += "simulation:\n  capture_distance_tol: 1.0e-6\n  capture_angle_tol_deg: 0.0\n"
    path.write_text(text)  # (tolerances > 0: 0 captures nothing)
    scenario = load_scenario(path)
    planner = grasp_planner_for(scenario, make_vehicle(scenario))
    assert planner.seeds


def test_an_arm_that_cannot_step_sideways_is_refused_for_the_cone(tmp_path):
    """Both joints pitch (a user's arm that plans and flies pose captures): straight ahead it
    grasps at d_cap and beyond, but a capture may leave the target d_cap tan(phi_max + tol) to
    a side, where it grasps nothing (the closed loop aborted and regrasped until it failed)."""
    write_model(
        tmp_path, "probe.urdf", PROBE_URDF.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 1 0"/>', 1)
    )
    data = spatial_scenario()
    data["capture"] = {"distance": 0.3}
    scenario = load_scenario(write_scenario(tmp_path, data, "pitch_pitch.yaml"))
    with pytest.raises(ScenarioError) as raised:
        grasp_planner_for(scenario, make_vehicle(scenario))
    message = str(raised.value)
    assert message.startswith(
        "capture.cone_half_angle_deg: the arm of probe.urdf grasps the point 0.3 m in front of "
        "its mount but not 0.31 m away 5.0 deg to its +y side"
    ), message


@pytest.mark.parametrize("name", ["table1", "debris3d", "inspector4"])
def test_the_built_in_arms_reach_beyond_the_tolerance(name):
    scenario = load_scenario(name)
    assert grasp_planner_for(scenario, make_vehicle(scenario)).seeds


def test_simulate_mission_refuses_the_arm_before_planning(tmp_path, monkeypatch):
    scenario = load_scenario(probe_scenario(tmp_path, 0.4))

    class NoPlanning:
        def __init__(self, *args, **kwargs):
            raise AssertionError("planned before the arm was checked")

    monkeypatch.setattr(simulate, "MissionPlanner", NoPlanning)
    with pytest.raises(ScenarioError, match="capture_distance_tol"):
        simulate.simulate_mission(scenario, capture="arm", progress=False)


def test_the_command_line_names_the_scenario_file(tmp_path):
    probe_scenario(tmp_path, 0.3, "short.yaml")  # no grasp at all 0.3 m ahead
    completed = run_mission("simulate", "--scenario", "short.yaml", "--no-store", cwd=tmp_path)
    assert completed.returncode == 2, completed.stderr
    lines = [x for x in completed.stderr.splitlines() if not x.startswith("WARNING:drake:")]
    assert len(lines) == 1, completed.stderr
    assert lines[0].startswith(
        "mission: error: short.yaml: capture.distance: the arm of probe.urdf reaches no grasp"
    ), lines[0]
    assert completed.stdout == ""
