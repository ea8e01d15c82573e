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

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

MAX_STEPS = 50  # Levenberg-Marquardt iterations before giving the seed to IPOPT
STEP_TOL = 1e-10  # [rad] a step this small ends the iteration
GRADIENT_TOL = 1e-9  # ||J' r|| at which the iteration has converged
LAMBDA0 = 1e-6  # initial damping, relative to the largest diagonal entry of J' J


class NewtonGrasp:
    """Levenberg-Marquardt on the grasp cost for one GraspPlanner's plant (see the module).

    Args:
        planner: the GraspPlanner (its plant, context, tool frame, arm indices, settings).
        position_weight: W [1/m^2] of the position term.
        min_distance: [m] the smallest accepted distance between collision geometries.
    """

    def __init__(self, planner, position_weight: float, min_distance: float):
        self.planner = planner
        plant = planner.plant
        self.arm = planner.arm_index
        self.lower = plant.GetPositionLowerLimits()[self.arm]
        self.upper = plant.GetPositionUpperLimits()[self.arm]
        self.dims = planner.vehicle.position_dims
        self.sqrt_w = math.sqrt(position_weight)
        self.min_distance = min_distance
        self.has_geometry = plant.geometry_source_is_registered()

    def solve(self, positions, p_WT, u, seed, *, box: float, axis_tol: float | None):
        """Arm angles (na,) minimising the cost from `seed` with the base at `positions`'s, or None
        when they are not an accepted grasp (see the module). `box` is the position box's
        half-width [m] per axis, `axis_tol` [rad] the axis constraint (None: unconstrained)."""
        q = np.clip(np.asarray(seed, float), self.lower, self.upper)
        positions = np.array(positions, float)
        cost, r, J = self._linearise(positions, q, p_WT, u)
        damping = LAMBDA0 * max(1.0, float(np.max(np.sum(J * J, axis=0))))
        converged = False
        for _ in range(MAX_STEPS):
            g = J.T @ r
            if np.linalg.norm(g) <= GRADIENT_TOL:
                converged = True
                break
            A = J.T @ J
            step = np.linalg.solve(A + damping * np.diag(np.diag(A) + 1e-12), -g)
            trial = np.clip(q + step, self.lower, self.upper)
            trial_cost, trial_r, trial_J = self._linearise(positions, trial, p_WT, u)
            if trial_cost < cost:
                moved = float(np.abs(trial - q).max())
                q, cost, r, J = trial, trial_cost, trial_r, trial_J
                damping = max(damping / 10.0, 1e-15)
                if moved <= STEP_TOL:
                    converged = True
                    break
            else:
                damping *= 10.0
                if damping > 1e12:  # no descent left: a minimum (or a bound) at this precision
                    converged = True
                    break
        if not converged or not self._accepted(positions, q, p_WT, u, box, axis_tol):
            return None
        return q

    def _linearise(self, positions, q, p_WT, u):
        """(cost, r, dr/dq) at arm angles q."""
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
        return float(r @ r), r, jacobian

    def _accepted(self, positions, q, p_WT, u, box: float, axis_tol) -> bool:
        """Whether q is a grasp the IK program accepts, strictly inside the joint limits."""
        if np.any(q <= self.lower) or np.any(q >= self.upper):
            return False
        planner = self.planner
        positions[self.arm] = q
        planner.plant.SetPositions(planner.context, positions)
        X_WT = planner.tool.CalcPoseInWorld(planner.context)
        if np.any(np.abs((X_WT.translation() - p_WT)[: self.dims]) > box):
            return False
        cosine = float(np.clip(X_WT.rotation().matrix()[:, 0] @ u, -1.0, 1.0))
        if axis_tol is not None and math.acos(cosine) > axis_tol:
            return False
        return self._clear(planner)

    def _clear(self, planner) -> bool:
        """No two collision geometries (the plant's filters applied) within min_distance."""
        if not self.has_geometry:
            return True
        query = planner.plant.get_geometry_query_input_port().Eval(planner.context)
        pairs = query.ComputeSignedDistancePairwiseClosestPoints(self.min_distance)
        return all(pair.distance >= self.min_distance for pair in pairs)
