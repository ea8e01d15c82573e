"""Arm captures against pose captures: the issue's targets, per capture and per mission.

For each scenario (table1 and debris3d by default) one evolution plan is made, then the same plan
is flown in closed loop with pose captures and with arm captures (no disturbance), alternating,
`--repeats` times each, so both wall times come from one run on one loaded machine (medians
quoted). Prints the arm run's per-capture table (reach time, grasp error, base drift and turn,
replan, the largest joint torque against its bound) and checks:

- every capture flown with the arm, each grasp within arm.grasp_distance (0.02 m);
- joint torques within their bounds;
- mission reward within 5 % of the pose-capture run;
- table1: arm-capture simulation wall time <= 5x the pose-capture one.

    python benchmarks/captures.py [--scenario table1 debris3d] [--repeats 3] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys

import numpy as np

from diagrams.sim_report import simulation_report
from diagrams.simulate import simulate_mission
from mission.planning.planner import MissionPlanner
from mission.scenario.loading import load_scenario

REWARD_TOLERANCE = 0.05
WALL_RATIO_TARGET = 5.0


def check(ok: bool, label: str, detail: str) -> bool:
    print(f"  [{'PASS' if ok else 'MISS'}] {label}: {detail}")
    return ok


def fly(scenario, planner, plan, capture: str):
    return simulate_mission(scenario, planner=planner, plan=plan, capture=capture, progress=False)


def capture_table(result) -> None:
    arm = {record.task: record for record in result.arm_captures}
    report = simulation_report(result, load_scenario(result.scenario))["captures"]
    print(
        f"  {'task':>4} {'arrival [s]':>11} {'reward':>8} {'reach [s]':>9} {'grasp [mm]':>10} "
        f"{'drift [mm]':>10} {'turn [deg]':>10} {'phase drift [mm]':>16} {'phase turn [deg]':>16} "
        f"{'release [mm/s]':>14} {'reaches':>7} {'replanned':>9}"
    )
    for row in report:
        record = arm.get(row["task"])
        if record is None:
            print(
                f"  {row['task']:>4} {row['time']:>11.2f} {row['reward']:>8.3f}   (no arm record)"
            )
            continue
        print(
            f"  {row['task']:>4} {row['time']:>11.2f} {row['reward']:>8.3f} {record.reach_s:>9.2f} "
            f"{1e3 * record.grasp_error:>10.2f} {1e3 * record.drift_position:>10.2f} "
            f"{math.degrees(record.drift_attitude):>10.3f} {1e3 * record.phase_drift_position:>16.2f} "
            f"{math.degrees(record.phase_drift_attitude):>16.3f} {1e3 * record.release_speed:>14.3f} "
            f"{record.reaches:>7} "
            f"{'yes' if row['replanned'] else 'no':>9}"
        )


def run_scenario(name: str, repeats: int) -> tuple[bool, dict]:
    scenario = load_scenario(name)
    print(f"\n== {name}: planning (evolution) ...", flush=True)
    planner = MissionPlanner(scenario, method="evolution", progress=sys.stderr.isatty())
    plan = planner.plan()
    print(f"plan {' '.join(map(str, plan.sequence))}; fine reward {plan.fine_reward:.3f}")
    walls = {"pose": [], "arm": []}
    results = {}
    for _ in range(repeats):
        for capture in ("pose", "arm"):
            result = fly(scenario, planner, plan, capture)
            walls[capture].append(result.simulation_wall_s)
            results[capture] = result
    pose, arm = results["pose"], results["arm"]
    wall = {capture: statistics.median(values) for capture, values in walls.items()}
    print(
        f"pose captures: reward {pose.total_reward:.3f}, {len(pose.captures)}/{len(plan.sequence)}, "
        f"simulated {pose.final_time:.1f} s, wall median {wall['pose']:.2f} s {walls['pose']}"
    )
    print(
        f"arm captures:  reward {arm.total_reward:.3f}, {len(arm.captures)}/{len(plan.sequence)}, "
        f"simulated {arm.final_time:.1f} s, wall median {wall['arm']:.2f} s {walls['arm']}"
    )
    if arm.failure:
        print(f"arm mission failed: {arm.failure}")
    for abort in arm.arm_aborts:
        print(f"arm abort at {abort.time:.1f} s: {abort.reason}")
    capture_table(arm)

    tasks = len(plan.sequence)
    grasps = [record.grasp_error for record in arm.arm_captures]
    limit = scenario.arm.grasp_distance
    torque = np.abs(arm.logs.arm_torque).max(axis=0) if arm.logs.arm_torque.size else np.zeros(0)
    limits = np.asarray(arm.torque_limits, float)
    ratio = wall["arm"] / wall["pose"]
    loss = 1.0 - arm.total_reward / pose.total_reward
    print("targets:")
    ok = check(
        arm.complete and len(grasps) == tasks and all(g <= limit for g in grasps),
        f"{tasks}/{tasks} grasps within {limit} m",
        f"{sum(g <= limit for g in grasps)}/{tasks}, worst {1e3 * max(grasps, default=math.nan):.2f} mm",
    )
    ok &= check(
        bool(torque.size) and bool(np.all(torque <= limits * (1 + 1e-9))),
        "joint torques within bounds",
        f"max |tau| {np.array2string(torque, precision=4)} N m, bounds {limits.tolist()}",
    )
    ok &= check(
        loss <= REWARD_TOLERANCE,
        "reward within 5 % of pose captures",
        f"{arm.total_reward:.3f} vs {pose.total_reward:.3f} ({100 * (1 - loss):.2f} %)",
    )
    if name == "table1":
        ok &= check(
            ratio <= WALL_RATIO_TARGET,
            f"simulation wall <= {WALL_RATIO_TARGET:g}x pose captures",
            f"{ratio:.2f}x ({wall['arm']:.2f} s vs {wall['pose']:.2f} s, medians of {repeats})",
        )
    else:
        print(f"  [info] simulation wall ratio {ratio:.2f}x")
    data = {
        "scenario": name,
        "pose": simulation_report(pose, scenario),
        "arm": simulation_report(arm, scenario),
        "walls": walls,
        "wall_ratio": ratio,
    }
    return ok, data


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", nargs="+", default=["table1", "debris3d"])
    parser.add_argument("--repeats", type=int, default=3, help="runs of each mode (median wall)")
    parser.add_argument("--json", metavar="PATH", help="also write both runs' reports here")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats: must be >= 1, got {args.repeats}")
    all_ok, data = True, []
    for name in args.scenario:
        ok, entry = run_scenario(name, args.repeats)
        all_ok &= ok
        data.append(entry)
    if args.json:
        from mission.reporting.files import write_text_atomic

        write_text_atomic(args.json, json.dumps(data, indent=2) + "\n")
    print("\nall targets met" if all_ok else "\nsome targets missed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
