"""Random layouts: valid by the same validation as scenario files, reachable, seeded."""

import math

import numpy as np
import pytest

from mission.cli.main import main
from mission.legs.cache import LegCache
from mission.scenario.layouts import LayoutError, random_layout
from mission.scenario.loading import load_scenario


@pytest.mark.parametrize("seed", range(8))
def test_layouts_are_valid_and_load_back(seed, tmp_path):
    scenario, text = random_layout(tasks=10, obstacles=3, seed=seed)
    path = tmp_path / "layout.yaml"
    path.write_text(text)
    loaded = load_scenario(path)  # validated as a hand-written file
    assert loaded.to_dict() == scenario.to_dict()
    assert len(loaded.tasks) == 10 and len(loaded.obstacles) == 3
    reach = scenario.spacecraft.mount_offset + scenario.capture.distance
    r = scenario.spacecraft.body_radius
    (x_lo, x_hi), (y_lo, y_hi) = scenario.workspace.x, scenario.workspace.y
    for task in scenario.tasks:  # some capture pose is free (inside the table, outside keep-outs)
        free = []
        for angle in np.linspace(0, 2 * math.pi, 72, endpoint=False):
            body = np.asarray(task.position) - reach * np.array([math.cos(angle), math.sin(angle)])
            inside = x_lo + r <= body[0] <= x_hi - r and y_lo + r <= body[1] <= y_hi - r
            clear = all(
                math.dist(body, o.center) >= scenario.keep_out_radius(o) for o in scenario.obstacles
            )
            free.append(inside and clear)
        assert any(free), task


def test_layouts_are_seeded():
    assert (
        random_layout(tasks=5, obstacles=2, seed=4)[1]
        == random_layout(tasks=5, obstacles=2, seed=4)[1]
    )
    assert (
        random_layout(tasks=5, obstacles=2, seed=4)[1]
        != random_layout(tasks=5, obstacles=2, seed=5)[1]
    )


def test_every_task_of_a_layout_is_reached_from_the_start():
    scenario, _ = random_layout(tasks=4, obstacles=3, seed=11)
    cache = LegCache(scenario)
    start = cache.solver.start_state()
    legs = cache.solve_many([(start, task_id) for task_id in scenario.task_ids])
    assert all(leg.success for leg in legs), [leg.status for leg in legs]


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"tasks": 400, "obstacles": 1}, "no room for task"),
        ({"tasks": 3, "obstacles": 40}, "no room for obstacle"),
        ({"tasks": 0, "obstacles": 1}, "--tasks: must be >= 1"),
        ({"tasks": 3, "obstacles": 1, "vehicle": "spatial"}, "not available yet"),
    ],
)
def test_impossible_layouts_are_rejected(kwargs, message):
    with pytest.raises(LayoutError, match=message):
        random_layout(seed=0, **kwargs)


def test_cli_writes_a_layout_and_rejects_bad_counts(tmp_path, capsys):
    out = tmp_path / "sub" / "layout.yaml"
    assert (
        main(
            [
                "scenario",
                "random",
                "--tasks",
                "6",
                "--obstacles",
                "2",
                "--seed",
                "3",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    assert load_scenario(out).name == "random-m6-o2-s3"
    assert main(["scenario", "random", "--tasks", "400", "-o", str(tmp_path / "x.yaml")]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("mission: error: --tasks 400: no room")
    assert not (tmp_path / "x.yaml").exists()
