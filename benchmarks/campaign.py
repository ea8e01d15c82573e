"""Campaign benchmark (issue 15): the three methods on seeded random layouts, the targets' figures.

    python benchmarks/campaign.py [--vehicle planar|spatial | --base B] [--tasks 10] [--obstacles 3]
        [--count 20] [--seed 0] [--planner-workers 2 | --dask local:2] [--speedup N]
        --out out/campaign.json [--plot P] [--reference R] [--set planner.FIELD=VALUE ...]

Runs (or resumes: layouts already in --out are not run again) the campaign without a leg store,
cold, K = 2, and prints, over the layouts finished:
    - per layout: evolution / exhaustive-tensor fine reward and solves, the three methods' walls
      and the evolution's wall over the non-tensor method's;
    - the distributions (min / median / max) and the layouts below 0.99 of the tensor;
    - with --speedup N: the first N layouts' evolution re-planned cold on 1 and on 2 local
      workers, one after the other, and the wall ratio (the worker speed-up);
    - the targets of issue 15 for the vehicle, PASS or MISS.
`--reference R` takes the exhaustive tensor's plans from the campaign JSON R (e.g. `mission
campaign --methods tensor --store S --out R`, computed once, with any executor) and runs only the
other two methods, cold, here. `--planner-workers 2` (the targets' setting) runs the layouts one after another, each planner on
2 local processes; `--dask local:2` runs two layouts side by side instead, each planner serial
(faster for a campaign, but the walls are then of one core each). `--set planner.FIELD=VALUE`
changes the planner block of every layout (e.g. `planner.batch_legs=2`); the campaign JSON
records it, so a campaign is never resumed with other settings. `--base B` draws the layouts for
the scenario B (a built-in name or a file: your own spacecraft and settings; `docs/method.md`,
section 13.1), the targets being its vehicle's. The targets assume `--planner-workers 2`: with
fewer the wall ratios are printed, with a note. The exit status is 1 when a target is missed
(benchmarks/arguments.py).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
from arguments import (
    check,
    check_outputs,
    dask_spec,
    exit_status,
    non_negative_int,
    path_argument,
    positive_int,
    script_parser,
)

from mission.cli.common import fail
from mission.cli.interrupts import run_script
from mission.errors import MissionError
from mission.execution.campaign import (
    CampaignSpec,
    layout_scenario,
    run_campaign,
    tensor_plans,
)
from mission.execution.campaign_summary import format_summary, plot_campaign
from mission.execution.executor import make_executor
from mission.planning.methods import METHODS
from mission.planning.planner import MissionPlanner
from mission.planning.tensors import exhaustive_chain_count
from mission.scenario.layout_base import load_layout_base
from mission.scenario.planner_block import Planner

TARGETS = {  # issue 15, K = 2, --workers 2
    "planar": {"every": 0.99, "median": 1.00, "solves": 0.08},
    "spatial": {"every": 0.99, "median": None, "solves": 0.10},
}
WALL_RATIO = 3.0  # evolution wall <= 3x the non-tensor method's (M = 10, cold)
SPEEDUP = 1.6  # evolution at least 1.6x shorter on 2 workers than on 1


def load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def ratios(data: dict) -> dict:
    """Per layout: evolution / tensor reward and solves, evolution / non-tensor wall."""
    rows = {"index": [], "reward": [], "solves": [], "wall": []}
    for lay in data["layouts"]:
        m = lay["methods"]
        rows["index"].append(lay["index"])
        if "tensor" in m and "evolution" in m:
            rows["reward"].append(m["evolution"]["fine_reward"] / m["tensor"]["fine_reward"])
            rows["solves"].append(m["evolution"]["solves"] / m["tensor"]["solves"])
        if "nontensor" in m and "evolution" in m:
            rows["wall"].append(m["evolution"]["wall_s"] / m["nontensor"]["wall_s"])
    return {key: np.array(value) for key, value in rows.items()}


def per_layout_table(data: dict) -> None:
    methods = [
        m for m in ("nontensor", "tensor", "evolution") if m in data["layouts"][0]["methods"]
    ]
    header = f"{'layout':>6} {'seed':>6} {'evo/tensor reward':>18} {'solves':>8} "
    header += "".join(f"{m + ' wall':>16}" for m in methods) + f"{'evo/nontensor wall':>20}"
    print(header)
    for lay in data["layouts"]:
        m = lay["methods"]
        reward = solves = wall = "-"
        if "tensor" in m and "evolution" in m:
            reward = f"{m['evolution']['fine_reward'] / m['tensor']['fine_reward']:.4f}"
            solves = f"{100 * m['evolution']['solves'] / m['tensor']['solves']:.1f} %"
        if "nontensor" in m and "evolution" in m:
            wall = f"{m['evolution']['wall_s'] / m['nontensor']['wall_s']:.2f}"
        walls = "".join(f"{m[name]['wall_s']:>14.1f} s" for name in methods)
        print(f"{lay['index']:>6} {lay['seed']:>6} {reward:>18} {solves:>8} {walls}{wall:>20}")


def distributions(values: np.ndarray, unit: str = "", digits: int = 4) -> str:
    if not values.size:
        return "-"
    low, middle, high = (
        f"{x:.{digits}f}{unit}" for x in (values.min(), np.median(values), values.max())
    )
    return f"min {low}, median {middle}, max {high}"


def targets(data: dict, vehicle: str, speedups: list[float]) -> bool:
    """Prints the targets, PASS or MISS; whether every one was met."""
    r, goal, ok = ratios(data), TARGETS[vehicle], True
    print(f"\ntargets (issue 15, {vehicle}), over {len(data['layouts'])} layouts:")
    if r["reward"].size:
        below = [int(i) for i, x in zip(r["index"], r["reward"]) if x < goal["every"]]
        ok &= check(
            f"evolution >= {goal['every']} of the tensor's fine reward on every layout",
            r["reward"].min() >= goal["every"],
            f"{distributions(r['reward'])}; layouts below {goal['every']}: {below or 'none'}",
        )
        if goal["median"] is not None:
            ok &= check(
                f"median >= {goal['median']:.2f}",
                np.median(r["reward"]) >= goal["median"],
                f"median {np.median(r['reward']):.4f}",
            )
        ok &= check(
            f"median solves <= {100 * goal['solves']:.0f} % of the tensor's",
            np.median(r["solves"]) <= goal["solves"],
            distributions(100 * r["solves"], " %", 1),
        )
    if r["wall"].size:
        ok &= check(
            f"evolution wall <= {WALL_RATIO:.0f}x the non-tensor method's (median)",
            np.median(r["wall"]) <= WALL_RATIO,
            distributions(r["wall"], "x", 2),
        )
    if speedups:
        ok &= check(
            f"evolution >= {SPEEDUP}x shorter on 2 workers than on 1",
            min(speedups) >= SPEEDUP,
            ", ".join(f"{x:.2f}x" for x in speedups),
        )
    return ok


def speedup(spec: CampaignSpec, count: int) -> list[float]:
    """The evolution of the first `count` layouts planned cold on 1 and 2 workers, alternating."""
    measured = []
    for index in range(min(count, spec.count)):
        scenario, walls = layout_scenario(spec, index), {}
        for workers in (1, 2):
            started = time.perf_counter()
            planner = MissionPlanner(scenario, method="evolution", progress=False, workers=workers)
            plan = planner.plan()
            walls[workers] = time.perf_counter() - started
        measured.append(walls[1] / walls[2])
        print(
            f"speed-up layout {index}: 1 worker {walls[1]:.1f} s, 2 workers {walls[2]:.1f} s "
            f"= {walls[1] / walls[2]:.2f}x ({plan.solves} solves; {load()})",
            flush=True,
        )
    return measured


def report(data: dict, vehicle: str, speedups: list[float]) -> bool:
    """Prints the campaign's tables and targets; whether every target was met."""
    print(format_summary(data))
    print()
    per_layout_table(data)
    print(model_errors(data))
    return targets(data, vehicle, speedups)


def model_errors(data: dict) -> str:
    """The evolution's learned model on the legs it predicted before solving them, pooled over
    the layouts by kind: legs, TOA mean absolute error, and the shares within one and two of the
    model's standard deviations."""
    lines = ["\nlearned model, online (held-out) errors over the layouts:"]
    for kind in ("learned", "context"):
        rows = [
            lay["methods"]["evolution"]["model_error"][kind]
            for lay in data["layouts"]
            if kind in lay["methods"].get("evolution", {}).get("model_error", {})
        ]
        legs = np.array([r["legs"] for r in rows], float)
        if not legs.sum():
            continue
        pooled = {
            key: float(np.dot(legs, [r[key] for r in rows]) / legs.sum())
            for key in ("toa_mae", "within_1_sigma", "within_2_sigma")
        }
        lines.append(
            f"  {kind:>8}: {int(legs.sum())} legs, TOA error {pooled['toa_mae']:.3f} s (mean abs), "
            f"{100 * pooled['within_1_sigma']:.0f} % within 1 sigma, "
            f"{100 * pooled['within_2_sigma']:.0f} % within 2"
        )
    return "\n".join(lines) if len(lines) > 1 else ""


def main(argv=None) -> int:
    parser = script_parser(__doc__)
    add_arguments(parser)
    args = parser.parse_args(argv)
    check_outputs({"--out": args.out, "--plot": args.plot}, figures=["--plot"])
    base = None
    if args.base is not None:
        try:  # a base that does not load, in one line
            base = load_layout_base(args.base)
        except MissionError as error:
            fail(f"--base: {error}")
    overrides = planner_overrides(args.set, args.reference)
    try:  # a --vehicle that is not the base's, in one line
        spec = CampaignSpec(
            tasks=args.tasks,
            obstacles=args.obstacles,
            count=args.count,
            seed=args.seed,
            vehicle=args.vehicle,
            base=base,
            overrides=overrides,
        )
    except MissionError as error:
        fail(str(error))  # (the layout's messages name their flag: --vehicle, --tasks, ...)
    try:  # the overrides validated up front, with the scenario's one-line errors
        first = layout_scenario(spec, 0)
    except MissionError as error:
        fail(f"{'--set: ' if args.set else ''}{error}")
    print(f"campaign benchmark: {spec.header()}, {load()}", flush=True)
    tensors = read_reference(args.reference, spec) if args.reference else None
    print(expected_solves(spec, first, tensors is None), flush=True)
    data = run(spec, args, tensors)
    speedups = speedup(spec, args.speedup) if args.speedup else []
    print(f"finished, {load()}")
    if args.dask is None and args.planner_workers < 2:
        print("(the targets assume --planner-workers 2; these walls are of 1 worker each)")
    ok = report(data, spec.vehicle, speedups)
    if args.plot:
        print(f"wrote {plot_campaign(data, args.plot)}")
    return exit_status(ok)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--vehicle", choices=tuple(TARGETS), help="default planar, or the base's")
    parser.add_argument("--base", metavar="NAME|PATH", help="draw the layouts for this scenario")
    parser.add_argument("--tasks", type=positive_int, default=10, help="tasks per layout (10)")
    parser.add_argument(
        "--obstacles", type=non_negative_int, default=3, help="obstacles per layout (3)"
    )
    parser.add_argument("--count", type=positive_int, default=20, help="layouts (20)")
    parser.add_argument(
        "--seed", type=non_negative_int, default=0, help="layout i has seed SEED + i (0)"
    )
    parser.add_argument(
        "--planner-workers",
        type=positive_int,
        default=1,
        help="local processes of each planner, the layouts one after another (1; the targets: 2)",
    )
    parser.add_argument(
        "--dask", type=dask_spec, help="run the layouts on Dask (local, local:N, tcp://HOST:PORT)"
    )
    parser.add_argument(
        "--speedup",
        type=non_negative_int,
        default=0,
        metavar="N",
        help="re-plan the first N layouts' evolution on 1 and 2 workers (the speed-up)",
    )
    parser.add_argument(
        "--out", required=True, type=path_argument, help="campaign JSON (resumed if present)"
    )
    parser.add_argument("--plot", type=path_argument, help="box plots (PNG, PDF, SVG, ...)")
    parser.add_argument("--reference", help="campaign JSON with the tensor's plans (not re-run)")
    parser.add_argument(
        "--set",
        nargs="*",
        default=[],
        metavar="planner.FIELD=VALUE",
        help="change a planner field of every layout",
    )


def expected_solves(spec: CampaignSpec, scenario, with_tensor: bool) -> str:
    """What the campaign will solve at most, before it starts (the layouts already in --out are
    not solved again): per layout the tensor's entries and fine legs, and the evolution's
    budget."""
    tasks, planner = spec.tasks, scenario.planner
    tensor = exhaustive_chain_count(tasks, planner.order) + tasks if with_tensor else 0
    per_layout = tasks + tensor + planner.solve_budget(tasks)
    return (
        f"at most {per_layout} solves per layout (non-tensor {tasks}"
        + (f", tensor {tensor}" if with_tensor else ", tensor from --reference")
        + f", evolution {planner.solve_budget(tasks)}), {per_layout * spec.count} for "
        f"{spec.count} layouts"
    )


def setting(pair: str) -> tuple[str, object]:
    """ "KEY=VALUE" -> (KEY, VALUE), VALUE read as JSON where it looks like a number, a list, an
    object, true, false or null, else kept as text (the --set of this and the tuning benchmark)."""
    key, _, value = pair.partition("=")
    if not value or value[0] not in "0123456789-[{tfn":
        return key, value
    try:
        return key, json.loads(value)
    except ValueError:  # 5-3, nan, [1,: looks like JSON, is none
        fail(f"--set {pair}: {value!r} is no number, list, object, true, false or null")


def planner_overrides(pairs: list[str], reference: str | None) -> dict:
    """["planner.batch_legs=2"] -> {"planner": {"batch_legs": 2}}; exits with one line on a pair
    that is not a planner field, or on planner.order with --reference (the reference's tensor
    is of the default order)."""
    fields = {f.name for f in dataclasses.fields(Planner)} - {"ga"}
    out = {}
    for pair in pairs:
        key, value = setting(pair)
        block, _, name = key.partition(".")
        if block != "planner" or name not in fields or "=" not in pair or value == "":
            fail(
                f"--set {pair}: expected planner.FIELD=VALUE, FIELD one of {', '.join(sorted(fields))}"
            )
        if name == "order" and reference:
            fail(f"--set {pair}: --reference holds the tensor of the default order")
        out[name] = value
    return {"planner": out} if out else {}


def run(spec: CampaignSpec, args, tensors: dict | None = None) -> dict:
    """The campaign (resumed from args.out); with `tensors` (the reference's plans,
    `read_reference`), the methods other than the tensor, and the tensor's plans from them."""
    if tensors is not None:
        spec = dataclasses.replace(spec, methods=tuple(m for m in spec.methods if m != "tensor"))
    executor = make_executor(dask=args.dask) if args.dask else None
    try:
        data = run_campaign(
            spec, args.out, executor=executor, progress=True, planner_workers=args.planner_workers
        )
    finally:
        if executor is not None:
            executor.close()
    return data if tensors is None else with_reference(data, tensors)


def read_reference(path: str, spec: CampaignSpec, flag: str = "--reference") -> dict[int, dict]:
    """The exhaustive tensor's plan of each layout of `spec`, by seed, from the campaign JSON at
    `path` (e.g. `mission campaign --methods tensor --store S --out PATH`: the tensor is the
    expensive reference, its wall is no target, and a leg store serves it as well as a cold run).
    Exits with one line, before anything runs, when the reference is another campaign's or
    lacks a layout."""
    try:
        ref = json.loads(Path(path).read_text(encoding="utf-8"))
        tensors, header = tensor_plans(ref), ref["campaign"]
    except (OSError, ValueError, KeyError, TypeError) as error:
        fail(f"{flag} {path}: not a campaign with the tensor method ({error})")
    check_same_layouts(flag, path, header, spec.header())
    missing = [spec.seed + i for i in range(spec.count) if spec.seed + i not in tensors]
    if missing:
        fail(f"{flag} {path}: no tensor plan for the layouts of seeds {missing}")
    return tensors


LAYOUT_KEYS = ("vehicle", "tasks", "obstacles", "base")  # what a campaign's layouts are drawn from


def check_same_layouts(flag: str, path: str, header, mine: dict) -> None:
    """Exits with one line when the header read from `path` (a campaign's, or the tuning
    harness's) is of other layouts than `mine` (the LAYOUT_KEYS; no base on either: both None),
    or was planned at another order than the default (its tensor is then of another order)."""
    if not isinstance(header, dict):
        fail(f"{flag} {path}: its header is not a campaign's")
    for key in LAYOUT_KEYS:
        if header.get(key) != mine.get(key):
            fail(f"{flag} {path}: {key} {header.get(key)!r}, not {mine.get(key)!r}")
    order = ((header.get("overrides") or {}).get("planner") or {}).get("order")
    if order is not None:
        fail(f"{flag} {path}: planned at planner.order {order}, not the default order")


def with_reference(data: dict, tensors: dict[int, dict]) -> dict:
    """`data`'s layouts with the exhaustive tensor's plan of each from `tensors` (by seed)."""
    for lay in data["layouts"]:
        methods = {**lay["methods"], "tensor": tensors[lay["seed"]]}
        lay["methods"] = {m: methods[m] for m in METHODS if m in methods}
    return data


if __name__ == "__main__":
    sys.exit(run_script(main))
