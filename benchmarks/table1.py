"""The paper's comparison on table1 (METHOD.md section 4): non-tensor, exhaustive tensor and
tensor evolution with K = 2, printed as the paper's table, with issue 3's targets checked.

    python benchmarks/table1.py [--scenario table1] [--json out/bench_table1.json] [--skip-workers]
    python benchmarks/table1.py --tensor-only     # the exhaustive tensor: serial, pool, Dask

Targets: evolution fine reward >= 99 % of the exhaustive tensor's; evolution solves <= 15 % of the
tensor's; evolution wall time <= 1.5x the non-tensor method's; the GA's plan equals the DP optimum
on the same predictions. The exhaustive tensor is also run on 2 local worker processes and on a
Dask LocalCluster of 2 workers (issue 9: >= 1.7x faster than serial, the same plan and reward);
their times include starting the workers. No leg store: every leg is solved.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

from mission.planner import MissionPlanner
from mission.report import format_table, make_report
from mission.report_io import write_json_atomic
from mission.scenario import load_scenario
from mission.sequencing import dynamic_programming


def check(label: str, ok: bool, detail: str) -> bool:
    print(f"  [{'PASS' if ok else 'MISS'}] {label}: {detail}")
    return ok


def compare_workers(scenario, serial, serial_wall: float) -> None:
    """The exhaustive tensor on 2 local processes and on a Dask LocalCluster of 2 workers."""
    from mission.executor import DaskExecutor, PoolExecutor

    print("\ntargets (issue 9): exhaustive tensor on 2 workers >= 1.7x faster than serial")
    for label, make in (("pool, 2 processes", lambda: PoolExecutor(2)),
                        ("dask local:2", lambda: DaskExecutor(None, 2))):
        print(f"running tensor on {label} ...", file=sys.stderr, flush=True)
        started = time.perf_counter()
        executor = make()
        try:
            plan = MissionPlanner(scenario, method="tensor", progress=True,
                                  executor=executor).plan()
        finally:
            executor.close()
        wall = time.perf_counter() - started
        same = plan.sequence == serial.sequence and plan.fine_reward == serial.fine_reward
        check(f"tensor on {label}", serial_wall / wall >= 1.7 and same,
              f"serial {serial_wall:.1f} s, {label} {wall:.1f} s: {serial_wall / wall:.2f}x; "
              f"same plan and fine reward (bit for bit): {same} ({plan.fine_reward:.6f}, "
              f"{plan.solves} solves)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="table1")
    parser.add_argument("--order", type=int, default=2)
    parser.add_argument("--json", help="write the full report here")
    parser.add_argument("--plot", help="write the Fig. 5/6 figure here")
    parser.add_argument("--skip-workers", action="store_true", help="skip the 2-worker tensor runs")
    parser.add_argument("--tensor-only", action="store_true",
                        help="only the exhaustive tensor: serial, then on 2 workers")
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    scenario = scenario.replace(planner=dataclasses.replace(scenario.planner, order=args.order))
    if args.tensor_only:
        started = time.perf_counter()
        serial = MissionPlanner(scenario, method="tensor", progress=True).plan()
        print(f"tensor, serial: {time.perf_counter() - started:.1f} s, {serial.solves} solves, "
              f"fine reward {serial.fine_reward:.3f}")
        compare_workers(scenario, serial, time.perf_counter() - started)
        return 0

    plans, planners = {}, {}
    for method in ("nontensor", "tensor", "evolution"):
        print(f"running {method} ...", file=sys.stderr, flush=True)
        planner = MissionPlanner(scenario, method=method, progress=True)
        plans[method] = planner.plan()
        planners[method] = planner
    print(format_table(plans))

    print("\ntargets (issue 3):")
    evo, ten, non = plans["evolution"], plans["tensor"], plans["nontensor"]
    check("evolution reward >= 99 % of tensor", evo.fine_reward >= 0.99 * ten.fine_reward,
          f"{100 * evo.fine_reward / ten.fine_reward:.2f} %")
    check("evolution solves <= 15 % of tensor", evo.solves <= 0.15 * ten.solves,
          f"{evo.solves} / {ten.solves} = {100 * evo.solves / ten.solves:.1f} %")
    check("evolution wall <= 1.5x nontensor", evo.wall_s <= 1.5 * non.wall_s,
          f"{evo.wall_s:.1f} s / {non.wall_s:.1f} s = {evo.wall_s / non.wall_s:.2f}x")
    check("beyond the paper: evolution >= tensor reward", evo.fine_reward >= ten.fine_reward - 1e-9,
          f"{evo.fine_reward:.3f} vs {ten.fine_reward:.3f}")
    for method in planners:
        dp = dynamic_programming(plans[method].reward_tensor)  # the W the GA ordered on
        ga = plans[method].sequencer
        check(f"{method}: GA plan = DP optimum on its final predictions",
              abs(ga.reward - dp.reward) <= 1e-9 * max(1.0, abs(dp.reward)),
              f"GA {ga.reward:.6f} ({' '.join(map(str, ga.sequence))}), "
              f"DP {dp.reward:.6f} ({' '.join(map(str, dp.sequence))})")

    if not args.skip_workers:
        compare_workers(scenario, ten, ten.wall_s)
    if args.json:
        print(f"wrote {write_json_atomic(args.json, make_report(scenario, plans))}")
    if args.plot:
        from mission.plots import plot_planning

        print(f"wrote {plot_planning(scenario, plans, args.plot)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
