"""Estimates of the legs no computed entry predicts (docs/method.md, sections 4.3 and 4.4).

    GeometricEstimate  the paper's (mission.planning.geometric_estimate): TOA = distance /
                       planner.mean_speed, refitted to the legs solved; no arrival state and no
                       uncertainty
    LearnedEstimate    the learned leg model (mission.planning.leg_model) fitted to every leg
                       solved in the run: TOA with its standard deviation, and an arrival state

An estimate supplies the reward table the GA falls back to where no computed entry predicts a leg
(rule 4 of section 4.3): for the geometric estimate a leg a -> b, for the learned one a leg a -> b
flown from the state the plan arrives at a in when it came from p, so the table is indexed
[p, a, b] (row [0, 0, b] is the leg X0 -> b, row [0, a, b] the leg a -> b after X0 -> a). That start
state is the arrival of a computed chain ending with (p, a) where there is one, else the model's
predicted arrival at a from the state at p (the arrival of the deepest computed chain ending at p,
else the leg X0 -> p's, computed or predicted).
The learned estimate also supplies an optimistic table, the reward at the TOA lowered by
planner.optimism standard deviations, which the guided evolution searches and stops on.
"""

from __future__ import annotations

import math

import numpy as np

from mission.planning.chain_store import leg_value
from mission.planning.geometric_estimate import GeometricEstimate
from mission.planning.leg_model import LegModel
from mission.planning.plan_values import PrefixIndex
from mission.planning.predicted_legs import PredictedLegs, Prediction

MIN_CALIBRATION = 5  # errors observed (of one kind) before they rescale its uncertainty
COVERAGE = 0.683  # share of the errors observed within one (rescaled) standard deviation


class LearnedEstimate:
    """The learned leg model's predictions of every leg of every plan (module docstring).

    Args:
        tensors: the EffectivenessTensors whose computed legs it learns from.
        optimism: k, the optimistic rewards' TOA is the mean less k standard deviations.
    """

    name = "learned"
    carries_state = True

    def __init__(self, tensors, optimism: float):
        self.tensors = tensors
        self.optimism = optimism
        self.model = LegModel.of(tensors.scenario, tensors.cache.solver.vehicle)
        self.geometric = GeometricEstimate(tensors)  # until the model has legs to learn from
        self.prefixes = PrefixIndex(tensors)
        side = tensors.num_tasks + 1
        self.rows = [(0, 0)] + [(p, a) for a in range(1, side) for p in range(side) if p != a]
        self.table = PredictedLegs((side * side, side), tensors.start_state.size)  # p * side + a
        self.after = PredictedLegs((1, side), tensors.start_state.size)  # rows: trie nodes
        self._synced = 0  # computed entries the table's start states account for
        self.fitted_on = -1  # computed entries the model was fitted to
        # the deepest computed chain (of 2 tasks or more, its leg solved) ending at each task, the
        # first of its length: the state at p of a table row (p, a) without a chain ending with (p, a)
        self.deepest_at: dict[int, tuple[int, ...]] = {}
        self.errors: list[tuple[str, float, float]] = []  # (kind, predicted - solved TOA, std)
        # the model's standard deviations are scaled by these, by kind of prediction (observe),
        # calibrated on the errors of the model as fitted now, in its own deviations (z)
        self.scales = {"learned": 1.0, "context": 1.0}
        self._z: dict[str, list[float]] = {kind: [] for kind in self.scales}
        # [s] the TOA spread across histories (`context_spread`), in the wide optimistic rewards
        self.context_spread = 0.0
        geometric = self.geometric.table()  # [a, b], the first plan's (the non-tensor plan)
        with self.table.writing(), self.after.writing():
            self.table.mean[:] = np.tile(geometric, (side, 1))
            self.after.mean[0] = geometric[0]

    # --- fitting -----------------------------------------------------------------------------
    def refit(self, optimism: float | None = None) -> bool:
        """Refits the model to the computed legs and re-predicts every leg, at `optimism` when
        given (the guided loop's next look, docs/method.md 5.6); returns whether the model
        changed (False when no leg was computed since the last refit: the legs are then predicted
        again only if the optimism changed)."""
        entries = self.tensors.entries
        if len(entries) == self.fitted_on:
            if optimism is not None:
                self.set_optimism(optimism)
            return False
        if optimism is not None:
            self.optimism = optimism  # the predictions below are made at it
        self.fitted_on = len(entries)
        self.model.fit(list(entries.values()))
        if not self.model.fitted:
            return False
        self.context_spread = context_spread(entries)
        # a new fit is rescaled on its own errors only (observe): an earlier fit's, in other
        # deviations, do not say how far off this one is; until it has MIN_CALIBRATION of a kind,
        # the last fit's scale stands (the next bound is computed right now, docs/method.md 4.4)
        self._z = {kind: [] for kind in self.scales}
        self._predict_all()  # the model changed
        return True

    def set_optimism(self, optimism: float) -> None:
        """Predicts every leg again with another optimism (the guided evolution's widened look,
        docs/method.md 5.6)."""
        if optimism != self.optimism:
            self.optimism = optimism
            self._predict_all()

    def _predict_all(self) -> None:
        """Every row of the table and every leg after a computed chain, predicted again."""
        self._synced = 0
        self.sync(nodes=range(len(self.prefixes.chains)))

    def sync(self, nodes=None) -> None:
        """Predicts, with the model as fitted, the legs whose start state became known since the
        last call (legs computed after the last refit): from each new computed chain's arrival,
        and the table rows whose start state it changes. A few rows of M legs each."""
        new = self.prefixes.update()
        if self.after.mean.shape[0] < len(self.prefixes.chains):
            self.after.grow(len(self.prefixes.chains))
        if not self.model.fitted:  # the geometric estimate of the legs from the new chains
            with self.after.writing():
                for node in new:
                    self.after.mean[node] = self.table.mean[self.prefixes.chains[node][-1]]
            return
        nodes = list(nodes) if nodes is not None else new
        side = self.tensors.num_tasks + 1
        if nodes:
            entries = self.tensors.entries
            chains = [self.prefixes.chains[n] for n in nodes]
            starts = [entries[c].arrival_state if c else self.tensors.start_state for c in chains]
            self._predict(self.after, nodes, np.array(starts), self.scales["learned"])
        if len(self.tensors.entries) != self._synced or self._synced == 0:
            rows = self._dirty_rows()
            if rows:
                rows_index = [p * side + a for p, a in rows]
                self._predict(
                    self.table, rows_index, self._row_starts(rows), self.scales["context"]
                )

    def _predict(self, legs: PredictedLegs, rows, starts: np.ndarray, scale: float = 1.0) -> None:
        """Predicts the legs from `starts` (one per row) to every task into `legs`' rows, their
        standard deviations scaled by `scale`."""
        side = self.tensors.num_tasks + 1
        targets = np.tile(self.tensors.positions[1:], (len(rows), 1))
        prediction = self.model.predict(np.repeat(starts, side - 1, axis=0), targets)
        shape = (len(rows), side - 1)
        toa, std = prediction.toa.reshape(shape), scale * prediction.toa_std.reshape(shape)
        reward = self.tensors.scenario.reward
        mean = reward.R * np.exp(-reward.alpha * toa)
        rows = np.asarray(rows)
        with legs.writing():
            legs.toa[rows, 1:], legs.std[rows, 1:] = toa, std
            legs.mean[rows, 1:], legs.bonus[rows, 1:] = mean, self._bonus(toa, std, mean)
            legs.wide_bonus[rows, 1:] = self._wide_bonus(legs, toa, std, mean)
            legs.arrival[rows, 1:] = prediction.arrival.reshape(len(rows), side - 1, -1)

    def _bonus(self, toa: np.ndarray, std: np.ndarray, mean: np.ndarray) -> np.ndarray:
        """Optimistic minus predicted reward: the TOA lowered by `optimism` deviations."""
        scenario = self.tensors.scenario
        optimistic = scenario.reward.R * np.exp(
            -scenario.reward.alpha * np.maximum(toa - self.optimism * std, 0.0)
        )
        return np.where(mean > 0, optimistic - mean, 0.0)

    def _wide_bonus(self, legs, toa, std, mean) -> np.ndarray:
        """The bonus with the context spread beside the deviation (in quadrature): the table's
        legs only, whose start state is another history's arrival or a guess."""
        if legs is not self.table:
            return self._bonus(toa, std, mean)
        return self._bonus(toa, np.hypot(std, self.context_spread), mean)

    def _dirty_rows(self) -> list[tuple[int, int]]:
        """The table rows whose start state may have changed since the last update: a new chain
        ending with (p, a) changes row (p, a); a new leg X0 -> p, or a new deepest chain ending
        at p (`deepest_at`), every row (p, a)."""
        entries = self.tensors.entries
        side = self.tensors.num_tasks + 1
        if self._synced == 0:
            self.deepest_at = {}
        dirty = set(self.rows) if self._synced == 0 else set()
        for chain in list(entries)[self._synced :]:
            p = chain[-1]
            dirty.add((0, chain[0]) if len(chain) == 1 else chain[-2:])
            deeper = entries[chain].success and len(chain) > max(1, len(self.deepest_at.get(p, ())))
            if deeper:
                self.deepest_at[p] = chain
            if len(chain) == 1 or deeper:
                dirty.update((p, a) for a in range(1, side) if a != p)
        self._synced = len(entries)
        return sorted(dirty)

    # --- start states of the table's rows ----------------------------------------------------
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
        """A state at each task p with no context of its own: X0 for p = 0, else the arrival of
        the deepest computed chain ending at p (the first of that length: a plan reaches p after
        other tasks, as that chain did, not from the rest start), else the leg X0 -> p's arrival,
        computed or predicted (docs/method.md 4.4: tuning layout 39)."""
        tensors = self.tensors
        states = {p: tensors.start_state for p in tasks if p == 0}
        states.update(
            {p: tensors.entries[(p,)].arrival_state for p in tasks if (p,) in tensors.entries}
        )
        deepest = self.deepest_at
        states.update({p: tensors.entries[deepest[p]].arrival_state for p in tasks if p in deepest})
        missing = [p for p in tasks if p not in states]
        if missing:
            origin = np.tile(tensors.start_state, (len(missing), 1))
            states.update(zip(missing, self.model.features(origin, tensors.positions[missing])[1]))
        return states

    def _known_chain(self, p: int, a: int):
        entries, deepest = self.tensors.entries, self.tensors.store.deepest
        if p == 0:
            return (a,) if (a,) in entries else None
        if (p, a) in entries:
            return (p, a)
        return deepest.get((p, a))

    # --- online calibration ------------------------------------------------------------------
    def observe(self, prediction, leg) -> None:
        """Notes how far a learned prediction was from the leg then solved (held out: the model
        had not seen the leg), and rescales the standard deviations of that kind of prediction
        so that COVERAGE of the errors observed fall within one of them: "learned" predictions
        (from a solved start state) and "context" ones (from a table row, whose start state is
        guessed from the last two tasks and may differ from the plan's true one)."""
        if prediction.source not in self.scales or not leg.success:
            return
        kind = prediction.source
        model_std = prediction.toa_std / prediction.scale  # as the model stated it
        error = prediction.toa - leg.toa
        self.errors.append((kind, error, model_std))
        z = self._z[kind]
        z.append(abs(error) / max(model_std, 1e-6))
        if len(z) < MIN_CALIBRATION:
            return
        scale = max(1.0, float(np.quantile(z, COVERAGE)))
        if scale != self.scales[kind]:
            legs = self.after if kind == "learned" else self.table
            with legs.writing():
                legs.std *= scale / self.scales[kind]
                legs.bonus = self._bonus(legs.toa, legs.std, legs.mean)
                legs.wide_bonus = self._wide_bonus(legs, legs.toa, legs.std, legs.mean)
            self.scales[kind] = scale

    def error_summary(self) -> dict:
        """The online (held-out) errors of the learned predictions, by kind: "learned" (from a
        solved start state) and "context" (from a table row's guessed start); the shares within
        one and two of the model's own standard deviations, before `observe` rescales them."""
        out = {}
        for kind in ("learned", "context"):
            rows = [(e, s) for k, e, s in self.errors if k == kind]
            if rows:
                error, std = np.array(rows).T
                out[kind] = {
                    "legs": len(rows),
                    "toa_mae": float(np.mean(np.abs(error))),
                    "within_1_sigma": float(np.mean(np.abs(error) <= std)),
                    "within_2_sigma": float(np.mean(np.abs(error) <= 2 * std)),
                }
        out["scales"] = dict(self.scales)
        return out

    # --- plans -------------------------------------------------------------------------------
    def leg_rewards(
        self, sequences: np.ndarray, *, optimistic: bool = False, wide: bool = False
    ) -> np.ndarray:
        """(P, n) rewards of the legs of (P, n) partial plans: exact along the computed prefix,
        the model's from the prefix's arrival for the next leg, the table's after that; with
        `optimistic`, the unsolved legs at their optimistic rewards."""
        self.sync()
        sequences = np.asarray(sequences, dtype=np.intp)
        count, n = sequences.shape
        exact, node, values = self.prefixes.walk(sequences)
        side = self.tensors.num_tasks + 1
        cells = sequences.copy()
        cells[:, 1:] += side * sequences[:, :-1]
        cells[:, 2:] += side * side * sequences[:, :-2]
        rewards = self.table.rewards(optimistic, wide).ravel()[cells]
        rows = np.flatnonzero(exact < n)
        if rows.size:
            first = self.after.rewards(optimistic, wide)
            rewards[rows, exact[rows]] = first[node[rows], sequences[rows, exact[rows]]]
        return np.where(np.arange(n)[None, :] < exact[:, None], values, rewards)

    # --- the GA's incremental move scores (mission.planning.rewards, moves) ------------------
    @property
    def windowed(self) -> bool:
        """The legs after a plan's first unsolved one read the table [p, a, b], their last three
        tasks: a window when K >= 2 (K = 1 windows are two tasks)."""
        return self.tensors.order >= 2

    def window_rewards(self, windows, *, optimistic: bool = False, wide: bool = False):
        """(N,) the table's rewards of legs whose last K + 1 tasks are the rows of `windows`."""
        self.sync()
        side = self.tensors.num_tasks + 1
        windows = np.asarray(windows, dtype=np.intp)[:, -3:]
        cells = (windows[:, 0] * side + windows[:, 1]) * side + windows[:, 2]
        return self.table.rewards(optimistic, wide).ravel()[cells]

    def context_flags(self, windows) -> None:
        """None: no leg after the leading ones reads more than its window (`prefix_legs`)."""
        return None

    def prefix_legs(self, sequences) -> np.ndarray:
        """(P,) each plan's leading legs that read more than their window: the exact ones and
        the first unsolved one (predicted from the exact prefix's arrival)."""
        exact = self.prefixes.walk(sequences)[0]
        return np.minimum(exact + 1, np.shape(sequences)[1])

    def leading_legs(
        self, sequences, rows, positions, tasks, *, optimistic: bool = False, wide: bool = False
    ) -> np.ndarray:
        """The first unsolved leg of a plan that keeps the first `positions` tasks of
        `sequences[rows]` and then flies to `tasks` (`PrefixIndex.leading_legs`)."""
        self.sync()
        first_legs = self.after.rewards(optimistic, wide)
        return self.prefixes.leading_legs(sequences, rows, positions, tasks, first_legs)

    def predict_in_plan(self, sequence, j: int):
        """The prediction of leg j of a plan, by the rule `leg_rewards` scores it with."""
        self.sync()  # the legs from chains computed since the last read
        sequence = tuple(sequence)
        exact, node, _ = self.prefixes.walk(np.array([sequence]))
        chain = sequence[: j + 1]
        if j < exact[0]:
            leg = self.tensors.entries[chain]
            return Prediction(leg.arrival_state, leg_value(leg), leg.toa, "computed", chain)
        if not self.model.fitted:
            return self.geometric.predict(chain)
        if j == exact[0]:
            legs, row = self.after, int(node[0])
        else:
            side = self.tensors.num_tasks + 1
            legs, row = self.table, (sequence[j - 2] if j >= 2 else 0) * side + sequence[j - 1]
        b = sequence[j]
        kind = "learned" if legs is self.after else "context"
        return Prediction(
            legs.arrival[row, b],
            float(legs.mean[row, b]),
            float(legs.toa[row, b]),
            kind,
            chain,
            float(legs.std[row, b]),
            self.scales[kind],
        )

    def predict(self, chain: tuple[int, ...]):
        """A chain's last leg as the plan `chain` would score it (its prefix as flown)."""
        return self.predict_in_plan(chain, len(chain) - 1)


def context_spread(entries) -> float:
    """[s] The standard deviation of a leg's TOA over the histories that lead to its context:
    pooled over the computed legs that share their last three tasks (p, a -> b) and differ
    before them. A context prediction starts from one history's arrival at a (or a guess of it);
    the plan's own arrival at a may differ, and the model, given one start state, cannot see by
    how much. 0 until some (p, a, b) was computed after two histories."""
    groups: dict[tuple[int, ...], list[float]] = {}
    for chain, leg in entries.items():
        if len(chain) >= 3 and leg.success:
            groups.setdefault(chain[-3:], []).append(leg.toa)
    squares, dof = 0.0, 0
    for toas in groups.values():
        if len(toas) > 1:
            squares += float(np.sum((np.asarray(toas) - np.mean(toas)) ** 2))
            dof += len(toas) - 1
    return math.sqrt(squares / dof) if dof else 0.0
