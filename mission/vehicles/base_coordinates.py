"""The coordinates a vehicle plans in, on the model's base body: the model's own joints, or added.

- planar: q = [x, y, theta] of one planar joint whose parent is the world (or a body welded to
  it), so that p_WB = [x, y, z0] and R_WB = Rz(theta) (docs/method.md, section 2);
- spatial: q = [x, y, z, roll, pitch, yaw] of six one-coordinate joints from the world to the
  base, prismatic along world x, y and z, then revolute about z (yaw), y (pitch) and x (roll), so
  that R_WB = Rz(yaw) Ry(pitch) Rx(roll) and q' = v (docs/method.md, section 10.1).

A base body without a joint to a parent floats free (a URDF's root link, an SDF link with no
joint): `attach` then adds the vehicle's joints between the world and it (planar: the planar
joint `planar_base`; spatial: the chain `base_x`, `base_y`, `base_z`, `base_yaw`, `base_pitch`,
`base_roll` through five massless bodies). A model that has them already keeps its own, under any
names: they are recognised by their types and axes. `check` verifies on the finalized plant that
the joints give exactly the vehicle's coordinates (X_WB at random configurations). Anything else
(a base welded to the world, hanging from another body, on other joints) is a `ScenarioError`
naming `spacecraft.base_body` and the model.

`BASES` holds one entry per vehicle name (mission.scenario.vehicle_forms.VEHICLES).
"""

from __future__ import annotations

import abc

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.multibody.tree import PlanarJoint, PrismaticJoint, RevoluteJoint, SpatialInertia

from mission.errors import ScenarioError

AXES = np.eye(3)  # world x, y, z
CHAIN_JOINTS = ("base_x", "base_y", "base_z", "base_yaw", "base_pitch", "base_roll")  # from W
KINEMATICS_TOL = 1e-9  # [m] and [rad] on X_WB against the coordinates
CHECKS = 3  # random configurations `check` places the base at


def inboard_joint(plant, body):
    """The joint whose child is `body`, or None (before or after Finalize)."""
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.child_body().index() == body.index():
            return joint
    return None


def path_to_world(plant, body) -> tuple[list, object]:
    """The joints from `body` up to its root (nearest first) and the root body reached."""
    joints = []
    joint = inboard_joint(plant, body)
    while joint is not None:
        joints.append(joint)
        body = joint.parent_body()
        joint = inboard_joint(plant, body)
    return joints, body


def joints_between(plant, body, ancestor) -> list | None:
    """The joints from `body` up to `ancestor` (nearest first; empty when they are the same
    body), or None when `ancestor` does not carry `body`."""
    joints = []
    while body.index() != ancestor.index():
        joint = inboard_joint(plant, body)
        if joint is None:
            return None
        joints.append(joint)
        body = joint.parent_body()
    return joints


def _describe(joints) -> str:
    return ", ".join(
        f"'{j.name()}' ({j.type_name()}) from '{j.parent_body().name()}'" for j in joints
    )


def _axis_index(axis) -> int | None:
    """0, 1 or 2 when `axis` is world x, y or z (to KINEMATICS_TOL), else None."""
    for i in range(3):
        if np.abs(np.asarray(axis) - AXES[i]).max() < KINEMATICS_TOL:
            return i
    return None


class BaseCoordinates(abc.ABC):
    """Finds, adds and checks a vehicle's base joints (one subclass per vehicle)."""

    vehicle = ""  # the vehicle's name, for error messages
    expected = ""  # what the joints must be, for error messages
    # the base-frame axes (besides x) on which the mount must sit at 0: the line of sight's
    # geometry lives in them (the planar vehicle's in the plane, its mount at any height)
    mount_axes: tuple[int, ...] = (1, 2)
    mount_rule = "on the base's +x axis"  # the same, as the refusal says it

    def attach(self, plant, base, model: str) -> tuple[str, ...]:
        """The names of the base joints in q order, added first when the base floats free."""
        joints, root = path_to_world(plant, base)
        if not joints:
            self.add(plant, base, model)
            return self.joint_names(plant, base, model)
        if root.index() != plant.world_body().index():
            raise ScenarioError(
                f"spacecraft.base_body: '{base.name()}' hangs from '{root.name()}' in {model} "
                f"({_describe(joints)}); name the model's root body, which floats free"
            )
        if len(joints) == 1 and joints[0].type_name() == "weld":
            raise ScenarioError(
                f"spacecraft.base_body: '{base.name()}' is welded to the world by "
                f"'{joints[0].name()}' in {model}; the base must be free to move"
            )
        return self.joint_names(plant, base, model)

    def _unexpected(self, base, model: str, joints) -> ScenarioError:
        return ScenarioError(
            f"spacecraft.base_body: '{base.name()}' is joined to the world by "
            f"{_describe(joints)} in {model}; the {self.vehicle} vehicle needs it free (no "
            f"joint) or on {self.expected}"
        )

    def check(self, plant, context, base, names: tuple[str, ...], model: str) -> None:
        """Raises ScenarioError unless the joints `names` place `base` at the pose their
        coordinates say, at CHECKS random configurations (the other joints as in `context`)."""
        rng = np.random.default_rng(0)
        starts = self.position_indices(plant, names)
        z0 = None
        for _ in range(CHECKS):
            q = rng.uniform(-1.0, 1.0, len(starts))
            positions = plant.GetPositions(context)
            positions[starts] = q
            plant.SetPositions(context, positions)
            X_WB = base.EvalPoseInWorld(context)
            p_expected, R_expected = self.pose(q)
            if z0 is None:
                z0 = X_WB.translation()[2]
            p_expected = np.where(np.isnan(p_expected), z0, p_expected)
            error = max(
                np.abs(X_WB.translation() - p_expected).max(),
                np.abs(X_WB.rotation().matrix() - R_expected).max(),
            )
            if error > KINEMATICS_TOL:
                raise ScenarioError(
                    f"spacecraft.base_body: the joints {', '.join(names)} of {model} do not "
                    f"place '{base.name()}' where its coordinates say (off by {error:.1e}): "
                    f"their frames must be aligned with the world's, at its origin"
                )

    def check_arm(self, plant, context, arm, model: str) -> None:
        """Raises ScenarioError unless the arm joints `arm` (revolute) move as the vehicle's
        motion allows; any arm does on a base that moves in every direction."""
        del plant, context, arm, model  # no rule for such a base

    @abc.abstractmethod
    def position_indices(self, plant, names) -> np.ndarray:
        """q's indices in the plant's positions."""

    @abc.abstractmethod
    def pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        """(p_WB, R_WB) the coordinates q say; NaN where p_WB is free (the planar height)."""

    @abc.abstractmethod
    def add(self, plant, base, model: str) -> None:
        """Adds the vehicle's joints between the world and a free-floating `base` (before
        Finalize)."""

    @abc.abstractmethod
    def joint_names(self, plant, base, model: str) -> tuple[str, ...]:
        """The names of the joints from the world to `base`, in q order; ScenarioError when they
        are not the vehicle's kind."""


class PlanarBase(BaseCoordinates):
    """q = [x, y, theta] of a planar joint from the world (or a body welded to it)."""

    vehicle = "planar"
    expected = "a planar joint from the world"
    joint_name = "planar_base"
    mount_axes = (1,)  # y only: the planar capture geometry ignores the mount's height
    mount_rule = "on the base's +x axis (at any height)"

    def add(self, plant, base, model: str) -> None:
        if plant.HasJointNamed(self.joint_name, base.model_instance()):
            raise ScenarioError(
                f"spacecraft.base_body: '{base.name()}' floats free in {model}, which has a "
                f"joint named '{self.joint_name}' already; rename it"
            )
        frame = plant.world_frame()
        plant.AddJoint(PlanarJoint(self.joint_name, frame, base.body_frame(), np.zeros(3)))

    def joint_names(self, plant, base, model: str) -> tuple[str, ...]:
        joints, _ = path_to_world(plant, base)
        if joints[0].type_name() != "planar" or any(j.type_name() != "weld" for j in joints[1:]):
            raise self._unexpected(base, model, joints)
        return (joints[0].name(),)

    def check_arm(self, plant, context, arm, model: str) -> None:
        """Each arm joint turns about the plane's normal z: an arm that leaves the plane could
        never reach a task in it (the arm's captures would all miss)."""
        for i, joint in enumerate(arm):
            R_WF = joint.frame_on_parent().CalcRotationMatrixInWorld(context).matrix()
            axis = R_WF @ np.asarray(joint.revolute_axis(), float)
            if abs(abs(axis[2]) - 1.0) > 1e-9:
                raise ScenarioError(
                    f"spacecraft.arm_joints[{i}]: '{joint.name()}' of {model} turns about "
                    f"{np.round(axis, 3).tolist()} in the world; the planar vehicle's arm joints "
                    f"must turn about z, in the plane"
                )

    def position_indices(self, plant, names) -> np.ndarray:
        return plant.GetJointByName(names[0]).position_start() + np.arange(3)

    def pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        return np.array([q[0], q[1], np.nan]), RollPitchYaw(
            0.0, 0.0, q[2]
        ).ToRotationMatrix().matrix()


class SpatialBase(BaseCoordinates):
    """q = [x, y, z, roll, pitch, yaw] of three prismatic and three revolute joints."""

    vehicle = "spatial"
    expected = (
        "six joints from the world: prismatic along world x, y and z, then revolute about z, y "
        "and x (yaw, pitch, roll), through massless bodies"
    )

    def add(self, plant, base, model: str) -> None:
        instance = base.model_instance()
        for name in CHAIN_JOINTS:
            if plant.HasJointNamed(name, instance) or plant.HasBodyNamed(f"{name}_link", instance):
                raise ScenarioError(
                    f"spacecraft.base_body: '{base.name()}' floats free in {model}, which has a "
                    f"joint '{name}' or body '{name}_link' already; rename it"
                )
        axes = (AXES[0], AXES[1], AXES[2], AXES[2], AXES[1], AXES[0])
        parent = plant.world_body()
        for k, (name, axis) in enumerate(zip(CHAIN_JOINTS, axes)):
            last = k == len(CHAIN_JOINTS) - 1
            child = (
                base
                if last
                else plant.AddRigidBody(f"{name}_link", instance, SpatialInertia.Zero())
            )
            kind = PrismaticJoint if k < 3 else RevoluteJoint
            plant.AddJoint(kind(name, parent.body_frame(), child.body_frame(), axis, damping=0.0))
            parent = child

    def joint_names(self, plant, base, model: str) -> tuple[str, ...]:
        joints, _ = path_to_world(plant, base)
        chain = joints[::-1]  # from the world
        kinds = [j.type_name() for j in chain]
        if kinds != ["prismatic"] * 3 + ["revolute"] * 3:
            raise self._unexpected(base, model, joints)
        slides = [_axis_index(j.translation_axis()) for j in chain[:3]]
        turns = [_axis_index(j.revolute_axis()) for j in chain[3:]]
        if sorted(s for s in slides if s is not None) != [0, 1, 2] or turns != [2, 1, 0]:
            raise self._unexpected(base, model, joints)
        for joint in chain[:-1]:
            if joint.child_body().default_mass() != 0.0:
                raise ScenarioError(
                    f"spacecraft.base_body: the base joints' body '{joint.child_body().name()}' "
                    f"in {model} has mass {joint.child_body().default_mass()} kg; the bodies "
                    "between the world and the base must be massless"
                )
        by_axis = {axis: joint.name() for axis, joint in zip(slides, chain[:3])}
        # q = [x, y, z, roll, pitch, yaw]: the revolute chain runs yaw, pitch, roll from W
        return (
            by_axis[0],
            by_axis[1],
            by_axis[2],
            chain[5].name(),
            chain[4].name(),
            chain[3].name(),
        )

    def position_indices(self, plant, names) -> np.ndarray:
        return np.array([plant.GetJointByName(name).position_start() for name in names])

    def pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(q[:3], float), RollPitchYaw(q[3], q[4], q[5]).ToRotationMatrix().matrix()


BASES: dict[str, BaseCoordinates] = {"planar": PlanarBase(), "spatial": SpatialBase()}
