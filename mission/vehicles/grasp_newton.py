"""The grasp IK's fast path: the same cost minimised by Levenberg-Marquardt on the plant's Jacobians.

`GraspPlanner.solve` asks IPOPT (through Drake's InverseKinematics) for arm angles that put the
tool on the target with the gripper axis along the line of sight. Its program has 3-7 variables,
yet IPOPT's limited-memory Hessian takes about 30 iterations and 150 evaluations on it (18 ms a
solve; 39 solves per `table1` mission). The cost is a sum of squares,

    C(q) = W ||p_tool(q) - p_WT||^2 + (1 - cos theta) = ||r(q)||^2,
    r = [sqrt(W) (p_tool - p_WT); (x_tool - u) / sqrt(2)]        (x_tool, u unit: 1 - cos = |x - u|^2 / 2)

(W = POSITION_WEIGHT on the problem's dims, x_tool the gripper axis, u the line of sight), so a
Gauss-Newton method with the plant's own Jacobians finds the same minimiser in a few steps:
d p_tool / dq = J_v and d x_tool / dq = -[x_tool]x J_w (the tool frame's spatial Jacobian with
respect to q, arm columns only). Joint limits are kept by projecting each step onto them.

The result is used only when it is a grasp IPOPT would accept: converged, every joint inside its
limits (none on a bound, where a constrained optimum would differ), the tool inside the position box,
the axis within the attainable tolerance when `GraspPlanner` constrains it, and no pair of
collision geometries closer than MIN_DISTANCE. Otherwise `GraspPlanner` runs IPOPT from the same
seed, so every grasp still satisfies every constraint of the IK program.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

MAX_STEPS = 50  # Levenberg-Marquardt iterations before giving the seed to IPOPT
STEP_TOL = 1e-10  # [rad] a step this small ends the iteration
GRADIENT_TOL = 1e-9  # ||J' r|| at which the iteration has converged
LAMBDA0 = 1e-6  # initial damping, relative to the largest diagonal entry of J' J


@dataclass(frozen=True)
class _Point:
    """The cost's linearisation at arm angles q, with the tool's pose figures it came from."""

    q: np.ndarray  # (na,) arm angles [rad]
    cost: float  # ||r||^2
    r: np.ndarray  # the residual
    jacobian: np.ndarray  # dr/dq
    position_error: np.ndarray  # (dims,) p_tool - p_WT [m]
    axis: np.ndarray  # (3,) the gripper axis x_tool in W


@dataclass(frozen=True)
class NewtonSolution:
    """An accepted grasp: the arm angles and the figures `GraspPlanner.errors` gives for them."""

    joints: np.ndarray  # (na,) [rad]
    tool_error: float  # [m] ||p_tool - p_WT|| in the problem's dims
    axis_angle: float  # [rad] gripper axis vs the line of sight


class NewtonGrasp:
    """Levenberg-Marquardt on the grasp cost for one GraspPlanner's plant (see the module).

    Args:
        planner: the GraspPlanner (its plant, context, tool frame, arm indices).
        position_weight: W [1/m^2] of the position term.
        min_distance: [m] the smallest accepted distance between collision geometries.
        box: [m] the position box's half-width per axis.
        axis_tol: [rad] the axis constraint, or None where the arm cannot align its axis.
    """

    def __init__(self, planner, position_weight: float, min_distance: float, box: float, axis_tol):
        self.planner = planner
        plant = planner.plant
        self.arm = planner.arm_index
        self.lower = plant.GetPositionLowerLimits()[self.arm]
        self.upper = plant.GetPositionUpperLimits()[self.arm]
        self.dims = planner.vehicle.position_dims
        self.sqrt_w = math.sqrt(position_weight)
        self.min_distance, self.box, self.axis_tol = min_distance, box, axis_tol
        self.has_geometry = plant.geometry_source_is_registered()

    def solve(self, positions, p_WT, u, seed) -> NewtonSolution | None:
        """The grasp minimising the cost from `seed` with the base at `positions`'s, or None when
        it is not one the IK program accepts (see the module)."""
        positions = np.array(positions, float)
        point = self._point(
            positions, np.clip(np.asarray(seed, float), self.lower, self.upper), p_WT, u
        )
        damping = LAMBDA0 * max(1.0, float(np.max(np.sum(point.jacobian**2, axis=0))))
        converged = False
        for _ in range(MAX_STEPS):
            J = point.jacobian
            g = J.T @ point.r
            if np.linalg.norm(g) <= GRADIENT_TOL:
                converged = True
                break
            A = J.T @ J
            step = np.linalg.solve(A + damping * np.diag(np.diag(A) + 1e-12), -g)
            trial = self._point(positions, np.clip(point.q + step, self.lower, self.upper), p_WT, u)
            if trial.cost < point.cost:
                moved = float(np.abs(trial.q - point.q).max())
                point = trial
                damping = max(damping / 10.0, 1e-15)
                if moved <= STEP_TOL:
                    converged = True
                    break
            else:
                damping *= 10.0
                if damping > 1e12:  # no descent left: a minimum (or a bound) at this precision
                    converged = True
                    break
        if not converged:
            return None
        cosine = float(np.clip(point.axis @ u, -1.0, 1.0))
        if not self._accepted(positions, point, cosine):
            return None
        return NewtonSolution(
            joints=point.q,
            tool_error=float(np.linalg.norm(point.position_error)),
            axis_angle=math.acos(cosine),
        )

    def _point(self, positions, q, p_WT, u) -> _Point:
        """The linearisation at arm angles q (writes them into `positions` and the context)."""
        planner, dims = self.planner, self.dims
        plant, context = planner.plant, planner.context
        positions[self.arm] = q
        plant.SetPositions(context, positions)
        X_WT = planner.tool.CalcPoseInWorld(context)
        J = plant.CalcJacobianSpatialVelocity(
            context,
            JacobianWrtVariable.kQDot,
            planner.tool,
            np.zeros(3),
            plant.world_frame(),
            plant.world_frame(),
        )[:, self.arm]
        x = X_WT.rotation().matrix()[:, 0]
        position_error = (X_WT.translation() - p_WT)[:dims]
        r = np.concatenate([self.sqrt_w * position_error, (x - u) / math.sqrt(2.0)])
        J_x = -np.cross(x, J[:3].T).T  # d x / dq = w x x = -[x]x w, column by column
        jacobian = np.vstack([self.sqrt_w * J[3 : 3 + dims], J_x / math.sqrt(2.0)])
        return _Point(q, float(r @ r), r, jacobian, position_error, x)

    def _accepted(self, positions, point: _Point, cosine: float) -> bool:
        """Whether the point is a grasp the IK program accepts, strictly inside the joint limits."""
        q = point.q
        if np.any(q <= self.lower) or np.any(q >= self.upper):
            return False
        if np.any(np.abs(point.position_error) > self.box):
            return False
        if self.axis_tol is not None and math.acos(cosine) > self.axis_tol:
            return False
        return self._clear(positions, q)

    def _clear(self, positions, q) -> bool:
        """No two collision geometries (the plant's filters applied) within min_distance at q."""
        if not self.has_geometry:
            return True
        planner = self.planner
        positions[self.arm] = q  # the context may hold a rejected trial's angles
        planner.plant.SetPositions(planner.context, positions)
        query = planner.plant.get_geometry_query_input_port().Eval(planner.context)
        pairs = query.ComputeSignedDistancePairwiseClosestPoints(self.min_distance)
        return all(pair.distance >= self.min_distance for pair in pairs)
