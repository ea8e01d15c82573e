"""Assembling one leg's MathematicalProgram (docs/method.md, sections 2, 10.3 and 14.1): the
scenario's transcription on a mesh with the vehicle's dynamics strategy, the initial state and the
final rest, the position, velocity and input bounds, the energy-time cost, the capture and the
line-of-sight cone over the final approach, obstacle clearance at the nodes and between them, and
the bounds between the nodes where the path crossed them, for the constraint families and samples
of the lazy active set (`mission.legs.active_set`)."""

from __future__ import annotations

import numpy as np

from mission.legs import residuals
from mission.legs.active_set import velocity_and_input_limits
from mission.legs.transcriptions.base import PSD, Transcription, column_major
from mission.legs.transcriptions.mesh import cone_first_node


def cone_first_knot(knots: int, fraction: float) -> int:
    """First knot of the final approach of equal-step knots (`cone_first_node` of any nodes)."""
    return cone_first_node(np.linspace(0.0, 1.0, knots), fraction)


class LegProgramBuilder:
    """Builds the programs of one scenario's legs.

    Args:
        scenario: the mission (bounds, cost, capture and solver settings).
        vehicle: its vehicle (state layout, bounds, capture constraints).
        transcription: the Transcription subclass (mission.legs.transcriptions).
        dynamics: that transcription's dynamics strategy for the vehicle's transfer model.
        circles: [(centre, keep-out radius), ...] of the obstacles.
    """

    def __init__(self, scenario, vehicle, transcription, dynamics, circles):
        self.scenario, self.vehicle, self.circles = scenario, vehicle, circles
        self.transcription, self.dynamics = transcription, dynamics

    def build(self, x0, p_WT, nominal_duration: float, active: frozenset, mesh) -> Transcription:
        """The leg from state x0 to the capture of p_WT on `mesh` with the constraint items
        `active`."""
        s, vehicle = self.scenario, self.vehicle
        leg = self.transcription(
            self.dynamics,
            mesh,
            nominal_duration,
            s.bounds.duration,
            position_dims=vehicle.position_dims,
        )
        leg.add_initial_state(x0)
        leg.add_final_rest()
        nq = vehicle.num_positions
        x_lo, x_hi = vehicle.state_bounds()
        leg.add_position_bounds(x_lo[:nq], x_hi[:nq])
        v_limit, u_limit = velocity_and_input_limits(vehicle)
        for kind, add, limits in (
            ("v", leg.add_velocity_bounds, v_limit),
            ("u", leg.add_input_bounds, u_limit),
        ):
            for i in range(len(limits)):
                if (kind, i) in active:
                    add(i, limits[i])
        cost = residuals.EnergyTimeCost(
            leg.energy_weights(),
            nominal_duration,
            s.cost.time_weight,
            num_inputs=vehicle.num_inputs,
        )
        binding = leg.prog.AddCost(cost.scalar_autodiff, np.concatenate([leg.s, leg.u.T.ravel()]))
        binding.evaluator().set_description("energy-time cost")
        self._add_capture(leg, p_WT)
        self._add_clearance(leg, active, self.sample_radii(x0))
        for _, k, tau, row in sorted(a for a in active if a[0] == "bound"):
            leg.add_bound_sample(k, tau, row, x_lo[row], x_hi[row])
        return leg

    def sample_radii(self, x0) -> list[float]:
        """Each obstacle's radius at the clearance samples of a leg from x0: its keep-out radius
        plus `solver.clearance_inflation`, but no more than the start's distance from it (never
        less than the keep-out radius). A start validated outside a keep-out can lie inside the
        inflation band (a random layout's start 0.2 mm from a keep-out did, at 1 mm inflation):
        the inflated samples near t = 0 were then unreachable and the leg Local_infeasibility."""
        position = np.asarray(x0, float)[: self.vehicle.position_dims]
        inflation = self.scenario.solver.clearance_inflation
        return [
            max(radius, min(radius + inflation, float(np.linalg.norm(position - center))))
            for center, radius in self.circles
        ]

    def _add_capture(self, leg, p_WT) -> None:
        nodes = leg.num_nodes
        first = cone_first_node(leg.fractions, self.scenario.capture.final_approach_fraction)
        poses = np.concatenate([leg.positions(k) for k in range(first, nodes)])
        arrival = self.vehicle.arrival_residual(p_WT, nodes - first)
        lower = np.zeros(arrival.num_values)
        upper = np.full(arrival.num_values, np.inf)
        upper[0] = 0.0  # capture distance is an equality
        binding = leg.prog.AddConstraint(arrival.autodiff, lower, upper, poses)
        binding.evaluator().set_description("capture distance and line-of-sight cone")
        binding.evaluator().SetGradientSparsityPattern(arrival.sparsity())

    def _add_clearance(self, leg, active, radii) -> None:
        """Clearance at the sampled fractions of every interval for the active obstacles, and at
        the single samples added where the path dipped between them."""
        intervals = leg.num_nodes - 1
        taus = residuals.clearance_fractions(self.scenario.solver.subsamples)
        obstacles = sorted(j for kind, j, *_ in active if kind == "obstacle")
        if obstacles:
            for k in range(intervals):
                for tau in np.append(taus, 1.0) if k == intervals - 1 else taus:
                    self._add_clearance_samples(leg, k, tau, obstacles, radii)
        for item in sorted(a for a in active if a[0] == "sample"):
            self._add_clearance_samples(leg, *item[1:3], [item[3]], radii)

    def _add_clearance_samples(self, leg, k: int, tau: float, obstacles, radii) -> None:
        """||p(tau) - c_j|| >= radius_j on interval k for each obstacle j of `obstacles`, as the
        convex form 0.5 z'Qz + b'z >= lb.

        The radii are inflated above the keep-out (`sample_radii`) so that the path between
        samples stays clear of the keep-out itself (checked by the active set's `violated`). The
        position's coefficients are the same for every obstacle: computed once per sample."""
        P, z = leg.position_terms(k, tau)
        keep = np.flatnonzero(np.abs(P).sum(0) > 0)
        P, z = P[:, keep], z[keep]
        # Column-major once: dividing it keeps the layout pydrake takes (`column_major`).
        curvature, slope = column_major(2 * P.T @ P), -2 * P.T
        for j in obstacles:
            center, radius = self.circles[j][0], radii[j]
            leg.prog.AddQuadraticConstraint(
                curvature / radius**2,
                slope @ center / radius**2,
                1 - center @ center / radius**2,
                np.inf,
                z,
                PSD,
            )
