"""Arm captures: the grasp inverse kinematics, the reach motion and the free-floating base's reaction.

After a leg the thrusters are off and the base floats free; the arm moves from its stowed angles to
a grasp (docs/method.md, section 11):

- `GraspPlanner.solve`: inverse kinematics with the base held where it is, only the arm free. The
  tool point (frame `vehicle.tool_frame_name`) lies within `arm.ik_position_tol` (a box half-width)
  of the target p_WT (planar: z free, the problem is 2-D), the joints within their limits, no arm
  link within MIN_DISTANCE of the base or of another link (Drake filters adjacent bodies), and the
  gripper axis (tool +x) as close as attainable to the line of sight u = (p_WT - p_WM) / ||.||
  from the mount M: a cost on the angle, and for the planar arm (three joints in the plane, so the
  angle is free) also a constraint. The spatial arm cannot align it: its gripper is rigid with the
  forearm, so the tool axis is the elbow -> tool line of the triangle mount-elbow-tool with sides
  0.30, 0.40, 0.40 m, whose angle at the tool is acos(0.71875) = 44 deg (`axis_angle` reports it).
- `JointMotion`: the quintic minimum-jerk motion between two joint vectors, at rest at both ends.
- `GraspPlanner.predict_base`: the base's drift during a motion. No external force acts, so the
  system's spatial momentum is constant; from rest it stays zero, and so does the base coordinates'
  generalized momentum (the projection of the spatial momentum on the base joints' twists: every
  body is downstream of them), M_bb v_b + M_ba v_a = 0, and v_b = -M_bb^-1 M_ba v_a is integrated
  (RK4) along the motion: exact for both vehicles (planar joint; prismatic + revolute chain).
  The base is released with a small residual motion (below arm.release_speed), which would carry
  the tool millimetres off over a 5 s reach; given the base's velocity at the start, p_b =
  M_bb v_b + M_ba v_a is held at its initial value instead. That is exact for the coordinates the
  kinetic energy does not depend on (planar x, y, theta; spatial x, y, z and yaw, the outermost
  rotation) and, for roll and pitch, off by dT/dq integrated over the motion, second order in
  the residual rates (~1e-3 rad/s).
- `GraspPlanner.plan_reach`: solve, predict the base at the end of the reach, solve again there
  (REACH_ITERATIONS times), so the tool ends on the target despite the base's reaction.

IK solves use IPOPT (never SNOPT), seeded with an elbow pattern towards the target and its mirror.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.planning import RobotDiagramBuilder
from pydrake.solvers import IpoptSolver

MIN_DISTANCE = 0.002  # [m] between any two non-adjacent collision geometries at the grasp
INFLUENCE = 0.03  # [m] geometry pairs farther than MIN_DISTANCE + this are ignored by the IK
AXIS_TOL = math.radians(0.5)  # the planar arm's axis constraint (the cost takes it to ~0)
POSITION_WEIGHT = 1e5  # [1/m^2] keeps the tool at the box centre against the axis cost's pull
PREDICT_STEPS = 20  # RK4 steps of predict_base over a motion (5e-8 m, rad from 400 steps)
# solve -> predict rounds of plan_reach; each shrinks the miss about a hundredfold (table1: 8.4 mm
# with the base assumed fixed, 0.08 mm after three rounds; debris3d 12.4 mm, 0.05 mm)
REACH_ITERATIONS = 3


@dataclass(frozen=True)
class JointMotion:
    """Minimum-jerk (quintic) motion from `start` to `end` [rad] over `duration` [s]."""

    start: np.ndarray
    end: np.ndarray
    duration: float

    def at(self, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint angles, rates and accelerations at time `tau` (clamped to [0, duration])."""
        T = self.duration
        s = min(max(tau / T, 0.0), 1.0)
        delta = np.asarray(self.end, float) - np.asarray(self.start, float)
        shape = 10 * s**3 - 15 * s**4 + 6 * s**5
        rate = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
        accel = (60 * s - 180 * s**2 + 120 * s**3) / T**2
        return self.start + delta * shape, delta * rate, delta * accel


@dataclass(frozen=True)
class GraspSolution:
    """An arm configuration that puts the tool point on a target."""

    joints: np.ndarray  # (na,) [rad], in vehicle.arm_joints order
    success: bool  # the IK solver's verdict
    status: str  # the IK solver's SolutionResult name
    tool_error: float  # [m] tool point to target at `base` (planar: in the plane)
    axis_angle: float  # [rad] gripper axis (tool +x) vs the line of sight from the mount
    base: np.ndarray  # the plant positions of the base coordinates the errors refer to


# Seeds per arm (by joint names), from the line of sight's azimuth and elevation in the body frame:
# an elbow pattern that reaches the target, then its mirror.
def _planar_seeds(azimuth: float, elevation: float):
    del elevation  # the planar arm works in the plane
    return [np.array([azimuth + 0.8, -1.75, 0.95]), np.array([azimuth - 0.8, 1.75, -0.95])]


def _spatial_seeds(azimuth: float, elevation: float):
    # upper arm 68 deg off the mount -> tool line, elbow bent 112 deg: the 0.30/0.40/0.40 triangle
    return [
        np.array([azimuth, -elevation - 1.19, 1.95]),
        np.array([azimuth, -elevation + 1.19, -1.95]),
    ]


ARM_SEEDS = {
    ("shoulder", "elbow", "wrist"): (_planar_seeds, True),  # (seeds, axis alignment attainable)
    ("shoulder_yaw", "shoulder_pitch", "elbow_pitch"): (_spatial_seeds, False),
}


class GraspPlanner:
    """The grasp IK and the reach's base prediction on the vehicle's own plant and SceneGraph.

    `plant` is built from the same SDF as the simulation plant (same positions, same order), with
    zero gravity and the vehicle's mass properties (`prepare_context`, arm unlocked); `context` is
    its context, which `tool_pose` and `predict_base` overwrite.
    """

    def __init__(self, vehicle, arm_settings):
        self.vehicle, self.settings = vehicle, arm_settings
        builder = RobotDiagramBuilder(time_step=0.0)
        vehicle.add_model(builder.plant(), builder.parser())
        builder.plant().mutable_gravity_field().set_gravity_vector(np.zeros(3))
        builder.plant().Finalize()
        self.diagram = builder.Build()
        self.plant = self.diagram.plant()
        self.diagram_context = self.diagram.CreateDefaultContext()
        self.context = self.plant.GetMyMutableContextFromRoot(self.diagram_context)
        # One context for every IK solve (made once; each solve overwrites its positions).
        self._ik_root = self.diagram.CreateDefaultContext()
        self.ik_context = self.plant.GetMyMutableContextFromRoot(self._ik_root)
        vehicle.prepare_context(self.plant, self.context, lock_arm=False)
        self.base_index = np.asarray(vehicle.plant_indices(self.plant), int)
        self.arm_index = np.asarray(vehicle.arm_indices(self.plant), int)
        self.tool = self.plant.GetFrameByName(vehicle.tool_frame_name)
        self.body = self.plant.GetBodyByName(vehicle.body_name)
        self.seeds, self.axis_attainable = ARM_SEEDS[tuple(vehicle.arm_joints)]
        self.ipopt = IpoptSolver()

    # --- kinematics --------------------------------------------------------------------------
    def tool_pose(self, plant_positions) -> RigidTransform:
        """X_W_tool at `plant_positions`."""
        self.plant.SetPositions(self.context, np.asarray(plant_positions, float))
        return self.tool.CalcPoseInWorld(self.context)

    def line_of_sight(self, plant_positions, p_WT) -> np.ndarray:
        """u = (p_WT - p_WM) / ||.|| from the mount (planar: in the plane, z = 0)."""
        self.plant.SetPositions(self.context, np.asarray(plant_positions, float))
        X_WB = self.plant.EvalBodyPoseInWorld(self.context, self.body)
        u = np.asarray(p_WT, float) - X_WB @ np.array([self.vehicle.mount_offset, 0.0, 0.0])
        u[self.vehicle.position_dims :] = 0.0  # the planar problem lives in the plane
        return u / np.linalg.norm(u)

    def errors(self, plant_positions, p_WT) -> tuple[float, float]:
        """Tool point to target [m] (planar: in the plane) and gripper axis vs line of sight [rad]."""
        u = self.line_of_sight(plant_positions, p_WT)
        X_WT = self.tool_pose(plant_positions)
        dims = self.vehicle.position_dims
        error = float(np.linalg.norm((np.asarray(p_WT, float) - X_WT.translation())[:dims]))
        cosine = float(np.clip(X_WT.rotation().matrix()[:, 0] @ u, -1.0, 1.0))
        return error, math.acos(cosine)

    # --- inverse kinematics ------------------------------------------------------------------
    def solve(self, plant_positions, p_WT, initial=None) -> GraspSolution:
        """The arm angles that put the tool on p_WT with the base fixed at `plant_positions`'s.

        Tries `initial` (arm angles, e.g. the previous round's grasp) first when given, then each
        seed of the arm (ARM_SEEDS), until IPOPT succeeds; returns the first success, or the
        failure with the smallest tool error.
        """
        positions = np.array(plant_positions, float)
        p_WT = np.asarray(p_WT, float)
        u = self.line_of_sight(positions, p_WT)
        u_B = self.body.EvalPoseInWorld(self.context).rotation().inverse() @ u
        azimuth, elevation = math.atan2(u_B[1], u_B[0]), math.asin(float(np.clip(u_B[2], -1, 1)))
        best = None
        seeds = list(self.seeds(azimuth, elevation))
        if initial is not None:
            seeds.insert(0, np.asarray(initial, float))
        for seed in seeds:
            solution = self._solve_from(positions, p_WT, u, seed)
            if solution.success:
                return solution
            if best is None or solution.tool_error < best.tool_error:
                best = solution
        return best

    def _solve_from(self, positions, p_WT, u, seed) -> GraspSolution:
        context = self.ik_context  # the IK's own: it writes q while solving
        ik = InverseKinematics(self.plant, context, with_joint_limits=True)
        q, prog, world = ik.q(), ik.prog(), self.plant.world_frame()
        base = positions[self.base_index]
        prog.AddBoundingBoxConstraint(base, base, q[self.base_index])
        dims = self.vehicle.position_dims
        # A box of half-width tol / sqrt(dims): inside it the tool is within ik_position_tol of
        # the target (Euclidean), as the issue asks, not only per axis.
        tol = np.full(3, self.settings.ik_position_tol / math.sqrt(dims))
        tol[dims:] = np.inf  # planar: the tool's height is the model's, not the problem's
        ik.AddPositionConstraint(self.tool, np.zeros(3), world, p_WT - tol, p_WT + tol)
        weight = np.diag([POSITION_WEIGHT] * dims + [0.0] * (3 - dims))
        ik.AddPositionCost(world, p_WT, self.tool, np.zeros(3), weight)
        x_axis = np.array([1.0, 0.0, 0.0])
        ik.AddAngleBetweenVectorsCost(world, u, self.tool, x_axis, 1.0)
        if self.axis_attainable:
            ik.AddAngleBetweenVectorsConstraint(world, u, self.tool, x_axis, 0.0, AXIS_TOL)
        ik.AddMinimumDistanceLowerBoundConstraint(MIN_DISTANCE, INFLUENCE)
        guess = positions.copy()
        guess[self.arm_index] = seed
        result = self.ipopt.Solve(prog, guess, None)
        solved = positions.copy()
        solved[self.arm_index] = result.GetSolution(q)[self.arm_index]
        error, angle = self.errors(solved, p_WT)
        return GraspSolution(
            joints=solved[self.arm_index],
            success=bool(result.is_success()),
            status=result.get_solution_result().name,
            tool_error=error,
            axis_angle=angle,
            base=base,
        )

    # --- the free-floating base --------------------------------------------------------------
    def base_rates(self, plant_positions, arm_rates, base_momentum=None) -> np.ndarray:
        """q_b' of the free-floating base whose generalized momentum M_bb v_b + M_ba v_a is
        `base_momentum` (zero, the system at rest, when None)."""
        plant, context = self.plant, self.context
        plant.SetPositions(context, np.asarray(plant_positions, float))
        M = plant.CalcMassMatrix(context)
        b, a = self.base_index, self.arm_index
        p_b = np.zeros(len(b)) if base_momentum is None else np.asarray(base_momentum, float)
        v = np.zeros(plant.num_velocities())
        v[a] = arm_rates
        v[b] = np.linalg.solve(M[np.ix_(b, b)], p_b - M[np.ix_(b, a)] @ arm_rates)
        return plant.MapVelocityToQDot(context, v)[b]

    def base_momentum(self, plant_positions, plant_velocities) -> np.ndarray:
        """The base coordinates' generalized momentum (M v)_b at a state."""
        self.plant.SetPositions(self.context, np.asarray(plant_positions, float))
        M = self.plant.CalcMassMatrix(self.context)
        return (M @ np.asarray(plant_velocities, float))[self.base_index]

    def predict_base(
        self, plant_positions, motion: JointMotion, plant_velocities=None
    ) -> np.ndarray:
        """Plant positions at the end of `motion` for a free-floating base (RK4 over
        PREDICT_STEPS steps); the arm at motion.end. The base starts at rest, or with
        `plant_velocities` (its base momentum held, see the module)."""
        positions = np.array(plant_positions, float)
        b, a = self.base_index, self.arm_index
        h = motion.duration / PREDICT_STEPS
        momentum = None
        if plant_velocities is not None:
            momentum = self.base_momentum(positions, plant_velocities)

        def rate(t, q_base):
            arm, arm_rates, _ = motion.at(t)
            positions[b], positions[a] = q_base, arm
            return self.base_rates(positions, arm_rates, momentum)

        q_base = positions[b].copy()
        for k in range(PREDICT_STEPS):
            t = k * h
            k1 = rate(t, q_base)
            k2 = rate(t + h / 2, q_base + h / 2 * k1)
            k3 = rate(t + h / 2, q_base + h / 2 * k2)
            k4 = rate(t + h, q_base + h * k3)
            q_base = q_base + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        positions[b], positions[a] = q_base, motion.end
        return positions

    def plan_reach(
        self, plant_positions, p_WT, duration, plant_velocities=None
    ) -> tuple[GraspSolution, JointMotion]:
        """The grasp and the reach motion from the current arm angles, iterated on the predicted
        final base (REACH_ITERATIONS solves), so the tool ends on p_WT despite the base's reaction
        (and its residual motion, when `plant_velocities` are given).

        The returned solution's tool_error, axis_angle and base are those at the predicted final
        base of its own motion.
        """
        positions = np.array(plant_positions, float)
        start = positions[self.arm_index].copy()
        final, grasp = positions.copy(), None
        for _ in range(REACH_ITERATIONS):
            # From the second round on the base has moved a few millimetres: the previous
            # round's grasp is an excellent start (about half the IPOPT iterations).
            grasp = self.solve(final, p_WT, None if grasp is None else grasp.joints)
            motion = JointMotion(start, grasp.joints, float(duration))
            final = self.predict_base(positions, motion, plant_velocities)
        error, angle = self.errors(final, p_WT)
        grasp = dataclasses.replace(
            grasp, tool_error=error, axis_angle=angle, base=final[self.base_index]
        )
        return grasp, motion
