"""The Meshcat recording opens in headless Chromium: the scene renders and holds the spacecraft.

Needs Debian's `chromium` (`make test` installs it); without it these tests fail, saying so.
"""

import dataclasses
import os
import shutil
import signal
import subprocess

import numpy as np
import pytest

from diagrams import simulate_mission
from mission.scenario.loading import load_scenario
from tests.fake_legs import FakePlanner

pytestmark = pytest.mark.browser

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--virtual-time-budget=10000",
]


@pytest.fixture(scope="module")
def chromium():
    path = shutil.which("chromium")
    if path is None:
        pytest.fail("chromium is not installed: `apt-get install chromium` (make test installs it)")
    return path


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A one-task mission (planned with the real planner), recorded to standalone HTML."""
    table1 = load_scenario("table1")
    planner = dataclasses.replace(table1.planner, order=1)
    scenario = table1.replace(tasks=[table1.task(5)], planner=planner)
    path = tmp_path_factory.mktemp("recording") / "mission.html"
    result = simulate_mission(scenario, record=path, progress=False)
    assert result.complete, result.failure
    return path


@pytest.fixture(scope="module")
def spatial_recording(tmp_path_factory):
    """A two-task debris3d mission on hand-made legs (no solver: cheap), recorded."""
    debris3d = load_scenario("debris3d")
    scenario = debris3d.replace(tasks=[debris3d.task(6), debris3d.task(1)])
    planner = FakePlanner(scenario, [6, 1])
    path = tmp_path_factory.mktemp("recording3d") / "mission3d.html"
    result = simulate_mission(
        scenario, planner=planner, plan=planner.plan(), record=path, progress=False
    )
    assert result.complete, result.failure
    return path


def run_chromium(chromium, tmp_path, *args, attempts=3, timeout=40):
    """Runs headless Chromium; returns its stdout. Headless Chromium now and then never exits
    after a `--virtual-time-budget`: such a run is killed (its whole process group) and retried."""
    for attempt in range(attempts):
        profile = tmp_path / f"profile{attempt}"
        command = [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args]
        process = subprocess.Popen(
            command,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        try:
            stdout, stderr = process.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
            continue
        assert process.returncode == 0, f"chromium failed ({process.returncode}): {stderr[-2000:]}"
        return stdout
    pytest.fail(f"chromium did not finish within {timeout} s in {attempts} attempts")


def test_screenshot_is_not_blank(chromium, recording, tmp_path):
    from matplotlib.image import imread

    png = tmp_path / "mission.png"
    run_chromium(
        chromium, tmp_path, f"--screenshot={png}", "--window-size=1024,768", recording.as_uri()
    )
    assert png.exists(), "chromium wrote no screenshot"
    pixels = imread(png)[..., :3]
    assert pixels.shape[:2] == (768, 1024)
    colours = np.unique((pixels * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 50, f"only {len(colours)} colours: the scene did not render"
    assert pixels.std() > 0.05


def test_scene_tree_holds_the_spacecraft_the_debris_and_the_path(chromium, recording, tmp_path):
    dom = run_chromium(chromium, tmp_path, "--dump-dom", recording.as_uri())
    # Each one a node of the tree by its own title (a bare substring would take "obstacle_0"
    # from "obstacle_0_keep_out", or a name from anywhere in the page).
    for name in ("planar_spacecraft", "debris_task_5", "obstacle_0", "planned_path", "flown_path"):
        assert f'<li class="title">{name}</li>' in dom, f"{name} is not in the Meshcat scene tree"


def test_spatial_recording_renders_the_3d_scene(chromium, spatial_recording, tmp_path):
    from matplotlib.image import imread

    png = tmp_path / "mission3d.png"
    run_chromium(
        chromium,
        tmp_path,
        f"--screenshot={png}",
        "--window-size=1024,768",
        spatial_recording.as_uri(),
    )
    pixels = imread(png)[..., :3]
    # The obstacle spheres (red) and the debris markers (green) are on screen.
    red = (pixels[..., 0] > 0.45) & (pixels[..., 1] < 0.2) & (pixels[..., 2] < 0.2)
    assert red.sum() > 2000, f"{red.sum()} red pixels: no obstacle sphere in view"
    # The markers are translucent (alpha 0.35) over the grey-blue background: green well above
    # red and blue, which nothing else in the scene is (613 such pixels measured).
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    green = (g - r > 0.1) & (g - b > 0.1)
    assert green.sum() > 200, f"{green.sum()} green pixels: no debris marker in view"
    dom = run_chromium(chromium, tmp_path, "--dump-dom", spatial_recording.as_uri())
    for name in (
        "spatial_spacecraft",
        "upper_arm",
        "obstacle_2_keep_out",
        "debris_task_1",
        "task_6_marker",
        "planned_path",
        "flown_path",
    ):
        assert f'<li class="title">{name}</li>' in dom, f"{name} is not in the Meshcat scene tree"
    assert '<li class="title">table</li>' not in dom  # free space
