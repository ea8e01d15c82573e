"""The sequencer's cost: the GA at M = 10, 30, 50, before and after incremental local search.

    python benchmarks/sequencer.py [--sizes 10 30 50] [--generations 300] [--instances 100]

Two leg-reward models per M, K = 2:
    - dense: a random W, uniform in [10, 100];
    - store: a chain store as the evolution leaves it (every leg from X0, 10 M random order-K
      chains with their prefixes, 5 % of them failed, and 20 fine-planned plans with every
      prefix: long chains that rule 1 reads), with random rewards.
Each is sequenced twice with the same seed: "full" scores every neighbour of every climb step in
full and climbs every child from its start (the GA as it was), "incremental" is the default
(mission/planning/local_search.py). The two must give the same result (sequence, reward,
evaluations, generations); the CPU times (process time, robust to the load of a shared machine)
and their ratio are printed with the load average. Then the exact-optimum rate of the default GA
on `--instances` seeded M = 8, K = 2 instances against the exact DP.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass

import numpy as np
from arguments import exit_status, script_parser

from mission.cli.common import positive_int
from mission.cli.interrupts import run_script
from mission.planning import local_search
from mission.planning.chain_store import ChainStore
from mission.planning.exact import dynamic_programming
from mission.planning.genetic import genetic_algorithm


@dataclass
class StoredLeg:
    success: bool
    reward: float


def store_model(tasks: int, seed: int, order: int = 2) -> ChainStore:
    rng = np.random.default_rng(seed)
    store = ChainStore(tasks, order, rng.uniform(20.0, 90.0, (tasks + 1, tasks + 1)))
    chains = [(t,) for t in range(1, tasks + 1)]
    chains += [
        tuple(int(t) + 1 for t in rng.permutation(tasks)[: order + 1]) for _ in range(10 * tasks)
    ]
    chains += [tuple(int(t) + 1 for t in rng.permutation(tasks)) for _ in range(20)]
    for chain in chains:
        for length in range(1, len(chain) + 1):
            if chain[:length] not in store:
                leg = StoredLeg(bool(rng.random() > 0.05), float(rng.uniform(10.0, 80.0)))
                store.add(chain[:length], leg)
    return store


def timed(model, generations: int, *, incremental: bool):
    local_search.INCREMENTAL_WORK = 40_000 if incremental else np.inf
    local_search.REMEMBER = incremental
    started = time.process_time()
    result = genetic_algorithm(model, seed=0, generations=generations)
    return result, time.process_time() - started


def load() -> str:
    return "load " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv=None) -> int:
    parser = script_parser(__doc__)
    parser.add_argument("--sizes", type=positive_int, nargs="+", default=[10, 30, 50])
    parser.add_argument("--generations", type=positive_int, default=300)
    parser.add_argument("--instances", type=positive_int, default=100)
    args = parser.parse_args(argv)
    print(f"GA, population 100, up to {args.generations} generations, seed 0; CPU seconds")
    same = True
    for tasks in args.sizes:
        dense = np.random.default_rng(tasks).uniform(10.0, 100.0, (tasks + 1,) * 3)
        for name, model in (("dense", dense), ("store", store_model(tasks, tasks))):
            before, t_before = timed(model, args.generations, incremental=False)
            after, t_after = timed(model, args.generations, incremental=True)
            same &= before == after
            print(
                f"M = {tasks:>2} {name:<5} full {t_before:8.2f} s  incremental {t_after:7.2f} s  "
                f"ratio {t_before / t_after:5.1f}x  same result: {before == after}  "
                f"({after.generations} generations, {after.evaluations} evaluations; {load()})",
                flush=True,
            )
    local_search.INCREMENTAL_WORK, local_search.REMEMBER = 40_000, True
    found = 0
    for instance in range(args.instances):
        W = np.random.default_rng([8, instance]).uniform(10.0, 100.0, (9,) * 3)
        found += abs(genetic_algorithm(W).reward - dynamic_programming(W).reward) <= 1e-9
    print(f"exact optimum found on {found} of {args.instances} seeded M = 8, K = 2 instances")
    return exit_status(same)  # incremental scoring must choose what full scoring chooses


if __name__ == "__main__":
    sys.exit(run_script(main))
