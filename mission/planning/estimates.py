"""Estimates of the legs no computed entry predicts (docs/method.md, sections 4.3 and 4.4).

    GeometricEstimate  the paper's: TOA = distance / planner.mean_speed, refitted during the
                       evolution to TOA = a + b distance lowered to a quantile of the legs solved;
                       no arrival state and no uncertainty
    LearnedEstimate    the learned leg model (mission.planning.leg_model) fitted to every leg
                       solved in the run: TOA with its standard deviation, and an arrival state

An estimate supplies the reward table the GA falls back to where no computed entry predicts a leg
(rule 4 of section 4.3): for the geometric estimate a leg a -> b, for the learned one a leg a -> b
flown from the state the plan arrives at a in when it came from p, so the table is indexed
[p, a, b] (row [0, 0, b] is the leg X0 -> b, row [0, a, b] the leg a -> b after X0 -> a). That start
state is the arrival of a computed chain ending with (p, a) where there is one, else the model's
predicted arrival at a from the state at p (itself a computed arrival at p, or predicted from X0).
The learned estimate also supplies an optimistic table, the reward at the TOA lowered by
planner.optimism standard deviations, which the guided evolution searches and stops on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mission.planning.leg_model import FEATURES, LegModel


@dataclass(frozen=True)
class Prediction:
    """The prediction of a chain's last leg."""

    state: np.ndarray  # predicted arrival state (nx,)
    reward: float  # predicted reward of the leg
    toa: float  # predicted TOA [s]
    source: str  # "computed", "deeper", "lower", "geometric" or "learned"
    chain: tuple[int, ...]  # the chain that supplied it (the asked-for chain for an estimate)
    toa_std: float = 0.0  # the learned estimate's standard deviation of the TOA [s]


class GeometricEstimate:
    """The paper's estimate, calibrated on the legs solved (docs/method.md, section 4.3)."""

    name = "geometric"
    carries_state = False  # its state is a made-up capture pose, never trusted against xi

    def __init__(self, tensors):
        self.tensors = tensors
        self.toa_model = (0.0, 1.0 / tensors.scenario.planner.mean_speed)  # TOA = a + b distance

    def table(self) -> np.ndarray:
        """(M+1, M+1) rewards of the legs a -> b (row 0: from X0)."""
        side = self.tensors.num_tasks + 1
        table = np.zeros((side, side))
        for a in range(side):
            for b in range(1, side):
                if a != b:
                    table[a, b] = self.predict((a, b) if a else (b,)).reward
        return table

    def refit(self) -> bool:
        """Refits TOA = a + b distance to the computed legs (once there are at least 2 M of them,
        over three distances or more), lowered so that a share `planner.estimate_quantile` of
        them was faster: still optimistic, but no longer by the mean speed's wide margin.
        Returns whether the estimate changed."""
        tensors = self.tensors
        d, toa = [], []
        for chain, leg in tensors.entries.items():
            if leg.success:
                a = chain[-2] if len(chain) > 1 else 0
                d.append(float(np.linalg.norm(tensors.positions[chain[-1]] - tensors.positions[a])))
                toa.append(leg.toa)
        if len(d) < 2 * tensors.num_tasks or len(set(d)) < 3:
            return False  # too few legs to tell a fit from noise: keep the optimistic mean speed
        slope, intercept = np.polyfit(d, toa, 1)
        if slope <= 0:
            return False
        residuals = np.asarray(toa) - (intercept + slope * np.asarray(d))
        intercept += float(np.quantile(residuals, tensors.scenario.planner.estimate_quantile))
        self.toa_model = (max(float(intercept), 0.0), float(slope))
        return True

    def predict(self, chain: tuple[int, ...]):
        tensors = self.tensors
        a = chain[-2] if len(chain) > 1 else 0
        p_a, p_b = tensors.positions[a], tensors.positions[chain[-1]]
        toa = self.toa_model[0] + self.toa_model[1] * float(np.linalg.norm(p_b - p_a))
        vehicle = tensors.cache.solver.vehicle
        q = vehicle.capture_pose(p_b, vehicle.heading_towards(p_a, p_b))
        state = np.concatenate([q, np.zeros(vehicle.num_velocities)])
        return Prediction(state, tensors.cache.solver.reward(toa), toa, "geometric", chain)


class LearnedEstimate:
    """The learned leg model's predictions over the [p, a, b] table (module docstring).

    Args:
        tensors: the EffectivenessTensors whose computed legs it learns from.
        optimism: k, the optimistic table's TOA is the mean less k standard deviations.
    """

    name = "learned"
    carries_state = True

    def __init__(self, tensors, optimism: float):
        self.tensors = tensors
        self.optimism = optimism
        self.model = LegModel.of(tensors.scenario, tensors.cache.solver.vehicle)
        self.geometric = GeometricEstimate(tensors)  # until the model has legs to learn from
        side = tensors.num_tasks + 1
        self.rows = [(0, 0)] + [(p, a) for a in range(1, side) for p in range(side) if p != a]
        self._synced = 0  # computed entries the rows' start states account for
        self._features = np.zeros((side, side, side, len(FEATURES)))
        self._arrivals = np.zeros((side, side, side, tensors.start_state.size))
        self.mean = np.zeros((side, side, side))  # predicted rewards [p, a, b]
        self.bonus = np.zeros((side, side, side))  # optimistic minus predicted reward
        self.toa = np.zeros((side, side, side))
        self.toa_std = np.zeros((side, side, side))
        self.fitted_on = -1  # computed entries the tables were built from
        self._fill_geometric()

    # --- the tables --------------------------------------------------------------------------
    def refit(self) -> bool:
        """Refits the model to the computed legs and rebuilds the tables; returns whether
        anything changed (False when no leg was computed since the last refit)."""
        entries = self.tensors.entries
        if len(entries) == self.fitted_on:
            return False
        self.fitted_on = len(entries)
        self.model.fit(list(entries.values()))
        if not self.model.fitted:
            return False
        self._update_features(self._dirty_rows())
        self._predict_rows(self.rows)
        return True

    def sync(self) -> None:
        """Re-predicts, with the model as fitted, the rows whose start state became known since
        (legs computed after the last refit or sync); cheap: a few rows of M legs."""
        if self.model.fitted and len(self.tensors.entries) != self._synced:
            changed = self._dirty_rows()
            self._update_features(changed)
            self._predict_rows(changed)

    def _dirty_rows(self) -> list[tuple[int, int]]:
        """The rows whose start state may have changed since the last update: a new chain
        ending with (p, a) changes row (p, a); a new leg X0 -> p every row (p, a)."""
        entries = self.tensors.entries
        if self._synced == 0:
            dirty = set(self.rows)
        else:
            dirty = set()
            side = self.tensors.num_tasks + 1
            for chain in list(entries)[self._synced :]:
                dirty.add((0, chain[0]) if len(chain) == 1 else chain[-2:])
                if len(chain) == 1:
                    dirty.update((chain[0], a) for a in range(1, side) if a != chain[0])
        self._synced = len(entries)
        return sorted(dirty)

    def _update_features(self, rows) -> None:
        """Recomputes the features (and predicted arrivals) of the legs from these rows' starts."""
        if not rows:
            return
        side = self.tensors.num_tasks + 1
        starts = self._row_starts(rows)
        targets = np.tile(self.tensors.positions[1:], (len(rows), 1))
        features, arrivals = self.model.features(np.repeat(starts, side - 1, axis=0), targets)
        index = np.array(rows)
        self._features[index[:, 0], index[:, 1], 1:] = features.reshape(len(rows), side - 1, -1)
        self._arrivals[index[:, 0], index[:, 1], 1:] = arrivals.reshape(len(rows), side - 1, -1)

    def _predict_rows(self, rows) -> None:
        side = self.tensors.num_tasks + 1
        index = np.array(rows)
        features = self._features[index[:, 0], index[:, 1], 1:].reshape(
            -1, self._features.shape[-1]
        )
        prediction = self.model.toa.predict(features)
        toa = prediction.mean.reshape(len(rows), side - 1)
        std = prediction.std.reshape(len(rows), side - 1)
        solver = self.tensors.cache.solver
        R, alpha = solver.scenario.reward.R, solver.scenario.reward.alpha
        mean = R * np.exp(-alpha * toa)
        optimistic = R * np.exp(-alpha * np.maximum(toa - self.optimism * std, 0.0))
        p, a = index[:, 0], index[:, 1]
        self.toa[p, a, 1:], self.toa_std[p, a, 1:] = toa, std
        self.mean[p, a, 1:], self.bonus[p, a, 1:] = mean, optimistic - mean

    def _fill_geometric(self) -> None:
        """Before the model has legs: the geometric estimate, no bonus (nothing to be uncertain
        about yet: the first plan is the non-tensor plan)."""
        table = self.geometric.table()  # [a, b]
        self.mean[:] = table[None, :, :]
        self.bonus[:] = 0.0

    # --- start states ------------------------------------------------------------------------
    def _row_starts(self, rows) -> np.ndarray:
        """The state a plan is in at task a when it came from p, for each row (p, a): X0 for
        (0, 0), a computed arrival where a chain ending with (p, a) is known, else the predicted
        arrival at a from the state at p (all predicted legs in one batch)."""
        tensors = self.tensors
        starts = np.zeros((len(rows), tensors.start_state.size))
        guessed = []
        for i, (p, a) in enumerate(rows):
            chain = self._known_chain(p, a)
            if a == 0:
                starts[i] = tensors.start_state
            elif chain is not None:
                starts[i] = tensors.entries[chain].arrival_state
            else:
                guessed.append(i)
        if guessed:
            origins = self._states_at(sorted({rows[i][0] for i in guessed}))
            froms = np.array([origins[rows[i][0]] for i in guessed])
            targets = tensors.positions[[rows[i][1] for i in guessed]]
            starts[guessed] = self.model.features(froms, targets)[1]
        return starts

    def _states_at(self, tasks) -> dict[int, np.ndarray]:
        """A state at each task p with no context: X0 for p = 0, else the leg X0 -> p's arrival,
        computed or predicted."""
        tensors = self.tensors
        states = {p: tensors.start_state for p in tasks if p == 0}
        states.update(
            {p: tensors.entries[(p,)].arrival_state for p in tasks if (p,) in tensors.entries}
        )
        missing = [p for p in tasks if p not in states]
        if missing:
            origin = np.tile(tensors.start_state, (len(missing), 1))
            arrivals = self.model.features(origin, tensors.positions[missing])[1]
            states.update(zip(missing, arrivals))
        return states

    def _known_chain(self, p: int, a: int):
        entries, deepest = self.tensors.entries, self.tensors.store.deepest
        if p == 0:
            return (a,) if (a,) in entries else None
        if (p, a) in entries:
            return (p, a)
        return deepest.get((p, a))

    def cells(self, sequences: np.ndarray) -> np.ndarray:
        """(P, n) flat indices into the [p, a, b] tables of the legs of (P, n) partial plans."""
        sequences = np.asarray(sequences, dtype=np.intp)
        side = self.tensors.num_tasks + 1
        cells = sequences.copy()
        cells[:, 1:] += side * sequences[:, :-1]
        cells[:, 2:] += side * side * sequences[:, :-2]
        return cells

    # --- single legs -------------------------------------------------------------------------
    def predict(self, chain: tuple[int, ...]):
        """The prediction of a chain's last leg from the table (its arrival state included)."""
        if not self.model.fitted:
            return self.geometric.predict(chain)
        p, a, b = (0, 0, *chain)[-3:]
        self.sync()
        state = self._arrivals[p, a, b]
        reward, toa, std = self.mean[p, a, b], self.toa[p, a, b], self.toa_std[p, a, b]
        return Prediction(state, float(reward), float(toa), "learned", chain, float(std))
