"""Random layouts: valid by the same validation as scenario files, reachable, seeded."""

import itertools
import math

import numpy as np
import pytest

from mission.cli.main import main
from mission.legs.cache import LegCache
from mission.scenario.layouts import RULES, LayoutError, random_layout
from mission.scenario.loading import load_scenario
from mission.vehicles.registry import make_vehicle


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


def test_a_one_task_layout_plans_at_order_one(tmp_path):
    """The default K = 2 would exceed M = 1: a layout (or file) that gives no order gets M."""
    scenario, text = random_layout(tasks=1, obstacles=0, seed=0)
    assert scenario.planner.order == 1 and "order" not in text


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"tasks": 400, "obstacles": 1}, "no room for task"),
        ({"tasks": 3, "obstacles": 40}, "no room for obstacle"),
        ({"tasks": 3, "obstacles": 1, "seed": -5}, "--seed: must be >= 0, got -5"),
        ({"tasks": 0, "obstacles": 1}, "--tasks: must be >= 1"),
        ({"tasks": 3, "obstacles": 9, "vehicle": "spatial"}, "no room for obstacle"),
        ({"tasks": 3, "obstacles": 1, "vehicle": "boat"}, "--vehicle: unknown 'boat'"),
        ({"tasks": 2.5, "obstacles": 1}, "--tasks: must be an integer, got 2.5"),
        ({"tasks": 3, "obstacles": True}, "--obstacles: must be an integer, got True"),
        ({"tasks": 3, "obstacles": 1, "seed": "7"}, "--seed: must be an integer, got '7'"),
    ],
)
def test_impossible_layouts_are_rejected(kwargs, message):
    with pytest.raises(LayoutError, match=message):
        random_layout(**{"seed": 0, **kwargs})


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


def body_box(scenario) -> np.ndarray:
    r = scenario.spacecraft.body_radius
    w = scenario.workspace
    return np.array([[lo + r, hi - r] for lo, hi in (w.x, w.y, w.z)])


@pytest.mark.parametrize("seed", range(8))
def test_spatial_layouts_keep_the_planar_guarantees_in_3d(seed, tmp_path):
    scenario, text = random_layout(tasks=8, obstacles=3, seed=seed, vehicle="spatial")
    path = tmp_path / "layout.yaml"
    path.write_text(text)
    assert load_scenario(path).to_dict() == scenario.to_dict()  # validated as a hand-written file
    assert scenario.vehicle == "spatial" and scenario.workspace.z == [-2.0, 2.0]
    box, rules = body_box(scenario), RULES["spatial"]
    shells = [(np.array(o.center), scenario.keep_out_radius(o)) for o in scenario.obstacles]
    for (center, shell), obstacle in zip(shells, scenario.obstacles):
        assert rules.obstacle_radius[0] <= obstacle.radius <= rules.obstacle_radius[1]
        # the keep-out shell is inside the body's box with the gap to every face
        assert np.all(center - shell - rules.gap >= box[:, 0] - 1e-9), (center, shell)
        assert np.all(center + shell + rules.gap <= box[:, 1] + 1e-9), (center, shell)
    for (a, ra), (b, rb) in itertools.combinations(shells, 2):  # disjoint, a gap apart
        assert np.linalg.norm(a - b) >= ra + rb + rules.gap - 1e-9
    points = [np.array(scenario.start.position)] + [np.array(t.position) for t in scenario.tasks]
    for p, q in itertools.combinations(points, 2):
        assert np.linalg.norm(p - q) >= rules.spacing - 1e-9
    vehicle = make_vehicle(scenario)
    limit = math.radians(scenario.bounds.tilt_deg - 5.0)
    headings = [
        (y, p) for y in np.linspace(-math.pi, math.pi, 36) for p in np.linspace(-limit, limit, 9)
    ]
    for task in scenario.tasks:  # some capture pose of the vehicle's own is free and within tilt
        free = False
        for heading in headings:
            q = vehicle.capture_pose(task.position, heading)
            assert abs(q[4]) <= limit + 1e-12 and q[3] == 0.0
            inside = np.all((box[:, 0] <= q[:3]) & (q[:3] <= box[:, 1]))
            clear = all(np.linalg.norm(q[:3] - c) >= r for c, r in shells)
            free |= bool(inside and clear)
        assert free, task


def test_spatial_layout_tasks_are_reached_from_the_start():
    scenario, _ = random_layout(tasks=3, obstacles=3, seed=2, vehicle="spatial")
    cache = LegCache(scenario)
    start = cache.solver.start_state()
    legs = cache.solve_many([(start, task_id) for task_id in scenario.task_ids])
    assert all(leg.success for leg in legs), [leg.status for leg in legs]


def test_cli_writes_a_spatial_layout(tmp_path):
    out = tmp_path / "spatial.yaml"
    arguments = ["scenario", "random", "--vehicle", "spatial", "--tasks", "5", "--seed", "1"]
    assert main([*arguments, "-o", str(out)]) == 0
    scenario = load_scenario(out)
    assert scenario.name == "random-m5-o3-s1-spatial" and len(scenario.tasks[0].position) == 3
