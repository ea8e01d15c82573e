"""Seeded random layouts: tasks, obstacles and a start that make a valid, reachable scenario.

    scenario, text = random_layout(tasks=10, obstacles=3, seed=0)   # text: the scenario's YAML
    scenario, text = random_layout(tasks=8, obstacles=3, seed=0, vehicle="spatial")
    scenario, text = random_layout(tasks=8, obstacles=3, seed=0, base=load_layout_base(path))

Drawn for the vehicle's defaults, or for a base scenario's spacecraft, workspace and settings
(mission/scenario/layout_base.py: a user's own spacecraft, say).

Rules (on top of the validation every scenario file gets, which the layout is run through), in the
vehicle's own workspace and dimension (planar: the 6 m x 3 m table; spatial: the free space
[-4, 4] x [-4, 4] x [-2, 2] m), with the vehicle's body radius, margin, mount offset and capture
distance (`mission.scenario.types`, VEHICLE_DEFAULTS), or the base scenario's:
    - obstacles (circles / spheres): radius uniform in the vehicle's `LayoutRules.obstacle_radius`;
      each keep-out (radius + body radius + margin, about the body centre) stays `gap` away from
      every face of the body's box (the workspace less the body radius) and from every other
      keep-out, so the keep-outs are disjoint and inside the box: the free space is connected and
      every point of it can be reached;
    - start and tasks: inside the body's box, outside every keep-out, at least `spacing` apart;
    - every task has room for a capture pose: some approach direction puts the body's centre (at
      mount offset + capture distance from the task) inside the box and outside every keep-out;
      the spatial directions have roll 0 and |pitch| <= bounds.tilt_deg - PITCH_MARGIN_DEG (the
      margin the spatial vehicle keeps its headings inside the tilt bound), so the pose is
      reachable within the tilt limits.
Coordinates are rounded to the millimetre before the checks, so the written file is what was
checked.
"""

from __future__ import annotations

import json
import math
import re
import shlex
from dataclasses import dataclass

import numpy as np

from mission.errors import MissionError, ScenarioError
from mission.number_kinds import is_integer
from mission.scenario.layout_base import LayoutBase
from mission.scenario.loading import parse_scenario, with_vehicle_defaults
from mission.scenario.schema import from_plain
from mission.scenario.types import Scenario
from mission.scenario.vehicle_forms import FORMS, VEHICLES


@dataclass(frozen=True)
class LayoutRules:
    obstacle_radius: tuple[float, float]  # radius drawn uniformly in this range [m]
    gap: float  # free channel between keep-outs, and between a keep-out and the box faces [m]
    spacing: float  # least distance between two tasks, or a task and the start [m]


RULES = {
    # a body diameter (2 x 0.15 m) between keep-outs; tasks a body diameter apart
    "planar": LayoutRules(obstacle_radius=(0.10, 0.20), gap=0.30, spacing=0.30),
    # debris3d's spheres have radius 0.40 m; keep-outs of 0.80-1.00 m leave room for three of
    # them in the 3.1 m of the body's z range; tasks a reach (mount 0.20 + capture 0.40 m) apart
    "spatial": LayoutRules(obstacle_radius=(0.30, 0.50), gap=0.30, spacing=0.60),
}
# approach directions tried in the plane (planar); every other one as yaws (spatial: 36)
HEADINGS = 72
PITCHES = 11  # spatial: pitches tried, evenly over [-limit, limit]
PITCH_MARGIN_DEG = 5.0  # spatial: capture pitch kept this far inside bounds.tilt_deg [deg]
TRIES = 2000  # samples per object before the layout is declared impossible
DECIMALS = 3  # [m] millimetres
PLAIN_NAME = re.compile(r"[A-Za-z0-9_.+-]+")  # written as is; any other name quoted (a base's)


class LayoutError(MissionError, ValueError):
    """No valid layout could be drawn (too many objects for the workspace); one line, a user
    error wherever it is raised (the command line prints it and exits with status 2)."""


def vehicle_defaults(vehicle: str) -> Scenario:
    """A scenario of `vehicle` with every default (VEHICLE_DEFAULTS applied), not validated:
    the workspace, spacecraft, capture and bounds a layout is drawn for."""
    dims = FORMS[vehicle].dims
    data = {
        "name": "defaults",
        "vehicle": vehicle,
        "start": {"position": [0.0] * dims},
        "tasks": [{"id": 1, "position": [0.0] * dims}],
    }
    return from_plain(Scenario, with_vehicle_defaults(data))


def check_layout_arguments(
    *, tasks: int, obstacles: int, vehicle: str = "planar", seed: int = 0
) -> None:
    """Refuses counts, a vehicle or a seed no layout could be drawn with (`LayoutError`; named
    by the command line's flags, which are the keywords of `random_layout`)."""
    for key, value in (("seed", seed), ("tasks", tasks), ("obstacles", obstacles)):
        if not is_integer(value):
            raise LayoutError(f"--{key}: must be an integer, got {value!r}")
    if seed < 0:
        raise LayoutError(f"--seed: must be >= 0, got {seed}")  # as NumPy's generators
    if vehicle not in VEHICLES:
        raise LayoutError(f"--vehicle: unknown {vehicle!r} (expected one of {', '.join(VEHICLES)})")
    if tasks < 1:
        raise LayoutError(f"--tasks: must be >= 1, got {tasks}")
    if obstacles < 0:
        raise LayoutError(f"--obstacles: must be >= 0, got {obstacles}")


def layout_vehicle(vehicle: str | None, base: LayoutBase | None) -> str:
    """The vehicle of a layout: the base's (`vehicle` None or the same), else `vehicle` (planar
    when None).

    Raises:
        LayoutError: `vehicle` is not the base's.
    """
    if base is None:
        return vehicle or "planar"
    if vehicle not in (None, base.vehicle):
        raise LayoutError(
            f"--vehicle {vehicle}: the base scenario {base.name} is {base.vehicle}; "
            f"leave --vehicle out or give a {vehicle} base"
        )
    return base.vehicle


def random_layout(
    *,
    tasks: int,
    obstacles: int,
    seed: int,
    vehicle: str | None = None,
    base: LayoutBase | None = None,
) -> tuple[Scenario, str]:
    """Draws a valid layout and returns it as a validated Scenario and its YAML text.

    Args:
        vehicle: "planar" (when None and no base) or "spatial": drawn for its defaults.
        base: drawn for this scenario's spacecraft, workspace and settings instead (its vehicle
            is the layout's; `vehicle`, if given, must be the same).

    Raises:
        LayoutError: a count or the vehicle is out of range, or the objects do not fit.
        ScenarioError: the layout fails the scenario validation.
    """
    vehicle = layout_vehicle(vehicle, base)
    check_layout_arguments(tasks=tasks, obstacles=obstacles, vehicle=vehicle, seed=seed)
    order = (base.settings.get("planner") or {}).get("order") if base is not None else None
    if isinstance(order, int) and tasks < order:
        raise LayoutError(
            f"--tasks {tasks}: the base scenario {base.name} plans at planner.order = {order}; "
            f"give at least {order} tasks"
        )
    rng = np.random.default_rng(seed)
    defaults = vehicle_defaults(vehicle) if base is None else base.scenario
    rules = RULES[vehicle]
    box = _free_box(defaults)
    placed = _place_obstacles(rng, box, obstacles, defaults, rules)
    extra = defaults.spacecraft.body_radius + defaults.spacecraft.margin
    keep_outs = [(c, r + extra) for c, r in placed]
    directions = _capture_offsets(defaults)
    points = _place_points(rng, box, keep_outs, tasks + 1, rules.spacing, directions)
    recipe = f"--tasks {tasks} --obstacles {obstacles} --seed {seed}"
    if base is None:
        name = f"random-m{tasks}-o{obstacles}-s{seed}{FORMS[vehicle].layout_suffix}"
        recipe, settings = f"{recipe} --vehicle {vehicle}", ""
    else:
        name = f"{base.name}-m{tasks}-o{obstacles}-s{seed}"
        source = shlex.quote(" ".join(base.source.splitlines()))  # one comment line
        recipe, settings = f"{recipe} --base {source}", base.settings_yaml()
    text = _yaml(name, vehicle, points[0], points[1:], placed, recipe, settings)
    return parse_scenario(text, source=f"{name}.yaml"), text


def _free_box(defaults: Scenario) -> np.ndarray:
    """(dims, 2) bounds of the body centre: the workspace less the body radius."""
    r = defaults.spacecraft.body_radius
    workspace = defaults.workspace
    extents = [e for e in (workspace.x, workspace.y, workspace.z) if e is not None]
    return np.array([[lo + r, hi - r] for lo, hi in extents])


def _uniform(rng, box) -> np.ndarray:
    return np.round(rng.uniform(box[:, 0], box[:, 1]), DECIMALS)


def _place_obstacles(rng, box, count: int, defaults, rules) -> list[tuple[np.ndarray, float]]:
    gap = rules.gap
    extra = defaults.spacecraft.body_radius + defaults.spacecraft.margin
    placed: list[tuple[np.ndarray, float]] = []
    for index in range(count):
        for _ in range(TRIES):
            radius = round(float(rng.uniform(*rules.obstacle_radius)), DECIMALS)
            keep_out = radius + extra
            inner = box + np.array([keep_out + gap, -(keep_out + gap)])
            if np.any(inner[:, 0] >= inner[:, 1]):
                raise LayoutError(f"--obstacles: obstacle {index} does not fit in the workspace")
            center = _uniform(rng, inner)
            if all(math.dist(center, c) >= keep_out + r + extra + gap for c, r in placed):
                placed.append((center, radius))
                break
        else:
            raise LayoutError(f"--obstacles {count}: no room for obstacle {index}; use fewer")
    return placed


def _place_points(rng, box, keep_outs, count: int, spacing, offsets) -> list[np.ndarray]:
    """The start, then the tasks: free points with room for a capture pose."""
    points: list[np.ndarray] = []
    for index in range(count):
        for _ in range(TRIES):
            p = _uniform(rng, box)
            if not _free(p, box, keep_outs):
                continue
            if any(math.dist(p, q) < spacing for q in points):
                continue
            if index > 0 and not any(_free(p - offset, box, keep_outs) for offset in offsets):
                continue
            points.append(p)
            break
        else:
            what = "the start" if index == 0 else f"task {index}"
            raise LayoutError(
                f"--tasks {count - 1}: no room for {what}; use fewer tasks or obstacles"
            )
    return points


def _free(p, box, keep_outs) -> bool:
    inside = bool(np.all((box[:, 0] <= p) & (p <= box[:, 1])))
    return inside and all(math.dist(p, c) >= r for c, r in keep_outs)


def _capture_offsets(defaults: Scenario) -> list[np.ndarray]:
    """Task minus body centre of the capture poses tried: the reach (mount offset + capture
    distance) along each approach direction (spatial: roll 0, pitch within the tilt limits)."""
    reach = defaults.spacecraft.mount_offset + defaults.capture.distance
    yaws = np.linspace(0.0, 2 * math.pi, HEADINGS, endpoint=False)
    if FORMS[defaults.vehicle].dims == 2:
        return [reach * np.array([math.cos(yaw), math.sin(yaw)]) for yaw in yaws]
    limit = math.radians(defaults.bounds.tilt_deg - PITCH_MARGIN_DEG)
    return [
        reach * np.array([math.cos(y) * math.cos(p), math.sin(y) * math.cos(p), -math.sin(p)])
        for p in np.linspace(-limit, limit, PITCHES)
        for y in yaws[::2]
    ]


def _yaml(name, vehicle, start, tasks, obstacles, recipe: str, settings: str) -> str:
    def point(p) -> str:
        return "[" + ", ".join(f"{float(x):.3f}" for x in p) + "]"

    attitude = f"{FORMS[vehicle].zero_attitude}}}   # [m], [rad]"
    lines = [
        f"# Random layout: mission scenario random {recipe}",
        "# Every parameter not listed takes its default from mission/scenario/types.py.",
        f"name: {name if PLAIN_NAME.fullmatch(name) else json.dumps(name)}",
        f"vehicle: {vehicle}",
        *([settings.rstrip("\n")] if settings else []),
        f"start: {{position: {point(start)}, attitude: {attitude}; at rest",
        "tasks:                     # task points [m]",
        *[f"  - {{id: {i}, position: {point(p)}}}" for i, p in enumerate(tasks, start=1)],
    ]
    if obstacles:
        lines.append("obstacles:                 # centre [m], radius [m]")
        lines += [f"  - {{center: {point(c)}, radius: {r:.3f}}}" for c, r in obstacles]
    return "\n".join(lines) + "\n"


__all__ = [
    "LayoutError",
    "LayoutRules",
    "RULES",
    "ScenarioError",
    "check_layout_arguments",
    "layout_vehicle",
    "random_layout",
]
