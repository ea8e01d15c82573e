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

import dataclasses
import json
import math
import re
import time
from pathlib import Path

import numpy as np
from arguments import (
    check_outputs,
    input_files,
    path_argument,
    positive_float,
    positive_int,
    script_parser,
)
from campaign import check_same_layouts, setting

from mission.cli.common import ensure_store_folder, fail
from mission.cli.interrupts import run_script
from mission.errors import MissionError
from mission.execution.campaign import tensor_plans
from mission.legs.store import LegStore
from mission.planning.planner import MissionPlanner
from mission.reporting.files import write_json_atomic
from mission.scenario.layouts import random_layout
from mission.scenario.loading import load_scenario
from mission.scenario.planner_block import GeneticAlgorithm, Planner
from mission.scenario.types import Solver

HELD_OUT_FROM = 1000  # seeds from here on are never used for tuning
LAYOUT_OBSTACLES = 3  # every tuning layout's


def seeds(text: str) -> list[int]:
    """ "0-19" or "0,3,5-7" -> the seeds (one line naming --seeds for anything else)."""
    out = []
    for part in text.split(","):
        match = re.fullmatch(r"(\d+)(?:-(\d+))?", part.strip())
        if match is None:
            fail(f"--seeds {text}: expected seeds and ranges such as 0-19 or 0,3,5-7, got {part!r}")
        low, high = int(match[1]), int(match[2] or match[1])
        if high < low:
            fail(f"--seeds {text}: the range {part} is empty (its end is below its start)")
        out.extend(range(low, high + 1))
    if any(seed >= HELD_OUT_FROM for seed in out):
        fail(f"--seeds: seeds >= {HELD_OUT_FROM} are held out, never tuned on")
    return out


BLOCKS = {
    "ga": GeneticAlgorithm,
    "solver": Solver,
}  # `--set BLOCK.FIELD=`; a bare FIELD is the planner's


def overrides(pairs: list[str]) -> dict:
    """["optimism=1.5", "ga.population=50", "solver.warm_starts=false"] -> {"optimism": 1.5,
    "ga": {"population": 50}, "solver": {"warm_starts": False}}; one line naming the pair for a
    field that is none of these blocks'."""
    out: dict = {}
    planner_fields = {f.name for f in dataclasses.fields(Planner)} - {"ga"}
    for pair in pairs:
        key, parsed = setting(pair)
        block, _, name = key.rpartition(".")
        fields = (
            planner_fields
            if not block
            else {f.name for f in dataclasses.fields(BLOCKS.get(block, Planner))}
        )
        if "=" not in pair or (block and block not in BLOCKS) or name not in fields:
            fail(
                f"--set {pair}: expected FIELD=VALUE (a planner field), ga.FIELD=VALUE or "
                "solver.FIELD=VALUE"
            )
        if block:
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
    """(label, scenario) of every tuning layout and named scenario, with --set applied: all
    drawn, loaded and checked before any is planned."""
    out = [
        (
            f"seed {s}",
            random_layout(
                tasks=args.tasks, obstacles=LAYOUT_OBSTACLES, seed=s, vehicle=args.vehicle
            )[0],
        )
        for s in args.seed_list
    ]
    out += [(name, load_scenario(name)) for name in args.scenarios]
    try:
        return [(label, with_planner(scenario, args.changes)) for label, scenario in out]
    except (MissionError, TypeError, ValueError) as error:
        fail(f"--set: {' '.join(str(error).split())}")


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


def layouts_header(args) -> dict:
    """What the random layouts of this run are: a reference must be of the same."""
    return {"vehicle": args.vehicle, "tasks": args.tasks, "obstacles": LAYOUT_OBSTACLES}


def _read(flag: str, path: str) -> dict:
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        fail(f"{flag} {path}: cannot be read as JSON ({error})")
    if not isinstance(data, dict):
        fail(f"{flag} {path}: not a campaign or this script's --json")
    return data


def _same_layouts(flag: str, path: str, header: dict | None, args) -> None:
    """Refuses a reference of other layouts than this run's (`campaign.check_same_layouts`); a
    file of this script without the header, written before it existed, is taken as it is."""
    if header is not None:
        check_same_layouts(flag, path, header, layouts_header(args))


def load_references(paths: list[str], args) -> list[dict]:
    """Tensor figures by label from campaign JSONs (layout seed) or this script's JSON, each
    of the same layouts as this run's."""
    out = []
    for path in paths:
        data = _read("--reference", path)
        try:
            if "layouts" in data and "campaign" in data:  # a campaign
                _same_layouts("--reference", path, data["campaign"], args)
                out.append({f"seed {seed}": plan for seed, plan in tensor_plans(data).items()})
            else:
                _same_layouts("--reference", path, data.get("layouts"), args)
                out.append({row["label"]: row["tensor"] for row in data["rows"]})
        except (KeyError, TypeError, ValueError) as error:
            fail(
                f"--reference {path}: not a campaign with the tensor method or this script's "
                f"--json ({type(error).__name__}: {error})"
            )
    return out


def against(path: str | None, args) -> dict[str, float]:
    """Fine rewards by label of an earlier run of this script (--json), or {}."""
    if not path:
        return {}
    data = _read("--against", path)
    if "rows" not in data:
        fail(f"--against {path}: not this script's --json (no rows)")
    _same_layouts("--against", path, data.get("layouts"), args)
    try:
        return {row["label"]: row["fine_reward"] for row in data["rows"]}
    except (KeyError, TypeError) as error:
        fail(f"--against {path}: not this script's --json ({type(error).__name__}: {error})")


def run(args, scenarios) -> dict:
    rows = []
    for label, scenario in scenarios:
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
    return {"overrides": args.changes, "layouts": layouts_header(args), "rows": rows}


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
    parser = script_parser(__doc__)
    parser.add_argument("--store", required=True, help="leg store folder (yours alone)")
    parser.add_argument("--seeds", default="0-19", help="random layout seeds (default 0-19)")
    parser.add_argument("--vehicle", choices=("planar", "spatial"), default="planar")
    parser.add_argument(
        "--tasks", type=positive_int, default=10, help="tasks per layout (default 10)"
    )
    parser.add_argument(
        "--no-tensor", action="store_true", help="no tensor reference (see --against)"
    )
    parser.add_argument("--against", help="an earlier --json: each layout's reward against it")
    parser.add_argument("--scenarios", nargs="*", default=[], help="built-in scenarios too")
    parser.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE")
    parser.add_argument("--reference", nargs="*", default=[], help="JSONs with the tensor's plans")
    parser.add_argument("--workers", type=positive_int, default=1)
    parser.add_argument("--json", type=path_argument, help="write the rows here")
    parser.add_argument(
        "--budgets",
        nargs="*",
        type=positive_float,
        default=[],
        help="also print what these solves_per_task would have given (run with a larger one)",
    )
    args = parser.parse_args(argv)
    if args.no_tensor and args.budgets:
        parser.error("--budgets compares with the tensor's rewards: leave out --no-tensor")
    inputs = input_files(against=args.against, reference=args.reference, scenarios=args.scenarios)
    check_outputs({"--json": args.json}, inputs=inputs)
    ensure_store_folder(args.store)
    args.seed_list, args.changes = seeds(args.seeds), overrides(args.set)
    args.loaded = load_references(args.reference, args)
    args.against = against(args.against, args)
    data = run(args, tuning_scenarios(args))
    if args.json:  # first: the runs are the expensive part, the summary only reads them
        write_json_atomic(args.json, data)
    print(summary(data))
    if args.budgets:
        print(budget_table(data, args.budgets))
    return 0


if __name__ == "__main__":
    raise SystemExit(run_script(main))
