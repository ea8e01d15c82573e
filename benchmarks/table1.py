"""The paper's comparison on table1 (docs/method.md, section 6): non-tensor, exhaustive tensor and
tensor evolution with K = 2 in one run, the evolution's history, and issue 10's targets checked.

    python benchmarks/table1.py [--scenario table1] [--workers 2] [--json out/bench_table1.json]
                                [--plot out/bench_plan.png] [--skip-orders]

Targets: evolution (K = 2) fine reward >= 446.3 with <= 12 % of the exhaustive tensor's solves;
evolution wall time <= 8x the non-tensor method's (both in this run, with --workers); evolution at
K = 8 and K = 10 finishes with a peak resident set below 1 GB (each in its own process, measured
by /usr/bin/time -v). The GA's plan is checked against the exact DP on the same dense predictions
for the two methods whose GA objective is a dense order-K tensor.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import subprocess
import sys
import time
from pathlib import Path

from mission.planner import MissionPlanner
from mission.report import format_history, format_table, make_report
from mission.report_io import write_json_atomic
from mission.scenario import load_scenario
from mission.sequencing import dynamic_programming

REWARD_TARGET = 446.3  # 99 % of the best plan known, 10 7 5 8 6 2 3 4 1 9 (449.2 with these legs)
SOLVES_TARGET = 0.12  # of the exhaustive tensor's solves
WALL_TARGET = 8.0  # x the non-tensor method's wall time
MEMORY_TARGET_KB = 1024 * 1024  # 1 GB


def check(label: str, ok: bool, detail: str) -> bool:
    print(f"  [{'PASS' if ok else 'MISS'}] {label}: {detail}")
    return ok


def peak_memory(scenario: str, order: int) -> tuple[int | None, str]:
    """(max resident set size [kB], summary line) of `mission plan --method evolution --order K`."""
    command = [
        "/usr/bin/time",
        "-v",
        sys.executable,
        "-m",
        "mission",
        "plan",
        "--scenario",
        scenario,
        "--method",
        "evolution",
        "--order",
        str(order),
        "--no-progress",
    ]
    started = time.perf_counter()
    done = subprocess.run(
        command,
        capture_output=True,
        text=True,
        check=False,
        cwd=Path(__file__).resolve().parent.parent,
    )
    wall = time.perf_counter() - started
    match = re.search(r"Maximum resident set size \(kbytes\): (\d+)", done.stderr)
    line = next((x for x in done.stdout.splitlines() if x.startswith("  evolution:")), "")
    summary = f"exit {done.returncode}, {wall:.0f} s;{line.replace('  evolution:', '')}"
    return (int(match.group(1)) if match and done.returncode == 0 else None), summary


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="table1")
    parser.add_argument("--order", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", help="write the full report here")
    parser.add_argument("--plot", help="write the Fig. 5/6 figure here (and *_convergence)")
    parser.add_argument("--skip-orders", action="store_true", help="skip the K = 8, 10 memory runs")
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    scenario = scenario.replace(
        planner=dataclasses.replace(scenario.planner, order=args.order, workers=args.workers)
    )

    plans = {}
    for method in ("nontensor", "tensor", "evolution"):
        print(f"running {method} ...", file=sys.stderr, flush=True)
        plans[method] = MissionPlanner(scenario, method=method, progress=True).plan()
    print(f"scenario {scenario.name}, K = {args.order}, workers = {args.workers}\n")
    print(format_table(plans))
    evo, ten, non = plans["evolution"], plans["tensor"], plans["nontensor"]
    print(f"\nevolution history (xi = {scenario.planner.xi} m):")
    print(format_history(evo))
    fine = sum(r.fine_solves for r in evo.history)
    requested = sum(r.request_solves for r in evo.history)
    print(
        f"evolution solves: {fine} fine planning, {requested} requested entries "
        f"and refinements, {evo.solves} in all"
    )

    print("\ntargets (issue 10):")
    check(
        f"evolution fine reward >= {REWARD_TARGET}",
        evo.fine_reward >= REWARD_TARGET,
        f"{evo.fine_reward:.3f}",
    )
    check(
        f"evolution solves <= {100 * SOLVES_TARGET:.0f} % of tensor",
        evo.solves <= SOLVES_TARGET * ten.solves,
        f"{evo.solves} / {ten.solves} = {100 * evo.solves / ten.solves:.1f} %",
    )
    check(
        f"evolution wall <= {WALL_TARGET:g}x nontensor",
        evo.wall_s <= WALL_TARGET * non.wall_s,
        f"{evo.wall_s:.1f} s / {non.wall_s:.1f} s = {evo.wall_s / non.wall_s:.2f}x",
    )
    check(
        "evolution >= tensor reward",
        evo.fine_reward >= ten.fine_reward - 1e-9,
        f"{evo.fine_reward:.3f} vs {ten.fine_reward:.3f}",
    )
    for method in ("nontensor", "tensor"):
        dp = dynamic_programming(plans[method].reward_tensor)  # the W the GA ordered on
        ga = plans[method].sequencer
        check(
            f"{method}: GA plan = DP optimum on its predictions",
            abs(ga.reward - dp.reward) <= 1e-9 * max(1.0, abs(dp.reward)),
            f"GA {ga.reward:.6f} ({' '.join(map(str, ga.sequence))}), "
            f"DP {dp.reward:.6f} ({' '.join(map(str, dp.sequence))})",
        )
    if not args.skip_orders:
        for order in (8, 10):
            print(
                f"running evolution --order {order} under /usr/bin/time -v ...",
                file=sys.stderr,
                flush=True,
            )
            peak, summary = peak_memory(args.scenario, order)
            check(
                f"evolution --order {order} peak memory < 1 GB",
                peak is not None and peak < MEMORY_TARGET_KB,
                f"{'failed' if peak is None else f'{peak / 1024:.0f} MB'} ({summary.strip()})",
            )
    if args.json:
        print(f"wrote {write_json_atomic(args.json, make_report(scenario, plans))}")
    if args.plot:
        from mission.plots import convergence_path, plot_convergence, plot_planning

        print(f"wrote {plot_planning(scenario, plans, args.plot)}")
        print(f"wrote {plot_convergence(evo, convergence_path(args.plot), ten)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
