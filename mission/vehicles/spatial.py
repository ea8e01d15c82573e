"""The spatial vehicle: a 6-DOF free-flying base with an arm, stowed during transfers.

q = [x, y, z, roll, pitch, yaw] of the base frame B in W, v = q', u = the generalized forces of q
(docs/method.md, section 10). The base coordinates are three prismatic and three revolute joints
(the model's, as in sdf_models/spatial_spacecraft.sdf, or added when the model's base floats free:
mission/vehicles/base_coordinates.py), so the plant's velocities are these rates; the plant orders
them by its chain, and `plant_indices` maps between the two orders. Transfers hold the arm at `stowed_joints` (the context's arm joints are set and locked), so the
transfer dynamics are those of the composite rigid body (mission.vehicles.rigid_body), whose mass, centre of
mass and inertia are read off the plant.

Attitude R_WB = Rz(yaw) Ry(pitch) Rx(roll) is singular at pitch = +-90 deg; the bounds keep
|roll|, |pitch| <= tilt (60 deg by default) and yaw within [-2 pi, 2 pi].
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from mission.scenario.types import VEHICLE_DEFAULTS, Scenario
from mission.vehicles.base import Vehicle, one_row, wrap_angle
from mission.vehicles.constraints import SpatialArrivalResidual
from mission.vehicles.rigid_body import RigidBodyModel, rate_matrix, rotation
from mission.vehicles.spacecraft_model import ModelSpec

# The arm joints of this project's spatial model (sdf_models/spatial_spacecraft.sdf)
ARM_JOINTS = tuple(VEHICLE_DEFAULTS["spatial"]["spacecraft"]["arm_joints"])
HEADING_STEP = math.radians(30.0)  # alternatives for retries and blocked capture poses
PITCH_MARGIN = math.radians(5.0)  # headings keep this far inside the tilt bound


@dataclass(frozen=True)
class SpatialVehicle(Vehicle):
    mount_offset: float  # |p_BM| along body +x [m]
    capture_distance: float  # d_cap [m]
    cone_half_angle: float  # phi_max [rad]
    body_radius: float  # r_body (base with stowed arm) [m]
    max_force: float  # per axis [N]
    max_torque: float  # per rotational coordinate [N m]
    max_speed: float  # per axis [m/s]
    max_angular_rate: float  # per rotational coordinate [rad/s]
    tilt: float  # |roll|, |pitch| bound [rad]
    workspace: tuple[tuple[float, float], ...]  # x, y, z extents [m]
    model: ModelSpec  # the model file and the parts the scenario names
    body_name: str  # the base body, on its six-joint chain
    arm_joints: tuple[str, ...]  # proximal first
    stowed_joints: tuple[float, ...]  # one per arm joint during transfers [rad]
    tool_frame_name: str

    num_positions = 6
    num_velocities = 6
    num_inputs = 6
    position_dims = 3
    attitude_indices = (3, 4, 5)
    free_momentum_indices = (0, 1, 2, 3, 4, 5)  # free space: all of [h, l] is conserved

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> SpatialVehicle:
        s, b, w = scenario.spacecraft, scenario.bounds, scenario.workspace
        return cls(
            mount_offset=s.mount_offset,
            capture_distance=scenario.capture.distance,
            cone_half_angle=math.radians(scenario.capture.cone_half_angle_deg),
            body_radius=s.body_radius,
            max_force=b.force,
            max_torque=b.torque,
            max_speed=b.speed,
            max_angular_rate=b.angular_rate,
            tilt=math.radians(b.tilt_deg),
            workspace=(tuple(w.x), tuple(w.y), tuple(w.z)),
            model=ModelSpec.from_scenario(scenario),
            body_name=s.base_body,
            arm_joints=tuple(s.arm_joints),
            stowed_joints=tuple(math.radians(a) for a in s.stowed_joints_deg),
            tool_frame_name=s.tool_frame,
        )

    # --- model and dynamics ------------------------------------------------------------------
    def add_model(self, plant: MultibodyPlant, parser=None, *, collision=True):
        """Adds the spacecraft (Vehicle.add_model), and sets the plant's gravity to zero: it flies
        in free space."""
        instance = super().add_model(plant, parser, collision=collision)
        plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
        return instance

    def prepare_context(self, plant: MultibodyPlant, context, *, lock_arm: bool = True) -> None:
        """Sets the arm to its stowed angles, locked (held during transfers) unless `lock_arm` is
        False (the arm-capture simulation drives it)."""
        self.stow_arm(plant, context, lock_arm=lock_arm)

    def transfer_model(self, plant: MultibodyPlant, context) -> RigidBodyModel:
        """The composite rigid body (base and stowed arm) of the transfer plant."""
        model = self.composite(plant, context)
        self.__dict__.setdefault("rigid_body", model)  # the guesses' model too: no second plant
        return model

    def composite(self, plant: MultibodyPlant, context) -> RigidBodyModel:
        """Mass properties of base + stowed arm about the composite centre of mass, in B."""
        base = plant.GetBodyByName(self.body_name)
        bodies = plant.GetBodyIndices(base.model_instance())
        return RigidBodyModel.from_plant(plant, context, base.body_frame(), bodies)

    @functools.cached_property
    def rigid_body(self) -> RigidBodyModel:
        """The composite model of this vehicle's own transfer plant (built once, on first use)."""
        plant, context = self.make_transfer_plant()
        return self.composite(plant, context)

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        q, v, a = (np.asarray(x, float).T for x in (q, v, a))
        return self.rigid_body.inverse_dynamics(q, v, a).T

    @property
    def mass(self) -> float:
        return self.rigid_body.mass

    @functools.cached_property
    def attitude_inertias(self) -> np.ndarray:
        inertias = np.diag(self.rigid_body.mass_matrix(np.zeros(6)))[3:].copy()
        inertias.setflags(write=False)  # one array for every caller (the guesses read it)
        return inertias

    # --- states and bounds -------------------------------------------------------------------
    def rest_state(self, position, attitude) -> np.ndarray:
        return np.concatenate(
            [np.asarray(position, float), np.asarray(attitude, float), np.zeros(6)]
        )

    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        r = self.body_radius
        lower_p = [lo + r for lo, _ in self.workspace]
        upper_p = [hi - r for _, hi in self.workspace]
        angles = [self.tilt, self.tilt, 2 * math.pi]
        rates = [self.max_speed] * 3 + [self.max_angular_rate] * 3
        lower = np.array([*lower_p, *(-a for a in angles), *(-x for x in rates)])
        upper = np.array([*upper_p, *angles, *rates])
        return lower, upper

    def input_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        upper = np.array([self.max_force] * 3 + [self.max_torque] * 3)
        return -upper, upper

    # --- capture geometry --------------------------------------------------------------------
    def line_of_sight_in_body(self, q: np.ndarray, p_WT: np.ndarray) -> np.ndarray:
        """r_ct expressed in B (..., 3) for q of shape (..., 6): [along v_c, lateral y, lateral z]."""
        q = np.asarray(q)
        offset = np.asarray(p_WT) - q[..., :3]
        R = rotation(q[..., 3:6])
        return np.einsum("...ji,...j->...i", R, offset) - np.array([self.mount_offset, 0.0, 0.0])

    def sight(self, q, p_WT) -> tuple[float, float]:
        r_B = self.line_of_sight_in_body(np.asarray(q, float)[:6], p_WT)
        return float(np.linalg.norm(r_B)), math.atan2(math.hypot(r_B[1], r_B[2]), r_B[0])

    def point_speed(self, state, p_W) -> float:
        state = np.asarray(state, float)
        omega_W = rotation(state[3:6]) @ _body_rates(state)  # w_W = R w_B
        r = np.asarray(p_W, float) - state[:3]
        return float(np.linalg.norm(state[6:9] + np.cross(omega_W, r)))

    def body_rate(self, state) -> float:
        return float(np.linalg.norm(_body_rates(np.asarray(state, float))))

    def arrival_residual(self, p_WT, count: int):
        return SpatialArrivalResidual(self, p_WT, count)

    # One leg's capture geometry is the batched geometry (below) of one row: one source.
    def heading_towards(self, p_from, p_WT) -> tuple[float, float]:
        yaw, pitch = self.headings_towards(one_row(p_from), one_row(p_WT))[0]
        return float(yaw), float(pitch)

    def candidate_headings(self, p_from, p_WT, turn: int = 0):
        """The line of sight turned by `turn` x 30 deg in yaw, then other yaw turns, then pitched."""
        yaw, pitch = self.heading_towards(p_from, p_WT)
        limit = self.tilt - PITCH_MARGIN
        yaw_offsets = [turn] + [sign * k for k in range(1, 7) for sign in (1, -1)]
        for pitch_offset in (0, 1, -1):
            tilted = float(np.clip(pitch + pitch_offset * HEADING_STEP, -limit, limit))
            for k in yaw_offsets:
                yield wrap_angle(yaw + k * HEADING_STEP), tilted

    def attitude_change(self, q_from, heading) -> np.ndarray:
        return self.attitude_changes(one_row(q_from), one_row(heading))[0]

    def capture_pose(self, p_WT, heading) -> np.ndarray:
        return self.capture_poses(one_row(p_WT), one_row(heading))[0]

    def headings_towards(self, p_from: np.ndarray, p_WT: np.ndarray) -> np.ndarray:
        """(N, 2) (yaw, pitch) of the lines of sight from p_from to p_WT (rows), pitch kept
        inside the tilt bound."""
        d = np.asarray(p_WT, float) - np.asarray(p_from, float)[:, :3]
        across = np.fromiter(map(math.hypot, d[:, 0], d[:, 1]), float, len(d))  # math's rounding
        limit = self.tilt - PITCH_MARGIN
        pitch = np.clip(-np.arctan2(d[:, 2], across), -limit, limit)
        return np.column_stack([np.arctan2(d[:, 1], d[:, 0]), pitch])

    def attitude_changes(self, q_from: np.ndarray, headings: np.ndarray) -> np.ndarray:
        """(N, 3) from q_from's [roll, pitch, yaw] to [0, pitch, yaw] of the headings, the
        shorter way round in yaw (kept within [-2 pi, 2 pi])."""
        yaw, pitch = headings[:, 0], headings[:, 1]
        roll0, pitch0, yaw0 = np.asarray(q_from, float)[:, 3:6].T
        turn = wrap_angle(yaw - yaw0)
        turn = np.where(
            np.abs(yaw0 + turn) > 2 * math.pi, turn - np.copysign(2 * math.pi, turn), turn
        )
        return np.column_stack([-roll0, pitch - pitch0, turn])

    def capture_directions(self, cone: float) -> tuple[np.ndarray, float]:
        """Every yaw, 2 degrees apart, at elevations a degree apart within the tilt bound plus
        `cone` (a line of sight off the body axis looks that much higher or lower than the body
        is pitched); the step is the coarser of the two."""
        step = math.radians(2.0)
        limit = self.tilt + cone
        yaw, elevation = np.meshgrid(
            np.arange(180) * step, np.linspace(-limit, limit, math.ceil(limit / step * 2) + 1)
        )
        return line_of_sight(yaw.ravel(), elevation.ravel()), step

    def capture_poses(self, p_WT: np.ndarray, headings: np.ndarray) -> np.ndarray:
        """(N, 6) q with v_c along the headings (roll 0), the mount d_cap short of the targets."""
        yaw, pitch = headings[:, 0], headings[:, 1]
        p = np.asarray(p_WT, float) - self.capture_reach * line_of_sight(yaw, pitch)
        return np.column_stack([p, np.zeros(len(p)), pitch, yaw])


def line_of_sight(yaw, pitch) -> np.ndarray:
    """(N, 3) unit body +x axes at these yaws and pitches (roll 0): the line of sight of a body
    so turned (z-y-x Euler angles; a positive pitch looks down, -z)."""
    yaw, pitch = np.asarray(yaw, float), np.asarray(pitch, float)
    return rotation(np.stack([np.zeros_like(yaw), pitch, yaw], -1))[..., :, 0]  # R_WB's x


def _body_rates(state) -> np.ndarray:
    """w_B = E(phi) phi' (3,) of a state [q, v] (12,)."""
    return rate_matrix(state[3:6]) @ state[9:12]
