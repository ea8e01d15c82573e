"""Benchmark of the leg solver on the order-1 legs of a scenario (issue 2, item 7).

The order-1 legs: start -> m for every task m, then from each of those arrival states to every
other task (10 + 90 = 100 legs for table1). Prints successes, median / p90 / max wall time per leg,
median IPOPT iterations, mean TOA, and the agreement of the costs with tight-tolerance re-solves
(tol 1e-8, acceptable termination off) of a deterministic subset of the legs. One progress line
per leg goes to stderr.

    python benchmarks/legs.py --scenario table1 --json out/legs-bench.json
    python benchmarks/legs.py --scenario debris3d               # the spatial vehicle
    python benchmarks/legs.py --solver knots=21 --warm-start     # measure a variant

For the spatial vehicle every leg also goes through the independent re-check against the plant
(mission.legs.check: RK4 of the plant under the planned inputs, capture, cone, clearance, bounds,
cost), and the tight references are judged feasible by that check.

Wall times are of this process on a shared machine: compare runs by their medians.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import sys
import time

import numpy as np

from mission.legs.check import SpatialPlant, check_spatial_leg
from mission.legs.solver import TransferSolver
from mission.scenario.loading import load_scenario
from mission.scenario.types import Solver

# Tight re-solves: tol 1e-8 with acceptable-point termination off (acceptable_iter never reached),
# one attempt. With its quasi-Newton Hessian IPOPT usually cannot push the dual error to 1e-8 and
# ends "Error_in_step_computation" or similar after ~500-3000 iterations; the point it stops at is
# still far more converged than a production solve, so its cost is used once its feasibility is
# checked here (`violation`) instead of trusting the status. Two tight solves per leg: from the same
# first guess as the production solve, and from the production solution itself; the reference is
# the lower-cost feasible one (the same local optimum, polished further).
# acceptable_tol 1e-6 only labels such a stop "Stop_at_acceptable_point" when it is that close.
TIGHT = {
    "tol": 1e-8,
    "acceptable_tol": 1e-6,
    "acceptable_iter": 1_000_000,
    "max_iter": 3000,
    "attempts": 1,
}
FEASIBLE = 1e-6  # [m, m/s, rad, N]: a tight end point violating more is not a reference


def main(argv=None) -> int:
    args = _parse(argv)
    scenario = load_scenario(args.scenario)
    if args.solver:
        scenario = scenario.replace(solver=dataclasses.replace(scenario.solver, **args.solver))
    solver = TransferSolver(scenario)
    started = time.perf_counter()
    legs = solve_order1(scenario, solver, warm=args.warm_start)
    independent = independent_checks(scenario, legs)
    checks = tight_checks(scenario, legs, args.tight)
    summary = summarise(legs, checks)
    summary.update(independent)
    summary["total_wall_s"] = time.perf_counter() - started
    print_summary(scenario, summary, args)
    if args.json:
        report = {
            "scenario": scenario.name,
            "solver": dataclasses.asdict(scenario.solver),
            "warm_start": args.warm_start,
            "machine": platform.platform(),
            "summary": summary,
            "legs": [_record(key, leg) for key, leg in legs.items()],
            "tight_checks": checks,
        }
        with open(args.json, "w") as out:
            json.dump(report, out, indent=1)
    return 0 if summary["successes"] == summary["legs"] else 1


def _parse(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="table1", help="built-in name or YAML path")
    parser.add_argument("--json", metavar="PATH", help="write per-leg results and the summary")
    parser.add_argument(
        "--tight",
        type=int,
        default=20,
        metavar="N",
        help="legs re-solved at tight tolerance (every k-th leg; 0 = none)",
    )
    parser.add_argument(
        "--warm-start",
        action="store_true",
        help="warm-start each leg from the nearest solved leg to the same target",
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
    key, _, value = text.partition("=")
    return key, type(getattr(Solver(), key))(value)


CPU_S: dict = {}  # process CPU time of each leg's solve [s]: on a loaded machine, wall time is not


def solve_order1(scenario, solver, *, warm: bool) -> dict:
    """{(from, to): LegResult} for start -> m, then m's arrival -> n, in a fixed order."""
    ids = scenario.task_ids
    x0 = solver.start_state()
    plan = [(0, m) for m in ids] + [(m, n) for m in ids for n in ids if n != m]
    legs = {}
    for index, (a, b) in enumerate(plan, start=1):
        start = x0 if a == 0 else legs[(0, a)].arrival_state
        hint = _nearest_to_target(legs, b, start) if warm else None
        cpu = time.process_time()
        leg = solver.solve(start, scenario.task(b).position, warm_start=hint)
        CPU_S[(a, b)] = time.process_time() - cpu
        legs[(a, b)] = leg
        print(
            f"[{index:3d}/{len(plan)}] {a:2d} -> {b:2d}  {leg.status:26s} it {leg.iterations:4d}"
            f"  TOA {leg.toa:7.3f} s  J {leg.cost:.6f}  {leg.wall_s:5.2f} s",
            file=sys.stderr,
            flush=True,
        )
    return legs


def _nearest_to_target(legs, target, start):
    """The solved leg to `target` whose start position is nearest to `start`, or None."""
    candidates = [leg for (_, b), leg in legs.items() if b == target and leg.success]
    if not candidates:
        return None
    d = len(candidates[0].target)
    return min(candidates, key=lambda leg: float(np.linalg.norm(leg.q[0, :d] - start[:d])))


def independent_checks(scenario, legs) -> dict:
    """The spatial legs through mission.legs.check (the planar ones are re-checked by
    tests/test_transfer.py on every test run); {} for a planar scenario."""
    if scenario.vehicle != "spatial":
        return {}
    plain, failed = scenario.to_dict(), {}
    plant = SpatialPlant(plain)
    for key, leg in legs.items():
        if not leg.success:
            continue
        failures = check_spatial_leg(plain, leg.to_dict(), leg.start_state, leg.target, plant)
        if failures:
            failed[f"{key[0]}->{key[1]}"] = failures
            print(f"independent check {key[0]:2d} -> {key[1]:2d}: {failures}", file=sys.stderr)
    solved = sum(leg.success for leg in legs.values())
    return {"independent_passed": solved - len(failed), "independent_failures": failed}


def _violation(scenario, mass, leg) -> float:
    """Largest constraint violation of a tight reference; for the spatial vehicle 0 when it passes
    the independent check and inf otherwise."""
    if scenario.vehicle == "spatial":
        plain = scenario.to_dict()
        return (
            0.0
            if not check_spatial_leg(plain, leg.to_dict(), leg.start_state, leg.target)
            else float("inf")
        )
    return violation(scenario, mass, leg)


def tight_checks(scenario, legs, count: int) -> list[dict]:
    """Re-solves every k-th leg (k = len / count) with tight tolerances; compares the costs."""
    if count <= 0:
        return []
    tight = TransferSolver(scenario.replace(solver=dataclasses.replace(scenario.solver, **TIGHT)))
    index = tight.vehicle.plant_indices(tight.plant)  # the base block: the arm is locked stowed
    mass = tight.plant.CalcMassMatrix(tight.plant_context)[np.ix_(index, index)]
    keys = list(legs)[:: max(1, len(legs) // count)][:count]
    checks = []
    for key in keys:
        leg = legs[key]
        candidates = []
        for origin, hint in (("guess", None), ("solution", leg)):
            ref = tight.solve(leg.start_state, leg.target, warm_start=hint)
            worst = _violation(scenario, mass, ref)
            candidates.append((worst > FEASIBLE, ref.cost, origin, ref, worst))
            print(
                f"tight {key[0]:2d} -> {key[1]:2d} from {origin:8s} {ref.status:26s}"
                f" it {ref.iterations:5d}  J {ref.cost:.6f}  violation {worst:.1e}",
                file=sys.stderr,
                flush=True,
            )
        infeasible, cost, origin, reference, worst = min(candidates, key=lambda c: c[:2])
        difference = abs(leg.cost - cost) / abs(cost)
        checks.append(
            {
                "from": key[0],
                "to": key[1],
                "cost": leg.cost,
                "tight_cost": cost,
                "tight_from": origin,
                "tight_status": reference.status,
                "tight_iterations": reference.iterations,
                "tight_violation": worst,
                "tight_feasible": not infeasible,
                "relative_difference": difference,
                "toa": leg.toa,
                "tight_toa": reference.toa,
            }
        )
        print(f"      rel diff {difference:.2e} (reference from {origin})", file=sys.stderr)
    return checks


def violation(scenario, mass_matrix, leg) -> float:
    """Largest violation of a leg's constraints [m, m/s, rad or N]: exact first-order-hold
    propagation of M v' = u between knots, capture distance, cone tangent, arrival velocity,
    clearance of the cubic path (50 points per interval), input and velocity bounds."""
    t, q, v, u = leg.t, leg.q, leg.v, leg.u
    h = np.diff(t)[:, None]
    a = u @ np.linalg.inv(mass_matrix).T
    q_next = q[:-1] + h * v[:-1] + h**2 / 6 * (2 * a[:-1] + a[1:])
    v_next = v[:-1] + h / 2 * (a[:-1] + a[1:])
    worst = [np.abs(q_next - q[1:]).max(), np.abs(v_next - v[1:]).max(), np.abs(v[-1]).max()]
    axis = np.stack([np.cos(q[:, 2]), np.sin(q[:, 2])], axis=1)
    r_ct = leg.target - (q[:, :2] + scenario.spacecraft.mount_offset * axis)
    along, lateral = np.sum(axis * r_ct, 1), axis[:, 0] * r_ct[:, 1] - axis[:, 1] * r_ct[:, 0]
    final = t >= (1 - scenario.capture.final_approach_fraction) * t[-1]
    tan_phi = np.tan(np.radians(scenario.capture.cone_half_angle_deg))
    worst += [
        abs(np.linalg.norm(r_ct[-1]) - scenario.capture.distance),
        max(0.0, (np.abs(lateral) - tan_phi * along)[final].max()),
    ]
    s = np.linspace(0, 1, 51)[None, :, None]
    w0, w1 = h[:, :, None] * v[:-1, None, :2], h[:, :, None] * v[1:, None, :2]
    path = (
        (2 * s**3 - 3 * s**2 + 1) * q[:-1, None, :2]
        + (s**3 - 2 * s**2 + s) * w0
        + (-2 * s**3 + 3 * s**2) * q[1:, None, :2]
        + (s**3 - s**2) * w1
    )
    for obstacle in scenario.obstacles:
        gap = np.linalg.norm(path - obstacle.center, axis=-1).min() - scenario.keep_out_radius(
            obstacle
        )
        worst.append(max(0.0, -gap))
    b = scenario.bounds
    worst.append(max(0.0, (np.abs(u) - [b.force, b.force, b.torque]).max()))
    worst.append(max(0.0, (np.abs(v) - [b.speed, b.speed, b.angular_rate]).max()))
    return float(max(worst))


def summarise(legs, checks) -> dict:
    wall = np.array([leg.wall_s for leg in legs.values()])
    ok = [leg for leg in legs.values() if leg.success]
    summary = {
        "legs": len(legs),
        "successes": len(ok),
        "wall_median_s": float(np.median(wall)),
        "wall_p90_s": float(np.percentile(wall, 90)),
        "wall_max_s": float(wall.max()),
        "cpu_median_s": float(np.median(list(CPU_S.values()))) if CPU_S else float("nan"),
        "cpu_p90_s": float(np.percentile(list(CPU_S.values()), 90)) if CPU_S else float("nan"),
        "wall_sum_s": float(wall.sum()),
        "iterations_median": float(np.median([leg.iterations for leg in legs.values()])),
        "attempts_max": max(leg.attempts for leg in legs.values()),
        "toa_mean_s": float(np.mean([leg.toa for leg in ok])) if ok else float("nan"),
    }
    if checks:
        differences = [c["relative_difference"] for c in checks]
        summary["tight_checked"] = len(checks)
        summary["tight_max_relative_difference"] = float(max(differences))
        summary["tight_median_relative_difference"] = float(np.median(differences))
        summary["tight_max_violation"] = float(max(c["tight_violation"] for c in checks))
        summary["tight_infeasible"] = sum(not c["tight_feasible"] for c in checks)
        summary["tight_statuses"] = sorted({c["tight_status"] for c in checks})
    return summary


def print_summary(scenario, s, args) -> None:
    variant = ", ".join(f"{k}={v}" for k, v in args.solver.items()) or "defaults"
    print(
        f"scenario {scenario.name}: {s['legs']} order-1 legs, solver {variant}"
        f"{', warm starts' if args.warm_start else ''}"
    )
    print(f"successes            {s['successes']}/{s['legs']}")
    print(
        f"wall per leg         median {s['wall_median_s']:.2f} s, p90 {s['wall_p90_s']:.2f} s,"
        f" max {s['wall_max_s']:.2f} s (sum {s['wall_sum_s']:.1f} s)"
    )
    print(
        f"CPU per leg          median {s['cpu_median_s']:.2f} s, p90 {s['cpu_p90_s']:.2f} s"
        f" (process time; load average at the end {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)"
    )
    print(
        f"IPOPT iterations     median {s['iterations_median']:.0f}; attempts max {s['attempts_max']}"
    )
    print(f"mean TOA             {s['toa_mean_s']:.3f} s")
    if "independent_passed" in s:
        print(
            f"independent check    {s['independent_passed']}/{s['legs']} legs pass (mission.legs.check)"
        )
    if "tight_checked" in s:
        print(
            f"cost vs tight solve  max rel diff {s['tight_max_relative_difference']:.2e}, median"
            f" {s['tight_median_relative_difference']:.2e} over {s['tight_checked']} legs"
        )
        print(
            f"tight references     statuses {', '.join(s['tight_statuses'])};"
            f" max constraint violation {s['tight_max_violation']:.1e}"
            f" ({s['tight_infeasible']} above {FEASIBLE:g})"
        )
    print(f"total wall           {s['total_wall_s']:.1f} s")


def _record(key, leg) -> dict:
    return {
        "from": key[0],
        "to": key[1],
        "success": leg.success,
        "attempts": leg.attempts,
        **leg.to_dict(),
    }


if __name__ == "__main__":
    sys.exit(main())
