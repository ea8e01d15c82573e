"""Mission scenarios: typed dataclasses read from YAML, validated once at load time.

A scenario holds every number the planner and the simulator use (docs/method.md, sections 2, 3, 7
and 10); defaults live here and only here: the dataclass defaults are the planar vehicle's, and
VEHICLE_DEFAULTS holds the values that differ for the spatial vehicle (applied under the file's
own values). Load one with `load_scenario("table1")` (a built-in name) or
`load_scenario("path/to/file.yaml")`. Every invalid input raises `ScenarioError` whose message names
the file, the field and the value, e.g. `table1.yaml: tasks[3].position: inside obstacle 2 keep-out`.

Positions are in metres in the world frame W ([x, y] planar, [x, y, z] spatial); angles in radians
unless the field name says `_deg`; times in seconds; forces in newtons; torques in newton metres.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from mission.schema import SchemaError, from_plain, to_plain

VEHICLES = ("planar", "spatial")

# Values that differ from the (planar) dataclass defaults, by vehicle; a file's own values win.
VEHICLE_DEFAULTS: dict[str, dict] = {
    "planar": {},
    "spatial": {
        "start": {"attitude": [0.0, 0.0, 0.0]},
        "workspace": {"x": [-4.0, 4.0], "y": [-4.0, 4.0], "z": [-2.0, 2.0]},
        "spacecraft": {
            "mass": None,
            "inertia": None,
            "body_radius": 0.45,
            "margin": 0.05,
            "mount_offset": 0.20,
            "model": "spatial_spacecraft.sdf",
            "stowed_joints_deg": [0.0, -80.0, 170.0],
        },
        "capture": {"distance": 0.40},
        "bounds": {"force": 1.0, "torque": 0.10, "speed": 0.2, "angular_rate": 0.3},
        # The rigid body's nonlinear dynamics rows keep quasi-Newton IPOPT bouncing between 1e-6
        # and 1e-4 of violation for dozens of iterations; accepting 1e-5 saves about a quarter of
        # the iterations for costs within 0.3 % (measured on 7 legs of debris3d).
        "solver": {"spral_nemin": 4, "constraint_tol": 1e-5},
    },
}


class ScenarioError(ValueError):
    """A scenario file or field is invalid; the message is one line naming file, field and value."""


@dataclass
class Start:
    position: list[float]  # p_WB at t = 0 [m], [x, y] (planar) or [x, y, z] (spatial)
    # at t = 0, at rest: theta [rad] (planar) or [roll, pitch, yaw] [rad] (spatial)
    attitude: float | list[float] = 0.0


@dataclass
class Task:
    id: int  # task id, >= 1 and unique (0 is the start)
    position: list[float]  # p_WT, the task (debris) point [m]


@dataclass
class Obstacle:
    center: list[float]  # p_WO [m]
    radius: float  # r_obs [m]; keep-out radius is r_obs + body_radius + margin


@dataclass
class Reward:
    R: float = 100.0  # reward of an immediate arrival, Phi = R exp(-alpha TOA)
    alpha: float = 0.05  # decay rate [1/s]


@dataclass
class Workspace:
    """Extent of the free space; the body centre keeps body_radius inside it."""

    x: list[float] = field(default_factory=lambda: [-3.0, 3.0])  # table extent [m]
    y: list[float] = field(default_factory=lambda: [-1.5, 1.5])  # table extent [m]
    z: list[float] | None = None  # [m], spatial only


@dataclass
class Spacecraft:
    # Planar: the composite's mass and Izz, which the model's body takes up. Spatial: null, the
    # composite (base + stowed arm) mass properties come from the SDF model itself.
    mass: float | None = 12.731  # composite mass, body + arm [kg]
    inertia: float | None = 0.085  # composite Izz about the bearing axis [kg m^2]
    body_radius: float = 0.15  # bounding radius r_body (base with stowed arm) [m]
    margin: float = 0.05  # obstacle clearance margin [m]
    mount_offset: float = 0.10  # r_c = p_BM along body +x, the manipulator mount [m]
    model: str = "planar_spacecraft.sdf"  # SDF file in sdf_models/
    # arm joint angles held during transfers [deg]: planar shoulder, elbow, wrist (a Z-fold over
    # the hull, inside r_body and 10 deg off the joint limits); spatial shoulder yaw, shoulder
    # pitch, elbow pitch (VEHICLE_DEFAULTS)
    stowed_joints_deg: list[float] = field(default_factory=lambda: [160.0, -160.0, 160.0])


@dataclass
class Capture:
    distance: float = 0.15  # d_cap = ||r_ct|| at arrival [m]
    cone_half_angle_deg: float = 4.0  # phi_max, line-of-sight cone half angle [deg]
    final_approach_fraction: float = 0.3  # f_fov, cone enforced over this last share of a leg


@dataclass
class Arm:
    """The capture phase's arm motion (docs/method.md, section 11)."""

    reach_time: float = 5.0  # T_reach, stowed -> grasp [s]
    stow_time: float = 5.0  # grasp -> stowed [s]
    grasp_distance: float = 0.02  # tool point to target at grasp [m]
    ik_position_tol: float = 0.001  # IK: tool point within this of the target (box half-width) [m]
    natural_frequency: float = 4.0  # ArmController bandwidth [rad/s]
    damping_ratio: float = 1.0  # ArmController damping
    grasp_timeout: float = (
        3.0  # after the last reach ends, wait at most this long for the grasp [s]
    )
    corrections: int = 2  # corrective reaches when a reach ends beyond grasp_distance
    correction_time: float = 2.0  # duration of a corrective reach [s]
    # The base floats free only once the thrusters have nulled the arrival's residual motion
    # (capture allows up to simulation.capture_speed_tol, which would carry the tool away).
    release_speed: float = 0.001  # body speed below which the base is released [m/s]
    release_rate: float = 0.002  # attitude rates below which the base is released [rad/s]
    release_timeout: float = 5.0  # station keeping before the release lasts at most this [s]


@dataclass
class Bounds:
    force: float = 0.5  # |Fx|, |Fy| [N]
    torque: float = 0.05  # |tau| [N m]
    speed: float = 0.2  # |vx|, |vy| [m/s]
    angular_rate: float = 0.5  # |omega| [rad/s]; spatial: |roll'|, |pitch'|, |yaw'| each
    duration: list[float] = field(default_factory=lambda: [1.0, 120.0])  # leg duration [s]
    tilt_deg: float = 60.0  # spatial: |roll|, |pitch| <= this, away from pitch = 90 deg [deg]


@dataclass
class Cost:
    time_weight: float = 0.01  # w_T in J = int (u'u + w_T) dt [N^2]


@dataclass
class Solver:
    knots: int = 25  # collocation knots per leg (Hermite-Simpson)
    tol: float = 1e-5  # IPOPT tol
    acceptable_tol: float = 1e-3  # IPOPT acceptable_tol
    acceptable_iter: int = 2  # IPOPT acceptable_iter (2: costs within 0.1 % of tight solves)
    constraint_tol: float = 1e-6  # IPOPT (acceptable_)constr_viol_tol, unscaled residuals
    max_iter: int = 1000  # IPOPT max_iter per solve (successful legs take < 400)
    attempts: int = 3  # initial guesses tried before a leg is declared failed
    subsamples: int = 3  # clearance checks per interval besides knots and midpoints
    mu_strategy: str = "monotone"  # IPOPT mu_strategy; the guess is near-optimal, so start low
    mu_init: float = 1e-4  # IPOPT mu_init, initial barrier parameter [dimensionless]
    clearance_inflation: float = 0.001  # [m] added to keep-out radii at the clearance samples
    # SPRAL's supernode amalgamation size (IPOPT's spral_nemin, default 32); the spatial legs'
    # larger KKT systems factorise about 30 % faster with small supernodes (VEHICLE_DEFAULTS)
    spral_nemin: int = 32


@dataclass
class GeneticAlgorithm:
    population: int = 100
    generations: int = 300
    crossover_probability: float = 0.9
    mutation_probability: float = 0.3
    tournament_size: int = 3
    elite_count: int = 2
    stall_generations: int = 60  # stop after this many generations without improvement


@dataclass
class Planner:
    order: int = 2  # K, order of the effectiveness tensors
    xi: float = 0.1  # evolution threshold on arrival position deviation [m]
    seed: int = 0  # random seed of the genetic algorithm
    sequencer: str = "ga"  # "ga" (the paper) or "dp" (exact dynamic programming, M <= 12)
    mean_speed: float = 0.06  # non-tensor baseline's TOA = distance / mean_speed [m/s]
    max_iterations: int = 20  # cap on tensor-evolution iterations
    workers: int = 1  # processes computing independent tensor entries
    max_solves: int = 10_000  # the exhaustive tensor refuses to start above this many solves
    # the calibrated geometric estimate's TOA is lowered until this share of the computed legs
    # was faster than it (docs/method.md, section 4.3): smaller keeps it more optimistic
    estimate_quantile: float = 0.1
    ga: GeneticAlgorithm = field(default_factory=GeneticAlgorithm)


@dataclass
class Simulation:
    """Closed-loop mission simulation (diagrams/): tracking gains, capture tolerances, disturbance."""

    position_gain: float = 1.0  # Kp on position error during transfers [N/m]
    velocity_gain: float = 5.0  # Kd on velocity error during transfers [N s/m]
    capture_position_gain: float = 8.0  # Kp while holding a pose at rest (capture) [N/m]
    capture_velocity_gain: float = 16.0  # Kd while holding a pose at rest (capture) [N s/m]
    attitude_gain: float = 0.2  # Kp on attitude error [N m/rad]
    angular_rate_gain: float = 0.3  # Kd on angular-rate error [N m s/rad]
    capture_distance_tol: float = 0.01  # | ||r_ct|| - d_cap | at capture [m]
    capture_angle_tol_deg: float = 1.0  # allowed beyond phi_max at capture [deg]
    capture_speed_tol: float = 0.01  # body speed at capture [m/s]
    disturbance: float = 0.0  # standard deviation of the random disturbance force [N]
    disturbance_period: float = 2.0  # the disturbance is held constant this long [s]
    disturbance_torque_arm: float = 0.1  # torque sigma = disturbance x this arm [m]
    disturbance_seed: int = 0
    settle_timeout: float = 30.0  # after a leg's planned TOA, capture must happen within [s]
    supervisor_period: float = 0.1  # capture / deviation checks of the supervisor [s]
    max_replans: int = 20  # a mission needing more replan attempts is declared failed
    replan_interval: float = 5.0  # minimum time between two tracking-triggered replans [s]
    publish_period: float = 0.05  # Meshcat publish and logging period [s]
    integrator: str = "runge_kutta3"  # Drake integration scheme of the continuous plant
    max_step: float = 0.1  # integrator maximum step [s]
    accuracy: float = 1e-4  # integrator error-control accuracy (relative)


@dataclass
class Scenario:
    name: str
    vehicle: str  # "planar" (3-DOF air-bearing) or "spatial" (6-DOF)
    start: Start
    tasks: list[Task]
    obstacles: list[Obstacle] = field(default_factory=list)
    reward: Reward = field(default_factory=Reward)
    workspace: Workspace = field(default_factory=Workspace)
    spacecraft: Spacecraft = field(default_factory=Spacecraft)
    capture: Capture = field(default_factory=Capture)
    bounds: Bounds = field(default_factory=Bounds)
    cost: Cost = field(default_factory=Cost)
    solver: Solver = field(default_factory=Solver)
    planner: Planner = field(default_factory=Planner)
    simulation: Simulation = field(default_factory=Simulation)
    arm: Arm = field(default_factory=Arm)

    @property
    def task_ids(self) -> list[int]:
        return [task.id for task in self.tasks]

    def task(self, task_id: int) -> Task:
        for task in self.tasks:
            if task.id == task_id:
                return task
        raise KeyError(f"scenario {self.name!r} has no task {task_id}")

    def keep_out_radius(self, obstacle: Obstacle) -> float:
        """Minimum distance of the body centre from the obstacle centre [m]."""
        return obstacle.radius + self.spacecraft.body_radius + self.spacecraft.margin

    def to_dict(self) -> dict:
        """Every parameter in force, as plain JSON-ready data."""
        return to_plain(self)

    def replace(self, **changes) -> Scenario:
        """A validated copy with top-level fields replaced (e.g. `tasks=scenario.tasks[:3]`)."""
        copy = dataclasses.replace(self, **changes)
        validate(copy, source=f"{self.name} (modified)")
        return copy


def builtin_names() -> list[str]:
    folder = resources.files("mission") / "scenarios"
    return sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Loads a built-in scenario by name, or a YAML file by path, and validates it.

    Raises:
        ScenarioError: naming the file, the field and the value at fault.
    """
    text, source = _read(str(name_or_path))
    return parse_scenario(text, source=source)


def parse_scenario(text: str, *, source: str = "<string>") -> Scenario:
    import yaml  # local: only needed when reading files

    try:
        data = yaml.load(text, Loader=_unique_key_loader())
    except _DuplicateKey as error:
        raise ScenarioError(f"{source}: {error}") from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "?"
        raise ScenarioError(f"{source}: not valid YAML ({where})") from None
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: expected a mapping of scenario fields at the top level")
    try:
        scenario = from_plain(Scenario, with_vehicle_defaults(data))
    except SchemaError as error:
        raise ScenarioError(f"{source}: {error}") from None
    validate(scenario, source=source)
    return scenario


def with_vehicle_defaults(data: dict) -> dict:
    """`data` over the VEHICLE_DEFAULTS of its vehicle (nested mappings merged, data winning)."""
    defaults = VEHICLE_DEFAULTS.get(data.get("vehicle"), {})
    return _merge(defaults, data)


def _merge(base: dict, top: dict) -> dict:
    merged = dict(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            merged[key] = _merge(base[key], value)
        else:
            merged[key] = value
    return merged


class _DuplicateKey(ValueError):
    pass


def _unique_key_loader():
    """A SafeLoader that rejects a key given twice in one mapping (yaml keeps the last silently)."""
    import yaml

    class UniqueKeyLoader(yaml.SafeLoader):
        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=deep)
                if key in seen:
                    line = key_node.start_mark.line + 1
                    raise _DuplicateKey(f"{key}: given twice (line {line})")
                seen.add(key)
            return super().construct_mapping(node, deep=deep)

    return UniqueKeyLoader


def _read(name_or_path: str) -> tuple[str, str]:
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        try:
            return path.read_text(), path.name
        except OSError as error:
            raise ScenarioError(f"{name_or_path}: cannot read ({error.strerror})") from None
    if name_or_path in builtin_names():
        resource = resources.files("mission") / "scenarios" / f"{name_or_path}.yaml"
        return resource.read_text(), f"{name_or_path}.yaml"
    raise ScenarioError(
        f"{name_or_path}: no such scenario file, and not a built-in "
        f"(built-ins: {', '.join(builtin_names())})"
    )


def validate(scenario: Scenario, *, source: str) -> None:
    """Checks every semantic rule; raises ScenarioError naming the first field at fault."""
    try:
        _validate(scenario)
    except ScenarioError as error:
        raise ScenarioError(f"{source}: {error}") from None


def _fail(path: str, message: str):
    raise ScenarioError(f"{path}: {message}")


def _check_finite(value, path: str) -> None:
    if isinstance(value, float) and not math.isfinite(value):
        _fail(path, f"must be finite, got {value}")
    if dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            _check_finite(getattr(value, f.name), f"{path}.{f.name}" if path else f.name)
    elif isinstance(value, list):
        for i, item in enumerate(value):
            _check_finite(item, f"{path}[{i}]")


def _positive(value: float, path: str) -> None:
    if not value > 0:
        _fail(path, f"must be > 0, got {value}")


def _validate(s: Scenario) -> None:
    _check_finite(s, "")
    if s.vehicle not in VEHICLES:
        _fail("vehicle", f"unknown vehicle {s.vehicle!r} (expected one of {', '.join(VEHICLES)})")
    if not s.name:
        _fail("name", "must not be empty")
    _validate_spacecraft(s)
    if s.spacecraft.margin < 0:
        _fail("spacecraft.margin", f"must be >= 0, got {s.spacecraft.margin}")
    for key in ("force", "torque", "speed", "angular_rate"):
        _positive(getattr(s.bounds, key), f"bounds.{key}")
    if s.vehicle == "spatial" and not 0 < s.bounds.tilt_deg < 90:
        _fail(
            "bounds.tilt_deg",
            f"must be in (0, 90) deg, away from the pitch = 90 deg "
            f"singularity of roll-pitch-yaw, got {s.bounds.tilt_deg}",
        )
    _interval(s.bounds.duration, "bounds.duration", positive=True)
    _interval(s.workspace.x, "workspace.x")
    _interval(s.workspace.y, "workspace.y")
    if s.vehicle == "spatial":
        if s.workspace.z is None:
            _fail("workspace.z", "required for the spatial vehicle ([lower, upper] in m)")
        _interval(s.workspace.z, "workspace.z")
    elif s.workspace.z is not None:
        _fail("workspace.z", "the planar vehicle has no z extent; remove it")
    _positive(s.capture.distance, "capture.distance")
    if not 0 < s.capture.cone_half_angle_deg < 90:
        _fail(
            "capture.cone_half_angle_deg",
            f"must be in (0, 90), got {s.capture.cone_half_angle_deg}",
        )
    if not 0 <= s.capture.final_approach_fraction <= 1:
        _fail(
            "capture.final_approach_fraction",
            f"must be in [0, 1], got {s.capture.final_approach_fraction}",
        )
    _positive(s.reward.R, "reward.R")
    if s.reward.alpha < 0:
        _fail("reward.alpha", f"must be >= 0, got {s.reward.alpha}")
    if s.cost.time_weight < 0:
        _fail("cost.time_weight", f"must be >= 0, got {s.cost.time_weight}")
    _validate_solver(s.solver)
    _validate_geometry(s)
    _validate_planner(s.planner, len(s.tasks))
    validate_simulation(s.simulation)
    validate_arm(s.arm)


def validate_arm(arm: Arm) -> None:
    """The arm block: times, tolerances and controller gains are all > 0; corrections >= 0."""
    for f in dataclasses.fields(arm):
        if f.name == "corrections":
            if arm.corrections < 0:
                _fail("arm.corrections", f"must be >= 0, got {arm.corrections}")
            continue
        _positive(getattr(arm, f.name), f"arm.{f.name}")


def validate_simulation(sim: Simulation) -> None:
    """Numeric fields of the closed-loop simulation (the integrator's name is checked by the
    diagram builder, which has pydrake's list of schemes)."""
    for key in (
        "position_gain",
        "velocity_gain",
        "capture_position_gain",
        "capture_velocity_gain",
        "attitude_gain",
        "angular_rate_gain",
        "capture_distance_tol",
        "capture_angle_tol_deg",
        "capture_speed_tol",
        "disturbance",
        "disturbance_torque_arm",
    ):
        if getattr(sim, key) < 0:
            _fail(f"simulation.{key}", f"must be >= 0, got {getattr(sim, key)}")
    for key in (
        "disturbance_period",
        "settle_timeout",
        "supervisor_period",
        "publish_period",
        "max_step",
        "accuracy",
        "replan_interval",
    ):
        _positive(getattr(sim, key), f"simulation.{key}")
    if sim.max_replans < 0:
        _fail("simulation.max_replans", f"must be >= 0, got {sim.max_replans}")


def _interval(values: list[float], path: str, *, positive: bool = False) -> None:
    if len(values) != 2:
        _fail(path, f"must be [lower, upper], got {values}")
    if not values[0] < values[1]:
        _fail(path, f"lower must be < upper, got {values}")
    if positive and not values[0] > 0:
        _fail(path, f"lower must be > 0, got {values[0]}")


def _validate_solver(solver: Solver) -> None:
    if solver.knots < 5:
        _fail("solver.knots", f"must be >= 5, got {solver.knots}")
    for key in ("tol", "acceptable_tol", "constraint_tol"):
        _positive(getattr(solver, key), f"solver.{key}")
    for key in ("acceptable_iter", "max_iter", "attempts"):
        if getattr(solver, key) < 1:
            _fail(f"solver.{key}", f"must be >= 1, got {getattr(solver, key)}")
    if solver.spral_nemin < 1:
        _fail("solver.spral_nemin", f"must be >= 1, got {solver.spral_nemin}")
    if solver.subsamples < 0:
        _fail("solver.subsamples", f"must be >= 0, got {solver.subsamples}")


def _validate_spacecraft(s: Scenario) -> None:
    craft = s.spacecraft
    for key in ("body_radius", "mount_offset"):
        _positive(getattr(craft, key), f"spacecraft.{key}")
    if s.vehicle == "planar":
        for key in ("mass", "inertia"):
            if getattr(craft, key) is None:
                _fail(f"spacecraft.{key}", "required for the planar vehicle")
            _positive(getattr(craft, key), f"spacecraft.{key}")
    else:
        for key in ("mass", "inertia"):
            if getattr(craft, key) is not None:
                _fail(
                    f"spacecraft.{key}",
                    f"the spatial vehicle's {key} comes from its model "
                    f"({craft.model}, base and stowed arm); remove it",
                )
    if not craft.model.endswith(".sdf") or "/" in craft.model or ".." in craft.model:
        _fail("spacecraft.model", f"expected an SDF file name in sdf_models/, got {craft.model!r}")
    from mission.models import models_dir  # local: models imports no pydrake, but keep it lazy

    if not (models_dir() / craft.model).exists():
        _fail("spacecraft.model", f"{craft.model!r} is not in {models_dir()}")
    joints = 3  # both vehicles' arms have three joints
    if len(craft.stowed_joints_deg) != joints:
        _fail(
            "spacecraft.stowed_joints_deg",
            f"expected {joints} joint angles for the {s.vehicle} vehicle, got {craft.stowed_joints_deg}",
        )
    for i, angle in enumerate(craft.stowed_joints_deg):
        if abs(angle) > 170.0:
            _fail(
                f"spacecraft.stowed_joints_deg[{i}]",
                f"{angle} deg is beyond the joint limit of 170 deg",
            )


def _dims(s: Scenario) -> int:
    return 3 if s.vehicle == "spatial" else 2


def _coordinates(s: Scenario) -> str:
    return "[x, y, z]" if s.vehicle == "spatial" else "[x, y]"


def _validate_geometry(s: Scenario) -> None:
    dims, names = _dims(s), _coordinates(s)
    for i, obstacle in enumerate(s.obstacles):
        if len(obstacle.center) != dims:
            _fail(
                f"obstacles[{i}].center",
                f"must be {names} for the {s.vehicle} vehicle, got {obstacle.center}",
            )
        _positive(obstacle.radius, f"obstacles[{i}].radius")
    if len(s.start.position) != dims:
        _fail(
            "start.position", f"must be {names} for the {s.vehicle} vehicle, got {s.start.position}"
        )
    _validate_attitude(s)
    _check_free_point(s, s.start.position, "start.position")
    if not s.tasks:
        _fail("tasks", "at least one task is required")
    seen: set[int] = set()
    for i, task in enumerate(s.tasks):
        if task.id < 1:
            _fail(f"tasks[{i}].id", f"must be >= 1 (0 is the start), got {task.id}")
        if task.id in seen:
            _fail(f"tasks[{i}].id", f"duplicate task id {task.id}")
        seen.add(task.id)
        if len(task.position) != dims:
            _fail(
                f"tasks[{i}].position",
                f"must be {names} for the {s.vehicle} vehicle, got {task.position}",
            )
        _check_free_point(s, task.position, f"tasks[{i}].position")


def _validate_attitude(s: Scenario) -> None:
    attitude = s.start.attitude
    if s.vehicle == "planar":
        if isinstance(attitude, list):
            _fail("start.attitude", f"must be theta [rad] for the planar vehicle, got {attitude}")
        return
    if not isinstance(attitude, list) or len(attitude) != 3:
        _fail(
            "start.attitude",
            f"must be [roll, pitch, yaw] [rad] for the spatial vehicle, got {attitude}",
        )
    tilt = math.radians(s.bounds.tilt_deg)
    for i, name in enumerate(("roll", "pitch")):
        if abs(attitude[i]) > tilt:
            _fail(
                f"start.attitude[{i}]",
                f"{name} {attitude[i]} rad is beyond bounds.tilt_deg = {s.bounds.tilt_deg}",
            )
    if abs(attitude[2]) > 2 * math.pi:
        _fail("start.attitude[2]", f"yaw {attitude[2]} rad is outside [-2 pi, 2 pi]")


def _check_free_point(s: Scenario, p: list[float], path: str) -> None:
    r = s.spacecraft.body_radius
    extents = [s.workspace.x, s.workspace.y, s.workspace.z][: _dims(s)]
    if not all(lo + r <= value <= hi - r for value, (lo, hi) in zip(p, extents)):
        _fail(path, f"{p} is outside the workspace (less body radius {r} m)")
    for j, obstacle in enumerate(s.obstacles):
        distance = math.dist(p, obstacle.center)
        if distance < s.keep_out_radius(obstacle):
            _fail(
                path,
                f"{p} is inside obstacle {j} keep-out "
                f"({distance:.3f} m < {s.keep_out_radius(obstacle):.3f} m)",
            )


def _validate_planner(planner: Planner, num_tasks: int) -> None:
    if not 1 <= planner.order <= num_tasks:
        _fail(
            "planner.order", f"must be in [1, number of tasks = {num_tasks}], got {planner.order}"
        )
    _positive(planner.xi, "planner.xi")
    _positive(planner.mean_speed, "planner.mean_speed")
    if planner.sequencer not in ("ga", "dp"):
        _fail("planner.sequencer", f"must be 'ga' or 'dp', got {planner.sequencer!r}")
    if not 0 <= planner.estimate_quantile <= 1:
        _fail("planner.estimate_quantile", f"must be in [0, 1], got {planner.estimate_quantile}")
    if planner.max_iterations < 1:
        _fail("planner.max_iterations", f"must be >= 1, got {planner.max_iterations}")
    if planner.workers < 1:
        _fail("planner.workers", f"must be >= 1, got {planner.workers}")
    if (
        isinstance(planner.max_solves, bool)
        or not isinstance(planner.max_solves, int)
        or planner.max_solves < 1
    ):
        _fail("planner.max_solves", f"must be an integer >= 1, got {planner.max_solves!r}")
    ga = planner.ga
    if ga.population < 2:
        _fail("planner.ga.population", f"must be >= 2, got {ga.population}")
    if ga.generations < 1:
        _fail("planner.ga.generations", f"must be >= 1, got {ga.generations}")
    for key in ("crossover_probability", "mutation_probability"):
        if not 0 <= getattr(ga, key) <= 1:
            _fail(f"planner.ga.{key}", f"must be in [0, 1], got {getattr(ga, key)}")
    if not 1 <= ga.tournament_size <= ga.population:
        _fail("planner.ga.tournament_size", f"must be in [1, population], got {ga.tournament_size}")
    if not 0 <= ga.elite_count < ga.population:
        _fail("planner.ga.elite_count", f"must be in [0, population), got {ga.elite_count}")
    if ga.stall_generations < 1:
        _fail("planner.ga.stall_generations", f"must be >= 1, got {ga.stall_generations}")
