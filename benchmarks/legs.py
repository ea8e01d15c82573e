"""Benchmark of the leg solver on the order-1 legs of a scenario (docs/method.md, section 14).

The order-1 legs: start -> m for every task m, then from each of those arrival states to every
other task (10 + 90 = 100 legs for table1 and debris3d), solved one after another through a leg
cache (no store), with the scenario's `solver.warm_starts` (off by default: every leg from the
cold guesses, as the planner's legs are; `--warm-starts` starts each leg from the nearest leg
solved before it). Every leg is verified by the solver against the plant (mission.legs.check)
and refined where it misses; the benchmark re-checks each successful leg from its plain record.
Prints successes, checks passed, refinements, warm starts, median / p90 / max wall and CPU time
per leg, median IPOPT iterations, mean TOA, and the agreement of the costs with tight-tolerance
re-solves (tol 1e-8, acceptable termination off) of a deterministic subset of the legs. One
progress line per leg goes to stderr.

    python benchmarks/legs.py --scenario table1 --json out/legs-bench.json
    python benchmarks/legs.py --scenario debris3d --transcription radau
    python benchmarks/legs.py --scenario debris3d --compare      # both transcriptions, side by side
    python benchmarks/legs.py --solver knots=21 --warm-starts  # measure a variant

`--compare` solves the legs in Hermite-Simpson, then in Radau (each chain from its own arrivals)
and prints the side-by-side table: successes, checks, iterations, wall, and the cost and TOA
differences (median, max, legs beyond 1 %, each of those listed).

Wall times are of this process on a shared machine: compare runs by their medians, in one
sitting, and quote the load average.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import sys
import time

import numpy as np
from arguments import (
    check_outputs,
    exit_status,
    input_files,
    non_negative_int,
    path_argument,
    script_parser,
)

from mission.cli.interrupts import run_script
from mission.legs.cache import LegCache
from mission.legs.check import LegChecker
from mission.legs.solver import TransferSolver
from mission.reporting.files import write_json_atomic
from mission.scenario.loading import load_scenario
from mission.scenario.types import Solver
from mission.scenario.validation import TRANSCRIPTIONS

# Tight re-solves: tol 1e-8 with acceptable-point termination off (acceptable_iter never reached),
# one attempt, no warm start. With its quasi-Newton Hessian IPOPT usually cannot push the dual
# error to 1e-8 and ends "Error_in_step_computation" or similar after ~500-3000 iterations; the
# point it stops at is still far more converged than a production solve, so its cost is used once
# the independent check passes it instead of trusting the status. Two tight solves per leg: from
# the same first guess as the production solve, and from the production solution itself; the
# reference is the lower-cost one that passes (the same local optimum, polished further).
TIGHT = {
    "tol": 1e-8,
    "acceptable_tol": 1e-6,
    "acceptable_iter": 1_000_000,
    "max_iter": 3000,
    "attempts": 1,
}
BEYOND = 0.01  # a cost difference between transcriptions above this is listed and explained


def main(argv=None) -> int:
    args = _parse(argv)
    check_outputs({"--json": args.json}, inputs=input_files(scenario=args.scenario))
    scenario = load_scenario(args.scenario)
    overrides = dict(args.solver)
    if args.warm_starts is not None:
        overrides["warm_starts"] = args.warm_starts
    if args.transcription:
        overrides["transcription"] = args.transcription
    scenario = scenario.replace(solver=dataclasses.replace(scenario.solver, **overrides))
    names = TRANSCRIPTIONS if args.compare else (scenario.solver.transcription,)
    runs = {}
    for name in names:
        variant = scenario.replace(solver=dataclasses.replace(scenario.solver, transcription=name))
        runs[name] = run(variant, args)
        print_summary(variant, runs[name]["summary"], args)
    if args.compare:
        print_comparison(scenario, runs)
    if args.json:
        report = {
            "scenario": scenario.name,
            "machine": platform.platform(),
            "runs": runs,
            **({"comparison": compare(runs)} if args.compare else {}),
        }
        print(f"wrote {write_json_atomic(args.json, report)}")
    ok = all(r["summary"]["passed"] == r["summary"]["legs"] for r in runs.values())
    return exit_status(ok)


def _parse(argv):
    parser = script_parser(__doc__)
    parser.add_argument("--scenario", default="table1", help="built-in name or YAML path")
    parser.add_argument(
        "--json", metavar="PATH", type=path_argument, help="write per-leg results and the summary"
    )
    parser.add_argument("--transcription", choices=TRANSCRIPTIONS, help="the scenario's if absent")
    parser.add_argument("--compare", action="store_true", help="both transcriptions side by side")
    parser.add_argument(
        "--tight",
        type=non_negative_int,
        default=20,
        metavar="N",
        help="legs re-solved at tight tolerance (every k-th leg; 0 = none)",
    )
    parser.add_argument(
        "--warm-starts",
        action=argparse.BooleanOptionalAction,
        help="start each leg from the nearest solved one (default: the scenario's solver.warm_starts)",
    )
    parser.add_argument(
        "--solver",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        type=_key_value,
        help="override a field of the scenario's solver settings",
    )
    args = parser.parse_args(argv)
    args.solver = dict(args.solver)
    return args


def _key_value(text: str):
    """`--solver KEY=VALUE`: a field of the solver block and a value of its type (argparse
    prints a wrong one as one line)."""
    key, _, value = text.partition("=")
    fields = [f.name for f in dataclasses.fields(Solver)]
    if key not in fields:
        raise argparse.ArgumentTypeError(f"{key!r} is no solver field ({', '.join(fields)})")
    kind = type(getattr(Solver(), key))
    if kind is bool:
        words = {"1": True, "true": True, "yes": True, "0": False, "false": False, "no": False}
        if value.lower() not in words:
            raise argparse.ArgumentTypeError(f"{key}: expected true or false, got {value!r}")
        return key, words[value.lower()]
    try:
        return key, kind(value)
    except ValueError:
        wanted = {int: "an integer", float: "a number"}.get(kind, f"a {kind.__name__}")
        raise argparse.ArgumentTypeError(f"{key}: expected {wanted}, got {value!r}") from None


def run(scenario, args) -> dict:
    started = time.perf_counter()
    legs, cpu = solve_order1(scenario)
    rechecked = recheck(scenario, legs)
    checks = tight_checks(scenario, legs, args.tight)
    summary = summarise(legs, cpu, rechecked, checks)
    summary["total_wall_s"] = time.perf_counter() - started
    return {
        "solver": dataclasses.asdict(scenario.solver),
        "summary": summary,
        "legs": [_record(key, leg, cpu[key]) for key, leg in legs.items()],
        "tight_checks": checks,
    }


def solve_order1(scenario):
    """({(from, to): LegResult}, {(from, to): CPU s}) for start -> m, then m's arrival -> n, in a
    fixed order, through one leg cache (so the warm starts are the planner's)."""
    cache = LegCache(scenario, TransferSolver(scenario))
    ids = scenario.task_ids
    x0 = cache.solver.start_state()
    plan = [(0, m) for m in ids] + [(m, n) for m in ids for n in ids if n != m]
    legs, cpu = {}, {}
    name = scenario.solver.transcription
    for index, (a, b) in enumerate(plan, start=1):
        start = x0 if a == 0 else legs[(0, a)].arrival_state
        clock = time.process_time()
        leg = cache.solve(start, b)
        cpu[(a, b)] = time.process_time() - clock
        legs[(a, b)] = leg
        print(
            f"{name} [{index:3d}/{len(plan)}] {a:2d} -> {b:2d}  {leg.status[:26]:26s} "
            f"it {leg.iterations:4d} {leg.guess} ref {leg.refinements}  TOA {leg.toa:7.3f} s  "
            f"J {leg.cost:.6f}  {leg.wall_s:5.2f} s",
            file=sys.stderr,
            flush=True,
        )
    return legs, cpu


def recheck(scenario, legs) -> dict:
    """Every successful leg through mission.legs.check again, from its plain record alone."""
    plain, failed = scenario.to_dict(), {}
    checker = LegChecker(plain)
    for key, leg in legs.items():
        if not leg.success:
            continue
        failures = checker.check(leg.to_dict(), leg.start_state, leg.target).failures
        if failures:
            failed[f"{key[0]}->{key[1]}"] = list(failures)
            print(f"re-check {key[0]:2d} -> {key[1]:2d}: {failures}", file=sys.stderr)
    return failed


def tight_checks(scenario, legs, count: int) -> list[dict]:
    """Re-solves every k-th leg (k = len / count) with tight tolerances; compares the costs."""
    if count <= 0:
        return []
    tight_scenario = scenario.replace(
        solver=dataclasses.replace(scenario.solver, warm_starts=False, **TIGHT)
    )
    tight = TransferSolver(tight_scenario)
    keys = list(legs)[:: max(1, len(legs) // count)][:count]
    checks = []
    for key in keys:
        leg = legs[key]
        candidates = []
        for origin, hint in (("guess", None), ("solution", leg)):
            ref = tight.solve(leg.start_state, leg.target, warm_start=hint)
            passes = ref.success or bool(ref.check.get("passed"))
            candidates.append((not passes, ref.cost, origin, ref))
            print(
                f"tight {key[0]:2d} -> {key[1]:2d} from {origin:8s} {ref.status[:26]:26s}"
                f" it {ref.iterations:5d}  J {ref.cost:.6f}  check {'passes' if passes else 'fails'}",
                file=sys.stderr,
                flush=True,
            )
        infeasible, cost, origin, reference = min(candidates, key=lambda c: c[:2])
        checks.append(
            {
                "from": key[0],
                "to": key[1],
                "cost": leg.cost,
                "tight_cost": cost,
                "tight_from": origin,
                "tight_status": reference.status,
                "tight_iterations": reference.iterations,
                "tight_feasible": not infeasible,
                "relative_difference": abs(leg.cost - cost) / abs(cost),
                "toa": leg.toa,
                "tight_toa": reference.toa,
            }
        )
    return checks


def summarise(legs, cpu, rechecked, checks) -> dict:
    wall = np.array([leg.wall_s for leg in legs.values()])
    cpu_s = np.array(list(cpu.values()))
    ok = [leg for leg in legs.values() if leg.success]
    summary = {
        "legs": len(legs),
        "successes": len(ok),
        "passed": len(ok) - len(rechecked),
        "recheck_failures": rechecked,
        "refined": sum(leg.refinements > 0 for leg in legs.values()),
        "refinements_max": max(leg.refinements for leg in legs.values()),
        "warm": sum(leg.guess == "warm" for leg in legs.values()),
        "wall_median_s": float(np.median(wall)),
        "wall_p90_s": float(np.percentile(wall, 90)),
        "wall_max_s": float(wall.max()),
        "wall_sum_s": float(wall.sum()),
        "cpu_median_s": float(np.median(cpu_s)),
        "cpu_p90_s": float(np.percentile(cpu_s, 90)),
        "iterations_median": float(np.median([leg.iterations for leg in legs.values()])),
        "attempts_max": max(leg.attempts for leg in legs.values()),
        "toa_mean_s": float(np.mean([leg.toa for leg in ok])) if ok else float("nan"),
        "position_error_max": max((leg.check.get("position_error", 0.0) for leg in ok), default=0),
        "attitude_error_max": max((leg.check.get("attitude_error", 0.0) for leg in ok), default=0),
    }
    if checks:
        differences = [c["relative_difference"] for c in checks]
        summary["tight_checked"] = len(checks)
        summary["tight_max_relative_difference"] = float(max(differences))
        summary["tight_median_relative_difference"] = float(np.median(differences))
        summary["tight_infeasible"] = sum(not c["tight_feasible"] for c in checks)
    return summary


def print_summary(scenario, s, args) -> None:
    variant = ", ".join(f"{k}={v}" for k, v in args.solver.items()) or "defaults"
    warm = f"{s['warm']} legs warm-started" if scenario.solver.warm_starts else "no warm starts"
    print(
        f"scenario {scenario.name}: {s['legs']} order-1 legs, {scenario.solver.transcription}, "
        f"solver {variant}, {warm}"
    )
    print(f"successes            {s['successes']}/{s['legs']}")
    print(
        f"independent check    {s['passed']}/{s['legs']} pass (max error {s['position_error_max']:.1e} m, "
        f"{s['attitude_error_max']:.1e} rad); {s['refined']} legs refined (at most "
        f"{s['refinements_max']} times)"
    )
    print(
        f"wall per leg         median {s['wall_median_s']:.3f} s, p90 {s['wall_p90_s']:.3f} s,"
        f" max {s['wall_max_s']:.2f} s (sum {s['wall_sum_s']:.1f} s)"
    )
    print(
        f"CPU per leg          median {s['cpu_median_s']:.3f} s, p90 {s['cpu_p90_s']:.3f} s"
        f" (load average at the end {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)"
    )
    print(
        f"IPOPT iterations     median {s['iterations_median']:.0f}; attempts max {s['attempts_max']}"
    )
    print(f"mean TOA             {s['toa_mean_s']:.3f} s")
    if "tight_checked" in s:
        print(
            f"cost vs tight solve  max rel diff {s['tight_max_relative_difference']:.2e}, median"
            f" {s['tight_median_relative_difference']:.2e} over {s['tight_checked']} legs"
            f" ({s['tight_infeasible']} references failing the check)"
        )
    print(f"total wall           {s['total_wall_s']:.1f} s")


def compare(runs) -> dict:
    """Per-leg cost and TOA differences of the second transcription from the first."""
    (first, a), (second, b) = runs.items()
    pairs = [
        (x, y)
        for x, y in zip(a["legs"], b["legs"])
        if x["success"] and y["success"] and (x["from"], x["to"]) == (y["from"], y["to"])
    ]
    cost = np.array([(y["cost"] - x["cost"]) / x["cost"] for x, y in pairs])
    toa = np.array([(y["toa"] - x["toa"]) / x["toa"] for x, y in pairs])
    beyond = [
        {
            "from": x["from"],
            "to": x["to"],
            f"{first}_cost": x["cost"],
            f"{second}_cost": y["cost"],
            f"{first}_toa": x["toa"],
            f"{second}_toa": y["toa"],
        }
        for (x, y), c in zip(pairs, cost)
        if abs(c) > BEYOND
    ]
    return {
        "pairs": len(pairs),
        "cost_median": float(np.median(np.abs(cost))),
        "cost_max": float(np.abs(cost).max()),
        "cost_median_signed": float(np.median(cost)),
        "toa_median": float(np.median(np.abs(toa))),
        "toa_max": float(np.abs(toa).max()),
        "beyond": beyond,
    }


def print_comparison(scenario, runs) -> None:
    c = compare(runs)
    rows = [
        ("successes", lambda s: f"{s['successes']}/{s['legs']}"),
        ("pass the check", lambda s: f"{s['passed']}/{s['legs']}"),
        ("legs refined", lambda s: f"{s['refined']}"),
        ("warm-started", lambda s: f"{s['warm']}"),
        ("iterations (median)", lambda s: f"{s['iterations_median']:.0f}"),
        ("wall median [s]", lambda s: f"{s['wall_median_s']:.3f}"),
        ("wall p90 [s]", lambda s: f"{s['wall_p90_s']:.3f}"),
        ("wall max [s]", lambda s: f"{s['wall_max_s']:.2f}"),
        ("CPU median [s]", lambda s: f"{s['cpu_median_s']:.3f}"),
    ]
    names = list(runs)
    print(f"\n{scenario.name}: " + " vs ".join(names))
    print(f"{'':22s}" + "".join(f"{name:>18s}" for name in names))
    for label, cell in rows:
        print(f"{label:22s}" + "".join(f"{cell(runs[n]['summary']):>18s}" for n in names))
    print(
        f"cost difference        median {100 * c['cost_median']:.3f} %, max {100 * c['cost_max']:.3f} %"
        f" (signed median {100 * c['cost_median_signed']:+.3f} %) over {c['pairs']} legs"
    )
    print(
        f"TOA difference         median {100 * c['toa_median']:.3f} %, max {100 * c['toa_max']:.3f} %"
    )
    for leg in c["beyond"]:
        print(f"beyond {100 * BEYOND:.0f} %: {leg}")


def _record(key, leg, cpu) -> dict:
    return {
        "from": key[0],
        "to": key[1],
        "success": leg.success,
        "attempts": leg.attempts,
        "cpu_s": cpu,
        **leg.to_dict(),
    }


if __name__ == "__main__":
    sys.exit(run_script(main))
