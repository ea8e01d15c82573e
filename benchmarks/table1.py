"""The paper's comparison on table1 (docs/method.md, section 6): non-tensor, exhaustive tensor and
tensor evolution with K = 2 in one run, the evolution's history, and issue 10's targets checked.

    python benchmarks/table1.py [--scenario table1] [--order 2] [--workers 2]
                                [--json out/bench_table1.json]
                                [--plot out/bench_plan.png] [--skip-orders] [--skip-tensor]
                                [--skip-workers]
    python benchmarks/table1.py --tensor-only     # the exhaustive tensor: serial, pool, Dask

Targets: evolution (K = 2) fine reward >= 446.3 with <= 12 % of the exhaustive tensor's solves;
evolution wall time <= 8x the non-tensor method's (both in this run, with --workers); evolution at
K = 8 and K = 10 finishes with a peak resident set below 1 GB (each in its own process, measured
by /usr/bin/time -v, run alongside the main comparison). The GA's plan is checked against the
exact DP on the same dense predictions for the methods whose GA objective is a dense order-K
tensor.

--skip-tensor leaves out the exhaustive tensor (about 3 min serial; far longer on a loaded
machine): the solves target is then taken against its entry count, sum over n = 1..K+1 of
M!/(M-n)!, a lower bound of its solves (its fine planning adds the plan's chains longer than
K + 1), so the fraction checked is an upper bound of the true one.

The exhaustive tensor is also run on 2 local worker processes and on a Dask LocalCluster of 2
workers (issue 9: >= 1.7x faster than serial, the same plan and reward); their times include
starting the workers. No leg store: every leg is solved. The exit status is 1 when a target is
missed (benchmarks/arguments.py); the memory runs end with this script, however it ends.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

from arguments import (
    check,
    check_outputs,
    exit_status,
    input_files,
    path_argument,
    positive_int,
    script_parser,
)

from mission.cli.interrupts import run_script
from mission.planning.exact import dynamic_programming
from mission.planning.planner import MissionPlanner, SolveBudgetError, check_tensor_budget
from mission.planning.tensors import exhaustive_chain_count
from mission.reporting.files import convergence_path, write_json_atomic
from mission.reporting.report import format_history, format_table, make_report
from mission.scenario.loading import load_scenario

REWARD_TARGET = 446.3  # 99 % of the best plan known, 10 7 5 8 6 2 3 4 1 9 (449.2 with these legs)
SOLVES_TARGET = 0.12  # of the exhaustive tensor's solves
# Other scenarios (issue 7 for debris3d): evolution >= 99 % of the exhaustive tensor's fine reward
# with <= 20 % of its solves.
RELATIVE_REWARD_TARGET = 0.99
OTHER_SOLVES_TARGET = 0.20
WALL_TARGET = 8.0  # x the non-tensor method's wall time
MEMORY_TARGET_KB = 1024 * 1024  # 1 GB


def compare_workers(scenario, serial, serial_wall: float) -> bool:
    """The exhaustive tensor on 2 local processes and on a Dask LocalCluster of 2 workers;
    whether both met the target."""
    from mission.execution.executor import DaskExecutor, PoolExecutor

    ok = True
    print("\ntargets (issue 9): exhaustive tensor on 2 workers >= 1.7x faster than serial")
    for label, make in (
        ("pool, 2 processes", lambda: PoolExecutor(2)),
        ("dask local:2", lambda: DaskExecutor(None, 2)),
    ):
        print(f"running tensor on {label} ...", file=sys.stderr, flush=True)
        started = time.perf_counter()
        executor = make()
        try:
            plan = MissionPlanner(
                scenario, method="tensor", progress=True, executor=executor
            ).plan()
        finally:
            executor.close()
        wall = time.perf_counter() - started
        same = plan.sequence == serial.sequence and plan.fine_reward == serial.fine_reward
        ok &= check(
            f"tensor on {label}",
            serial_wall / wall >= 1.7 and same,
            f"serial {serial_wall:.1f} s, {label} {wall:.1f} s: {serial_wall / wall:.2f}x; "
            f"same plan and fine reward (bit for bit): {same} ({plan.fine_reward:.6f}, "
            f"{plan.solves} solves)",
        )
    return ok


def start_memory_run(scenario: str, order: int) -> tuple[subprocess.Popen, float]:
    """Starts `mission plan --method evolution --order K` under /usr/bin/time -v, in a session
    of its own (the terminal's Ctrl-C reaches this script, which ends the run: `memory_runs`)."""
    if Path(scenario).is_file():  # the run's folder is the repository's, not the caller's
        scenario = str(Path(scenario).resolve())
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
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=Path(__file__).resolve().parent.parent,
        start_new_session=True,
    )
    return process, time.perf_counter()


@contextlib.contextmanager
def memory_runs(scenario: str, orders):
    """{order: (process, start time)} of the memory runs, each ended with its process group
    (/usr/bin/time and the planner under it) when the block is left before it finished."""
    runs = {}
    try:
        for order in orders:
            runs[order] = start_memory_run(scenario, order)
        yield runs
    finally:
        for process, _ in runs.values():
            if process.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(process.pid, signal.SIGTERM)
                process.wait()


def peak_memory(process: subprocess.Popen, started: float) -> tuple[int | None, str]:
    """(max resident set size [kB], summary) of a run started by `start_memory_run`."""
    stdout, stderr = process.communicate()
    wall = time.perf_counter() - started
    match = re.search(r"Maximum resident set size \(kbytes\): (\d+)", stderr)
    line = next((x for x in stdout.splitlines() if x.startswith("  evolution:")), "")
    summary = f"exit {process.returncode}, {wall:.0f} s;{line.replace('  evolution:', '')}"
    return (int(match.group(1)) if match and process.returncode == 0 else None), summary


def main() -> int:
    parser = script_parser(__doc__)
    parser.add_argument("--scenario", default="table1", type=path_argument)
    parser.add_argument("--order", type=positive_int, default=2)
    parser.add_argument("--workers", type=positive_int, default=2)
    parser.add_argument("--json", type=path_argument, help="write the full report here")
    parser.add_argument(
        "--plot", type=path_argument, help="write the Fig. 5/6 figure here (and *_convergence)"
    )
    parser.add_argument("--skip-orders", action="store_true", help="skip the K = 8, 10 memory runs")
    parser.add_argument("--skip-tensor", action="store_true", help="skip the exhaustive tensor")
    parser.add_argument("--skip-workers", action="store_true", help="skip the 2-worker tensor runs")
    parser.add_argument(
        "--tensor-only",
        action="store_true",
        help="only the exhaustive tensor: serial, then on 2 workers",
    )
    args = parser.parse_args()
    if args.tensor_only and (args.json or args.plot):
        parser.error("--tensor-only writes no report or figure: leave out --json and --plot")
    if args.tensor_only and args.skip_tensor:
        parser.error("--tensor-only and --skip-tensor: give one of them")
    plot = args.plot and convergence_path(args.plot)
    outputs = {"--json": args.json, "--plot": args.plot, "--plot (convergence)": plot}
    check_outputs(outputs, inputs=input_files(scenario=args.scenario), figures=["--plot"])
    scenario = load_scenario(args.scenario)
    scenario = scenario.replace(
        planner=dataclasses.replace(scenario.planner, order=args.order, workers=args.workers)
    )
    if not args.skip_tensor:  # a tensor beyond planner.max_solves: refused before any run
        try:
            check_tensor_budget(scenario, args.order)
        except SolveBudgetError as error:
            parser.error(str(error))
    if args.tensor_only:
        serial_scenario = scenario.replace(planner=dataclasses.replace(scenario.planner, workers=1))
        started = time.perf_counter()
        serial = MissionPlanner(serial_scenario, method="tensor", progress=True).plan()
        print(
            f"tensor, serial: {time.perf_counter() - started:.1f} s, {serial.solves} solves, "
            f"fine reward {serial.fine_reward:.3f}"
        )
        return exit_status(compare_workers(serial_scenario, serial, time.perf_counter() - started))
    with memory_runs(args.scenario, () if args.skip_orders else (8, 10)) as runs:
        return compare(args, scenario, runs)


def compare(args, scenario, memory_runs) -> int:
    """The three methods, the targets and the memory runs' peaks; the exit status."""
    methods = (
        ("nontensor", "evolution") if args.skip_tensor else ("nontensor", "tensor", "evolution")
    )
    plans, ok = {}, True
    for method in methods:
        print(f"running {method} ...", file=sys.stderr, flush=True)
        plans[method] = MissionPlanner(scenario, method=method, progress=True).plan()
    print(f"scenario {scenario.name}, K = {args.order}, workers = {args.workers}\n")
    print(format_table(plans))
    evo, ten, non = plans["evolution"], plans.get("tensor"), plans["nontensor"]
    if ten is not None:
        tensor_solves, of = ten.solves, "tensor"
    else:
        tensor_solves = exhaustive_chain_count(len(scenario.tasks), args.order)
        of = "the tensor's entry count (tensor not run)"
    print(f"\nevolution history (xi = {scenario.planner.xi} m):")
    print(format_history(evo))
    fine = sum(r.fine_solves for r in evo.history)
    requested = sum(r.request_solves for r in evo.history)
    print(
        f"evolution solves: {fine} fine planning, {requested} requested entries "
        f"and refinements, {evo.solves} in all"
    )

    if scenario.name == "table1":
        print("\ntargets (issue 10):")
        ok &= check(
            f"evolution fine reward >= {REWARD_TARGET}",
            evo.fine_reward >= REWARD_TARGET,
            f"{evo.fine_reward:.3f}",
        )
        solves_target = SOLVES_TARGET
    else:
        print(f"\ntargets ({scenario.name}):")
        if ten is not None:
            ok &= check(
                f"evolution fine reward >= {100 * RELATIVE_REWARD_TARGET:.0f} % of tensor",
                evo.fine_reward >= RELATIVE_REWARD_TARGET * ten.fine_reward,
                f"{evo.fine_reward:.3f} / {ten.fine_reward:.3f} = "
                f"{100 * evo.fine_reward / ten.fine_reward:.1f} %",
            )
        solves_target = OTHER_SOLVES_TARGET
    ok &= check(
        f"evolution solves <= {100 * solves_target:.0f} % of {of}",
        evo.solves <= solves_target * tensor_solves,
        f"{evo.solves} / {tensor_solves} = {100 * evo.solves / tensor_solves:.1f} %",
    )
    ok &= check(
        f"evolution wall <= {WALL_TARGET:g}x nontensor",
        evo.wall_s <= WALL_TARGET * non.wall_s,
        f"{evo.wall_s:.1f} s / {non.wall_s:.1f} s = {evo.wall_s / non.wall_s:.2f}x",
    )
    if ten is not None:
        ok &= check(
            "evolution >= tensor reward",
            evo.fine_reward >= ten.fine_reward - 1e-9,
            f"{evo.fine_reward:.3f} vs {ten.fine_reward:.3f}",
        )
    for method in [m for m in ("nontensor", "tensor") if m in plans]:
        dp = dynamic_programming(plans[method].reward_tensor)  # the W the GA ordered on
        ga = plans[method].sequencer
        ok &= check(
            f"{method}: GA plan = DP optimum on its predictions",
            abs(ga.reward - dp.reward) <= 1e-9 * max(1.0, abs(dp.reward)),
            f"GA {ga.reward:.6f} ({' '.join(map(str, ga.sequence))}), "
            f"DP {dp.reward:.6f} ({' '.join(map(str, dp.sequence))})",
        )
    for order, (process, started) in memory_runs.items():
        print(f"waiting for evolution --order {order} ...", file=sys.stderr, flush=True)
        peak, summary = peak_memory(process, started)
        ok &= check(
            f"evolution --order {order} peak memory < 1 GB",
            peak is not None and peak < MEMORY_TARGET_KB,
            f"{'failed' if peak is None else f'{peak / 1024:.0f} MB'} ({summary.strip()})",
        )

    if not args.skip_workers and ten is not None:
        if scenario.planner.workers > 1:  # the run above already spread the tensor
            print("(the serial-versus-2-workers tensor comparison: run with --tensor-only)")
        else:
            ok &= compare_workers(scenario, ten, ten.wall_s)
    if args.json:
        print(f"wrote {write_json_atomic(args.json, make_report(scenario, plans))}")
    if args.plot:
        from mission.reporting.plots import plot_convergence, plot_planning

        print(f"wrote {plot_planning(scenario, plans, args.plot)}")
        print(f"wrote {plot_convergence(evo, convergence_path(args.plot), ten)}")
    return exit_status(ok)


if __name__ == "__main__":
    sys.exit(run_script(main))
