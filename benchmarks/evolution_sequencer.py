"""The GA's cost inside the evolution: full against incremental move scores on the learned estimate.

    python benchmarks/evolution_sequencer.py [--tasks 30] [--seed 5] [--obstacles 3]
        [--repeats 2] [--store out/evolution_sequencer_store]

A seeded random planar layout (`mission scenario random --tasks M --seed S`) is planned once by
the evolution (K = 2, one worker) into a leg store, which then holds every leg the evolution
solves. The evolution is then run again `--repeats` times in each mode, the modes alternating, on
that store: every leg is a store hit, so what is timed is the loop itself, mostly its GAs.
"full" scores every move of every climb step in full (`local_search.INCREMENTAL_WORK` = inf),
"incremental" is the default (docs/method.md, section 13.3). The two must give the same plan,
reward and solve count; the medians of the wall and CPU times, their ratio and the load average
are printed. The store is kept (a second run of the benchmark skips the filling run).
"""

from __future__ import annotations

import os
import statistics
import sys
import time

import numpy as np
from arguments import (
    exit_status,
    non_negative_int,
    path_argument,
    positive_int,
    script_parser,
)

from mission.cli.common import ensure_store_folder
from mission.cli.interrupts import run_script
from mission.legs.store import LegStore
from mission.planning import local_search
from mission.planning.planner import MissionPlanner
from mission.scenario.layouts import random_layout

MODES = {"full": np.inf, "incremental": local_search.INCREMENTAL_WORK}


def plan_once(scenario, store_root: str, mode: str):
    """(plan, wall s, CPU s) of one evolution on the store with the mode's move scores."""
    local_search.INCREMENTAL_WORK = MODES[mode]
    store = LegStore(store_root, scenario)
    planner = MissionPlanner(scenario, method="evolution", progress=False, workers=1, store=store)
    cpu, wall = time.process_time(), time.perf_counter()
    plan = planner.plan()
    return plan, time.perf_counter() - wall, time.process_time() - cpu


def load() -> str:
    return "load " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv=None) -> int:
    parser = script_parser(__doc__)
    parser.add_argument("--tasks", type=positive_int, default=30)
    parser.add_argument("--seed", type=non_negative_int, default=5)
    parser.add_argument("--obstacles", type=non_negative_int, default=3)
    parser.add_argument("--repeats", type=positive_int, default=2)
    parser.add_argument("--store", type=path_argument, default="out/evolution_sequencer_store")
    args = parser.parse_args(argv)
    ensure_store_folder(args.store)  # the timed runs read every leg from it
    scenario, _ = random_layout(tasks=args.tasks, obstacles=args.obstacles, seed=args.seed)
    print(f"{scenario.name}: the evolution into the store {args.store} ({load()})", flush=True)
    plan, wall, _ = plan_once(scenario, args.store, "incremental")
    print(
        f"  filled: {plan.solves} solves, {plan.store_hits} from the store, {wall:.1f} s",
        flush=True,
    )
    runs = {mode: [] for mode in MODES}
    for repeat in range(args.repeats):
        order = list(MODES) if repeat % 2 == 0 else list(MODES)[::-1]
        for mode in order:
            plan, wall, cpu = plan_once(scenario, args.store, mode)
            runs[mode].append((plan, wall, cpu))
            print(
                f"  {mode:<12} wall {wall:7.1f} s  CPU {cpu:7.1f} s  fine reward "
                f"{plan.fine_reward:.3f}  {plan.solves} solves ({plan.store_hits} from the store)"
                f"  {plan.iterations} iterations  ({load()})",
                flush=True,
            )
    plans = [(p.sequence, p.fine_reward, p.solves) for mode in MODES for p, _, _ in runs[mode]]
    same = all(p == plans[0] for p in plans)
    cold = [p.solves - p.store_hits for mode in MODES for p, _, _ in runs[mode]]
    if any(cold):  # the store did not serve them: the walls time the legs, not the sequencer
        print(f"[MISS] every leg of the timed runs from the store: {max(cold)} solved in a run")
    median = {
        mode: (statistics.median(w for _, w, _ in r), statistics.median(c for _, _, c in r))
        for mode, r in runs.items()
    }
    (full_wall, full_cpu), (incremental_wall, incremental_cpu) = (
        median["full"],
        median["incremental"],
    )
    print(
        f"median wall: full {full_wall:.1f} s, incremental {incremental_wall:.1f} s "
        f"({full_wall / incremental_wall:.1f}x); CPU {full_cpu:.1f} s against "
        f"{incremental_cpu:.1f} s ({full_cpu / incremental_cpu:.1f}x); same plan: {same}"
    )
    local_search.INCREMENTAL_WORK = MODES["incremental"]
    return exit_status(same and not any(cold))


if __name__ == "__main__":
    sys.exit(run_script(main))
