"""The spacecraft model a scenario names, added to a plant the way the vehicle needs it.

`ModelSpec` is what the vehicle needs from its model file, as the scenario's `spacecraft` block
names it (docs/method.md, section 12): the file (SDF or URDF) and the packages it refers to, the
base body, the arm joints (any number, proximal first), the tool and mount frames, and the
scenario's overrides of the arm's joint limits and torque bounds.

`add_spacecraft_model(plant, spec)` parses the file and, before Finalize,
- gives the base the coordinates its vehicle plans in (mission.vehicles.base_coordinates: the
  model's own joints, or added when the base floats free);
- checks that every arm joint exists and is revolute, and applies the overrides;
- makes the arm joints the plant's actuators, in `arm_joints` order (the actuation input port's
  order, which the arm controller relies on): a model whose actuators are exactly those, in that
  order, keeps them; otherwise its actuators are replaced (the base takes generalized forces, so
  an actuator anywhere else has no use), each arm joint keeping its model's effort limit.
Every missing, misnamed or inconsistent part raises a one-line `ScenarioError` naming the
scenario field and the model file. `mission.vehicles.model_inspection` checks the rest on the
finalized plant, once per model (scenario validation calls it).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import re
import textwrap
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import PurePosixPath

import numpy as np
from pydrake.multibody.parsing import Parser

from mission.errors import ScenarioError
from mission.vehicles.base_coordinates import BASES
from mission.vehicles.models import add_model_file, configure_parser

LISTED = 12  # names listed in an error message at most


@dataclass(frozen=True)
class ModelSpec:
    """What a vehicle needs from its model file (the scenario's spacecraft block)."""

    vehicle: str  # "planar" or "spatial": which base coordinates (base_coordinates.BASES)
    model: str  # an absolute path or a package:// URL (mission.vehicles.models)
    packages: tuple[tuple[str, str], ...]  # (package name, absolute folder), sorted
    base_body: str
    arm_joints: tuple[str, ...]  # revolute, proximal first: the actuation order
    tool_frame: str  # the gripper's tool point; its +x axis is the gripper axis
    mount_frame: str | None  # the manipulator mount M, on the base's +x axis
    joint_limits: tuple[tuple[float, float], ...] | None  # [rad] per arm joint; None: the model's
    joint_torques: tuple[float, ...] | None  # [N m] per arm joint; None: the model's

    @classmethod
    def from_plain(cls, vehicle: str, craft: Mapping) -> ModelSpec:
        """From a scenario's `spacecraft` block as plain data (a report's, or `to_dict()`'s)."""
        limits = craft.get("joint_limits_deg")
        torques = craft.get("joint_torques")
        return cls(
            vehicle=vehicle,
            model=craft["model"],
            packages=tuple(sorted((craft.get("packages") or {}).items())),
            base_body=craft["base_body"],
            arm_joints=tuple(craft["arm_joints"]),
            tool_frame=craft["tool_frame"],
            mount_frame=craft.get("mount_frame"),
            joint_limits=None
            if limits is None
            else tuple((math.radians(lo), math.radians(hi)) for lo, hi in limits),
            joint_torques=None if torques is None else tuple(float(t) for t in torques),
        )

    @classmethod
    def from_scenario(cls, scenario) -> ModelSpec:
        """From a `mission.scenario.types.Scenario`."""
        return cls.from_plain(scenario.vehicle, dataclasses.asdict(scenario.spacecraft))

    @property
    def name(self) -> str:
        """The model file's name, for messages."""
        return PurePosixPath(self.model).name


@dataclass(frozen=True)
class LoadedModel:
    instance: object  # the ModelInstanceIndex of the spacecraft
    base_joints: tuple[str, ...]  # the base coordinates' joints, in q order


def add_spacecraft_model(
    plant, spec: ModelSpec, parser=None, *, collision=True, visual=True
) -> LoadedModel:
    """Adds the spacecraft of `spec` to `plant` (before Finalize), as the module says.

    Without `collision` its collision geometry is left out, without `visual` its visual
    geometry (mission.vehicles.models.add_model_file).

    Raises:
        ScenarioError: one line naming the scenario field and the model file at fault.
    """
    parser = configure_parser(parser or Parser(plant), spec.packages)
    parser_warnings = _ParserWarnings(spec.name)
    try:
        with parser_warnings:
            instances = add_model_file(
                parser, spec.model, dict(spec.packages), collision=collision, visual=visual
            )
    except RuntimeError as error:
        lines = named_in(str(error), spec.name).strip().splitlines() or ["no message"]
        raise ScenarioError(
            f"spacecraft.model: {spec.name} does not parse ({lines[0].strip()})"
        ) from None
    parser_warnings.refuse_inertia()
    if len(instances) != 1:
        raise ScenarioError(
            f"spacecraft.model: {spec.name} holds {len(instances)} models; expected one spacecraft"
        )
    (instance,) = instances
    base = _base_body(plant, instance, spec)
    arm = [_arm_joint(plant, instance, spec, i) for i in range(len(spec.arm_joints))]
    base_joints = BASES[spec.vehicle].attach(plant, base, spec.name)
    if spec.joint_limits is not None:
        for joint, (lower, upper) in zip(arm, spec.joint_limits, strict=True):
            joint.set_position_limits(np.array([lower]), np.array([upper]))
    _actuate_arm(plant, arm, spec.joint_torques)
    return LoadedModel(instance, base_joints)


_SHOWN: set[str] = set()  # the parser warnings this process has printed


class _ParserWarnings(logging.Filter):
    """Drake's parser's warnings while a model is added: they name the model file (a model
    parsed from a string is "<literal-string>" to Drake), and one about a mass or an inertia is
    kept back for `refuse_inertia`. Drake replaces a link's mass or inertia that cannot be
    physical (a mass <= 0, a negative moment, moments that break the triangle inequality) by a
    default and only warns: the plan would be of another spacecraft."""

    def __init__(self, name: str):
        super().__init__()
        self.name = name
        self.inertia: list[str] = []
        self._level = logging.NOTSET  # the user's level of the logger, while parsing

    def filter(self, record) -> bool:
        message = named_in(record.getMessage(), self.name)
        record.msg, record.args = message, ()
        if "inertia" in message.partition(": warning: ")[2].lower():
            self.inertia.append(message)
            return False
        # Once per process: a command parses its model for several plants (the solver's, the
        # simulation's, the grasp's), and the same warning three times says nothing more.
        if message in _SHOWN or record.levelno < self._level:  # (the user's level too)
            return False
        _SHOWN.add(message)
        return True

    def __enter__(self):
        # Warnings must reach the filter even when a user quieted Drake's logger (a notebook's
        # setLevel(ERROR)); the filter then passes on only what that level would have.
        logger = logging.getLogger("drake")
        self._level, self._own = logger.getEffectiveLevel(), logger.level
        logger.setLevel(min(self._level, logging.WARNING))
        logger.addFilter(self)
        return self

    def __exit__(self, *exc) -> None:
        logger = logging.getLogger("drake")
        logger.removeFilter(self)
        logger.setLevel(self._own)

    def refuse_inertia(self) -> None:
        """Raises ScenarioError naming the model, the line and Drake's reason for the first
        warning about a mass or an inertia."""
        for message in self.inertia:
            where, _, text = message.partition(": warning: ")
            line = where.rpartition(":")[2]
            at = f" (line {line})" if line.isdigit() else ""
            reason = " ".join(re.sub(r"Failure at \S+ in \S+: ", "", text).split())
            raise ScenarioError(
                f"spacecraft.model: {self.name}{at}: a link's mass or inertia cannot be physical, "
                f"and Drake would fly a default in its place ({_shortened(reason)})"
            )


def _shortened(reason: str, width: int = 240) -> str:
    """Drake's reason without the matrix its inertia messages print (the model's line holds
    it), cut at a word before `width` characters."""
    reason = re.sub(r"(\s*\[[^\]]*\]){2,}", "", reason)
    return textwrap.shorten(reason, width, placeholder=" ...")


def named_in(message: str, name: str) -> str:
    """Drake's message about a model parsed from a string, naming the model file instead."""
    return re.sub(r"<literal-string>\.(urdf|sdf)", name, message)


def names_of(items) -> str:
    """Up to LISTED names, for an error message."""
    names = [item.name() for item in items]
    more = f", ... ({len(names)} in all)" if len(names) > LISTED else ""
    return ", ".join(names[:LISTED]) + more


def _base_body(plant, instance, spec: ModelSpec):
    if not plant.HasBodyNamed(spec.base_body, instance):
        bodies = [plant.get_body(i) for i in plant.GetBodyIndices(instance)]
        raise ScenarioError(
            f"spacecraft.base_body: no body '{spec.base_body}' in {spec.name} "
            f"(its bodies: {names_of(bodies)})"
        )
    return plant.GetBodyByName(spec.base_body, instance)


def _arm_joint(plant, instance, spec: ModelSpec, i: int):
    name = spec.arm_joints[i]
    if not plant.HasJointNamed(name, instance):
        joints = [plant.get_joint(j) for j in plant.GetJointIndices(instance)]
        raise ScenarioError(
            f"spacecraft.arm_joints[{i}]: no joint '{name}' in {spec.name} "
            f"(its joints: {names_of(joints)})"
        )
    joint = plant.GetJointByName(name, instance)
    if joint.type_name() != "revolute":
        raise ScenarioError(
            f"spacecraft.arm_joints[{i}]: '{name}' is a {joint.type_name()} joint in "
            f"{spec.name}; the arm's joints must be revolute"
        )
    return joint


def _actuate_arm(plant, arm, torques) -> None:
    """The arm joints as the plant's only actuators, in arm order; `torques` override the
    effort limits (an arm joint without an actuator gets an unlimited one, which the model
    inspection refuses unless `torques` bounds it)."""
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
    if [a.joint().index() for a in actuators] != [joint.index() for joint in arm]:
        effort = {a.joint().index(): a.effort_limit() for a in actuators}
        for actuator in actuators:
            plant.RemoveJointActuator(actuator)
        actuators = [
            plant.AddJointActuator(
                f"{joint.name()}_arm", joint, effort.get(joint.index(), math.inf)
            )
            for joint in arm
        ]
    if torques is not None:
        for actuator, limit in zip(actuators, torques, strict=True):
            actuator.set_effort_limit(limit)
