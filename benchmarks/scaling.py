"""Scaling study: solves and wall time of the planning methods against the number of tasks M.

    python benchmarks/scaling.py [--sizes 5 10 15 20 30] [--obstacles 3] [--seed 0]
                                 [--budget 900] [--json out/scaling.json] [--plot out/scaling.png]

Each M is a seeded random layout (`mission scenario random --tasks M --obstacles 3 --seed S`).
Non-tensor and evolution run at every M; the exhaustive tensor only where its solve count, known
before it starts (every chain of up to K + 1 distinct tasks, plus the fine legs), is within
`--budget`: the others are listed as skipped with their count. Solves are in this process, one
after another, with no leg store (every leg is solved). The fitted exponent p of solves ~ M^p and
wall ~ M^p is a least-squares line in log-log; the plot shows the points and the fits.

Target (issue 9): evolution solves grow at most linearly in M, <= 6 M up to M = 30.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from mission.planning.planner import MissionPlanner
from mission.reporting.files import atomic_path, write_json_atomic
from mission.scenario.layouts import random_layout

METHODS = ("nontensor", "evolution", "tensor")
COLOURS = {"nontensor": "tab:gray", "tensor": "tab:blue", "evolution": "tab:orange"}


def tensor_solves(tasks: int, order: int) -> int:
    """Legs the exhaustive tensor solves before fine planning: chains of 1..K+1 distinct tasks."""
    return sum(math.perm(tasks, length) for length in range(1, order + 2))


def run(args) -> dict:
    rows = []
    for tasks in args.sizes:
        scenario, _ = random_layout(tasks=tasks, obstacles=args.obstacles, seed=args.seed)
        order = scenario.planner.order
        expected = tensor_solves(tasks, order)
        print(
            f"M = {tasks}: {scenario.name}; exhaustive tensor (K = {order}) needs {expected} "
            f"solves + fine legs",
            flush=True,
        )
        for method in METHODS:
            if method == "tensor" and expected > args.budget:
                print(f"  tensor     skipped: {expected} solves > budget {args.budget}", flush=True)
                rows.append(
                    {"tasks": tasks, "method": method, "skipped": True, "expected_solves": expected}
                )
                continue
            started = time.perf_counter()
            plan = MissionPlanner(scenario, method=method, progress=False).plan()
            wall = time.perf_counter() - started
            rows.append(
                {
                    "tasks": tasks,
                    "method": method,
                    "skipped": False,
                    "solves": plan.solves,
                    "wall_s": wall,
                    "iterations": plan.iterations,
                    "fine_reward": plan.fine_reward,
                    "success": plan.success,
                    "expected_solves": expected if method == "tensor" else None,
                }
            )
            print(
                f"  {method:<10} {plan.solves:>6d} solves ({plan.solves / tasks:5.2f} M)  "
                f"{wall:8.1f} s  {plan.iterations:>3d} iterations  fine reward "
                f"{plan.fine_reward:9.3f}{'' if plan.success else '  FAILED LEGS'}",
                flush=True,
            )
    return {
        "sizes": list(args.sizes),
        "obstacles": args.obstacles,
        "seed": args.seed,
        "budget": args.budget,
        "rows": rows,
        "fits": fits(rows),
    }


def fits(rows: list[dict]) -> dict:
    """Per method, the exponents p of solves ~ c M^p and wall ~ c M^p (least squares, log-log)."""
    out = {}
    for method in METHODS:
        done = [row for row in rows if row["method"] == method and not row["skipped"]]
        if len(done) < 2:
            continue
        m = np.log([row["tasks"] for row in done])
        out[method] = {
            key: float(np.polyfit(m, np.log([row[key] for row in done]), 1)[0])
            for key in ("solves", "wall_s")
        }
    return out


def print_summary(data: dict) -> None:
    print("\nM      " + "".join(f"{method + ' solves':>18}{'wall [s]':>10}" for method in METHODS))
    for tasks in data["sizes"]:
        cells = []
        for method in METHODS:
            (row,) = [r for r in data["rows"] if r["tasks"] == tasks and r["method"] == method]
            if row["skipped"]:
                cells.append(f"{'(' + str(row['expected_solves']) + ' skipped)':>18}{'-':>10}")
            else:
                cells.append(f"{row['solves']:>18d}{row['wall_s']:>10.1f}")
        print(f"{tasks:<7}" + "".join(cells))
    for method, fit in data["fits"].items():
        print(f"fit {method:<10} solves ~ M^{fit['solves']:.2f}, wall ~ M^{fit['wall_s']:.2f}")
    evolution = [r for r in data["rows"] if r["method"] == "evolution"]
    worst = max(r["solves"] / r["tasks"] for r in evolution)
    ok = all(r["solves"] <= 6 * r["tasks"] for r in evolution)
    print(
        f"\ntarget: evolution solves <= 6 M at every M: [{'PASS' if ok else 'MISS'}] "
        f"(largest {worst:.2f} M)"
    )
    affordable = [r["tasks"] for r in data["rows"] if r["method"] == "tensor" and not r["skipped"]]
    skipped = [
        (r["tasks"], r["expected_solves"])
        for r in data["rows"]
        if r["method"] == "tensor" and r["skipped"]
    ]
    tensor = [r for r in data["rows"] if r["method"] == "tensor" and not r["skipped"]]
    per_leg = sum(r["wall_s"] for r in tensor) / max(1, sum(r["solves"] for r in tensor))
    print(
        f"exhaustive tensor within the budget of {data['budget']} solves at M = "
        f"{', '.join(map(str, affordable)) or 'none'}; beyond it"
        + (f" (at the {per_leg:.2f} s per solve it took here)" if tensor else "")
        + ": "
        + ", ".join(
            f"M = {m} needs {n} solves" + (f", about {n * per_leg / 3600:.1f} h" if tensor else "")
            for m, n in skipped
        )
    )


def plot(data: dict, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.3), constrained_layout=True)
    sizes = np.array(data["sizes"], dtype=float)
    for ax, key, label in (
        (axes[0], "solves", "trajectory solves"),
        (axes[1], "wall_s", "planning wall time [s]"),
    ):
        for method in METHODS:
            done = [r for r in data["rows"] if r["method"] == method and not r["skipped"]]
            if not done:
                continue
            m = np.array([r["tasks"] for r in done], dtype=float)
            y = np.array([r[key] for r in done], dtype=float)
            fit = data["fits"].get(method, {}).get(key)
            name = method + (f" (~M^{fit:.2f})" if fit is not None else "")
            ax.loglog(m, y, "o-", color=COLOURS[method], label=name)
        if key == "solves":
            expected = [tensor_solves(int(m), 2) for m in sizes]
            ax.loglog(
                sizes,
                expected,
                "--",
                color=COLOURS["tensor"],
                alpha=0.6,
                label="exhaustive tensor, counted (K = 2)",
            )
            ax.loglog(sizes, 6 * sizes, ":", color="black", label="6 M")
            ax.axhline(data["budget"], color="tab:red", lw=0.8, label=f"budget {data['budget']}")
        ax.set_xticks(sizes, [str(int(m)) for m in sizes])
        ax.minorticks_off()
        ax.set_xlabel("tasks M")
        ax.set_title(label)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.suptitle(
        f"scaling on seeded random layouts ({data['obstacles']} obstacles, seed {data['seed']})"
    )
    try:
        with atomic_path(path) as temporary:
            fig.savefig(temporary, dpi=110, format="png")
    finally:
        plt.close(fig)
    print(f"wrote {path}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[5, 10, 15, 20, 30])
    parser.add_argument("--obstacles", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--budget",
        type=int,
        default=900,
        help="largest exhaustive-tensor solve count run (default 900)",
    )
    parser.add_argument("--json", help="write the measurements here")
    parser.add_argument("--plot", help="write the log-log figure here (PNG)")
    args = parser.parse_args(argv)
    data = run(args)
    print_summary(data)
    if args.json:
        print(f"wrote {write_json_atomic(args.json, data)}")
    if args.plot:
        plot(data, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
