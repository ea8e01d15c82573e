"""Scaling study: solves, wall time and reward of the planning methods against the number of tasks.

    python benchmarks/scaling.py [--sizes 5 10 15 20 30 40 50] [--spatial-sizes 5 10 15 20]
        [--obstacles 3] [--seed 0] [--workers 2] [--budget 900] [--spatial-budget 400]
        [--no-reference] [--reference-iterations 100] [--reference-budget 20]
        [--json out/scaling.json]
        [--plot out/scaling.png]

Each M is a seeded random layout (`mission scenario random --tasks M --obstacles 3 --seed S`,
planar, and `--vehicle spatial` for the spatial series), planned cold (no leg store), K = 2, each
planner on `--workers` local processes. Per M:
    - non-tensor and evolution always;
    - the exhaustive tensor where its solve count, known before it starts (every chain of 1 to
      K + 1 distinct tasks; fine planning adds at most M), is within the budget; above it the
      count is printed and the tensor skipped, so the run never starts what it cannot finish;
    - where the tensor is skipped, a reference plan from a much larger budget: the evolution again
      with planner.max_iterations = --reference-iterations (100, five times the default),
      planner.solves_per_task = --reference-budget (20, 2.9 times the default) and a GA of
      population 200, 600 generations, stall 120 (restarts 60), on the same leg cache (the legs
      of the first evolution are not solved again; its extra solves are counted apart). The
      reference reward is the best fine reward of every plan made at that M (non-tensor,
      evolution, reference).
The fitted exponent p of solves ~ M^p and wall ~ M^p is a least-squares line in log-log over the
sizes M >= 10 (all sizes if fewer than two); the plot shows the points and the fits. The load
average is printed with every timing. The peak memory is the planning process's running peak
(getrusage's ru_maxrss, the workers' apart): the sizes run in increasing order in one process, so
each figure is the largest of its size and the smaller ones. Before each size the run prints what
it will solve at most: the tensor's count (or that it is skipped) and the evolution's budget.
The exit status is 1 when a target is missed (benchmarks/arguments.py).

Targets (issue 15, planar, K = 2, --workers 2): evolution solves <= 5 M at every M from 10 to 50,
fitted exponent <= 1.2; M = 30 in <= 5 min and M = 50 in <= 15 min wall, each ahead of the
non-tensor plan by more than +1.3 %.
"""

from __future__ import annotations

import dataclasses
import os
import resource
import sys
import time

import numpy as np
from arguments import (
    check,
    check_outputs,
    exit_status,
    non_negative_int,
    path_argument,
    positive_float,
    positive_int,
    script_parser,
)

from mission.cli.interrupts import run_script
from mission.planning.planner import MissionPlanner
from mission.planning.tensors import exhaustive_chain_count
from mission.reporting.files import save_figure_atomic, write_json_atomic
from mission.scenario.layouts import random_layout

METHODS = ("nontensor", "evolution", "tensor", "reference")
COLOURS = {
    "nontensor": "tab:gray",
    "tensor": "tab:blue",
    "evolution": "tab:orange",
    "reference": "tab:green",
}
SOLVES_PER_TASK, EXPONENT = 5.0, 1.2  # targets: solves <= 5 M, exponent <= 1.2
WALL_TARGETS = {30: 300.0, 50: 900.0}  # [s]
AHEAD = 0.013  # ahead of the non-tensor plan by more than this at M = 30 and 50


def load() -> str:
    return "load " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def reference_scenario(scenario, iterations: int, solves_per_task: float):
    """The scenario with the reference's larger budget (docstring)."""
    planner = scenario.planner
    ga = dataclasses.replace(
        planner.ga,
        population=200,
        generations=600,
        stall_generations=120,
        restart_stall_generations=60,
    )
    larger = dataclasses.replace(
        planner, max_iterations=iterations, solves_per_task=solves_per_task, ga=ga
    )
    return scenario.replace(planner=larger)


def plan_row(vehicle, tasks, method, planner) -> dict:
    before = planner.cache.solves
    started = time.perf_counter()
    plan = planner.plan()
    wall = time.perf_counter() - started
    return {
        "vehicle": vehicle,
        "tasks": tasks,
        "method": method,
        "skipped": False,
        "solves": plan.solves - before,
        "wall_s": wall,
        "iterations": plan.iterations,
        "fine_reward": plan.fine_reward,
        "success": plan.success,
        "sequence": plan.sequence,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "load": list(os.getloadavg()),
    }


def print_row(row: dict) -> None:
    if row["skipped"]:
        print(
            f"  {row['method']:<10} skipped: {row['expected_solves']} solves > budget "
            f"{row['budget']}",
            flush=True,
        )
        return
    m = row["tasks"]
    print(
        f"  {row['method']:<10} {row['solves']:>6d} solves ({row['solves'] / m:5.2f} M) "
        f"{row['wall_s']:8.1f} s {row['iterations']:>4d} it. fine reward "
        f"{row['fine_reward']:9.3f}  peak {row['peak_rss_mb']:.0f} MB  ({load()})"
        f"{'' if row['success'] else '  FAILED LEGS'}",
        flush=True,
    )


def run_size(vehicle: str, tasks: int, args) -> list[dict]:
    scenario, _ = random_layout(
        tasks=tasks, obstacles=args.obstacles, seed=args.seed, vehicle=vehicle
    )
    order = scenario.planner.order
    expected = exhaustive_chain_count(tasks, order)
    budget = args.budget if vehicle == "planar" else args.spatial_budget
    print(
        f"{vehicle} M = {tasks}: {scenario.name}; the exhaustive tensor (K = {order}) needs "
        f"{expected} solves + at most {tasks} fine legs"
        f"{'' if expected + tasks <= budget else f' (over --budget {budget}: skipped)'}; the "
        f"evolution at most {scenario.planner.solve_budget(tasks)} (its budget)",
        flush=True,
    )
    rows, workers = [], args.workers
    for method in ("nontensor", "evolution"):
        planner = MissionPlanner(scenario, method=method, progress=False, workers=workers)
        rows.append(plan_row(vehicle, tasks, method, planner))
        print_row(rows[-1])
        if method == "evolution":
            evolution_cache = planner.cache
    if expected + tasks <= budget:
        planner = MissionPlanner(scenario, method="tensor", progress=False, workers=workers)
        rows.append(plan_row(vehicle, tasks, "tensor", planner))
    else:
        rows.append(_skipped(vehicle, tasks, "tensor", expected, budget))
    print_row(rows[-1])
    if rows[-1]["skipped"] and args.reference:
        reference = reference_scenario(scenario, args.reference_iterations, args.reference_budget)
        planner = MissionPlanner(  # on the evolution's leg cache: its legs are not solved again
            reference, method="evolution", progress=False, cache=evolution_cache
        )
        rows.append(plan_row(vehicle, tasks, "reference", planner))
        print_row(rows[-1])
    if evolution_cache.executor is not None:
        evolution_cache.executor.close()
    return rows


def _skipped(vehicle, tasks, method, expected, budget) -> dict:
    return {
        "vehicle": vehicle,
        "tasks": tasks,
        "method": method,
        "skipped": True,
        "expected_solves": expected,
        "budget": budget,
    }


def fits(rows: list[dict]) -> dict:
    """Per vehicle and method, the exponents p of solves ~ c M^p and wall ~ c M^p (least squares
    in log-log over M >= 10, or over every size if fewer than two are >= 10)."""
    out = {}
    for vehicle in sorted({row["vehicle"] for row in rows}):
        for method in METHODS:
            done = [
                r
                for r in rows
                if (r["vehicle"], r["method"]) == (vehicle, method) and not r["skipped"]
            ]
            large = [r for r in done if r["tasks"] >= 10]
            done = large if len(large) >= 2 else done
            if len(done) < 2 or method == "reference":
                continue
            m = np.log([r["tasks"] for r in done])
            out[f"{vehicle}/{method}"] = {
                "sizes": [r["tasks"] for r in done],
                **{
                    key: float(np.polyfit(m, np.log([max(r[key], 1e-9) for r in done]), 1)[0])
                    for key in ("solves", "wall_s")
                },
            }
    return out


def find(rows, vehicle, tasks, method):
    for row in rows:
        if (row["vehicle"], row["tasks"], row["method"]) == (vehicle, tasks, method):
            return row
    return None


def print_summary(data: dict) -> bool:
    """Prints the tables, the fits and the targets; whether every target was met."""
    rows = data["rows"]
    for vehicle in ("planar", "spatial"):
        sizes = sorted({r["tasks"] for r in rows if r["vehicle"] == vehicle})
        if not sizes:
            continue
        print(f"\n{vehicle}")
        print(
            f"{'M':>4} {'nontensor':>10} {'evolution':>10} {'evo/M':>6} {'tensor':>18} "
            f"{'evo wall':>9} {'nt wall':>8} {'evo/nt':>8} {'evo/tensor':>10} "
            f"{'evo/reference':>13} {'peak MB':>8}"
        )
        for m in sizes:
            print(_summary_line(rows, vehicle, m))
        for name, fit in data["fits"].items():
            if name.startswith(vehicle + "/"):
                print(
                    f"fit {name:<20} over M = {fit['sizes']}: solves ~ M^{fit['solves']:.2f}, "
                    f"wall ~ M^{fit['wall_s']:.2f}"
                )
    return print_targets(data)


def _summary_line(rows, vehicle, m) -> str:
    nt, evo = find(rows, vehicle, m, "nontensor"), find(rows, vehicle, m, "evolution")
    tensor, ref = find(rows, vehicle, m, "tensor"), find(rows, vehicle, m, "reference")
    if tensor["skipped"]:
        tensor_cell = f"({tensor['expected_solves']} skipped)"
        versus = "-"
    else:
        tensor_cell = f"{tensor['solves']}"
        versus = f"{evo['fine_reward'] / tensor['fine_reward']:.4f}"
    best = max(r["fine_reward"] for r in (nt, evo, tensor, ref) if r and not r["skipped"])
    return (
        f"{m:>4} {nt['solves']:>10d} {evo['solves']:>10d} {evo['solves'] / m:>6.2f} "
        f"{tensor_cell:>18} {evo['wall_s']:>8.1f}s {nt['wall_s']:>7.1f}s "
        f"{evo['fine_reward'] / nt['fine_reward'] - 1:>+8.2%} {versus:>10} "
        f"{evo['fine_reward'] / best:>13.4f} {evo['peak_rss_mb']:>8.0f}"
    )


def print_targets(data: dict) -> bool:
    """Prints the planar targets, PASS or MISS; whether every one was met."""
    rows, ok = data["rows"], True
    evolution = [
        r
        for r in rows
        if (r["vehicle"], r["method"]) == ("planar", "evolution") and r["tasks"] >= 10
    ]
    if not evolution:
        return ok
    print("\ntargets (issue 15, planar):")
    worst = max(evolution, key=lambda r: r["solves"] / r["tasks"])
    ok &= check(
        f"evolution solves <= {SOLVES_PER_TASK:.0f} M at every M >= 10",
        all(r["solves"] <= SOLVES_PER_TASK * r["tasks"] for r in evolution),
        f"largest {worst['solves'] / worst['tasks']:.2f} M (M = {worst['tasks']})",
    )
    fit = data["fits"].get("planar/evolution")
    if fit:
        ok &= check(
            f"fitted exponent of solves <= {EXPONENT}",
            fit["solves"] <= EXPONENT,
            f"M^{fit['solves']:.2f}",
        )
    for m, limit in WALL_TARGETS.items():
        evo, nt = find(rows, "planar", m, "evolution"), find(rows, "planar", m, "nontensor")
        if evo is None:
            continue
        ahead = evo["fine_reward"] / nt["fine_reward"] - 1
        ok &= check(
            f"M = {m} plans in <= {limit / 60:.0f} min",
            evo["wall_s"] <= limit,
            f"{evo['wall_s']:.0f} s",
        )
        ok &= check(
            f"M = {m} ahead of the non-tensor plan by > {AHEAD:+.1%}",
            ahead > AHEAD,
            f"{ahead:+.2%}",
        )
    return ok


def plot(data: dict, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    vehicles = [v for v in ("planar", "spatial") if any(r["vehicle"] == v for r in data["rows"])]
    fig, axes = plt.subplots(len(vehicles), 2, figsize=(11, 4.3 * len(vehicles)), squeeze=False)
    for row_axes, vehicle in zip(axes, vehicles):
        rows = [r for r in data["rows"] if r["vehicle"] == vehicle and not r["skipped"]]
        sizes = np.array(sorted({r["tasks"] for r in data["rows"] if r["vehicle"] == vehicle}))
        for ax, key, label in zip(row_axes, ("solves", "wall_s"), ("solves", "wall time [s]")):
            for method in METHODS:
                done = [r for r in rows if r["method"] == method]
                if not done:
                    continue
                fit = data["fits"].get(f"{vehicle}/{method}", {}).get(key)
                name = method + (f" (~M^{fit:.2f})" if fit is not None else "")
                ax.loglog(
                    [r["tasks"] for r in done],
                    [r[key] for r in done],
                    "o-",
                    color=COLOURS[method],
                    label=name,
                )
            if key == "solves":
                ax.loglog(
                    sizes,
                    [exhaustive_chain_count(int(m), 2) for m in sizes],
                    "--",
                    color=COLOURS["tensor"],
                    alpha=0.6,
                    label="exhaustive tensor, counted",
                )
                ax.loglog(sizes, SOLVES_PER_TASK * sizes, ":", color="black", label="5 M")
            ax.set_xticks(sizes, [str(int(m)) for m in sizes])
            ax.minorticks_off()
            ax.set_xlabel("tasks M")
            ax.set_title(f"{vehicle}: {label}")
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=8)
    fig.suptitle(
        f"scaling on seeded random layouts ({data['obstacles']} obstacles, "
        f"seed {data['seed']}, {data['workers']} workers)"
    )
    fig.tight_layout()
    print(f"wrote {save_figure_atomic(fig, path)}")


def main(argv=None) -> int:
    parser = script_parser(__doc__)
    parser.add_argument(
        "--sizes",
        type=positive_int,
        nargs="*",
        default=[5, 10, 15, 20, 30, 40, 50],
        help="planar task counts (none: no planar series)",
    )
    parser.add_argument(
        "--spatial-sizes",
        type=positive_int,
        nargs="*",
        default=[5, 10, 15, 20],
        help="spatial task counts (none: no spatial series)",
    )
    parser.add_argument("--obstacles", type=non_negative_int, default=3)
    parser.add_argument("--seed", type=non_negative_int, default=0, help="every size's layout seed")
    parser.add_argument("--workers", type=positive_int, default=2, help="processes per planner")
    parser.add_argument(
        "--budget", type=non_negative_int, default=900, help="planar tensor solves (900)"
    )
    parser.add_argument(
        "--spatial-budget", type=non_negative_int, default=400, help="spatial (400)"
    )
    parser.add_argument(
        "--no-reference",
        dest="reference",
        action="store_false",
        help="no reference plan where the tensor is skipped",
    )
    parser.add_argument("--reference-iterations", type=positive_int, default=100)
    parser.add_argument(
        "--reference-budget", type=positive_float, default=20.0, help="solves per task"
    )
    parser.add_argument("--json", type=path_argument, help="write the measurements here")
    parser.add_argument(
        "--plot", type=path_argument, help="write the log-log figure here (PNG, PDF, ...)"
    )
    args = parser.parse_args(argv)
    if not args.sizes and not args.spatial_sizes:
        parser.error("--sizes and --spatial-sizes are both empty: nothing to measure")
    check_outputs({"--json": args.json, "--plot": args.plot}, figures=["--plot"])
    print(f"scaling benchmark, {args.workers} workers per planner, {load()}", flush=True)
    rows = []
    for vehicle, sizes in (("planar", args.sizes), ("spatial", args.spatial_sizes)):
        for tasks in sizes:
            rows += run_size(vehicle, tasks, args)
    data = {
        "sizes": args.sizes,
        "spatial_sizes": args.spatial_sizes,
        "obstacles": args.obstacles,
        "seed": args.seed,
        "workers": args.workers,
        "budget": args.budget,
        "spatial_budget": args.spatial_budget,
        "rows": rows,
        "fits": fits(rows),
    }
    ok = print_summary(data)
    print(f"finished, {load()}")
    if args.json:
        print(f"wrote {write_json_atomic(args.json, data)}")
    if args.plot:
        plot(data, args.plot)
    return exit_status(ok)


if __name__ == "__main__":
    sys.exit(run_script(main))
