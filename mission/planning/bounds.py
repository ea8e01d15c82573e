"""The guided evolution's bound (docs/method.md 5.6): the optimistic rewards the GA bounds every
plan with, and the looks at them that decide whether the loop stops: the narrow one on the
model's calibrated deviations, the wide one with the context legs' TOA spread, and, below
planner.widen_below solves per task, the same looks with the optimism doubled."""

from __future__ import annotations

import numpy as np

WIDENING = 2.0  # a widened look multiplies the optimism by this (planner.widen_below)
MAX_WIDENINGS = 4  # at most k x 16: beyond it the unsolved legs are near their full reward


class OptimisticRewards:
    """The leg-reward model the GA bounds the plans with: exact legs along computed prefixes,
    every other leg at the learned estimate's optimistic reward (TOA lowered by
    planner.optimism standard deviations)."""

    def __init__(self, tensors, wide: bool = False):
        self.tensors = tensors
        self.num_tasks = tensors.num_tasks
        self.order = tensors.order
        self.wide = wide  # context legs with the TOA spread across histories (the second look)

    def leg_rewards(self, sequences: np.ndarray) -> np.ndarray:
        return self.tensors.estimate.leg_rewards(sequences, optimistic=True, wide=self.wide)

    # the learned estimate's windows at the optimistic rewards (the GA's incremental move scores)
    @property
    def windowed(self) -> bool:
        return self.tensors.estimate.windowed

    def window_rewards(self, windows: np.ndarray) -> np.ndarray:
        return self.tensors.estimate.window_rewards(windows, optimistic=True, wide=self.wide)

    def context_flags(self, windows: np.ndarray) -> None:
        return self.tensors.estimate.context_flags(windows)

    def prefix_legs(self, sequences: np.ndarray) -> np.ndarray:
        return self.tensors.estimate.prefix_legs(sequences)

    def leading_legs(self, sequences, rows, positions, tasks) -> np.ndarray:
        estimate = self.tensors.estimate
        return estimate.leading_legs(
            sequences, rows, positions, tasks, optimistic=True, wide=self.wide
        )

    def value(self, sequence) -> float:
        """The optimistic reward of one (partial) plan."""
        return float(self.leg_rewards(np.array([sequence]))[0].sum())


class Bounds:
    """The bound's looks (docs/method.md 5.6): the optimistic GA on the model's calibrated
    deviations (narrow); where that one is reached, a second GA whose context legs also hold the
    TOA spread across histories (wide), which the loop stops on only if it is reached too; and,
    where both are reached below `widen_below` solves, both again with the optimism doubled. The
    narrow look steers the search: it is the calibrated one, and a wide search spends the
    budget on spatial layouts' uncertain legs before it finds the plan (4.4). Each GA restarts
    from its own last population."""

    def __init__(self, planner, tensors, widen_below: int):
        self.planner, self.tensors = planner, tensors
        self.narrow = OptimisticRewards(tensors)
        self.wide = OptimisticRewards(tensors, wide=True)
        self.populations = {False: None, True: None}
        self.widen_below = widen_below  # solves of the cache below which a bound widens
        self.optimism = tensors.estimate.optimism  # planner.optimism, each look's first

    def look(self, best, tolerance: float):
        """Refits the learned model to the legs solved so far at planner.optimism (one
        prediction of every leg, even after a widened look), then looks: (the optimistic rewards
        looked with, their GA's plan, "bound" or ""). A bound reached below `widen_below` solves
        is looked at again with the optimism doubled, up to MAX_WIDENINGS times."""
        estimate = self.tensors.estimate
        estimate.refit(self.optimism)
        optimistic, bound, stop = self._look_both(best, tolerance)
        widenings = 0
        while stop and self.tensors.cache.solves < self.widen_below and widenings < MAX_WIDENINGS:
            widenings += 1
            estimate.set_optimism(self.optimism * WIDENING**widenings)
            optimistic, bound, stop = self._look_both(best, tolerance)
        return optimistic, bound, stop

    def _look_both(self, best, tolerance: float):
        optimistic, bound, stop = self._look(self.narrow, best, tolerance)
        if stop and self.tensors.estimate.context_spread > 0:
            optimistic, bound, stop = self._look(self.wide, best, tolerance)
        return optimistic, bound, stop

    def _look(self, optimistic, best, tolerance: float):
        start = self.populations[optimistic.wide]
        if start is None and optimistic.wide:  # the narrow GA's last plans are good starts
            start = self.populations[False]
        bound = self.planner.sequence(optimistic, start)
        self.populations[optimistic.wide] = bound.population
        return optimistic, bound, bound_reached(best, bound, tolerance)


def bound_reached(best, bound, tolerance: float) -> str:
    """ "bound" when no plan's optimistic value beats the best fine-planned plan by more than the
    tolerance (the loop stops before it sequences the predictions), else ""."""
    if best is not None and bound.reward <= best.fine_reward * (1 + tolerance):
        return "bound"
    return ""
