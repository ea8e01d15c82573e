"""Tuning harness of the evolution: plans the tuning layouts with a leg store and prints the
distribution of evolution / exhaustive-tensor reward and solves (issue 15).

    python benchmarks/evolution_tuning.py --store /work/stores/NAME \\
        [--seeds 0-19] [--scenarios table1 debris3d] [--set optimism=1.5 candidates=1]
        [--reference out/ref.json] [--workers 1] [--json out/tuning.json] [--budgets 4 5 6]
        [--vehicle spatial --tasks 8] [--no-tensor --against out/before.json]

The tuning layouts are `mission scenario random --tasks 10 --obstacles 3 --seed S` (S in
--seeds) and the built-in scenarios named by --scenarios. Each is planned by the evolution with the
scenario's planner block overridden by --set (planner fields; `ga.FIELD=` for the GA's), and
compared with the exhaustive tensor's plan: read from --reference (a campaign JSON with the tensor
method, e.g. `mission campaign ... --methods tensor --out F`, or this script's own --json), else
planned here through the store (the first time, all of its 820+ legs are solved: compute it once
with a campaign under nice). With the store, every leg the evolution shares with the tensor (or
with an earlier run) is read, not solved, and still counts as a solve in the plan's figures, so
tuning iterations take minutes and the solve counts stay honest; wall times are only meaningful
with cold runs (--no-store in `mission plan`), not here.

With --budgets, a run with a large planner.solves_per_task also prints what each smaller budget
would have given: the best plan finished in the iterations that ended within that many solves.
It is an estimate: a run with the smaller budget also keeps the solves to finish its reserved
plan (docs/method.md 5.6), so it stops a little earlier and then finishes a plan; run it with
`--set solves_per_task=...` for the exact figure.

--vehicle spatial (with --tasks 8, as in the spatial campaigns) tunes on spatial layouts, whose
exhaustive tensors cost 10-15 minutes each: --no-tensor leaves the tensor out and compares each
layout's evolution reward with --against (an earlier run's --json, e.g. of the defaults), its
solves with the count of the tensor's (K+1)-chains, sum of M!/(M-k)! for k = 1..K+1 (400 at M = 8).

Never run it on the held-out layouts (seeds above 1000): those are for the generalisation
benchmark only.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np
from campaign import setting

from mission.cli.common import fail
from mission.cli.interrupts import run_script
from mission.execution.campaign import tensor_plans
from mission.legs.store import LegStore
from mission.planning.planner import MissionPlanner
from mission.reporting.files import write_json_atomic
from mission.scenario.layouts import random_layout
from mission.scenario.loading import load_scenario

HELD_OUT_FROM = 1000  # seeds from here on are never used for tuning


def seeds(text: str) -> list[int]:
    """ "0-19" or "0,3,5-7" -> the seeds."""
    out = []
    for part in text.split(","):
        low, _, high = part.partition("-")
        out.extend(range(int(low), int(high or low) + 1))
    if any(seed >= HELD_OUT_FROM for seed in out):
        fail(f"--seeds: seeds >= {HELD_OUT_FROM} are held out, never tuned on")
    return out


def overrides(pairs: list[str]) -> dict:
    """["optimism=1.5", "ga.population=50", "solver.warm_starts=false"] -> {"optimism": 1.5,
    "ga": {"population": 50}, "solver": {"warm_starts": False}}."""
    out: dict = {}
    for pair in pairs:
        key, parsed = setting(pair)
        if key.startswith(("ga.", "solver.")):
            block, _, name = key.partition(".")
            out.setdefault(block, {})[name] = parsed
        else:
            out[key] = parsed
    return out


def with_planner(scenario, changes: dict):
    if not changes:
        return scenario
    ga = dataclasses.replace(scenario.planner.ga, **changes.get("ga", {}))
    solver = dataclasses.replace(scenario.solver, **changes.get("solver", {}))
    fields = {k: v for k, v in changes.items() if k not in ("ga", "solver")}
    planner = dataclasses.replace(scenario.planner, ga=ga, **fields)
    return scenario.replace(planner=planner, solver=solver)


def tuning_scenarios(args) -> list[tuple[str, object]]:
    out = [
        (f"seed {s}", random_layout(tasks=args.tasks, obstacles=3, seed=s, vehicle=args.vehicle)[0])
        for s in seeds(args.seeds)
    ]
    return out + [(name, load_scenario(name)) for name in args.scenarios]


def reference(args, label: str, scenario, store) -> dict:
    """The exhaustive tensor's fine reward and solves on this layout (with --no-tensor: no
    reward, and the count of its (K+1)-chains)."""
    if args.no_tensor:
        m, k = len(scenario.tasks), scenario.planner.order
        return {"fine_reward": None, "solves": sum(math.perm(m, j) for j in range(1, k + 2))}
    for source in args.loaded:
        if label in source:
            return source[label]
    plan = MissionPlanner(
        scenario, method="tensor", progress=False, workers=args.workers, store=store
    ).plan()
    return {"fine_reward": plan.fine_reward, "solves": plan.solves}


def load_references(paths: list[str]) -> list[dict]:
    """Tensor figures by label from campaign JSONs (layout seed) or this script's JSON."""
    out = []
    for path in paths:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        if "layouts" in data:  # a campaign
            out.append({f"seed {seed}": plan for seed, plan in tensor_plans(data).items()})
        else:
            out.append({row["label"]: row["tensor"] for row in data["rows"]})
    return out


def against(path: str | None) -> dict[str, float]:
    """Fine rewards by label of an earlier run of this script (--json), or {}."""
    if not path:
        return {}
    rows = json.loads(Path(path).read_text(encoding="utf-8"))["rows"]
    return {row["label"]: row["fine_reward"] for row in rows}


def run(args) -> dict:
    changes = overrides(args.set)
    rows = []
    for label, scenario in tuning_scenarios(args):
        scenario = with_planner(scenario, changes)
        store = LegStore(args.store, scenario)
        tensor = reference(args, label, scenario, store)
        started = time.perf_counter()
        plan = MissionPlanner(
            scenario, method="evolution", progress=False, workers=args.workers, store=store
        ).plan()
        wall = time.perf_counter() - started
        stops = [r.stop for r in plan.history if getattr(r, "stop", "")]
        row = {
            "label": label,
            "tensor": {"fine_reward": tensor["fine_reward"], "solves": tensor["solves"]},
            "fine_reward": plan.fine_reward,
            "solves": plan.solves,
            "iterations": plan.iterations,
            "wall_s": wall,
            "stop": stops[-1] if stops else "",
            "reward_fraction": plan.fine_reward / tensor["fine_reward"]
            if tensor["fine_reward"]
            else None,
            "solves_fraction": plan.solves / tensor["solves"],
            "sequence": plan.sequence,
            # (cumulative solves, best fine reward so far) after each iteration: what a smaller
            # budget would have returned (`budget_table`)
            "curve": best_so_far(plan.history),
        }
        rows.append(row)
        if row["reward_fraction"] is None:  # --no-tensor
            before = args.against.get(label)
            change = f" ({plan.fine_reward / before:.4f} of before)" if before else ""
            reward = f"reward {plan.fine_reward:8.3f}{change}"
        else:
            reward = f"reward {100 * row['reward_fraction']:7.2f} %"
        print(
            f"{label:>10}: {reward}  solves "
            f"{plan.solves:4d} ({100 * row['solves_fraction']:5.1f} %)  iter {plan.iterations:3d}"
            f"  stop {row['stop'] or '-':>6}  wall {wall:6.1f} s",
            flush=True,
        )
    return {"overrides": changes, "rows": rows}


def best_so_far(history) -> list[list[float]]:
    """[[cumulative solves, best fine reward of the plans finished by then]] per iteration."""
    out, best = [], None
    for record in history:
        if record.fine_reward is not None:
            best = record.fine_reward if best is None else max(best, record.fine_reward)
        out.append([record.cumulative_solves, best])
    return out


def at_budget(row: dict, per_task: float) -> float | None:
    """The reward fraction the run would have had with planner.solves_per_task = per_task: the
    best plan finished in the iterations that ended within that many solves (the run with the
    smaller budget is this one stopped there, so this is its reward, or a little below when that
    run would have finished a plan inside its last iteration). None: no plan finished by then."""
    budget = math.ceil(per_task * len(row["sequence"]))
    best = [reward for solves, reward in row["curve"] if solves <= budget and reward is not None]
    return max(best) / row["tensor"]["fine_reward"] if best else None


def budget_table(data: dict, budgets: list[float]) -> str:
    """Per budget (solves per task): min / median reward fraction over the random layouts, the
    layouts below 0.99, and the median solves fraction."""
    rows = [r for r in data["rows"] if r["label"].startswith("seed") and r.get("curve")]
    lines = ["budget  min [%]  median [%]  below 99 %  unfinished  median solves [%]"]
    for per_task in budgets:
        fractions = [at_budget(r, per_task) for r in rows]
        done = [f for f in fractions if f is not None]
        used = [
            min(r["solves"], math.ceil(per_task * len(r["sequence"]))) / r["tensor"]["solves"]
            for r in rows
        ]
        lines.append(
            f"{per_task:6.1f}  {100 * min(done, default=0):7.2f}  "
            f"{100 * float(np.median(done)) if done else 0:10.2f}  "
            f"{sum(f < 0.99 for f in done):10d}  {len(fractions) - len(done):10d}  "
            f"{100 * float(np.median(used)):17.1f}"
        )
    return "\n".join(lines)


def summary(data: dict) -> str:
    rows = [r for r in data["rows"] if r["label"].startswith("seed")]
    lines = [f"overrides: {data['overrides'] or 'none (defaults)'}"]
    if rows and rows[0]["reward_fraction"] is None:  # --no-tensor
        solves = np.array([r["solves_fraction"] for r in rows])
        lines.append(
            f"random layouts ({len(rows)}): solves / the tensor's chains median "
            f"{100 * np.median(solves):.1f} %, max {100 * solves.max():.1f} %; solves median "
            f"{np.median([r['solves'] for r in rows]):.1f}"
        )
    elif rows:
        reward = np.array([r["reward_fraction"] for r in rows])
        solves = np.array([r["solves_fraction"] for r in rows])
        below = [
            f"{r['label']} ({100 * r['reward_fraction']:.2f} %)"
            for r in rows
            if r["reward_fraction"] < 0.99
        ]
        lines += [
            f"random layouts ({len(rows)}): evolution / tensor reward min {100 * reward.min():.2f} %, "
            f"median {100 * np.median(reward):.2f} %; below 99 %: {', '.join(below) or 'none'}",
            f"  solves / tensor median {100 * np.median(solves):.1f} %, max {100 * solves.max():.1f} %;"
            f" solves median {np.median([r['solves'] for r in rows]):.0f}",
        ]
    for r in data["rows"]:
        if r["label"].startswith("seed"):
            continue
        if r["reward_fraction"] is None:  # --no-tensor
            lines.append(f"{r['label']}: reward {r['fine_reward']:.3f}, solves {r['solves']}")
        else:
            lines.append(
                f"{r['label']}: reward {r['fine_reward']:.3f} ({100 * r['reward_fraction']:.2f} % "
                f"of the tensor's {r['tensor']['fine_reward']:.3f}), solves {r['solves']} "
                f"({100 * r['solves_fraction']:.1f} %)"
            )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", required=True, help="leg store folder (yours alone)")
    parser.add_argument("--seeds", default="0-19", help="random layout seeds (default 0-19)")
    parser.add_argument("--vehicle", choices=("planar", "spatial"), default="planar")
    parser.add_argument("--tasks", type=int, default=10, help="tasks per layout (default 10)")
    parser.add_argument(
        "--no-tensor", action="store_true", help="no tensor reference (see --against)"
    )
    parser.add_argument("--against", help="an earlier --json: each layout's reward against it")
    parser.add_argument("--scenarios", nargs="*", default=[], help="built-in scenarios too")
    parser.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE")
    parser.add_argument("--reference", nargs="*", default=[], help="JSONs with the tensor's plans")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--json", help="write the rows here")
    parser.add_argument(
        "--budgets",
        nargs="*",
        type=float,
        default=[],
        help="also print what these solves_per_task would have given (run with a larger one)",
    )
    args = parser.parse_args(argv)
    args.loaded = load_references(args.reference)
    args.against = against(args.against)
    data = run(args)
    if args.json:  # first: the runs are the expensive part, the summary only reads them
        write_json_atomic(args.json, data)
    print(summary(data))
    if args.budgets:
        print(budget_table(data, args.budgets))
    return 0


if __name__ == "__main__":
    raise SystemExit(run_script(main))
