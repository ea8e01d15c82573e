"""The lazy constraint set of a leg solve.

IPOPT's time per iteration grows with the number of constraint rows, and most rows of a leg are
far from active: velocity and input bounds bind in about 2 legs of 100, and a leg passes near one
obstacle or none. So a solve starts with the constraint families that the initial guess comes
near (`ActiveSet.initial`), then checks the solution against EVERY constraint
(`ActiveSet.violated`): a violated family is added and the leg re-solved from the violating
solution, until nothing is violated. The answer therefore satisfies every constraint whether or
not it was in the program; pruning only decides how fast it gets there. The same check samples
the path between the clearance samples (FINE_SAMPLES per interval) and adds a clearance sample
where it dips.

The bounds hold at the nodes (the position bounds always, a velocity or input bound once its
family is in), and between them: where the path between two nodes (`Transcription.path_states`)
crosses a position or velocity bound by more than `solver.constraint_tol`, the worst of its
FINE_SAMPLES fractions there becomes a bound sample (before, a leg could keep its samples inside
the workspace and its path 72 mm beyond it, docs/method.md 14.2).

Items of a set: ("obstacle", j), ("v", i), ("u", i), ("sample", k, tau, j) (one clearance sample
of obstacle j at fraction tau of node interval k) and ("bound", k, tau, row) (state row `row`
bounded at fraction tau of node interval k); samples belong to one mesh and are dropped when the
mesh is refined, `families`).
"""

from __future__ import annotations

import numpy as np

from mission.legs import residuals

PRUNE_BAND = 0.3  # [m] obstacles whose keep-out circle the guess path passes within this are in
BOUND_SHARE = 0.8  # bound families the guess uses more than this share of are in
FINE_SAMPLES = 50  # path samples per interval for the clearance check between the samples
FINE_TAUS = np.linspace(0.0, 1.0, FINE_SAMPLES + 1)
INNER_TAUS = FINE_TAUS[1:-1]  # between the nodes, where the bounds are sampled


def velocity_and_input_limits(vehicle) -> tuple[np.ndarray, np.ndarray]:
    """The symmetric bounds |v_i| <= v_limit[i] and |u_i| <= u_limit[i] of a vehicle."""
    nq = vehicle.num_positions
    return vehicle.state_bounds()[1][nq:], vehicle.input_bounds()[1]


class ActiveSet:
    """Chooses and grows the constraint families of a leg's program.

    Args:
        vehicle: the vehicle (state layout, bounds).
        circles: [(centre, keep-out radius), ...] of the obstacles.
        solver: the scenario's `solver` block (constraint_tol, subsamples).
    """

    def __init__(self, vehicle, circles, solver):
        self.vehicle, self.circles, self.solver = vehicle, circles, solver

    def initial(self, guess) -> frozenset:
        """The families the guess comes near: obstacles within PRUNE_BAND of its path (the cubic
        Hermite of its knots), bounds above BOUND_SHARE of their limit."""
        nq, dims = self.vehicle.num_positions, self.vehicle.position_dims
        active = set()
        if self.circles:
            x = guess.x
            path = residuals.hermite_positions(
                x[:nq].T, x[nq:].T, np.diff(guess.t), FINE_TAUS, dims=dims
            )
            gaps = self._gaps(path)
            active |= _over(-gaps.min(axis=(0, 1)), -PRUNE_BAND, "obstacle")
        v_limit, u_limit = velocity_and_input_limits(self.vehicle)
        active |= _over(np.abs(guess.x[nq:]).max(1), BOUND_SHARE * v_limit, "v")
        active |= _over(np.abs(guess.u).max(1), BOUND_SHARE * u_limit, "u")
        return frozenset(active)

    def violated(self, x, u, active, states) -> frozenset:
        """Items to add because the solution (states x and inputs u at its nodes, and
        `states(taus)`: its states (intervals, J, nx) at fractions taus of every node interval)
        violates a constraint they would enforce."""
        tol, nq = self.solver.constraint_tol, self.vehicle.num_positions
        dims = self.vehicle.position_dims
        v_limit, u_limit = velocity_and_input_limits(self.vehicle)
        missing = _over(np.abs(x[nq:]).max(1), v_limit + tol, "v")
        missing |= _over(np.abs(u).max(1), u_limit + tol, "u")
        path = states(FINE_TAUS)  # one evaluation for the bounds and the clearance between nodes
        missing |= self._bounds_between_nodes(path[:, 1:-1], tol)  # INNER_TAUS
        if not self.circles:
            return frozenset(missing - active)
        taus = residuals.clearance_fractions(self.solver.subsamples)
        samples = self._gaps(states(taus)[..., :dims])
        fine = self._gaps(path[..., :dims])
        for j in range(len(self.circles)):
            if ("obstacle", j) not in active:
                if min(samples[..., j].min(), fine[..., j].min()) < -tol:
                    missing.add(("obstacle", j))
                continue
            # An enforced obstacle: where the path dips between its samples, the lowest point of
            # that interval becomes a sample too.
            for k in np.flatnonzero(fine[:, :, j].min(axis=1) < -tol):
                missing.add(("sample", int(k), float(FINE_TAUS[np.argmin(fine[k, :, j])]), j))
        return frozenset(missing - active)

    def _bounds_between_nodes(self, states, tol: float) -> set:
        """("bound", k, tau, row) where state row `row` of the path crosses its bound between
        nodes k and k + 1 (the nodes hold their bounds by themselves): a bound sample at the
        interval's worst fraction."""
        lower, upper = self.vehicle.state_bounds()
        excess = np.maximum(lower - states, states - upper)  # (intervals, J, nx)
        return {
            ("bound", int(k), float(INNER_TAUS[np.argmax(excess[k, :, row])]), int(row))
            for k, row in zip(*np.nonzero(excess.max(axis=1) > tol))
        }

    def _gaps(self, positions) -> np.ndarray:
        """Distance beyond each keep-out radius [m], (..., obstacles); negative inside."""
        radii = np.array([r for _, r in self.circles])
        return (residuals.clearance_ratios(positions, self.circles) - 1.0) * radii


def families(active) -> frozenset:
    """The items of `active` that hold on any mesh (all but the clearance and bound samples)."""
    return frozenset(item for item in active if item[0] not in ("sample", "bound"))


def _over(values, limits, kind: str) -> set:
    """{(kind, i)} for the indices i where values exceed limits."""
    return {(kind, int(i)) for i in np.flatnonzero(np.asarray(values) > limits)}
