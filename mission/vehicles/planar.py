"""The planar vehicle: the 3-DOF air-bearing spacecraft of the paper's experiment.

Planar vehicle (docs/method.md, section 2): q = [x, y, theta] of the body frame B in the world W, v = q',
u = [Fx, Fy, tau] generalized forces in W. The manipulator mount M sits at p_BM = [r_c, 0] and the
line-of-sight axis v_c is the body +x axis. For a target point T,
    r_ct = p_WT - (p_WB + R_WB(theta) p_BM)
is the line of sight; capture requires ||r_ct|| = d_cap and angle(v_c, r_ct) <= phi_max.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia, UnitInertia

from mission.errors import ScenarioError
from mission.scenario.types import Scenario
from mission.vehicles.base import Vehicle, one_row, wrap_angle
from mission.vehicles.base_coordinates import joints_between
from mission.vehicles.constraints import ArrivalResidual
from mission.vehicles.double_integrator import DoubleIntegrator
from mission.vehicles.model_inspection import model_digest, stowed_context
from mission.vehicles.spacecraft_model import ModelSpec


@dataclass(frozen=True)
class PlanarVehicle(Vehicle):
    """The 3-DOF air-bearing spacecraft; its arm is held stowed during transfers."""

    mass: float  # composite [kg]
    inertia: float  # composite Izz about the bearing axis [kg m^2]
    mount_offset: float  # r_c [m]
    capture_distance: float  # d_cap [m]
    cone_half_angle: float  # phi_max [rad]
    body_radius: float  # r_body [m]
    max_force: float  # [N]
    max_torque: float  # [N m]
    max_speed: float  # per axis [m/s]
    max_angular_rate: float  # [rad/s]
    workspace: tuple[tuple[float, float], tuple[float, float]]  # table x and y extents [m]
    model: ModelSpec  # the model file and the parts the scenario names
    body_name: str  # the base body, on the planar joint
    arm_joints: tuple[str, ...]  # proximal first
    stowed_joints: tuple[float, ...]  # one per arm joint during transfers [rad]
    tool_frame_name: str

    num_positions = 3
    num_velocities = 3
    num_inputs = 3
    position_dims = 2
    attitude_indices = (2,)
    # Drake's spatial momentum [h_x, h_y, h_z, l_x, l_y, l_z]: the air bearing carries the
    # out-of-plane components, so a free-floating base conserves h_z, l_x and l_y only.
    free_momentum_indices = (2, 3, 4)

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> PlanarVehicle:
        s, b = scenario.spacecraft, scenario.bounds
        return cls(
            mass=s.mass,
            inertia=s.inertia,
            mount_offset=s.mount_offset,
            capture_distance=scenario.capture.distance,
            cone_half_angle=math.radians(scenario.capture.cone_half_angle_deg),
            body_radius=s.body_radius,
            max_force=b.force,
            max_torque=b.torque,
            max_speed=b.speed,
            max_angular_rate=b.angular_rate,
            workspace=(tuple(scenario.workspace.x), tuple(scenario.workspace.y)),
            model=ModelSpec.from_scenario(scenario),
            body_name=s.base_body,
            arm_joints=tuple(s.arm_joints),
            stowed_joints=tuple(math.radians(a) for a in s.stowed_joints_deg),
            tool_frame_name=s.tool_frame,
        )

    # --- model -------------------------------------------------------------------------------
    def prepare_context(self, plant: MultibodyPlant, context, *, lock_arm: bool = True) -> None:
        """The arm at its stowed angles (locked unless `lock_arm` is False) and the scenario's
        composite mass properties in that configuration (`set_mass_properties`)."""
        self.stow_arm(plant, context, lock_arm=lock_arm)
        self.set_mass_properties(plant, context)

    def transfer_model(self, plant: MultibodyPlant, context) -> DoubleIntegrator:
        """x' = A x + B u of the base coordinates, read off the plant with the arm locked stowed."""
        return DoubleIntegrator.from_plant(plant, context, self.plant_indices(plant))

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """u = D a (n, N) for knot arrays (n, N): D is constant and diagonal, C = 0."""
        return self.generalized_inertia[:, None] * np.asarray(a)

    def set_mass_properties(self, plant: MultibodyPlant, context) -> None:
        """Sets the body's inertia in `context` so the composite has the scenario's mass and Izz.

        The bodies the base carries (the arm's links, and any welded to the base) keep their model's
        values and sit where `context` puts them (prepare_context: the stowed angles); the body's
        mass, centre-of-mass offset (which keeps the composite centre of mass on the bearing axis)
        and Izz take up the rest (`base_body_share`).
        """
        body = plant.GetBodyByName(self.body_name)
        body_mass, p_BBcm, izz_cm = self.base_body_share(carried_share(plant, context, body))
        old = body.default_rotational_inertia().CopyToFullMatrix3()
        ixx, iyy = max(old[0, 0], izz_cm / 2), max(old[1, 1], izz_cm / 2)
        unit = UnitInertia(ixx / body_mass, iyy / body_mass, izz_cm / body_mass)
        M_BBcm = SpatialInertia(body_mass, np.zeros(3), unit)
        body.SetSpatialInertiaInBodyFrame(context, M_BBcm.Shift(-p_BBcm))

    def base_body_share(self, carried: CarriedShare) -> tuple[float, np.ndarray, float]:
        """(mass [kg], centre of mass p_BBcm [m], Izz about it [kg m^2]) the base body takes for
        the composite to have the scenario's mass and Izz on the bearing axis, beside what it
        carries; ScenarioError when the composite is not heavier than that."""
        body_mass = self.mass - carried.mass
        if body_mass <= 0:
            raise ScenarioError(
                f"spacecraft.mass: {self.mass} kg is not above the {carried.mass:.4g} kg that the "
                f"base of {self.model.name} carries (its arm, and any body welded to it): the "
                f"composite's mass must include them"
            )
        p_BBcm = np.array([*(-carried.moment / body_mass), 0.0])
        izz_cm = self.inertia - carried.izz - body_mass * float(p_BBcm @ p_BBcm)
        if izz_cm <= 0:
            least = carried.izz + body_mass * float(p_BBcm @ p_BBcm)
            raise ScenarioError(
                f"spacecraft.inertia: {self.inertia} kg m^2 is not above the {least:.4g} kg m^2 "
                f"that the base of {self.model.name} carries (its stowed arm, and any body welded "
                f"to it): the composite's Izz must include them"
            )
        return body_mass, p_BBcm, izz_cm

    def check_model(self) -> None:
        """The composite's mass and Izz leave the base body some of each once the stowed arm has
        taken its share (`base_body_share`): refused when the scenario file is loaded, not only
        when a plant is first built."""
        self.base_body_share(
            _stowed_share(self.model, model_digest(self.model), self.body_name, self.stowed_arm)
        )
        super().check_model()

    @property
    def generalized_inertia(self) -> np.ndarray:
        """diag(D) for q = [x, y, theta]: the composite is balanced, so D is constant and diagonal."""
        return np.array([self.mass, self.mass, self.inertia])

    # --- states ------------------------------------------------------------------------------
    def rest_state(self, position, attitude: float) -> np.ndarray:
        return np.array([position[0], position[1], attitude, 0.0, 0.0, 0.0])

    @staticmethod
    def position(state: np.ndarray) -> np.ndarray:
        """p_WB, the body position, of a state or of an (N, 6) array of states."""
        return np.asarray(state)[..., :2]

    @property
    def attitude_inertias(self) -> np.ndarray:
        return np.array([self.inertia])

    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the state at every knot (workspace less r_body, speeds)."""
        (x_lo, x_hi), (y_lo, y_hi) = self.workspace
        r = self.body_radius
        vmax, wmax = self.max_speed, self.max_angular_rate
        lower = np.array([x_lo + r, y_lo + r, -np.inf, -vmax, -vmax, -wmax])
        upper = np.array([x_hi - r, y_hi - r, np.inf, vmax, vmax, wmax])
        return lower, upper

    def input_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        upper = np.array([self.max_force, self.max_force, self.max_torque])
        return -upper, upper

    # --- capture geometry --------------------------------------------------------------------
    def line_of_sight(self, q: np.ndarray, p_WT: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Components of r_ct along v_c (a) and along the body +y axis (b), for q of shape (..., 3).

        angle(v_c, r_ct) <= phi_max  <=>  a >= 0 and |b| <= a tan(phi_max).
        """
        q = np.asarray(q)
        c, s = np.cos(q[..., 2]), np.sin(q[..., 2])
        dx, dy = p_WT[0] - q[..., 0], p_WT[1] - q[..., 1]
        along = c * dx + s * dy - self.mount_offset
        lateral = -s * dx + c * dy
        return along, lateral

    def sight(self, q: np.ndarray, p_WT: np.ndarray) -> tuple[float, float]:
        """||r_ct|| [m] and angle(v_c, r_ct) [rad] at one configuration q."""
        along, lateral = self.line_of_sight(np.asarray(q)[:3], np.asarray(p_WT)[:2])
        return math.hypot(along, lateral), abs(math.atan2(lateral, along))

    def point_speed(self, state, p_W) -> float:
        state = np.asarray(state, float)
        rx, ry = np.asarray(p_W, float)[:2] - state[:2]
        rate = state[5]  # omega about z: v_P = v_B + rate z x r
        return math.hypot(state[3] - rate * ry, state[4] + rate * rx)

    def body_rate(self, state) -> float:
        return abs(float(np.asarray(state, float)[5]))

    def arrival_residual(self, p_WT: np.ndarray, count: int):
        return ArrivalResidual(self, p_WT, count)

    # One leg's capture geometry is the batched geometry (below) of one row: one source.
    def heading_towards(self, p_from: np.ndarray, p_WT: np.ndarray) -> float:
        return float(self.headings_towards(one_row(p_from), one_row(p_WT))[0, 0])

    def candidate_headings(self, p_from, p_WT, turn: int = 0):
        """The heading towards the target rotated by turn x 30 deg, then the other 30-deg turns."""
        base = self.heading_towards(p_from, p_WT)
        offsets = [turn * 30.0] + [sign * k * 30.0 for k in range(1, 7) for sign in (1, -1)]
        for offset in offsets:
            yield wrap_angle(base + math.radians(offset))

    def attitude_change(self, q_from: np.ndarray, heading: float) -> np.ndarray:
        return self.attitude_changes(one_row(q_from), one_row(heading))[0]

    def capture_pose(self, p_WT: np.ndarray, heading: float) -> np.ndarray:
        return self.capture_poses(one_row(p_WT), one_row(heading))[0]

    def headings_towards(self, p_from: np.ndarray, p_WT: np.ndarray) -> np.ndarray:
        """(N, 1) headings of the line of sight from p_from to p_WT (rows)."""
        d = np.asarray(p_WT, float) - np.asarray(p_from, float)[:, :2]
        return np.arctan2(d[:, 1], d[:, 0])[:, None]

    def attitude_changes(self, q_from: np.ndarray, headings: np.ndarray) -> np.ndarray:
        """(N, 1) turns [rad] from q_from's attitude to the headings, wrapped to (-pi, pi]."""
        return wrap_angle(headings[:, :1] - np.asarray(q_from, float)[:, 2:3])

    def capture_directions(self, cone: float) -> tuple[np.ndarray, float]:
        """Every heading in the plane (the heading is free), a degree apart."""
        step = math.radians(1.0)
        angles = np.arange(360) * step
        return np.column_stack([np.cos(angles), np.sin(angles)]), step

    def capture_poses(self, p_WT: np.ndarray, headings: np.ndarray) -> np.ndarray:
        """(N, 3) q at capture when approaching along the headings: v_c = r_ct / d_cap points at
        the target."""
        heading = headings[:, 0]
        direction = np.column_stack([np.cos(heading), np.sin(heading)])
        return np.column_stack([np.asarray(p_WT, float) - self.capture_reach * direction, heading])


@dataclass(frozen=True)
class CarriedShare:
    """What the planar base body carries besides itself (the arm's links, and any body welded to
    it), where a context puts them, seen from the base frame B."""

    mass: float  # [kg]
    moment: np.ndarray  # sum of m p_BLcm over the carried bodies, x and y [kg m]
    izz: float  # Izz about B's z axis [kg m^2]


def carried_share(plant: MultibodyPlant, context, body) -> CarriedShare:
    """The `CarriedShare` of `body` (the base) in `plant` at `context`."""
    carried = [
        plant.get_body(index)
        for index in plant.GetBodyIndices(body.model_instance())
        if index != body.index() and joints_between(plant, plant.get_body(index), body)
    ]
    mass, moment, izz = 0.0, np.zeros(2), 0.0
    for link in carried:
        X_BL = plant.CalcRelativeTransform(context, body.body_frame(), link.body_frame())
        M_LLo_L = link.default_spatial_inertia()
        p_BLcm = X_BL @ M_LLo_L.get_com()
        mass += M_LLo_L.get_mass()
        moment += M_LLo_L.get_mass() * p_BLcm[:2]
        izz_cm = M_LLo_L.Shift(M_LLo_L.get_com()).CalcRotationalInertia().CopyToFullMatrix3()[2, 2]
        izz += izz_cm + M_LLo_L.get_mass() * float(p_BLcm[:2] @ p_BLcm[:2])
    moment.setflags(write=False)  # a cached share is read by every scenario of its model
    return CarriedShare(mass, moment, izz)


@functools.lru_cache(maxsize=32)
def _stowed_share(spec: ModelSpec, digest: str, body_name: str, stowed_arm) -> CarriedShare:
    """The `CarriedShare` of the model's base with the arm stowed, on the model inspection's own
    plant (parsing the file again cost every command 0.2-0.3 s); cached per model, content
    (`digest`, part of the key only: the model's and its included files', as for the model
    inspection) and stowed angles."""
    del digest
    plant, context = stowed_context(spec, stowed_arm)
    return carried_share(plant, context, plant.GetBodyByName(body_name))
