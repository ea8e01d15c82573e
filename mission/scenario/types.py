"""Mission scenarios: typed dataclasses read from YAML, validated once at load time.

A scenario holds every number the planner and the simulator use (docs/method.md, sections 2, 3, 7
and 10); defaults live here and only here (the planner block's in `planner_block.py`, which this
module's Scenario holds): the dataclass defaults are the planar vehicle's, and
VEHICLE_DEFAULTS holds the values that differ for the spatial vehicle (applied under the file's
own values). Load one with `load_scenario("table1")` (a built-in name) or
`load_scenario("path/to/file.yaml")`. Every invalid input raises `ScenarioError` whose message names
the file, the field and the value, e.g. `table1.yaml: tasks[3].position: inside obstacle 2 keep-out`.

Positions are in metres in the world frame W ([x, y] planar, [x, y, z] spatial); angles in radians
unless the field name says `_deg`; times in seconds; forces in newtons; torques in newton metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from mission.errors import ScenarioError
from mission.scenario.planner_block import Planner
from mission.scenario.schema import SchemaError, from_plain, merge_plain, replaced, to_plain
from mission.scenario.validation import validate
from mission.vehicles.models import resolve_packages, resolve_reference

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
            "model": "package://spacecraft_missions/spatial_spacecraft.sdf",
            "base_body": "base",
            "arm_joints": ["shoulder_yaw", "shoulder_pitch", "elbow_pitch"],
            "stowed_joints_deg": [0.0, -80.0, 170.0],
        },
        "capture": {"distance": 0.40},
        "bounds": {"force": 1.0, "torque": 0.10, "speed": 0.2, "angular_rate": 0.3},
        # The rigid body's nonlinear dynamics rows keep quasi-Newton IPOPT bouncing between 1e-6
        # and 1e-4 of violation for dozens of iterations; accepting 1e-5 saves about a quarter of
        # the iterations for costs within 0.3 % (measured on 7 legs of debris3d).
        "solver": {"constraint_tol": 1e-5},
        # the widened look gained nothing on the spatial tuning layouts and doubled their solves
        # (docs/method.md 13.9)
        "planner": {"widen_below": 0.0},
    },
}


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
    """The spacecraft and its model file (docs/method.md, sections 2, 10 and 12). The defaults are
    the planar vehicle's own model's (VEHICLE_DEFAULTS: the spatial one's); a scenario naming a
    model of its own gives the fields that describe it (OWN_MODEL_FIELDS)."""

    # Planar: the composite's mass and Izz, which the model's base body takes up. Spatial: null, the
    # composite (base + stowed arm) mass properties come from the model itself.
    mass: float | None = 12.731  # composite mass, body + arm [kg]
    inertia: float | None = 0.085  # composite Izz about the bearing axis [kg m^2]
    body_radius: float = 0.15  # bounding radius r_body (base with stowed arm) [m]
    margin: float = 0.05  # obstacle clearance margin [m]
    # The model, an SDF or URDF file: a path relative to the scenario file, or a URL
    # package://<package>/<path> (this project's models are package://spacecraft_missions/...).
    # Kept resolved once loaded: an absolute path, or the URL.
    model: str = "package://spacecraft_missions/planar_spacecraft.sdf"
    # package name -> its folder (relative to the scenario file), for the model's package:// URLs
    packages: dict[str, str] = field(default_factory=dict)
    # the body the vehicle's coordinates place: on its planar joint (planar) or its six-joint chain
    # (spatial), which the vehicle adds when the body floats free in the model
    base_body: str = "body"
    # the arm's revolute joints, proximal first (their order is the actuation order)
    arm_joints: list[str] = field(default_factory=lambda: ["shoulder", "elbow", "wrist"])
    tool_frame: str = "tool"  # the gripper's tool point; its +x axis is the gripper axis
    # the model's frame at the manipulator mount M, on the base's +x axis: when given,
    # mount_offset is its distance from the base origin (derived when mount_offset is null)
    mount_frame: str | None = None
    mount_offset: float | None = 0.10  # r_c = p_BM along body +x, the manipulator mount [m]
    # arm joint angles held during transfers, one per arm joint [deg]: planar shoulder, elbow,
    # wrist (a Z-fold over the hull, inside r_body and 10 deg off the joint limits); spatial
    # shoulder yaw, shoulder pitch, elbow pitch (VEHICLE_DEFAULTS)
    stowed_joints_deg: list[float] = field(default_factory=lambda: [160.0, -160.0, 160.0])
    # [lower, upper] per arm joint [deg]; null: the model's position limits
    joint_limits_deg: list[list[float]] | None = None
    # |tau_j| bound per arm joint [N m]; null: the model's effort limits (required where it has none)
    joint_torques: list[float] | None = None


# What a scenario naming a model other than its vehicle's own must give in `spacecraft` (besides
# mount_offset or mount_frame): nothing of the built-in model is assumed of another one.
OWN_MODEL_FIELDS: dict[str, tuple[str, ...]] = {
    "planar": ("mass", "inertia", "body_radius", "base_body", "arm_joints", "stowed_joints_deg"),
    "spatial": ("body_radius", "base_body", "arm_joints", "stowed_joints_deg"),
}


def builtin_model(vehicle: str) -> str:
    """The vehicle's own model (`spacecraft.model` by default)."""
    defaults = VEHICLE_DEFAULTS.get(vehicle, {}).get("spacecraft", {})
    return defaults.get("model", Spacecraft.model)


def with_vehicle_defaults(data: dict) -> dict:
    """`data` over the VEHICLE_DEFAULTS of its vehicle (nested mappings merged, data winning)."""
    return merge_plain(VEHICLE_DEFAULTS.get(data.get("vehicle"), {}), data)


def _with_resolved_model(data: dict) -> dict:
    """Plain scenario data whose spacecraft.model and packages are resolved (a report's or a
    worker's are already; one written before models took paths names this project's by their
    bare file names, mission.vehicles.models.resolve_reference)."""
    craft = data.get("spacecraft")
    if not isinstance(craft, dict) or not isinstance(craft.get("model"), str):
        return data
    craft = dict(craft, model=resolve_reference(craft["model"], None))
    packages = craft.get("packages")
    if isinstance(packages, dict) and all(isinstance(p, str) for p in packages.values()):
        craft["packages"] = resolve_packages(packages, None)
    return {**data, "spacecraft": craft}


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
    ik_position_tol: float = 0.001  # IK: tool point within this of the target (Euclidean) [m]
    natural_frequency: float = 4.0  # ArmController bandwidth [rad/s]
    damping_ratio: float = 1.0  # ArmController damping
    grasp_timeout: float = 3.0  # after the last reach ends, wait this long for the grasp [s]
    corrections: int = 2  # corrective reaches when a reach ends beyond grasp_distance
    correction_time: float = 2.0  # duration of a corrective reach [s]
    # The base floats free only once the thrusters have nulled the arrival's residual motion
    # (capture allows up to simulation.capture_speed_tol, which would carry the tool away).
    release_speed: float = 0.001  # body speed below which the base is released [m/s]
    release_rate: float = 0.002  # the body's rate below which the base is released [rad/s]
    release_timeout: float = 5.0  # station keeping before the release lasts at most this [s]
    # the base while the arm moves (docs/method.md 11.3): "floating" (thrusters off, as on the
    # paper's air bearing) or "held" (thrusters on, holding the pose: under a disturbance)
    base: str = "floating"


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
    # w_T in J = int (u'u + w_T) dt, in u'u's numbers (N^2 and (N m)^2 summed as they come)
    time_weight: float = 0.01


@dataclass
class Solver:
    # how a leg is transcribed (docs/method.md, section 14.1): "hermite_simpson" (knots) or "radau"
    # (Legendre-Gauss-Radau collocation in segments)
    transcription: str = "hermite_simpson"
    knots: int = 25  # Hermite-Simpson knots per leg before refinement; also the guesses' knots
    segments: int = 8  # Radau segments per leg before refinement
    degree: int = 3  # Radau collocation points per segment (LGR points, the segment start included)
    # After each solve the leg is integrated against the plant (mission.legs.check); a leg whose
    # samples the plant misses by more than these is re-solved on a refined mesh.
    check_position_tol: float = 1e-3  # [m] integrated vs planned body positions at the samples
    check_attitude_tol: float = 1e-3  # [rad] integrated vs planned attitudes at the samples
    refinements: int = 3  # mesh refinements before a leg that still misses is declared failed
    # a new leg starts from the nearest leg already solved (section 14.3); off: no fewer
    # iterations, and a warm start can end in a worse local optimum (section 14.5)
    warm_starts: bool = False
    # ... when that leg is within this distance of it (starts, targets, attitudes, velocities) [m]
    warm_radius: float = 0.5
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
    # SPRAL's supernode amalgamation size (IPOPT's spral_nemin, its default 32): a leg's KKT
    # system is small and sparse; with 4 the planar legs take the same iterations to the same
    # point 1.6x faster (the spatial ones already had 4; docs/method.md, section 14.4)
    spral_nemin: int = 4
    # IPOPT's limited_memory_max_history (IPOPT's default 6): the quasi-Newton pairs kept; 2 are
    # faster but stop short legs farther from their optimum, so 6 (section 14.4)
    limited_memory_max_history: int = 6
    # IPOPT's limited_memory_aug_solver: "extended" factorises the quasi-Newton pairs into the
    # KKT system instead of IPOPT's default "sherman-morrison" back-solves per pair (section 14.4)
    limited_memory_aug_solver: str = "extended"


@dataclass
class Simulation:
    """Closed-loop mission simulation (diagrams/): tracking gains, capture tolerances, disturbance."""

    # Kp, Kd on position (transfers; capture: holding a pose at rest) [N/m, N s/m] and on the
    # attitude [N m/rad, N m s/rad]; null: the planar tuning scaled to the body's mass and
    # inertia (diagrams.tracker, docs/method.md 11.6: 1, 5; 8, 16; 0.2, 0.3 on table1's)
    position_gain: float | None = None
    velocity_gain: float | None = None
    capture_position_gain: float | None = None
    capture_velocity_gain: float | None = None
    attitude_gain: float | None = None
    angular_rate_gain: float | None = None
    capture_distance_tol: float = 0.01  # | ||r_ct|| - d_cap | at capture [m]
    capture_angle_tol_deg: float = 1.0  # allowed beyond phi_max at capture [deg]
    # speed at capture of the body's point at the target (base velocity and turn) [m/s]
    capture_speed_tol: float = 0.01
    disturbance: float = 0.0  # standard deviation of the random disturbance force [N]
    disturbance_period: float = 2.0  # the disturbance is held constant this long [s]
    disturbance_torque_arm: float = 0.1  # torque sigma = disturbance x this arm [m]
    disturbance_seed: int = 0
    settle_timeout: float = 30.0  # after a leg's planned TOA, capture must happen within [s]
    supervisor_period: float = 0.1  # capture / deviation checks of the supervisor [s]
    control_period: float = 0.05  # the controllers' zero-order holds (docs/method.md 11.6) [s]
    max_replans: int = 20  # a mission needing more replan attempts is declared failed
    replan_interval: float = 5.0  # minimum time between two tracking-triggered replans [s]
    publish_period: float = 0.05  # the loggers' period, and Meshcat's unless meshcat_period [s]
    meshcat_period: float | None = None  # Meshcat's period, so the recording's frames [s]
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

    @classmethod
    def from_dict(cls, data: dict, *, source: str = "scenario data") -> Scenario:
        """The validated Scenario of `to_dict()` data (a report's, or what workers receive); data
        written before a field existed takes its vehicle's default (VEHICLE_DEFAULTS), and a
        relative model path starts from the current directory.

        Raises:
            ScenarioError: naming `source`, the field and the value at fault.
        """
        if isinstance(data, dict):  # anything else: from_plain says what is wrong
            data = _with_resolved_model(with_vehicle_defaults(data))
        try:
            scenario = from_plain(cls, data)
        except SchemaError as error:
            raise ScenarioError(f"{source}: {error}") from None
        validate(scenario, source=source)
        return scenario

    def replace(self, **changes) -> Scenario:
        """A copy with fields replaced (`tasks=scenario.tasks[:3]`; a dict for a block changes
        the fields it names: `bounds={"force": 0.4}`), its types and rules checked as a file's
        are; the vehicle's checks of its model (`Vehicle.check_model`) when it is built."""
        source = f"{self.name} (modified)"
        try:
            copy = replaced(self, changes)
        except SchemaError as error:
            raise ScenarioError(f"{source}: {error}") from None
        validate(copy, source=source)
        return copy
