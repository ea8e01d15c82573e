"""The scenario's `planner` block: the planning methods' settings and the genetic algorithm's
(docs/method.md, section 7), their defaults the planar vehicle's (the spatial vehicle's that differ
are in `mission.scenario.types.VEHICLE_DEFAULTS`); validated by `planner_rules.py`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class GeneticAlgorithm:
    population: int = 100
    generations: int = 300
    crossover_probability: float = 0.9
    mutation_probability: float = 0.3
    tournament_size: int = 3
    elite_count: int = 2
    stall_generations: int = 60  # stop after this many generations without improvement
    # a run started from an earlier run's last population (the guided evolution's iterations
    # after the first, docs/method.md 5.6) stops after this many generations without improvement
    restart_stall_generations: int = 20


@dataclass
class Planner:
    order: int = 2  # K, order of the effectiveness tensors
    xi: float = 0.1  # evolution threshold on arrival position deviation [m]
    seed: int = 0  # random seed of the genetic algorithm
    sequencer: str = "ga"  # "ga" (the paper) or "dp" (exact DP, M <= 14, geometric estimate)
    mean_speed: float = 0.06  # non-tensor baseline's TOA = distance / mean_speed [m/s]
    max_iterations: int = 20  # cap on tensor-evolution iterations
    workers: int = 1  # default of --workers: processes for batches of independent legs; an
    # execution setting, never part of a plan or of a saved plan's identity (docs/method.md, 9)
    max_solves: int = 10_000  # the exhaustive tensor refuses to start above this many solves
    # the calibrated geometric estimate's TOA is lowered until this share of the computed legs
    # was faster than it (docs/method.md, section 4.3): smaller keeps it more optimistic
    estimate_quantile: float = 0.1
    # what the evolution predicts unsolved legs with (docs/method.md, sections 4.4 and 5.6):
    # "learned" (the leg model fitted to the legs solved so far, guided evolution) or "geometric"
    # (the paper's distance estimate and xi-driven loop, section 5.1)
    estimate: str = "learned"
    # guided evolution: optimistic TOA = predicted TOA less this many standard deviations [-]
    optimism: float = 1.0
    # guided evolution: stop once no plan's optimistic reward beats the best fine-planned plan's
    # by more than this share of it [-]
    tolerance: float = 0.002
    # guided evolution: at most this many solves per task, the finish's included, for the first
    # budget_tasks tasks; each further task adds solves_per_later_task (`solve_budget`). 7 lifts
    # the three tuning layouts 6 left on the budget, spatial ones gain nothing from 7 or 8, 5
    # loses a layout (docs/method.md 13.4); 3 per later task gives 5 M solves at M = 20 (3.8 M at
    # M = 50) and loses up to 2.8 % of the reward (13.5)
    solves_per_task: float = 7.0
    budget_tasks: int = 10
    solves_per_later_task: float = 7.0
    # guided evolution: a bound reached with fewer solves than this many per task (of the first
    # budget_tasks) doubles the optimism and looks again instead of stopping (docs/method.md
    # 5.6, 13.9); 0: the bound stops the loop at once. 5 lifts 7 of the 60 planar tuning
    # layouts (4 loses 4 of them, 6 adds one for 10 more solves); spatial 0 (VEHICLE_DEFAULTS)
    widen_below: float = 5.0
    # guided evolution: plans fine-planned side by side per iteration, their legs in one batch
    candidates: int = 2
    # guided evolution: at least this many distinct legs per fine-planning batch, the missing
    # ones from the next best plans of the GA's population; above 1 it trades solves for wall
    # time on several workers (docs/method.md, 5.6 and 13.4)
    batch_legs: int = 1
    ga: GeneticAlgorithm = field(default_factory=GeneticAlgorithm)

    def solve_budget(self, num_tasks: int) -> int:
        """The guided evolution's solves for M tasks, the finish's included (docs/method.md 5.6)."""
        full = min(num_tasks, self.budget_tasks)
        later = num_tasks - full
        return math.ceil(self.solves_per_task * full + self.solves_per_later_task * later)

    def widening_floor(self, num_tasks: int) -> int:
        """The solves below which the guided evolution widens a bound reached (docs/method.md
        5.6): widen_below per task for the first budget_tasks tasks, as the budget counts them."""
        return math.ceil(self.widen_below * min(num_tasks, self.budget_tasks))
