"""Arm captures: the grasp inverse kinematics, the reach motion and the free-floating base's reaction.

After a leg the thrusters are off and the base floats free (or, with arm.base held, they hold it
still: `mission.vehicles.held_base`); the arm moves from its stowed angles to a grasp
(docs/method.md, section 11):

- `GraspPlanner.solve`: inverse kinematics with the base held where it is, only the arm free. The
  tool point (frame `vehicle.tool_frame_name`) lies within `arm.ik_position_tol` of the target p_WT
  (Euclidean: a box of half-width ik_position_tol / sqrt(dims) about it; planar: z free, the
  problem is 2-D), the joints within their limits, no arm link within MIN_DISTANCE of the base or
  of another link (Drake filters adjacent bodies), and the gripper axis (tool +x) as close as
  attainable to the line of sight u = (p_WT - p_WM) / ||.|| from the mount M: a cost on the angle,
  and for an arm that can align it (found by `canonical_grasps`: the planar arm, three joints in
  the plane; the inspector's, with a wrist) also a constraint. This project's spatial arm cannot:
  its gripper is rigid with the forearm, so the tool axis is the elbow -> tool line of the triangle
  mount-elbow-tool (sides 0.30, 0.40, 0.40 m; 44 deg at the tool, which `axis_angle` reports).
- `JointMotion` (mission/vehicles/joint_motion.py): the quintic minimum-jerk motion between two
  joint vectors, at rest at both ends.
- `GraspPlanner.predict_base`: the base's drift during a motion. No external force acts, so the
  system's spatial momentum is constant; from rest it stays zero, and so does the base coordinates'
  generalized momentum (the projection of the spatial momentum on the base joints' twists: every
  body is downstream of them), M_bb v_b + M_ba v_a = 0, and v_b = -M_bb^-1 M_ba v_a is integrated
  (RK4) along the motion: exact for both vehicles (planar joint; prismatic + revolute chain).
  The base is released with a small residual motion (below arm.release_speed), which would carry
  the tool millimetres off over a 5 s reach; given the base's velocity at the start, p_b =
  M_bb v_b + M_ba v_a is held at its initial value instead (exact but for roll and pitch, where
  it is off to second order in the residual rates: docs/method.md 11.2).
- `GraspPlanner.plan_reach`: solve, predict the base at the end of the reach, solve again there
  (REACH_ITERATIONS times, more while the predicted miss exceeds arm.ik_position_tol, at most
  MAX_REACH_ITERATIONS), so the tool ends on the target despite the base's reaction; one solve
  where the base is held (`reach_end`).

A grasp is first sought by Levenberg-Marquardt on the IK's own cost (`mission.vehicles.grasp_newton`,
kept only where it meets every constraint of the IK program), else by IPOPT (never SNOPT). The
seeds come from the arm's geometry, for any number of joints (`mission.vehicles.grasp_seeds`): at
every capture the target lies d_cap along the body +x axis from the mount, so the grasps of that
one point in the base frame, found once per planner, start every solve (the base has drifted and
turned since).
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

from mission.interruption import sigterm_kept
from mission.scenario.validation import HELD
from mission.vehicles.grasp_newton import NewtonGrasp
from mission.vehicles.grasp_seeds import AXIS_TOL, canonical_grasps, check_reach
from mission.vehicles.held_base import check_held_reaction
from mission.vehicles.joint_motion import JointMotion

MIN_DISTANCE = 0.002  # [m] between any two non-adjacent collision geometries at the grasp
INFLUENCE = 0.03  # [m] geometry pairs farther than MIN_DISTANCE + this are ignored by the IK
POSITION_WEIGHT = 1e5  # [1/m^2] keeps the tool at the box centre against the axis cost's pull
PREDICT_STEPS = 20  # RK4 steps of predict_base over a motion (5e-8 m, rad from 400 steps)
# solve -> predict rounds of plan_reach; each shrinks the miss about a hundredfold (table1: 8.4 mm
# with the base assumed fixed, 0.08 mm after three rounds; debris3d 12.4 mm, 0.05 mm)
REACH_ITERATIONS = 3
# ... and more, up to this, while the predicted miss exceeds arm.ik_position_tol: an arm whose
# reach turns its base far converges more slowly (inspector4's turns it 18 deg in pitch; its
# miss shrinks fourfold per round: 9.7 mm after three rounds, 0.55 mm after five)
MAX_REACH_ITERATIONS = 10


def grasp_planner_for(scenario, vehicle) -> GraspPlanner:
    """The GraspPlanner of `scenario`'s arm on `vehicle` (make_vehicle(scenario)), held to reach
    wherever a capture may leave the target: simulation.capture_distance_tol farther out, and
    the cone's half angle + simulation.capture_angle_tol_deg off its axis."""
    return GraspPlanner(
        vehicle,
        scenario.arm,
        capture_distance_tol=scenario.simulation.capture_distance_tol,
        capture_angle=vehicle.capture_angle_limit(scenario.simulation.capture_angle_tol_deg),
    )


@dataclass(frozen=True)
class GraspSolution:
    """An arm configuration that puts the tool point on a target."""

    joints: np.ndarray  # (na,) [rad], in vehicle.arm_joints order
    success: bool  # the IK solver's verdict
    status: str  # the IK solver's SolutionResult name
    tool_error: float  # [m] tool point to target at `base` (planar: in the plane)
    axis_angle: float  # [rad] gripper axis (tool +x) vs the line of sight from the mount
    base: np.ndarray  # the plant positions of the base coordinates the errors refer to


class GraspPlanner:
    """The grasp IK and the reach's base prediction on the vehicle's own plant and SceneGraph.

    `plant` is built from the same SDF as the simulation plant (same positions, same order), with
    zero gravity and the vehicle's mass properties (`prepare_context`, arm unlocked); `context` is
    its context, which `tool_pose` and `predict_base` overwrite.
    """

    def __init__(
        self,
        vehicle,
        arm_settings,
        *,
        capture_distance_tol: float = 0.0,
        capture_angle: float = 0.0,
    ):
        """`capture_distance_tol` [m]: how much farther than d_cap a capture may leave the target
        (`simulation.capture_distance_tol`); `capture_angle` [rad]: how far off the line of
        sight (the cone's half angle + `simulation.capture_angle_tol_deg`). The arm must reach
        there too (`mission.vehicles.grasp_seeds.check_reach`).

        Raises:
            ScenarioError: naming capture.distance, when the arm reaches no grasp of the target
                at d_cap, or at d_cap + capture_distance_tol; naming capture.cone_half_angle_deg,
                when it reaches none d_cap tan(capture_angle) to a side of it.
        """
        self.vehicle, self.settings = vehicle, arm_settings
        self.base_held = arm_settings.base == HELD  # the thrusters hold it while the arm moves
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
        self.ipopt = IpoptSolver()
        # The tool's box about the target: inside it, within ik_position_tol of it (Euclidean).
        self.box = arm_settings.ik_position_tol / math.sqrt(vehicle.position_dims)
        self.axis_attainable = False  # canonical_grasps finds out
        self.seeds, self.axis_attainable = canonical_grasps(self)
        axis_tol = AXIS_TOL if self.axis_attainable else None
        self.newton = NewtonGrasp(self, POSITION_WEIGHT, MIN_DISTANCE, self.box, axis_tol)
        check_reach(self, capture_distance_tol, capture_angle)
        check_held_reaction(self)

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
        canonical grasp (`seeds`), until one succeeds; returns the first success, or the failure
        with the smallest tool error. From each seed, Levenberg-Marquardt first, then IPOPT.
        """
        positions = np.array(plant_positions, float)
        p_WT = np.asarray(p_WT, float)
        u = self.line_of_sight(positions, p_WT)
        best = None
        seeds = list(self.seeds)
        if initial is not None:
            seeds.insert(0, np.asarray(initial, float))
        for seed in seeds:
            solution = self._newton_from(positions, p_WT, u, seed)
            if solution is not None:
                return solution
            solution = self.solve_from(positions, p_WT, u, seed)
            if solution.success:
                return solution
            if best is None or solution.tool_error < best.tool_error:
                best = solution
        return best

    def _newton_from(self, positions, p_WT, u, seed) -> GraspSolution | None:
        """The Levenberg-Marquardt grasp from `seed`, or None where IPOPT must solve."""
        grasp = self.newton.solve(positions, p_WT, u, seed)
        if grasp is None:
            return None
        return GraspSolution(
            joints=grasp.joints,
            success=True,
            status="Levenberg-Marquardt",
            tool_error=grasp.tool_error,
            axis_angle=grasp.axis_angle,
            base=positions[self.base_index],
        )

    def solve_from(self, positions, p_WT, u, seed, *, axis: bool = True) -> GraspSolution:
        """One IK from `seed` (see `solve`); without `axis`, the tool point alone (no cost or
        constraint on the gripper axis: the fast first stage of `canonical_grasps`)."""
        context = self.ik_context  # the IK's own: it writes q while solving
        ik = InverseKinematics(self.plant, context, with_joint_limits=True)
        q, prog, world = ik.q(), ik.prog(), self.plant.world_frame()
        base = positions[self.base_index]
        prog.AddBoundingBoxConstraint(base, base, q[self.base_index])
        dims = self.vehicle.position_dims
        tol = np.full(3, self.box)
        tol[dims:] = np.inf  # planar: the tool's height is the model's, not the problem's
        ik.AddPositionConstraint(self.tool, np.zeros(3), world, p_WT - tol, p_WT + tol)
        weight = np.diag([POSITION_WEIGHT] * dims + [0.0] * (3 - dims))
        ik.AddPositionCost(world, p_WT, self.tool, np.zeros(3), weight)
        x_axis = np.array([1.0, 0.0, 0.0])
        if axis:
            ik.AddAngleBetweenVectorsCost(world, u, self.tool, x_axis, 1.0)
        if axis and self.axis_attainable:
            ik.AddAngleBetweenVectorsConstraint(world, u, self.tool, x_axis, 0.0, AXIS_TOL)
        ik.AddMinimumDistanceLowerBoundConstraint(MIN_DISTANCE, INFLUENCE)
        guess = positions.copy()
        guess[self.arm_index] = seed
        with sigterm_kept():  # METIS, inside the solve, can take a SIGTERM
            result = self.ipopt.Solve(prog, guess, None)
        solved = positions.copy()
        solved[self.arm_index] = result.GetSolution(q)[self.arm_index]
        if not np.all(np.isfinite(solved)):  # IPOPT refused to start: keep the seed
            solved[self.arm_index] = seed
            return GraspSolution(
                joints=solved[self.arm_index],
                success=False,
                status=result.get_solution_result().name,
                tool_error=math.inf,
                axis_angle=math.pi,
                base=base,
            )
        error, angle = self.errors(solved, p_WT)
        return GraspSolution(
            joints=solved[self.arm_index],
            success=bool(result.is_success()),
            status=result.get_solution_result().name,
            tool_error=error,
            axis_angle=angle,
            base=base,
        )

    def canonical_point(self, positions) -> np.ndarray:
        """p_WM + d_cap x_W at `positions` (planar: at the tool's height there)."""
        self.plant.SetPositions(self.context, np.asarray(positions, float))
        p_WM = self.plant.EvalBodyPoseInWorld(self.context, self.body) @ np.array(
            [self.vehicle.mount_offset, 0.0, 0.0]
        )
        p_WT = p_WM + np.array([self.vehicle.capture_distance, 0.0, 0.0])  # the base unturned
        if self.vehicle.position_dims == 2:  # the planar target at the stowed tool's height
            p_WT[2] = self.tool_pose(positions).translation()[2]
        return p_WT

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

    def reach_end(self, plant_positions, motion: JointMotion, plant_velocities=None):
        """Plant positions at the end of `motion`: the base where it is when the thrusters hold
        it (arm.base "held"), else where the arm's reaction takes it (`predict_base`)."""
        if self.base_held:
            positions = np.array(plant_positions, float)
            positions[self.arm_index] = motion.end
            return positions
        return self.predict_base(plant_positions, motion, plant_velocities)

    def plan_reach(
        self, plant_positions, p_WT, duration, plant_velocities=None
    ) -> tuple[GraspSolution, JointMotion]:
        """The grasp and the reach motion from the current arm angles, iterated on the predicted
        final base (REACH_ITERATIONS solves, and more while the predicted miss exceeds
        arm.ik_position_tol, at most MAX_REACH_ITERATIONS), so the tool ends on p_WT despite the
        base's reaction (and its residual motion, when `plant_velocities` are given). One solve
        when the thrusters hold the base (arm.base "held": it ends where it is).

        The returned solution's tool_error, axis_angle and base are those at the predicted final
        base of its own motion.
        """
        positions = np.array(plant_positions, float)
        start = positions[self.arm_index].copy()
        final, grasp = positions.copy(), None
        for round in range(1, MAX_REACH_ITERATIONS + 1):
            # From the second round on the base has moved a few millimetres: the previous
            # round's grasp is an excellent start (about half the IPOPT iterations).
            grasp = self.solve(final, p_WT, None if grasp is None else grasp.joints)
            motion = JointMotion(start, grasp.joints, float(duration))
            final = self.reach_end(positions, motion, plant_velocities)
            if self.base_held:
                break  # the base ends where it is: another solve would find the same grasp
            if round >= REACH_ITERATIONS and (
                self.errors(final, p_WT)[0] <= self.settings.ik_position_tol
            ):
                break
        error, angle = self.errors(final, p_WT)
        grasp = dataclasses.replace(
            grasp, tool_error=error, axis_angle=angle, base=final[self.base_index]
        )
        return grasp, motion
