"""The checks of a spacecraft model on its finalized plant, once per model: `inspect_model`.

Scenario validation calls `inspect_model(ModelSpec.from_scenario(scenario))`, so every missing,
misnamed or inconsistent part of a model is refused at load time with a one-line `ScenarioError`
naming the scenario field and the model file (those found while adding the model are
`mission.vehicles.spacecraft_model`'s):

- the base joints give exactly the vehicle's coordinates (`BaseCoordinates.check`);
- the tool frame exists and is carried by the arm; the arm joints are the movable joints between
  the base and the tool frame, proximal first; no other joint of the model moves;
- the mount frame, when named, is fixed to the base on its +x axis (it gives the mount offset);
- every arm joint has a torque bound (the model's effort limit or `spacecraft.joint_torques`).

The result (`ModelInfo`: the base joints, the joint limits and torque bounds in force, the mount
offset) is cached per model, keyed by the spec and the SHA-256 of the file and the files it
includes: a campaign's many layouts or a worker's many scenarios parse a model once, and an
edited file is parsed again.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import MultibodyPlant

from mission.errors import ScenarioError
from mission.vehicles import models
from mission.vehicles.base_coordinates import BASES, CHAIN_JOINTS, joints_between
from mission.vehicles.models import check_file_references
from mission.vehicles.spacecraft_model import ModelSpec, add_spacecraft_model, names_of

MOUNT_TOL = 1e-6  # [m] the mount frame's distance off the base's +x axis


@dataclass(frozen=True)
class ModelInfo:
    """What validation and the vehicles read off a checked model."""

    base_joints: tuple[str, ...]  # the base coordinates' joints, in q order
    joint_limits: tuple[tuple[float, float], ...]  # [rad] per arm joint, in force
    joint_torques: tuple[float, ...]  # [N m] per arm joint, in force
    mount_offset: float | None  # [m] p_BM along base +x from spacecraft.mount_frame, if named
    # the finalized plant the checks ran on, for the vehicles' own checks (`Vehicle.check_model`)
    # to read without parsing the file again; read only, never finalized or modified
    plant: MultibodyPlant = field(compare=False, repr=False)
    # its SceneGraph, which holds the model's collision geometry (no visual geometry: a visual
    # mesh is fetched only for a scene), for `mission.vehicles.geometry_extent`
    scene_graph: SceneGraph = field(compare=False, repr=False)


def inspect_model(spec: ModelSpec) -> ModelInfo:
    """Checks the model `spec` names (see the module); cached per spec and file content.

    Raises:
        ScenarioError: one line naming the scenario field and the model file at fault.
    """
    return _inspect(spec, model_digest(spec))


def model_digest(spec: ModelSpec) -> str:
    """The SHA-256 of the model `spec` names (its file and the files it includes,
    `mission.vehicles.models.model_digest`): with the spec, the key of what is cached per model
    (an edited file is read again)."""
    return models.model_digest(spec.model, dict(spec.packages))


@functools.lru_cache(maxsize=32)
def _inspect(spec: ModelSpec, digest: str) -> ModelInfo:
    del digest  # part of the cache key only
    check_file_references(spec.model, dict(spec.packages))  # meshes: Drake reads them only later
    plant, scene_graph = MultibodyPlant(time_step=0.0), SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    loaded = add_spacecraft_model(plant, spec, visual=False)
    tool = _frame(plant, loaded.instance, spec.tool_frame, "tool_frame", spec)
    mount = None
    if spec.mount_frame is not None:
        mount = _frame(plant, loaded.instance, spec.mount_frame, "mount_frame", spec)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    base = plant.GetBodyByName(spec.base_body, loaded.instance)
    BASES[spec.vehicle].check(plant, context, base, loaded.base_joints, spec.name)
    _check_arm_chain(plant, base, tool, spec)
    _check_other_joints(plant, loaded, spec)
    arm = [plant.GetJointByName(name, loaded.instance) for name in spec.arm_joints]
    BASES[spec.vehicle].check_arm(plant, context, arm, spec.name)
    limits = tuple(
        (float(j.position_lower_limits()[0]), float(j.position_upper_limits()[0])) for j in arm
    )
    return ModelInfo(
        base_joints=loaded.base_joints,
        joint_limits=limits,
        joint_torques=_torques(plant, spec),
        mount_offset=None if mount is None else _mount_offset(plant, context, base, mount, spec),
        plant=plant,
        scene_graph=scene_graph,
    )


def _frame(plant, instance, name: str, field: str, spec: ModelSpec):
    if not plant.HasFrameNamed(name, instance):
        # the model's own frames: not the joints' frames that Drake adds, nor the base chain's
        joints = [plant.get_joint(i).name() for i in plant.GetJointIndices(instance)]
        added = {f"{j}_{side}" for j in joints for side in ("parent", "child")}
        added |= {f"{j}_link" for j in CHAIN_JOINTS}
        frames = [plant.get_frame(i) for i in plant.GetFrameIndices(instance)]
        frames = [frame for frame in frames if frame.name() not in added]
        raise ScenarioError(
            f"spacecraft.{field}: no frame '{name}' in {spec.name} (its frames: {names_of(frames)})"
        )
    return plant.GetFrameByName(name, instance)


def _check_arm_chain(plant, base, tool, spec: ModelSpec) -> None:
    """The movable joints from the base out to the tool frame's body are the arm joints, in
    order (proximal first)."""
    outboard = joints_between(plant, tool.body(), base)
    if outboard is None:
        raise ScenarioError(
            f"spacecraft.tool_frame: '{spec.tool_frame}' is on '{tool.body().name()}', which "
            f"the base '{spec.base_body}' does not carry in {spec.name}"
        )
    chain = [j.name() for j in reversed(outboard) if j.num_positions() > 0]
    for i, name in enumerate(spec.arm_joints):
        if name not in chain:
            raise ScenarioError(
                f"spacecraft.arm_joints[{i}]: '{name}' is not between the base "
                f"'{spec.base_body}' and the tool frame '{spec.tool_frame}' in {spec.name}"
            )
    for name in chain:
        if name not in spec.arm_joints:
            raise ScenarioError(
                f"spacecraft.arm_joints: the joint '{name}' between the base and the tool frame "
                f"in {spec.name} is not named; the arm's joints are {', '.join(chain)}"
            )
    if tuple(chain) != spec.arm_joints:
        raise ScenarioError(
            f"spacecraft.arm_joints: must run from the base to the tool (proximal first); in "
            f"{spec.name} that is {', '.join(chain)}"
        )


def _check_other_joints(plant, loaded, spec: ModelSpec) -> None:
    """No joint of the model moves but the base's and the arm's: transfers hold the arm stowed
    and the capture moves only the arm, so any other joint would flap freely."""
    known = set(loaded.base_joints) | set(spec.arm_joints)
    for index in plant.GetJointIndices(loaded.instance):
        joint = plant.get_joint(index)
        if joint.num_positions() > 0 and joint.name() not in known:
            if joint.parent_body().index() == plant.world_body().index():
                # a second root link: Drake gives it a floating joint of its name at Finalize
                raise ScenarioError(
                    f"spacecraft.model: the link '{joint.child_body().name()}' of {spec.name} "
                    f"floats free beside the base '{spec.base_body}' (a second root link, or a "
                    f"joint from the world); fix it to the base with a fixed joint"
                )
            raise ScenarioError(
                f"spacecraft.arm_joints: the {joint.type_name()} joint '{joint.name()}' of "
                f"{spec.name} is neither a base nor an arm joint; make it fixed"
            )


def _torques(plant, spec: ModelSpec) -> tuple[float, ...]:
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
    torques = []
    for actuator in actuators:
        limit = float(actuator.effort_limit())
        if not (math.isfinite(limit) and limit > 0):
            what = "no effort limit" if math.isinf(limit) else f"the effort limit {limit:g} N m"
            # (Drake reads a URDF joint's effort only with a <transmission> that actuates it)
            via = " (a URDF joint's effort counts only through a <transmission> for it)"
            raise ScenarioError(
                f"spacecraft.joint_torques: the arm joint '{actuator.joint().name()}' has "
                f"{what} in {spec.name}{via if spec.name.lower().endswith('.urdf') else ''}; "
                f"give the arm's torque bounds [N m]"
            )
        torques.append(limit)
    return tuple(torques)


def _mount_offset(plant, context, base, mount, spec: ModelSpec) -> float:
    """p_BM's x [m] of a mount frame fixed to the base on its +x axis (planar: at any height)."""
    carried = joints_between(plant, mount.body(), base)
    if carried is None or any(j.num_positions() > 0 for j in carried):
        raise ScenarioError(
            f"spacecraft.mount_frame: '{spec.mount_frame}' is on '{mount.body().name()}', which "
            f"is not fixed to the base '{spec.base_body}' in {spec.name}"
        )
    p_BM = mount.CalcPose(context, base.body_frame()).translation()
    base_coordinates = BASES[spec.vehicle]
    if np.abs(p_BM[list(base_coordinates.mount_axes)]).max() > MOUNT_TOL or p_BM[0] <= 0:
        where = (np.round(p_BM, 6) + 0.0).tolist()
        raise ScenarioError(
            f"spacecraft.mount_frame: '{spec.mount_frame}' is at {where} m in the base frame of "
            f"{spec.name}; the mount must lie {base_coordinates.mount_rule}"
        )
    return float(p_BM[0])


def stowed_context(spec: ModelSpec, stowed_arm):
    """(the inspection's own plant of the model, a new context of it with the arm at the stowed
    angles `stowed_arm`, (joint, angle [rad]) pairs): what the vehicles' checks read, the plant
    not parsed again and left unmodified."""
    plant = inspect_model(spec).plant
    context = plant.CreateDefaultContext()
    for name, angle in stowed_arm:
        plant.GetJointByName(name).set_angle(context, angle)
    return plant, context


@functools.lru_cache(maxsize=32)
def stowed_extent(spec: ModelSpec, digest: str, stowed_arm, dims: int) -> tuple[float, str]:
    """(the largest distance [m] from the base body's origin, over its first `dims` axes, of the
    tool frame and of every arm link's frame with the arm at its stowed angles; that frame's
    name), on the inspection's own plant; cached per model, content (`digest`: the key only)
    and stowed angles."""
    del digest
    plant, context = stowed_context(spec, stowed_arm)
    base = plant.GetBodyByName(spec.base_body).body_frame()
    frames = [plant.GetFrameByName(spec.tool_frame)]
    frames += [plant.GetJointByName(name).child_body().body_frame() for name in spec.arm_joints]
    reach = [
        (float(np.linalg.norm(frame.CalcPose(context, base).translation()[:dims])), frame.name())
        for frame in frames
    ]
    return max(reach)
