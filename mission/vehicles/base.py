"""The vehicle interface: everything that is specific to a vehicle, behind one set of methods.

The transfer solver, the planner and the diagrams ask the vehicle object for its model, state
layout, bounds, dynamics and capture geometry, so the two vehicles (docs/method.md, sections 2 and 10) slot in
without `if planar:` anywhere else:

    PlanarVehicle   mission/vehicles/planar.py    3-DOF air-bearing table, q = [x, y, theta]
    SpatialVehicle  mission/vehicles/spatial.py   6-DOF free flyer, q = [x, y, z, roll, pitch, yaw]

`make_vehicle(scenario)` (mission/vehicles/registry.py) builds the scenario's vehicle. Both take
their model from the scenario (`spacecraft.model` and the parts it names, docs/method.md, section
12; mission/vehicles/spacecraft_model.py): this project's two models by default, or a user's SDF or
URDF file.

For both, v = q' and u are the generalized forces of q; the manipulator mount M sits at p_BM on
the body +x axis, v_c = body +x is the line of sight, and for a target T
    r_ct = p_WT - (p_WB + R_WB p_BM),
with capture at ||r_ct|| = d_cap and angle(v_c, r_ct) <= phi_max.
"""

from __future__ import annotations

import abc
import math

import numpy as np

from mission.errors import ScenarioError
from mission.vehicles.base_coordinates import BASES
from mission.vehicles.geometry_extent import geometry_extent
from mission.vehicles.model_inspection import inspect_model, model_digest, stowed_extent
from mission.vehicles.spacecraft_model import ModelSpec, add_spacecraft_model

EXTENT_TOL = 1e-9  # [m] a stowed frame this far beyond body_radius still counts as inside
SINGULAR_MASS = 1e-12  # smallest eigenvalue of M, relative to its largest, of a sound model


def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """Wraps angles [rad] to (-pi, pi]: a float, or a NumPy array elementwise."""
    return -((-angle + math.pi) % (2 * math.pi) - math.pi)


def one_row(value) -> np.ndarray:
    """A vector (or a scalar heading) as the single row of a batch: (1, n) floats."""
    return np.atleast_2d(np.asarray(value, float))


class Vehicle(abc.ABC):
    """What the solver, planner and diagrams need of a vehicle. Implementations are frozen
    dataclasses built from a scenario (`from_scenario`)."""

    num_positions: int
    num_velocities: int
    num_inputs: int
    position_dims: int  # 2 (planar) or 3: p_WB = q[:position_dims]
    attitude_indices: tuple[int, ...]  # where the attitude sits in q
    # the components of Drake's spatial momentum [h, l] (about a world point, in W) that the
    # base conserves when it floats free (no thrust): what the arm's torques cannot change
    free_momentum_indices: tuple[int, ...]
    # What the scenario names of the model (spacecraft_model.ModelSpec): the fields below repeat
    # the parts everything else reads by name.
    model: ModelSpec
    body_name: str  # the base body, which the vehicle's coordinates place
    arm_joints: tuple[str, ...]  # the arm's revolute joints, proximal first (= actuation order)
    stowed_joints: tuple[float, ...]  # the arm's angles during transfers [rad]
    tool_frame_name: str  # the gripper's tool point; its +x axis is the gripper axis
    mount_offset: float  # [m] the mount on the body +x axis, the line of sight's origin
    capture_distance: float  # d_cap [m] from the mount to the target at capture
    cone_half_angle: float  # phi_max [rad]: the line of sight's cone on the final approach

    # --- model and dynamics ------------------------------------------------------------------
    def add_model(self, plant, parser=None, *, collision: bool = True):
        """Adds the spacecraft to `plant` (before Finalize) with its base coordinates and its arm
        joints as the actuators (mission.vehicles.spacecraft_model); returns its model instance.
        Without `collision` its collision geometry is left out."""
        self.check_model()  # a scenario made in Python meets it here (a file's, at its load)
        return add_spacecraft_model(plant, self.model, parser, collision=collision).instance

    def check_model(self) -> None:
        """Checks what this vehicle needs of its model beyond the model inspection
        (mission.vehicles.model_inspection); raises ScenarioError. Run when a scenario file is
        loaded (mission.scenario.loading), so that the message names the file. Every vehicle:
        the stowed arm's frames and all the collision geometry of the spacecraft, arm stowed,
        lie inside the keep-out radius `body_radius` (the obstacles' keep-out zones and the
        planned clearance hold the spacecraft only within it;
        mission.vehicles.geometry_extent), and the mass
        matrix of the spacecraft as flown, arm free, is positive definite (`_check_mass_matrix`)."""
        key = (self.model, model_digest(self.model), self.stowed_arm, self.position_dims)
        parts = (  # (its extent, what it is, where it lies, what would bring it in)
            (stowed_extent, "the stowed arm's frame", "lies", "stowed angles that fold it closer"),
            (geometry_extent, "the collision geometry", "(arm stowed) reaches", "a smaller shape"),
        )
        for extent, what, lies, remedy in parts:
            reach, name = extent(*key)
            if reach > self.body_radius + EXTENT_TOL:
                raise ScenarioError(
                    f"spacecraft.body_radius: {self.body_radius} m, but {what} '{name}' of "
                    f"{self.model.name} {lies} {reach:.3f} m from the base's origin: the keep-out "
                    f"zones would not hold the stowed spacecraft (give body_radius >= "
                    f"{reach:.3f}, or {remedy})"
                )
        self._check_mass_matrix()

    def _check_mass_matrix(self) -> None:
        """The mass matrix of the spacecraft as this vehicle flies it (`prepare_context`, arm
        free: the planar vehicle's composite mass and Izz are the scenario's), at the stowed
        angles, is positive definite. A joint that moves no mass or inertia (a link without
        <inertial> at the end of the arm) leaves it singular, and the arm-capture simulation
        would stop on it."""
        plant = inspect_model(self.model).plant  # read only: the context is this check's own
        context = plant.CreateDefaultContext()
        self.prepare_context(plant, context, lock_arm=False)
        M = plant.CalcMassMatrix(context)
        eigenvalues = np.linalg.eigvalsh(M)
        if eigenvalues.min() > SINGULAR_MASS * eigenvalues.max():
            return
        diagonal = np.diag(M)
        idle = [
            name
            for name in self.arm_joints
            if diagonal[plant.GetJointByName(name).velocity_start()]
            <= SINGULAR_MASS * eigenvalues.max()
        ]
        named = f": the joint {', '.join(repr(n) for n in idle)} moves none" if idle else ""
        raise ScenarioError(
            f"spacecraft.model: {self.model.name}: its mass matrix is singular (a joint moves no "
            f"mass or inertia; give every link it carries an <inertial>){named}"
        )

    @property
    def stowed_arm(self) -> tuple[tuple[str, float], ...]:
        """(arm joint, stowed angle [rad]) pairs."""
        return tuple(zip(self.arm_joints, self.stowed_joints, strict=True))

    @abc.abstractmethod
    def prepare_context(self, plant, context, *, lock_arm: bool = True) -> None:
        """Puts the vehicle's context into its transfer configuration: mass properties (planar) and
        the arm at its stowed angles, locked when `lock_arm` (transfers, the pose-capture
        simulation), free otherwise (the arm-capture simulation)."""

    def stow_arm(self, plant, context, *, lock_arm: bool = True) -> None:
        """Sets the arm joints to the stowed angles; locks or unlocks them."""
        for name, angle in zip(self.arm_joints, self.stowed_joints, strict=True):
            joint = plant.GetJointByName(name)
            joint.set_angle(context, angle)
            if lock_arm:
                joint.Lock(context)
            else:
                joint.Unlock(context)

    def arm_indices(self, plant) -> np.ndarray:
        """Indices of the arm joints' angles in the plant's positions (= in its velocities)."""
        return np.array([plant.GetJointByName(name).position_start() for name in self.arm_joints])

    def joint_torque_limits(self, plant) -> np.ndarray:
        """|tau_j| bound per arm joint [N m], the actuators' effort limits (from the SDF).

        Raises:
            ValueError: if the plant's actuators are not the arm joints in `arm_joints` order (the
                actuation input port's order, which the arm controller relies on).
        """
        actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
        names = tuple(actuator.joint().name() for actuator in actuators)
        if names != tuple(self.arm_joints):
            raise ValueError(f"actuated joints {names} are not the arm joints {self.arm_joints}")
        return np.array([actuator.effort_limit() for actuator in actuators])

    def make_transfer_plant(self):
        """A continuous MultibodyPlant of the vehicle alone and a context in its transfer
        configuration; the transcription's dynamics are read off it."""
        from pydrake.multibody.plant import MultibodyPlant

        plant = MultibodyPlant(time_step=0.0)
        self.add_model(plant)
        plant.Finalize()
        context = plant.CreateDefaultContext()
        self.prepare_context(plant, context)
        return plant, context

    @abc.abstractmethod
    def transfer_model(self, plant, context):
        """The model of the transfer dynamics read off `plant` in its transfer configuration
        (e.g. `DoubleIntegrator`, `RigidBodyModel`); the leg solver picks its transcription's
        dynamics strategy for it (`dynamics_strategy` of each transcription in `mission.legs.transcriptions`)."""

    @abc.abstractmethod
    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """u = D(q) a + C(q, v) v for knot arrays of shape (n, N)."""

    def plant_indices(self, plant) -> np.ndarray:
        """Indices of q's coordinates in the plant's positions, which are also the indices of v's
        in the plant's velocities and of u's in its generalized forces (the base joints are
        one-coordinate joints, or the planar joint whose q' = v; found by their types and axes,
        mission.vehicles.base_coordinates). The plant has more coordinates (the arm), which the
        vehicle's u leaves at zero."""
        coordinates = BASES[self.model.vehicle]
        base = plant.GetBodyByName(self.body_name)
        names = coordinates.joint_names(plant, base, self.model.name)
        return coordinates.position_indices(plant, names)

    # --- states and bounds -------------------------------------------------------------------
    @property
    @abc.abstractmethod
    def attitude_inertias(self) -> np.ndarray:
        """D's diagonal at the attitude coordinates, at zero attitude [kg m^2]: what turns each
        (the attitude loop's default gains scale with it)."""

    @property
    def guess_inertia(self) -> float:
        """The largest of the `attitude_inertias` [kg m^2] (sizes the initial guess's turns)."""
        return float(np.max(self.attitude_inertias))

    @property
    def capture_reach(self) -> float:
        """mount_offset + d_cap [m]: how far the target lies from the base's origin at capture,
        along the line of sight."""
        return self.mount_offset + self.capture_distance

    def capture_angle_limit(self, angle_tol_deg: float) -> float:
        """phi_max + `angle_tol_deg` (simulation.capture_angle_tol_deg) [rad]: how far off the
        body axis a capture may leave the target (the supervisor's test, the arm's reach)."""
        return self.cone_half_angle + math.radians(angle_tol_deg)

    @abc.abstractmethod
    def rest_state(self, position, attitude) -> np.ndarray:
        """The state at rest at `position` with `attitude` (the scenario's start format)."""

    def position(self, state: np.ndarray) -> np.ndarray:
        """p_WB of a state or of an (N, n) array of states or configurations."""
        return np.asarray(state)[..., : self.position_dims]

    @abc.abstractmethod
    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the state at every knot."""

    @abc.abstractmethod
    def input_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of u."""

    # --- capture geometry --------------------------------------------------------------------
    @abc.abstractmethod
    def sight(self, q, p_WT) -> tuple[float, float]:
        """||r_ct|| [m] and angle(v_c, r_ct) [rad] at one configuration q."""

    @abc.abstractmethod
    def point_speed(self, state, p_W) -> float:
        """||v_WP|| [m/s] in `state` (2 n) of the body-fixed point P at p_W: the base's velocity
        and its rotation about the base's origin. At a target, the speed the capture meets it
        with (a turning body sweeps its point of capture past the target)."""

    @abc.abstractmethod
    def body_rate(self, state) -> float:
        """||omega|| [rad/s] in `state` (2 n): how fast the body turns, about any axis (the
        attitude coordinates' rates are not it: the spatial ones are Euler-angle rates)."""

    @abc.abstractmethod
    def arrival_residual(self, p_WT, count: int):
        """The capture-and-cone residual (mission.vehicles.constraints) over the last `count`
        poses."""

    @abc.abstractmethod
    def heading_towards(self, p_from, p_WT):
        """The arrival heading that looks at p_WT from p_from (capture_pose's `heading`)."""

    @abc.abstractmethod
    def candidate_headings(self, p_from, p_WT, turn: int = 0):
        """Arrival headings to try, the first one chosen by the retry index `turn`."""

    @abc.abstractmethod
    def attitude_change(self, q_from, heading) -> np.ndarray:
        """Change of q's attitude coordinates from q_from to the capture pose's heading [rad]."""

    @abc.abstractmethod
    def capture_pose(self, p_WT, heading) -> np.ndarray:
        """q at capture with the line of sight along `heading`, at d_cap from the target."""

    @abc.abstractmethod
    def capture_directions(self, cone: float) -> tuple[np.ndarray, float]:
        """((N, d) unit vectors, step [rad]): a grid, `step` apart, of the directions from the
        body's centre to a target it can capture, its line of sight up to `cone` [rad] off the
        body axis (the check that a task has room for a capture pose:
        `mission.legs.capture_room`)."""

    # The same three for N legs at once, headings as (N, h) arrays (the learned leg model
    # featurises every leg of its table at each refit); the vehicles define the one-leg methods
    # as these on one row (`one_row`), so the two never differ.
    @abc.abstractmethod
    def headings_towards(self, p_from: np.ndarray, p_WT: np.ndarray) -> np.ndarray:
        """(N, h) `heading_towards` of the rows of (N, d) p_from and p_WT."""

    @abc.abstractmethod
    def attitude_changes(self, q_from: np.ndarray, headings: np.ndarray) -> np.ndarray:
        """(N, a) `attitude_change` of the rows of (N, nq) q_from and (N, h) headings."""

    @abc.abstractmethod
    def capture_poses(self, p_WT: np.ndarray, headings: np.ndarray) -> np.ndarray:
        """(N, nq) `capture_pose` of the rows of (N, d) p_WT and (N, h) headings."""
