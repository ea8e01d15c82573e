"""The grasp IK's two paths side by side: Levenberg-Marquardt (mission/vehicles/grasp_newton.py)
against IPOPT on Drake's InverseKinematics, per built-in vehicle with an arm.

For each scenario, `--targets` points scattered (normal, `--spread` m per coordinate in the
problem's dims, a fixed seed) about the canonical capture point (d_cap along the body +x axis from
the mount, the base at the origin, the arm stowed), each solved by `GraspPlanner.solve` twice:
IPOPT alone (the fast path switched off) and as the planner runs it (the fast path first). Prints
per scenario the wall per solve of each, how many solves the fast path answered, the largest joint
difference between the two answers and the largest cost difference (the fast path never ends
higher), and the solves each path reported failed. `docs/method.md` 11.2 quotes its output.

    python benchmarks/grasp_ik.py [--scenario table1 debris3d inspector4] [--targets 40]
                                  [--spread 0.03]
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from arguments import (
    add_scenarios_argument,
    load_scenarios,
    positive_float,
    positive_int,
    script_parser,
)

from mission.cli.interrupts import run_script
from mission.vehicles.grasp import POSITION_WEIGHT, GraspPlanner
from mission.vehicles.registry import make_vehicle


def canonical_targets(planner: GraspPlanner, vehicle, count: int, spread: float):
    """(the base positions: at the origin, arm stowed; `count` targets about the capture point)."""
    positions = planner.plant.GetPositions(planner.context).copy()
    p_WT = planner.canonical_point(positions)
    rng = np.random.default_rng(0)
    dims = vehicle.position_dims
    offsets = [np.r_[rng.normal(0.0, spread, dims), np.zeros(3 - dims)] for _ in range(count)]
    return positions, [p_WT + offset for offset in offsets]


def cost(solution) -> float:
    """The IK's cost at a solution: W ||tool error||^2 + (1 - cos axis angle)."""
    return POSITION_WEIGHT * solution.tool_error**2 + (1.0 - math.cos(solution.axis_angle))


def solve_all(planner: GraspPlanner, positions, targets, *, fast: bool):
    """(solutions, wall [s]) of `planner.solve` at every target, with or without the fast path."""
    original = planner._newton_from
    if not fast:
        planner._newton_from = lambda *args: None
    try:
        started = time.perf_counter()
        solutions = [planner.solve(positions, target) for target in targets]
        return solutions, time.perf_counter() - started
    finally:
        planner._newton_from = original


def run(name: str, scenario, count: int, spread: float) -> None:
    vehicle = make_vehicle(scenario)
    planner = GraspPlanner(vehicle, scenario.arm)
    positions, targets = canonical_targets(planner, vehicle, count, spread)
    slow, slow_wall = solve_all(planner, positions, targets, fast=False)
    fast, fast_wall = solve_all(planner, positions, targets, fast=True)
    both = [(a, b) for a, b in zip(slow, fast) if a.success and b.success]
    joints = max((float(np.abs(a.joints - b.joints).max()) for a, b in both), default=0.0)
    gain = max((cost(b) - cost(a) for a, b in both), default=0.0)
    answered = sum(s.status == "Levenberg-Marquardt" for s in fast)
    print(
        f"{name}: IPOPT {1e3 * slow_wall / count:.1f} ms/solve, with the fast path "
        f"{1e3 * fast_wall / count:.1f} ms/solve ({slow_wall / fast_wall:.1f}x); fast path "
        f"answered {answered}/{count}; max |joint difference| {joints:.1e} rad, max cost "
        f"difference (fast - IPOPT) {gain:.1e}; failed: IPOPT {sum(not s.success for s in slow)}, "
        f"with the fast path {sum(not s.success for s in fast)}"
    )


def main(argv=None) -> int:
    parser = script_parser(__doc__)
    add_scenarios_argument(
        parser,
        ["table1", "debris3d", "inspector4"],
        "built-in names or YAML paths of scenarios with an arm (all loaded first)",
    )
    parser.add_argument("--targets", type=positive_int, default=40, help="targets per scenario")
    parser.add_argument("--spread", type=positive_float, default=0.03, help="their spread [m]")
    args = parser.parse_args(argv)
    scenarios = load_scenarios(args.scenario)
    for name, scenario in scenarios:
        run(name, scenario, args.targets, args.spread)
    return 0


if __name__ == "__main__":
    sys.exit(run_script(main))
