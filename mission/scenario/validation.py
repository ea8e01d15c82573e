"""The semantic rules of a scenario, checked once at load time (`validate`): every rule that
fails raises `ScenarioError` naming the field and the value, e.g.
`tasks[3].position: [0.4, 0.6] is inside obstacle 0 keep-out (...)`.
"""

from __future__ import annotations

import dataclasses
import math

from mission.errors import ScenarioError
from mission.number_kinds import is_number
from mission.scenario.placement_rules import validate_placement
from mission.scenario.planner_rules import fail as _fail
from mission.scenario.planner_rules import integer as _integer
from mission.scenario.planner_rules import one_of as _one_of
from mission.scenario.planner_rules import positive as _positive
from mission.scenario.planner_rules import validate_planner
from mission.scenario.vehicle_forms import FORMS, VEHICLES
from mission.vehicles.models import check_packages, model_file
from mission.wording import counted

# How a leg is transcribed (docs/method.md, section 14.1; classes in mission.legs.transcriptions).
TRANSCRIPTIONS = ("hermite_simpson", "radau")
MAX_DEGREE = 10  # Radau collocation points per segment
# IPOPT's barrier-parameter strategies (solver.mu_strategy): an unknown one is refused here, by
# name, rather than by IPOPT at every leg's solve
MU_STRATEGIES = ("monotone", "adaptive")
AUG_SOLVERS = ("sherman-morrison", "extended")  # IPOPT limited_memory_aug_solver
# How a simulated capture happens (docs/method.md, section 11): the manipulator reaches, grasps and
# stows while the base floats free ("arm"), or the base's capture pose counts ("pose").
CAPTURE_MODES = ("arm", "pose")
# [rad] a stowed angle may sit this far beyond a joint limit: model files give limits rounded
# (this project's 170 deg is 2.967059728 rad, 4e-10 rad short of it)
LIMIT_TOL = 1e-9


def validate(scenario, *, source: str) -> None:
    """Checks every semantic rule of a `mission.scenario.types.Scenario` (typed by duck: the types
    module validates its copies with this one); raises ScenarioError naming the first field at
    fault, prefixed by `source`."""
    try:
        _validate(scenario)
    except ScenarioError as error:
        raise ScenarioError(f"{source}: {error}") from None


def _check_finite(value, path: str) -> None:
    if isinstance(value, float) and not math.isfinite(value):
        _fail(path, f"must be finite, got {value}")
    if dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            _check_finite(getattr(value, f.name), f"{path}.{f.name}" if path else f.name)
    elif isinstance(value, list):
        for i, item in enumerate(value):
            _check_finite(item, f"{path}[{i}]")


def _validate(s) -> None:
    _check_finite(s, "")
    if s.vehicle not in VEHICLES:
        _fail("vehicle", f"unknown vehicle {s.vehicle!r} (expected one of {', '.join(VEHICLES)})")
    if not s.name:
        _fail("name", "must not be empty")
    if not s.name.isprintable():  # it is printed: a newline or a terminal escape would garble it
        _fail("name", f"must be printable text, got {s.name!r}")
    _validate_spacecraft(s)
    if s.spacecraft.margin < 0:
        _fail("spacecraft.margin", f"must be >= 0, got {s.spacecraft.margin}")
    for key in ("force", "torque", "speed", "angular_rate"):
        _positive(getattr(s.bounds, key), f"bounds.{key}")
    form = FORMS[s.vehicle]
    if form.tilted and not 0 < s.bounds.tilt_deg < 90:
        _fail(
            "bounds.tilt_deg",
            f"must be in (0, 90) deg, away from the pitch = 90 deg "
            f"singularity of roll-pitch-yaw, got {s.bounds.tilt_deg}",
        )
    _interval(s.bounds.duration, "bounds.duration", positive=True)
    _interval(s.workspace.x, "workspace.x")
    _interval(s.workspace.y, "workspace.y")
    if "z" in form.coordinates:
        if s.workspace.z is None:
            _fail("workspace.z", f"required for the {s.vehicle} vehicle ([lower, upper] in m)")
        _interval(s.workspace.z, "workspace.z")
    elif s.workspace.z is not None:
        _fail("workspace.z", f"the {s.vehicle} vehicle has no z extent; remove it")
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
    validate_placement(s)
    validate_planner(s.planner, len(s.tasks))
    validate_simulation(s.simulation)
    validate_disturbance(s, s.simulation.disturbance, "simulation.disturbance")
    validate_arm(s.arm)
    _validate_model(s)  # last: it parses the model file (once per model and content)


FLOATING, HELD = ARM_BASES = ("floating", "held")  # arm.base


def validate_arm(arm) -> None:
    """The arm block: times, tolerances and controller gains are all > 0; corrections >= 0; the
    base one of ARM_BASES."""
    for f in dataclasses.fields(arm):
        if f.name == "corrections":
            if arm.corrections < 0:
                _fail("arm.corrections", f"must be >= 0, got {arm.corrections}")
            continue
        if f.name == "base":
            _one_of(arm.base, ARM_BASES, "arm.base")
            continue
        _positive(getattr(arm, f.name), f"arm.{f.name}")


def validate_simulation(sim) -> None:
    """Numeric fields of the closed-loop simulation (the integrator's name is checked by the
    diagram builder, which has pydrake's list of schemes)."""
    for key in (
        "position_gain",
        "velocity_gain",
        "capture_position_gain",
        "capture_velocity_gain",
        "attitude_gain",
        "angular_rate_gain",
        "capture_angle_tol_deg",  # beyond the cone's half-angle: 0 is a capture inside it
        "disturbance",
        "disturbance_torque_arm",
    ):
        if getattr(sim, key) is not None and getattr(sim, key) < 0:  # gains: null
            _fail(f"simulation.{key}", f"must be >= 0, got {getattr(sim, key)}")
    for key in (
        # a capture at exactly its distance, or at rest exactly, never happens: the loop would
        # settle until settle_timeout and fail every task
        "capture_distance_tol",
        "capture_speed_tol",
        "disturbance_period",
        "settle_timeout",
        "supervisor_period",
        "control_period",
        "publish_period",
        "max_step",
        "accuracy",
        "replan_interval",
    ):
        _positive(getattr(sim, key), f"simulation.{key}")
    if sim.meshcat_period is not None:
        _positive(sim.meshcat_period, "simulation.meshcat_period")
        _whole_multiple(sim, "meshcat_period", "control_period")
    if sim.max_replans < 0:
        _fail("simulation.max_replans", f"must be >= 0, got {sim.max_replans}")
    _integer(sim.disturbance_seed, "simulation.disturbance_seed", 0)  # as NumPy's generators


def validate_disturbance(s, sigma, field: str) -> None:
    """A random force's sigma [N]: a finite number >= 0 within the thrusters' bounds, the force at
    most `bounds.force`, its torque (sigma x `simulation.disturbance_torque_arm`) at most
    `bounds.torque`. Above them the tracker cannot reject a typical sample, and a mission could
    only fail after `simulation.max_replans` replans (docs/method.md 11.4); `field` names the
    input at fault (the scenario's field, `--disturbance`, or the API's `disturbance`)."""
    if not is_number(sigma) or not (math.isfinite(sigma) and sigma >= 0):
        _fail(field, f"must be a finite force >= 0 [N], got {sigma!r}")
    if sigma > s.bounds.force:
        _fail(
            field,
            f"{sigma:g} N is above the thrusters' force bound (bounds.force = "
            f"{s.bounds.force:g} N): the tracker could not reject it",
        )
    torque = sigma * s.simulation.disturbance_torque_arm
    if torque > s.bounds.torque * (1 + 1e-12):  # rounding: 0.5 x 0.1 is above 0.05
        _fail(
            field,
            f"{sigma:g} N gives a torque sigma of {torque:g} N m (simulation."
            f"disturbance_torque_arm = {s.simulation.disturbance_torque_arm:g} m), above the "
            f"thrusters' torque bound (bounds.torque = {s.bounds.torque:g} N m): the tracker "
            "could not reject it",
        )


def _whole_multiple(sim, key: str, of: str) -> None:
    """`simulation.key` a whole multiple of `simulation.of`: its events then fall on those, so it
    adds no step to the integrator and moves the flown run by rounding at most (0.15 s moved
    grasp errors in the 13th digit, 0.2 s nothing)."""
    value, period = getattr(sim, key), getattr(sim, of)
    ratio = value / period
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
        _fail(
            f"simulation.{key}",
            f"must be a whole multiple of simulation.{of} ({period}), got {value}",
        )


def _interval(values: list[float], path: str, *, positive: bool = False) -> None:
    if len(values) != 2:
        _fail(path, f"must be [lower, upper], got {values}")
    if not values[0] < values[1]:
        _fail(path, f"lower must be < upper, got {values}")
    if positive and not values[0] > 0:
        _fail(path, f"lower must be > 0, got {values[0]}")


def _validate_solver(solver) -> None:
    _one_of(solver.transcription, TRANSCRIPTIONS, "solver.transcription")
    if solver.knots < 5:
        _fail("solver.knots", f"must be >= 5, got {solver.knots}")
    if solver.segments < 2:
        _fail("solver.segments", f"must be >= 2, got {solver.segments}")
    if not 3 <= solver.degree <= MAX_DEGREE:  # 3: a segment's polynomial holds a cubic path
        _fail("solver.degree", f"must be in [3, {MAX_DEGREE}], got {solver.degree}")
    for key in ("check_position_tol", "check_attitude_tol", "warm_radius"):
        _positive(getattr(solver, key), f"solver.{key}")
    if solver.refinements < 0:
        _fail("solver.refinements", f"must be >= 0, got {solver.refinements}")
    for key in ("tol", "acceptable_tol", "constraint_tol", "mu_init"):
        _positive(getattr(solver, key), f"solver.{key}")
    _one_of(solver.mu_strategy, MU_STRATEGIES, "solver.mu_strategy")
    _one_of(solver.limited_memory_aug_solver, AUG_SOLVERS, "solver.limited_memory_aug_solver")
    counts = (
        "acceptable_iter",
        "max_iter",
        "attempts",
        "spral_nemin",
        "limited_memory_max_history",
    )
    for key in counts:
        if getattr(solver, key) < 1:
            _fail(f"solver.{key}", f"must be >= 1, got {getattr(solver, key)}")
    if solver.subsamples < 0:
        _fail("solver.subsamples", f"must be >= 0, got {solver.subsamples}")


def _validate_spacecraft(s) -> None:
    """The spacecraft block's own rules; the model file itself is `_validate_model`'s."""
    craft = s.spacecraft
    _positive(craft.body_radius, "spacecraft.body_radius")
    if craft.mount_offset is not None:
        _positive(craft.mount_offset, "spacecraft.mount_offset")
    elif craft.mount_frame is None:
        _fail("spacecraft.mount_offset", "required, or spacecraft.mount_frame (the model's frame)")
    if not FORMS[s.vehicle].mass_from_model:
        for key in ("mass", "inertia"):
            if getattr(craft, key) is None:
                _fail(f"spacecraft.{key}", f"required for the {s.vehicle} vehicle")
            _positive(getattr(craft, key), f"spacecraft.{key}")
    else:
        for key in ("mass", "inertia"):
            if getattr(craft, key) is not None:
                _fail(
                    f"spacecraft.{key}",
                    f"the {s.vehicle} vehicle's {key} comes from its model "
                    f"({craft.model}, base and stowed arm); remove it",
                )
    check_packages(craft.packages)
    model_file(craft.model, craft.packages)
    _validate_arm_fields(craft)


def _validate_arm_fields(craft) -> None:
    """One stowed angle, joint limit and torque bound (when given) per arm joint."""
    names = craft.arm_joints
    if not names:
        _fail("spacecraft.arm_joints", "at least one arm joint is required")
    for i, name in enumerate(names):
        if name in names[:i]:
            _fail(f"spacecraft.arm_joints[{i}]", f"'{name}' is named twice")
    per_joint = f"one per arm joint ({', '.join(names)})"
    if len(craft.stowed_joints_deg) != len(names):
        _fail(
            "spacecraft.stowed_joints_deg",
            f"expected {counted(len(names), 'angle')}, {per_joint}, got {craft.stowed_joints_deg}",
        )
    if craft.joint_limits_deg is not None:
        if len(craft.joint_limits_deg) != len(names):
            _fail(
                "spacecraft.joint_limits_deg", f"expected {len(names)} [lower, upper], {per_joint}"
            )
        for i, limits in enumerate(craft.joint_limits_deg):
            _interval(limits, f"spacecraft.joint_limits_deg[{i}]")
    if craft.joint_torques is not None:
        if len(craft.joint_torques) != len(names):
            _fail("spacecraft.joint_torques", f"expected {len(names)} bounds [N m], {per_joint}")
        for i, torque in enumerate(craft.joint_torques):
            _positive(torque, f"spacecraft.joint_torques[{i}]")


def _validate_model(s) -> None:
    """The model file against the spacecraft block (mission.vehicles.model_inspection: its
    parts, base joints, arm chain and torque bounds), then the stowed angles within the joint
    limits in force and the mount offset against the mount frame (a null mount_offset becomes
    the mount frame's)."""
    from mission.vehicles.model_inspection import inspect_model
    from mission.vehicles.spacecraft_model import ModelSpec

    craft = s.spacecraft
    spec = ModelSpec.from_scenario(s)
    info = inspect_model(spec)
    for i, (angle, (lower, upper)) in enumerate(zip(craft.stowed_joints_deg, info.joint_limits)):
        if not lower - LIMIT_TOL <= math.radians(angle) <= upper + LIMIT_TOL:
            _fail(
                f"spacecraft.stowed_joints_deg[{i}]",
                f"{angle} deg is beyond the limits of '{craft.arm_joints[i]}' in {spec.name} "
                f"[{math.degrees(lower):g}, {math.degrees(upper):g}] deg",
            )
    if info.mount_offset is None:
        return
    if craft.mount_offset is None:
        craft.mount_offset = info.mount_offset
    elif abs(craft.mount_offset - info.mount_offset) > 1e-9:
        _fail(
            "spacecraft.mount_offset",
            f"{craft.mount_offset} m, but the mount frame '{craft.mount_frame}' of {spec.name} "
            f"is {info.mount_offset:.6g} m along the base's +x axis",
        )


def validate_capture(capture: str) -> str:
    """`capture` if it is one of CAPTURE_MODES; raises ScenarioError otherwise."""
    if capture not in CAPTURE_MODES:
        raise ScenarioError(f"capture: must be one of {', '.join(CAPTURE_MODES)}, got {capture!r}")
    return capture
