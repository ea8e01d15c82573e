"""Scenario files: docs/method.md defaults, the built-in table1, overrides and every rejection."""

from __future__ import annotations

import dataclasses
import re
import sys
from pathlib import Path

import pytest
import yaml

from mission.errors import ScenarioError
from mission.scenario.loading import load_scenario, parse_scenario
from mission.scenario.types import Scenario
from tests.cli_helpers import ROOT, run_mission  # noqa: E402

# The minimal file (issue 2, item 3): everything else defaults to docs/method.md, section 7.
MINIMAL_YAML = """\
name: table1
vehicle: planar            # planar | spatial
start: {position: [-1.80, 0.00], attitude: 0.0}
tasks:
  - {id: 1, position: [1.11, 0.65]}
  - {id: 2, position: [0.43, -1.05]}
obstacles:
  - {center: [0.40, 0.60], radius: 0.15}
reward: {R: 100.0, alpha: 0.05}
planner: {order: 2, xi: 0.1, seed: 0}
"""

# docs/method.md sections 2, 3.1 and 7, field by field: this test is the contract check of the defaults.
METHOD_DEFAULTS = {
    ("spacecraft", "mass"): 12.731,  # kg
    ("spacecraft", "inertia"): 0.085,  # kg m^2
    ("spacecraft", "body_radius"): 0.15,  # m
    ("spacecraft", "margin"): 0.05,  # m
    ("spacecraft", "mount_offset"): 0.10,  # r_c [m]
    ("capture", "distance"): 0.15,  # d_cap [m]
    ("capture", "cone_half_angle_deg"): 4.0,  # phi_max [deg]
    ("capture", "final_approach_fraction"): 0.30,  # f_fov
    ("bounds", "force"): 0.5,  # N
    ("bounds", "torque"): 0.05,  # N m
    ("bounds", "speed"): 0.2,  # m/s
    ("bounds", "angular_rate"): 0.5,  # rad/s
    ("bounds", "duration"): [1.0, 120.0],  # s
    ("workspace", "x"): [-3.0, 3.0],  # m
    ("workspace", "y"): [-1.5, 1.5],  # m
    ("cost", "time_weight"): 0.01,  # w_T
    ("reward", "R"): 100.0,
    ("reward", "alpha"): 0.05,  # 1/s
    ("planner", "order"): 2,  # K
    ("planner", "xi"): 0.1,  # m
}

# docs/method.md, section 3.2 (the paper's Table 1 and this project's obstacles).
TABLE1_START = [-1.80, 0.00]
TABLE1_TASKS = {
    1: [1.11, 0.65], 2: [0.43, -1.05], 3: [0.12, -0.82], 4: [1.19, 1.16], 5: [-1.76, -0.14],
    6: [-0.65, 0.39], 7: [-1.53, -0.79], 8: [-0.12, 0.06], 9: [1.64, 0.85], 10: [-1.77, 0.17],
}  # fmt: skip
TABLE1_OBSTACLES = [([0.40, 0.60], 0.15), ([-1.05, -0.25], 0.15), ([0.75, -0.25], 0.15)]


def minimal_data() -> dict:
    return yaml.safe_load(MINIMAL_YAML)


def write(tmp_path: Path, data, name: str = "scenario.yaml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def field_value(scenario: Scenario, keys: tuple[str, ...]):
    value = scenario
    for key in keys:
        value = getattr(value, key)
    return value


def test_minimal_file_loads_with_method_defaults(tmp_path):
    scenario = load_scenario(write(tmp_path, MINIMAL_YAML))
    assert scenario.name == "table1"
    assert scenario.vehicle == "planar"
    assert scenario.start.position == [-1.80, 0.00]
    assert scenario.start.attitude == 0.0
    assert scenario.task_ids == [1, 2]
    assert scenario.task(2).position == [0.43, -1.05]
    assert [(o.center, o.radius) for o in scenario.obstacles] == [([0.40, 0.60], 0.15)]
    assert scenario.planner.seed == 0
    for keys, expected in METHOD_DEFAULTS.items():
        assert field_value(scenario, keys) == pytest.approx(expected), ".".join(keys)


def test_yaml_merge_keys_read_as_yaml_means_them():
    """`<<: *anchor` merges the anchored mapping; a key of the mapping itself wins over it, and a
    key given twice in one mapping is still refused."""
    text = MINIMAL_YAML.replace(
        "  - {id: 1, position: [1.11, 0.65]}\n  - {id: 2, position: [0.43, -1.05]}",
        "  - &first {id: 1, position: [1.11, 0.65]}\n  - {<<: *first, id: 2, position: [0.43, -1.05]}",
    ).replace(
        "  - {center: [0.40, 0.60], radius: 0.15}",
        "  - &rock {center: [0.40, 0.60], radius: 0.15}\n  - {<<: *rock, center: [-1.0, 1.0]}",
    )
    scenario = parse_scenario(text)
    assert scenario.task_ids == [1, 2]
    assert scenario.task(2).position == [0.43, -1.05]  # its own key wins
    assert scenario.obstacles[1].radius == 0.15  # a key it does not give is merged in
    assert scenario.obstacles[1].center == [-1.0, 1.0]
    twice = text.replace("id: 2, position", "id: 2, id: 3, position")
    with pytest.raises(ScenarioError, match="id: given twice"):
        parse_scenario(twice)


def test_table1_is_method_section_1_3():
    scenario = load_scenario("table1")
    assert scenario.start.position == pytest.approx(TABLE1_START)
    assert scenario.start.attitude == 0.0
    assert {task.id: task.position for task in scenario.tasks} == TABLE1_TASKS
    assert [(o.center, o.radius) for o in scenario.obstacles] == TABLE1_OBSTACLES
    for keys, expected in METHOD_DEFAULTS.items():
        assert field_value(scenario, keys) == pytest.approx(expected), ".".join(keys)


def test_table1_loads_by_path_as_by_name():
    by_path = load_scenario(ROOT / "mission" / "scenario" / "builtin" / "table1.yaml")
    assert by_path == load_scenario("table1")


def test_to_dict_round_trips_every_parameter(tmp_path):
    scenario = load_scenario("table1")
    plain = scenario.to_dict()
    assert set(plain) == {f.name for f in dataclasses.fields(Scenario)}
    assert load_scenario(write(tmp_path, plain)) == scenario


def test_nested_override_keeps_sibling_defaults(tmp_path):
    data = minimal_data()
    data["bounds"] = {"force": 0.4}
    data["planner"] = {"order": 1, "xi": 0.2, "seed": 3, "ga": {"population": 50}}
    scenario = load_scenario(write(tmp_path, data))
    assert scenario.bounds.force == 0.4
    assert scenario.bounds.torque == METHOD_DEFAULTS[("bounds", "torque")]
    assert (scenario.planner.order, scenario.planner.xi, scenario.planner.seed) == (1, 0.2, 3)
    assert scenario.planner.ga.population == 50
    default = load_scenario(write(tmp_path, MINIMAL_YAML, "default.yaml"))
    assert scenario.planner.ga.generations == default.planner.ga.generations


def fifteen_tasks() -> list[dict]:
    """Fifteen tasks on the table, spaced, clear of MINIMAL_YAML's obstacle and start."""
    spots = [(x, y) for y in (-1.0, 1.2) for x in (-1.2, -0.6, 0.0, 0.6, 1.2, 1.8, 2.4)]
    return [{"id": i + 1, "position": list(p)} for i, p in enumerate([*spots, (2.4, 0.1)])]


def set_path(data: dict, dotted: str, value) -> dict:
    """Sets `a.b[1].c` in nested plain data."""
    target, keys = data, dotted.replace("[", ".").replace("]", "").split(".")
    for key in keys[:-1]:
        key = int(key) if key.isdigit() else key
        if not isinstance(key, int) and key not in target:
            target[key] = {}
        target = target[key]
    last = keys[-1]
    target[int(last) if last.isdigit() else last] = value
    return data


def drop(data: dict, key: str) -> dict:
    del data[key]
    return data


REJECTED = {
    # id: (modified plain data, field named in the message)
    "missing name": (lambda d: drop(d, "name"), "name"),
    "name with a terminal escape": (lambda d: set_path(d, "name", "a\x1b[31mb"), "name"),
    "name over two lines": (lambda d: set_path(d, "name", "a\nb"), "name"),
    "missing tasks": (lambda d: drop(d, "tasks"), "tasks"),
    "missing task position": (lambda d: set_path(d, "tasks", [{"id": 1}]), "tasks[0].position"),
    "unknown top-level key": (lambda d: set_path(d, "planer", {"order": 2}), "planer"),
    "unknown nested key": (lambda d: set_path(d, "reward", {"R": 1, "alhpa": 2}), "reward.alhpa"),
    "unknown deep key": (lambda d: set_path(d, "planner.ga.popultion", 5), "planner.ga.popultion"),
    "order: two": (lambda d: set_path(d, "planner.order", "two"), "planner.order"),
    "position: abc": (lambda d: set_path(d, "tasks[1].position", "abc"), "tasks[1].position"),
    "id: 1.5": (lambda d: set_path(d, "tasks[0].id", 1.5), "tasks[0].id"),
    "mass: true": (lambda d: set_path(d, "spacecraft.mass", True), "spacecraft.mass"),
    "start: list": (lambda d: set_path(d, "start", [0, 0]), "start"),
    "NaN": (lambda d: set_path(d, "planner.xi", float("nan")), "planner.xi"),
    "inf": (lambda d: set_path(d, "tasks[0].position[1]", float("inf")), "tasks[0].position[1]"),
    "-inf mass": (lambda d: set_path(d, "spacecraft.mass", float("-inf")), "spacecraft.mass"),
    "zero radius": (lambda d: set_path(d, "obstacles[0].radius", 0.0), "obstacles[0].radius"),
    "negative radius": (lambda d: set_path(d, "obstacles[0].radius", -0.1), "obstacles[0].radius"),
    "zero mass": (lambda d: set_path(d, "spacecraft.mass", 0.0), "spacecraft.mass"),
    "negative inertia": (lambda d: set_path(d, "spacecraft.inertia", -1.0), "spacecraft.inertia"),
    "zero force bound": (lambda d: set_path(d, "bounds.force", 0.0), "bounds.force"),
    "negative speed bound": (lambda d: set_path(d, "bounds.speed", -0.2), "bounds.speed"),
    "zero duration bound": (
        lambda d: set_path(d, "bounds.duration", [0.0, 10.0]),
        "bounds.duration",
    ),
    "task outside workspace": (
        lambda d: set_path(d, "tasks[1].position", [3.5, 0.0]),
        "tasks[1].position",
    ),
    "task on the table edge": (
        lambda d: set_path(d, "tasks[0].position", [2.9, 0.0]),  # within r_body of the edge
        "tasks[0].position",
    ),
    "start outside workspace": (
        lambda d: set_path(d, "start.position", [0.0, -1.6]),
        "start.position",
    ),
    "start inside keep-out": (
        lambda d: set_path(d, "start.position", [0.40, 0.90]),  # 0.30 m < 0.15 + 0.20 m
        "start.position",
    ),
    "task inside keep-out": (
        lambda d: set_path(d, "tasks[0].position", [0.70, 0.60]),
        "tasks[0].position",
    ),
    "duplicate task ids": (lambda d: set_path(d, "tasks[1].id", 1), "tasks[1].id"),
    "two tasks at one point": (  # one capture pose would take both
        lambda d: set_path(d, "tasks[1].position", [1.11, 0.655]),  # 5 mm from tasks[0]
        "tasks[1].position",
    ),
    "task id beyond 2**53": (lambda d: set_path(d, "tasks[1].id", 2**53 + 1), "tasks[1].id"),
    "no tasks": (lambda d: set_path(d, "tasks", []), "tasks"),
    "order < 1": (lambda d: set_path(d, "planner.order", 0), "planner.order"),
    "order > tasks": (lambda d: set_path(d, "planner.order", 3), "planner.order"),
    "xi = 0": (lambda d: set_path(d, "planner.xi", 0.0), "planner.xi"),
    "xi < 0": (lambda d: set_path(d, "planner.xi", -0.1), "planner.xi"),
    "batch of no legs": (lambda d: set_path(d, "planner.batch_legs", 0), "planner.batch_legs"),
    "negative widening floor": (
        lambda d: set_path(d, "planner.widen_below", -1),
        "planner.widen_below",
    ),
    "no budget for later tasks": (
        lambda d: set_path(d, "planner.solves_per_later_task", 0.0),
        "planner.solves_per_later_task",
    ),
    "budget tasks 0": (lambda d: set_path(d, "planner.budget_tasks", 0), "planner.budget_tasks"),
    "negative GA seed": (lambda d: set_path(d, "planner.seed", -3), "planner.seed"),
    "negative disturbance seed": (
        lambda d: set_path(d, "simulation.disturbance_seed", -1),
        "simulation.disturbance_seed",
    ),
    # above the thrusters' bounds (table1: 0.5 N, 0.05 N m) no controller rejects it
    "disturbance above the force bound": (
        lambda d: set_path(d, "simulation.disturbance", 0.6),
        "simulation.disturbance",
    ),
    "disturbance torque above the torque bound": (
        lambda d: set_path(
            set_path(d, "simulation.disturbance_torque_arm", 0.2), "simulation.disturbance", 0.3
        ),
        "simulation.disturbance",
    ),
    # a capture at exactly its distance, or exactly at rest, never happens
    "capture distance tolerance 0": (
        lambda d: set_path(d, "simulation.capture_distance_tol", 0.0),
        "simulation.capture_distance_tol",
    ),
    "capture speed tolerance 0": (
        lambda d: set_path(d, "simulation.capture_speed_tol", 0.0),
        "simulation.capture_speed_tol",
    ),
    "meshcat period 0": (
        lambda d: set_path(d, "simulation.meshcat_period", 0.0),
        "simulation.meshcat_period",
    ),
    "meshcat period between control steps": (
        lambda d: set_path(d, "simulation.meshcat_period", 0.12),
        "simulation.meshcat_period",
    ),
    "meshcat period a word": (
        lambda d: set_path(d, "simulation.meshcat_period", "fast"),
        "simulation.meshcat_period",
    ),
    "restart stall 0": (
        lambda d: set_path(d, "planner.ga.restart_stall_generations", 0),
        "planner.ga.restart_stall_generations",
    ),
    "dp with the learned estimate": (
        lambda d: set_path(d, "planner.sequencer", "dp"),
        "planner.sequencer",
    ),
    "dp on more tasks than its table holds": (
        lambda d: set_path(
            set_path(set_path(d, "planner.estimate", "geometric"), "planner.sequencer", "dp"),
            "tasks",
            fifteen_tasks(),
        ),
        "planner.sequencer",
    ),
    "unknown vehicle": (lambda d: set_path(d, "vehicle", "rover"), "vehicle"),
    "unknown barrier strategy": (
        lambda d: set_path(d, "solver.mu_strategy", "fast"),
        "solver.mu_strategy",
    ),
    "zero initial barrier": (lambda d: set_path(d, "solver.mu_init", 0.0), "solver.mu_init"),
    "unknown quasi-Newton solve": (
        lambda d: set_path(d, "solver.limited_memory_aug_solver", "woodbury"),
        "solver.limited_memory_aug_solver",
    ),
    "zero reach time": (lambda d: set_path(d, "arm.reach_time", 0.0), "arm.reach_time"),
    "negative stow time": (lambda d: set_path(d, "arm.stow_time", -5.0), "arm.stow_time"),
    "zero grasp distance": (lambda d: set_path(d, "arm.grasp_distance", 0.0), "arm.grasp_distance"),
    "negative IK tolerance": (
        lambda d: set_path(d, "arm.ik_position_tol", -1e-3),
        "arm.ik_position_tol",
    ),
    "zero arm bandwidth": (
        lambda d: set_path(d, "arm.natural_frequency", 0.0),
        "arm.natural_frequency",
    ),
    "zero arm damping": (lambda d: set_path(d, "arm.damping_ratio", 0.0), "arm.damping_ratio"),
    "zero grasp timeout": (lambda d: set_path(d, "arm.grasp_timeout", 0.0), "arm.grasp_timeout"),
    "unknown arm key": (lambda d: set_path(d, "arm.reach", 5.0), "arm.reach"),
    "unknown arm base": (lambda d: set_path(d, "arm.base", "magnetic"), "arm.base"),
    "planar: no stowed angles": (
        lambda d: set_path(d, "spacecraft.stowed_joints_deg", []),
        "spacecraft.stowed_joints_deg",
    ),
    "planar: stowed beyond the limit": (
        lambda d: set_path(d, "spacecraft.stowed_joints_deg", [160.0, -171.0, 160.0]),
        "spacecraft.stowed_joints_deg[1]",
    ),
}

# The capture phase (contract issue 8): the arm block's defaults.
ARM_DEFAULTS = {
    "reach_time": 5.0, "stow_time": 5.0, "grasp_distance": 0.02, "ik_position_tol": 0.001,
    "natural_frequency": 4.0, "damping_ratio": 1.0, "grasp_timeout": 3.0, "corrections": 2, "correction_time": 2.0,
    "release_speed": 0.001, "release_rate": 0.002, "release_timeout": 5.0, "base": "floating",
}  # fmt: skip


def test_arm_block_defaults_and_planar_stowed_pose():
    for name in ("table1", "debris3d"):
        scenario = load_scenario(name)
        assert dataclasses.asdict(scenario.arm) == ARM_DEFAULTS, name
    assert load_scenario("table1").spacecraft.stowed_joints_deg == [160.0, -160.0, 160.0]


def test_arm_block_overrides_keep_sibling_defaults(tmp_path):
    data = set_path(minimal_data(), "arm", {"reach_time": 8.0})
    scenario = load_scenario(write(tmp_path, data))
    assert scenario.arm.reach_time == 8.0 and scenario.arm.stow_time == 5.0


@pytest.mark.parametrize("case", list(REJECTED))
def test_rejected_with_one_line_naming_the_field(tmp_path, case):
    modify, field_path = REJECTED[case]
    path = write(tmp_path, modify(minimal_data()))
    with pytest.raises(ScenarioError) as raised:
        load_scenario(path)
    message = str(raised.value)
    assert "\n" not in message
    assert message.startswith(f"{path.name}: {field_path}:"), message


@pytest.mark.parametrize("text", [".nan", ".inf", "-.inf", ".NaN"])
def test_yaml_non_finite_spellings_are_rejected(text):
    with pytest.raises(ScenarioError, match=r"^x\.yaml: reward\.alpha: must be finite"):
        parse_scenario(MINIMAL_YAML.replace("alpha: 0.05", f"alpha: {text}"), source="x.yaml")


@pytest.mark.parametrize("text", ["1e-6", "1E-6", "+1e-6", "1.0e-6", ".1e-5", "0.000_001"])
def test_an_exponent_without_a_dot_is_a_number(text):
    """YAML 1.1 would read 1e-6 (and 1.0e-6, .1e-5) as a string; a user means the number."""
    scenario = parse_scenario(MINIMAL_YAML + f"solver: {{tol: {text}}}\n", source="x.yaml")
    assert scenario.solver.tol == pytest.approx(1e-6, rel=1e-12)


@pytest.mark.parametrize("text, value", [("2.5e2", 250.0), ("2.5E2", 250.0), (".5e3", 500.0)])
def test_a_decimal_with_an_unsigned_exponent_is_a_number(text, value):
    """YAML 1.1 reads 2.5e2 as a string (its exponent needs a sign): 'expected a number'."""
    scenario = parse_scenario(MINIMAL_YAML.replace("R: 100.0", f"R: {text}"), source="x.yaml")
    assert scenario.reward.R == value


def test_a_leading_zero_is_a_decimal_not_octal():
    """YAML 1.1 reads 010 as octal 8: task 010 would silently be task 8."""
    text = MINIMAL_YAML.replace("{id: 1,", "{id: 010,").replace("seed: 0", "seed: 0o17")
    scenario = parse_scenario(text, source="x.yaml")
    assert [task.id for task in scenario.tasks] == [10, 2] and scenario.planner.seed == 15


@pytest.mark.parametrize("field, old, new", [("tasks[0].id", "{id: 1,", "{id: 1:30,")])
def test_base_60_is_text_not_a_number(field, old, new):
    """YAML 1.1 reads 1:30 as 90 (base 60): a task id would silently change."""
    with pytest.raises(ScenarioError, match=rf"^x\.yaml: {re.escape(field)}: .*'1:30'"):
        parse_scenario(MINIMAL_YAML.replace(old, new), source="x.yaml")


def test_an_integer_too_large_for_a_float_is_one_line_naming_the_field():
    text = MINIMAL_YAML.replace("[1.11, 0.65]", "[1.11, " + "9" * 400 + "]")
    with pytest.raises(ScenarioError) as raised:
        parse_scenario(text, source="x.yaml")
    assert (
        str(raised.value) == "x.yaml: tasks[0].position[1]: an integer of 400 digits is too large"
    )


@pytest.mark.skipif(
    not hasattr(sys, "get_int_max_str_digits"), reason="Python without the digit limit"
)
def test_an_integer_longer_than_python_reads_is_one_line_without_pythons_advice():
    text = MINIMAL_YAML.replace("[1.11, 0.65]", "[1.11, " + "9" * 5000 + "]")
    with pytest.raises(ScenarioError) as raised:
        parse_scenario(text, source="x.yaml")
    digits = sys.get_int_max_str_digits()
    assert str(raised.value) == (
        f"x.yaml: a value YAML cannot read (a number of more than {digits} digits)"
    )


def test_one_task_takes_order_one_unless_the_file_gives_another():
    one = "\n".join(line for line in MINIMAL_YAML.splitlines() if "id: 2" not in line)
    unplanned = "\n".join(line for line in one.splitlines() if not line.startswith("planner"))
    assert parse_scenario(unplanned, source="x.yaml").planner.order == 1
    with pytest.raises(ScenarioError, match=r"^x.yaml: planner.order: must be in \[1, number"):
        parse_scenario(one, source="x.yaml")  # its planner block asks for order 2


def test_a_list_of_the_wrong_type_is_named_in_plain_words():
    text = MINIMAL_YAML.replace("position: [1.11, 0.65]", "position: 5")
    with pytest.raises(ScenarioError, match=r"tasks\[0\].position: expected a list, got 5"):
        parse_scenario(text, source="x.yaml")
    text = MINIMAL_YAML.replace("attitude: 0.0", "attitude: {a: 1}")
    with pytest.raises(ScenarioError, match="expected a number or a list of numbers, got dict"):
        parse_scenario(text, source="x.yaml")


def test_not_yaml_and_not_a_mapping_are_rejected():
    with pytest.raises(ScenarioError, match=r"^x\.yaml: not valid YAML"):
        parse_scenario("name: [unclosed", source="x.yaml")
    with pytest.raises(ScenarioError, match=r"^x\.yaml: expected a mapping"):
        parse_scenario("- just a list", source="x.yaml")


def test_unknown_builtin_and_missing_file_are_rejected(tmp_path):
    with pytest.raises(ScenarioError, match="not a built-in"):
        load_scenario("no_such_scenario")
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "missing.yaml")


def test_cli_rejects_a_bad_scenario_with_one_line_and_status_2(tmp_path):
    write(tmp_path, minimal_data() | {"planer": {"order": 2}}, "bad.yaml")
    completed = run_mission("leg", "--scenario", "bad.yaml", "--chain", "1", cwd=tmp_path)
    assert completed.returncode == 2
    lines = completed.stderr.splitlines()
    assert len(lines) == 1, completed.stderr
    assert lines[0].startswith("mission: error: bad.yaml: planer: unknown field")
    assert "Traceback" not in completed.stderr + completed.stdout


# --- the spatial vehicle (docs/method.md, section 10) ---------------------------------------
DEBRIS3D_TASKS = {
    1: [-1.10, -2.46, -0.65], 2: [-2.85, 2.03, -0.07], 3: [-2.24, 1.44, -0.61],
    4: [-2.44, -2.89, -0.41], 5: [2.87, 2.65, -0.32], 6: [-0.38, -1.11, 0.49],
    7: [-1.53, 2.07, 0.48], 8: [1.69, 2.57, -0.70], 9: [1.72, 2.37, 0.52], 10: [-2.79, -0.84, -0.67],
}  # fmt: skip
DEBRIS3D_OBSTACLES = [[-1.63, 0.00, 0.16], [1.39, 0.22, 0.77], [0.84, -1.96, -0.75]]


def spatial_data() -> dict:
    data = yaml.safe_load((ROOT / "mission" / "scenario" / "builtin" / "debris3d.yaml").read_text())
    data["tasks"] = data["tasks"][:3]
    return data


def test_debris3d_is_the_spatial_problem():
    s = load_scenario("debris3d")
    assert s.vehicle == "spatial"
    assert s.start.position == [0.0, 0.0, 0.0] and s.start.attitude == [0.0, 0.0, 0.0]
    assert {t.id: t.position for t in s.tasks} == DEBRIS3D_TASKS
    assert [o.center for o in s.obstacles] == DEBRIS3D_OBSTACLES
    assert all(o.radius == 0.40 for o in s.obstacles)
    assert s.keep_out_radius(s.obstacles[0]) == pytest.approx(0.40 + 0.50)
    assert (s.spacecraft.mass, s.spacecraft.inertia) == (None, None)  # from the model
    assert (s.spacecraft.mount_offset, s.capture.distance) == (0.20, 0.40)
    assert (s.bounds.force, s.bounds.torque, s.bounds.speed, s.bounds.angular_rate) == (
        1.0,
        0.10,
        0.2,
        0.3,
    )
    assert s.bounds.tilt_deg == 60.0
    assert (s.workspace.x, s.workspace.y, s.workspace.z) == ([-4.0, 4.0], [-4.0, 4.0], [-2.0, 2.0])
    assert s.spacecraft.stowed_joints_deg == [0.0, -80.0, 170.0]


def test_spatial_defaults_apply_under_the_files_values(tmp_path):
    data = spatial_data()
    data["bounds"] = {"force": 0.8}
    s = load_scenario(write(tmp_path, data))
    assert (
        s.bounds.force == 0.8 and s.bounds.torque == 0.10
    )  # the sibling keeps the spatial default


def test_the_spatial_vehicle_plans_without_the_widened_look_unless_its_file_asks():
    """planner.widen_below is 0 for the spatial vehicle (docs/method.md 13.9: no spatial tuning
    layout gained from it, for twice the solves), 5 for the planar one; a file's value wins."""
    assert load_scenario("debris3d").planner.widen_below == 0.0
    assert load_scenario("table1").planner.widen_below == 5.0
    data = spatial_data()
    data["planner"] = {"widen_below": 3}
    assert parse_scenario(yaml.safe_dump(data)).planner.widen_below == 3


SPATIAL_REJECTED = {
    "2-D task": (lambda d: set_path(d, "tasks[1].position", [0.5, 0.5]), "tasks[1].position"),
    "2-D start": (lambda d: set_path(d, "start.position", [0.0, 0.0]), "start.position"),
    "2-D obstacle": (
        lambda d: set_path(d, "obstacles[0].center", [1.0, 1.0]),
        "obstacles[0].center",
    ),
    "scalar attitude": (lambda d: set_path(d, "start.attitude", 0.0), "start.attitude"),
    "start pitched beyond the tilt": (
        lambda d: set_path(d, "start.attitude", [0.0, 1.2, 0.0]),
        "start.attitude[1]",
    ),
    "task inside a keep-out sphere": (
        lambda d: set_path(d, "tasks[0].position", [-1.63, 0.0, 0.9]),  # 0.74 m < 0.90 m
        "tasks[0].position",
    ),
    "task above the workspace": (
        lambda d: set_path(d, "tasks[0].position", [0.0, 1.0, 1.7]),
        "tasks[0].position",
    ),
    "pitch bound at 90 deg": (lambda d: set_path(d, "bounds.tilt_deg", 90.0), "bounds.tilt_deg"),
    "mass given": (lambda d: set_path(d, "spacecraft.mass", 19.7), "spacecraft.mass"),
    "no z extent": (
        lambda d: set_path(d, "workspace", {"x": [-4, 4], "y": [-4, 4], "z": None}),
        "workspace.z",
    ),
    "two stowed angles": (
        lambda d: set_path(d, "spacecraft.stowed_joints_deg", [0.0, 10.0]),
        "spacecraft.stowed_joints_deg",
    ),
    "stowed beyond the limit": (
        lambda d: set_path(d, "spacecraft.stowed_joints_deg", [0.0, -80.0, 175.0]),
        "spacecraft.stowed_joints_deg[2]",
    ),
    "model path": (
        lambda d: set_path(d, "spacecraft.model", "../elsewhere.sdf"),
        "spacecraft.model",
    ),
}


@pytest.mark.parametrize("case", list(SPATIAL_REJECTED))
def test_spatial_rejected_with_one_line_naming_the_field(tmp_path, case):
    modify, field_path = SPATIAL_REJECTED[case]
    path = write(tmp_path, modify(spatial_data()))
    with pytest.raises(ScenarioError) as raised:
        load_scenario(path)
    message = str(raised.value)
    assert "\n" not in message
    assert message.startswith(f"{path.name}: {field_path}:"), message


def test_planar_rejects_3d_positions_and_a_z_extent(tmp_path):
    data = set_path(minimal_data(), "tasks[0].position", [1.11, 0.65, 0.0])
    with pytest.raises(
        ScenarioError, match=r"tasks\[0\]\.position: must be \[x, y\] for the planar"
    ):
        load_scenario(write(tmp_path, data))
    data = set_path(minimal_data(), "workspace.z", [-1.0, 1.0])
    with pytest.raises(ScenarioError, match=r"workspace\.z: the planar vehicle has no z extent"):
        load_scenario(write(tmp_path, data))


def test_a_missing_model_file_is_rejected(tmp_path):
    data = set_path(spatial_data(), "spacecraft.model", "no_such_spacecraft.sdf")
    missing = tmp_path / "no_such_spacecraft.sdf"  # relative to the scenario file
    with pytest.raises(ScenarioError, match=rf"spacecraft\.model: no such file {missing}$"):
        load_scenario(write(tmp_path, data))


def test_a_folder_named_like_a_built_in_does_not_hide_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "table1").mkdir()  # e.g. a run's output folder
    assert load_scenario("table1").name == "table1"


def test_a_scenario_changed_in_python_is_type_checked_as_a_file_is():
    import numpy as np

    table1 = load_scenario("table1")
    first = table1.tasks[0]
    cases = {
        "bounds.force: expected a number, got '0.4'": dict(
            bounds=dataclasses.replace(table1.bounds, force="0.4")
        ),
        "name: expected a string, got 5": dict(name=5),
        "tasks[0].id: expected an integer, got True": dict(
            tasks=[dataclasses.replace(first, id=True), *table1.tasks[1:]]
        ),
        "planner.order: expected an integer, got 2.0": dict(
            planner=dataclasses.replace(table1.planner, order=2.0)
        ),
        # an unknown field named as in a file, with the fields there are
        "bounds.forse: unknown field (expected one of force, torque, ": dict(bounds={"forse": 1.0}),
        "obstacle: unknown field (expected one of name, vehicle, start, ": dict(obstacle=[]),
    }
    for message, changes in cases.items():
        with pytest.raises(ScenarioError) as raised:
            table1.replace(**changes)
        assert str(raised.value).startswith(f"table1 (modified): {message}")
    # a block as a dict changes the fields it names; a position may be an array
    changed = table1.replace(
        bounds={"force": 0.3},
        tasks=[dataclasses.replace(first, position=np.array([1.0, 0.5])), *table1.tasks[1:]],
    )
    assert changed.bounds == dataclasses.replace(table1.bounds, force=0.3)
    assert changed.tasks[0].position == [1.0, 0.5]
    assert changed.to_dict()["tasks"][0]["position"] == [1.0, 0.5]  # JSON-ready
