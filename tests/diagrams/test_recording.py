"""The Meshcat recording of an arm capture: the arm moves and the captured debris is carried.

A two-task table1 mission planned by the real planner, recorded; the animation read back from the
HTML (tests/meshcat_html.py) must show the first debris at its task point until the grasp, riding
with the gripper through the stow (constant offset while the gripper moves), then in its hold slot
on the body through the next leg.
"""

import dataclasses

import numpy as np
import pytest

from diagrams import simulate_mission
from mission.scenario.loading import load_scenario
from tests.meshcat_html import recorded_tracks

PREFIX = "/drake/visualizer"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    table1 = load_scenario("table1")
    planner = dataclasses.replace(table1.planner, order=1)
    scenario = table1.replace(tasks=[table1.task(5), table1.task(3)], planner=planner)
    path = tmp_path_factory.mktemp("arm") / "arm.html"
    result = simulate_mission(scenario, record=path, progress=False)
    assert result.complete, result.failure
    return scenario, result, recorded_tracks(path), path


def positions(tracks, name):
    return tracks[f"{PREFIX}/{name}"][".position"]


def test_the_debris_is_carried_by_the_gripper_and_stowed_on_the_body(recorded):
    scenario, result, tracks, _ = recorded
    arm = result.arm_captures[0]
    t, debris = positions(tracks, f"debris_task_{arm.task}")
    _, gripper = positions(tracks, "planar_spacecraft/gripper")
    _, body = positions(tracks, "planar_spacecraft/body")
    grasp = arm.start_time + arm.reach_s
    before = t < grasp - 0.1
    assert before.sum() > 5
    assert np.abs(debris[before, :2] - scenario.task(arm.task).position).max() < 1e-12
    # Carried through the stow: a constant offset from the gripper link, which moves.
    stow = (t > grasp + 0.1) & (t < arm.end_time - 0.1)
    offset = np.linalg.norm(debris[stow] - gripper[stow], axis=1)
    assert np.ptp(offset) < 1e-9
    assert np.ptp(gripper[stow], axis=0).max() > 0.05
    # Then in its hold slot, riding with the body through the next leg.
    after = t > arm.end_time + 0.1
    assert np.ptp(body[after], axis=0).max() > 0.1
    assert after.sum() > 5
    slot = np.linalg.norm(debris[after] - body[after], axis=1)
    assert np.ptp(slot) < 1e-9 and slot[0] < scenario.spacecraft.body_radius


def test_the_arm_links_move_in_the_recording(recorded):
    _, _, tracks, _ = recorded
    for link in ("upper_arm", "forearm", "gripper"):
        _, quaternion = tracks[f"{PREFIX}/planar_spacecraft/{link}"][".quaternion"]
        assert np.ptp(quaternion, axis=0).max() > 0.1, link


def test_a_coarser_meshcat_period_records_fewer_frames_of_the_same_mission(recorded, tmp_path):
    """`simulation.meshcat_period` sets Meshcat's period, so the recording's frames, apart from
    the loggers' `publish_period`: the same mission, a smaller page."""
    scenario, result, tracks, default = recorded  # the default period's page
    coarse = scenario.replace(
        simulation=dataclasses.replace(scenario.simulation, meshcat_period=0.2)
    )
    path = tmp_path / "coarse.html"
    flown = simulate_mission(coarse, plan=result.plan, record=path, progress=False)
    # the same captures at the same times: its events fall on the controllers' (a whole multiple
    # of control_period), so it adds no integrator step
    assert [(c.task, c.time, c.reward) for c in flown.captures] == [
        (c.task, c.time, c.reward) for c in result.captures
    ]
    assert len(flown.logs.t) == len(result.logs.t)  # the loggers keep publish_period
    t_fine, _ = positions(tracks, "planar_spacecraft/body")
    t_coarse, _ = positions(recorded_tracks(path), "planar_spacecraft/body")
    np.testing.assert_allclose(np.diff(t_fine), scenario.simulation.publish_period, atol=1e-9)
    np.testing.assert_allclose(np.diff(t_coarse), 0.2, atol=1e-9)
    assert len(t_coarse) <= len(t_fine) // 4 + 1
    # the page: the scene (about 2.3 MB) and the frames; this short mission's 0.8 MB smaller
    assert path.stat().st_size < default.stat().st_size - 500_000
