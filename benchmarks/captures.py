"""Arm captures against pose captures: the issue's targets, per capture and per mission.

For each scenario (table1 and debris3d by default) one evolution plan is made, then the same plan
is flown in closed loop with pose captures and with arm captures (no disturbance), alternating,
`--repeats` times each, so both wall times come from one run on one loaded machine (medians
quoted, with the load average). Prints the arm run's per-capture table (reach time, grasp error,
base drift and turn, replan), the tracking error of the transfers in both modes, the share of the
arm run's wall spent planning reaches (inverse kinematics and the base's prediction,
`GraspPlanner.plan_reach`), and checks:

- every capture flown with the arm, each grasp within arm.grasp_distance (0.02 m);
- joint torques within their bounds;
- mission reward within 5 % of the pose-capture run;
- table1: arm-capture simulation wall time <= 2x the pose-capture one.

It also times the plant alone ("plant floor"): the mission's plant (arm locked for the pose run,
free for the arm run) under zero inputs held at the control period, with the same integrator, for
each run's simulated time. That is the part of a run no controller or supervisor code takes; the
rest of each wall is the loop's own (docs/method.md 11.6 splits the ratio so).

`--compare BEFORE.json` (the `--json` of an earlier run, e.g. of older code) also prints, per
scenario and mode, the rewards, capture times, worst grasp and tracking errors against it and
checks the rewards within 1 %; its walls come from another sitting, so their ratio is printed,
not checked.

    python benchmarks/captures.py [--scenario table1 debris3d] [--repeats 3] [--json out.json]
                                  [--compare before.json]
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import statistics
import sys
import time

import numpy as np
from arguments import (
    add_scenarios_argument,
    check,
    check_outputs,
    check_within,
    exit_status,
    input_files,
    load_scenarios,
    path_argument,
    positive_int,
    script_parser,
)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, ZeroOrderHold

from diagrams.builder import add_simulation_plant
from diagrams.sim_report import simulation_report
from diagrams.simulate import make_simulator, simulate_mission
from diagrams.supervisor import STATUS_FIELDS
from mission.cli.interrupts import run_script
from mission.planning.planner import MissionPlanner
from mission.vehicles.grasp import GraspPlanner
from mission.vehicles.registry import make_vehicle

REWARD_TOLERANCE = 0.05  # arm against pose captures
COMPARE_TOLERANCE = 0.01  # the same mode against an earlier run
WALL_RATIO_TARGET = 2.0
MODES = ("pose", "arm")


def load_average() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


@contextlib.contextmanager
def timed_reach_planning(walls: list[float]):
    """Appends the wall time [s] of every GraspPlanner.plan_reach call made inside to `walls`."""
    original = GraspPlanner.plan_reach

    def timed(self, *args, **kwargs):
        started = time.perf_counter()
        try:
            return original(self, *args, **kwargs)
        finally:
            walls.append(time.perf_counter() - started)

    GraspPlanner.plan_reach = timed
    try:
        yield
    finally:
        GraspPlanner.plan_reach = original


def plant_floor(scenario, capture: str, seconds: float) -> float:
    """Wall [s] of the mission's plant alone simulated for `seconds`, arm locked (pose captures)
    or free (arm captures), zero inputs through holds at the control period, the mission's
    integrator settings."""
    sim = scenario.simulation
    vehicle = make_vehicle(scenario)
    builder = DiagramBuilder()
    plant, _ = add_simulation_plant(builder, vehicle)
    plant.Finalize()
    inputs = (
        (plant.get_actuation_input_port(), plant.num_actuators()),
        (plant.get_applied_generalized_force_input_port(), plant.num_velocities()),
    )
    for port, size in inputs:
        hold = builder.AddSystem(ZeroOrderHold(sim.control_period, size))
        builder.Connect(
            builder.AddSystem(ConstantVectorSource(np.zeros(size))).get_output_port(),
            hold.get_input_port(),
        )
        builder.Connect(hold.get_output_port(), port)
    simulator = make_simulator(scenario, builder.Build())
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    vehicle.prepare_context(plant, plant_context, lock_arm=capture == "pose")
    simulator.Initialize()
    started = time.perf_counter()
    simulator.AdvanceTo(seconds)
    return time.perf_counter() - started


def plant_floors(scenario, results, repeats: int) -> dict[str, float]:
    """The median `plant_floor` of each mode over its run's simulated time; prints them."""
    floors = {
        capture: statistics.median(
            plant_floor(scenario, capture, results[capture].final_time) for _ in range(repeats)
        )
        for capture in MODES
    }
    print(
        f"plant floor (the plant alone, zero inputs, medians of {repeats}): pose "
        f"{floors['pose']:.3f} s, arm {floors['arm']:.3f} s, ratio "
        f"{floors['arm'] / floors['pose']:.2f}x"
    )
    return floors


def tracking_errors(result) -> tuple[float, float]:
    """(max, mean) of ||p - p_ref|| [m] over the logged samples of the transfers (a leg active,
    no arm capture under way)."""
    status = result.logs.status
    column = {field: i for i, field in enumerate(STATUS_FIELDS)}
    transfer = (status[:, column["task"]] != 0) & (status[:, column["capturing"]] == 0)
    errors = status[transfer, column["tracking_error"]]
    return (float(errors.max()), float(errors.mean())) if errors.size else (math.nan, math.nan)


def capture_table(result, scenario) -> None:
    arm = {record.task: record for record in result.arm_captures}
    report = simulation_report(result, scenario)["captures"]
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


def fly_alternating(scenario, planner, plan, repeats: int):
    """Flies `plan` in both modes, alternating; returns (the last result per mode, the walls per
    mode [s], the reach-planning walls of the arm runs [s])."""
    walls = {capture: [] for capture in MODES}
    reach_walls, results = [], {}
    for _ in range(repeats):
        for capture in MODES:
            planning: list[float] = []
            with timed_reach_planning(planning):
                result = simulate_mission(
                    scenario, planner=planner, plan=plan, capture=capture, progress=False
                )
            walls[capture].append(result.simulation_wall_s)
            if capture == "arm":
                reach_walls.append(sum(planning))
            results[capture] = result
    return results, walls, reach_walls


def summary(name: str, result, wall: float, walls: list[float], tasks: int) -> None:
    worst, mean = tracking_errors(result)
    print(
        f"{name} captures: reward {result.total_reward:.3f}, {len(result.captures)}/{tasks}, "
        f"simulated {result.final_time:.1f} s, wall median {wall:.2f} s "
        f"{[round(w, 2) for w in walls]}; tracking error max {1e3 * worst:.2f} mm, "
        f"mean {1e3 * mean:.2f} mm"
    )


def run_scenario(name: str, scenario, repeats: int) -> tuple[bool, dict]:
    print(f"\n== {name}: planning (evolution) ...", flush=True)
    planner = MissionPlanner(scenario, method="evolution", progress=True)  # a bar, or log lines
    plan = planner.plan()
    print(f"plan {' '.join(map(str, plan.sequence))}; fine reward {plan.fine_reward:.3f}")
    print(
        f"control period {scenario.simulation.control_period} s, integrator "
        f"{scenario.simulation.integrator} (accuracy {scenario.simulation.accuracy}, max step "
        f"{scenario.simulation.max_step} s); load average before: {load_average()}"
    )
    results, walls, reach_walls = fly_alternating(scenario, planner, plan, repeats)
    print(f"load average after: {load_average()}")
    pose, arm = results["pose"], results["arm"]
    wall = {capture: statistics.median(values) for capture, values in walls.items()}
    tasks = len(plan.sequence)
    summary("pose", pose, wall["pose"], walls["pose"], tasks)
    summary("arm ", arm, wall["arm"], walls["arm"], tasks)
    floors = plant_floors(scenario, results, repeats)
    reach_wall = statistics.median(reach_walls)
    print(
        f"arm run: reach planning (IK and prediction, {len(arm.arm_captures)} reaches) "
        f"{reach_wall:.2f} s of {wall['arm']:.2f} s (medians); the rest "
        f"{wall['arm'] - reach_wall:.2f} s"
    )
    if arm.failure:
        print(f"arm mission failed: {arm.failure}")
    for abort in arm.arm_aborts:
        print(f"arm abort at {abort.time:.1f} s: {abort.reason}")
    capture_table(arm, scenario)
    ok = check_targets(name, scenario, tasks, pose, arm, wall, repeats)
    data = {
        "scenario": name,
        "pose": simulation_report(pose, scenario),
        "arm": simulation_report(arm, scenario),
        "walls": walls,
        "reach_planning_walls": reach_walls,
        "wall_ratio": wall["arm"] / wall["pose"],
        "plant_floor_walls": floors,
        "tracking_errors": {capture: tracking_errors(results[capture]) for capture in MODES},
    }
    return ok, data


def check_targets(name, scenario, tasks, pose, arm, wall, repeats) -> bool:
    grasps = [record.grasp_error for record in arm.arm_captures]
    limit = scenario.arm.grasp_distance
    torque = np.abs(arm.logs.arm_torque).max(axis=0) if arm.logs.arm_torque.size else np.zeros(0)
    limits = np.asarray(arm.torque_limits, float)
    ratio = wall["arm"] / wall["pose"]
    loss = 1.0 - arm.total_reward / pose.total_reward
    print("targets:")
    ok = check(
        f"{tasks}/{tasks} grasps within {limit} m",
        arm.complete and len(grasps) == tasks and all(g <= limit for g in grasps),
        f"{sum(g <= limit for g in grasps)}/{tasks}, worst {1e3 * max(grasps, default=math.nan):.2f} mm",
    )
    ok &= check(
        "joint torques within bounds",
        bool(torque.size) and bool(np.all(torque <= limits * (1 + 1e-9))),
        f"max |tau| {np.array2string(torque, precision=4)} N m, bounds {limits.tolist()}",
    )
    ok &= check(
        "reward within 5 % of pose captures",
        loss <= REWARD_TOLERANCE,
        f"{arm.total_reward:.3f} vs {pose.total_reward:.3f} ({100 * (1 - loss):.2f} %)",
    )
    detail = f"{ratio:.2f}x ({wall['arm']:.2f} s vs {wall['pose']:.2f} s, medians of {repeats})"
    if name == "table1":
        ok &= check(
            f"simulation wall <= {WALL_RATIO_TARGET:g}x pose", ratio <= WALL_RATIO_TARGET, detail
        )
    else:
        print(f"  [info] simulation wall ratio {detail}")
    return ok


def compare(entry: dict, before: dict) -> bool:
    """Prints this run against an earlier one of the same scenario; checks the rewards."""
    print(f"\n== {entry['scenario']} against the earlier run")
    ok = True
    for capture in MODES:
        now, then = entry[capture], before[capture]
        reward, earlier = now["totals"]["reward"], then["totals"]["reward"]
        times = [c["time"] for c in now["captures"]]
        shift = max((abs(a - c["time"]) for a, c in zip(times, then["captures"])), default=math.nan)
        grasp = now["totals"]["max_grasp_error"], then["totals"]["max_grasp_error"]
        if capture == "arm":
            print(f"  arm: worst grasp {grasp[0]:.2e} m, earlier {grasp[1]:.2e} m")
        if "tracking_errors" in before:
            now_max, then_max = (
                entry["tracking_errors"][capture][0],
                before["tracking_errors"][capture][0],
            )
            print(
                f"  {capture}: tracking error max {1e3 * now_max:.2f} mm, earlier {1e3 * then_max:.2f} mm"
            )
        wall_now = statistics.median(entry["walls"][capture])
        wall_then = statistics.median(before["walls"][capture])
        print(
            f"  {capture}: capture times within {shift:.2f} s of the earlier run's; wall median "
            f"{wall_now:.2f} s, earlier {wall_then:.2f} s ({wall_then / wall_now:.2f}x faster; "
            "another sitting: indicative only)"
        )
        ok &= check_within(
            f"{capture} reward within 1 % of the earlier run", reward, earlier, COMPARE_TOLERANCE
        )
    return ok


def main(argv=None) -> int:
    parser = script_parser(__doc__)
    add_scenarios_argument(
        parser,
        ["table1", "debris3d"],
        "built-in names or YAML paths (all loaded before any is flown)",
    )
    parser.add_argument(
        "--repeats", type=positive_int, default=3, help="runs of each mode (median wall)"
    )
    parser.add_argument(
        "--json", metavar="PATH", type=path_argument, help="also write both runs' reports here"
    )
    parser.add_argument("--compare", metavar="PATH", help="an earlier run's --json to compare")
    args = parser.parse_args(argv)
    check_outputs(
        {"--json": args.json}, inputs=input_files(scenario=args.scenario, compare=args.compare)
    )
    scenarios = load_scenarios(args.scenario)
    earlier = {}
    if args.compare:
        try:
            with open(args.compare, encoding="utf-8") as file:
                earlier = {entry["scenario"]: entry for entry in json.load(file)}
        except (OSError, ValueError, KeyError, TypeError) as error:
            parser.error(f"--compare: {args.compare}: not a captures.py --json ({error})")
    all_ok, data = True, []
    for name, scenario in scenarios:
        ok, entry = run_scenario(name, scenario, args.repeats)
        all_ok &= ok
        data.append(entry)
    for entry in data:
        if entry["scenario"] in earlier:
            all_ok &= compare(entry, earlier[entry["scenario"]])
    if args.json:
        from mission.reporting.files import write_text_atomic

        write_text_atomic(args.json, json.dumps(data, indent=2) + "\n")
    print("\nall targets met" if all_ok else "\nsome targets missed")
    return exit_status(all_ok)


if __name__ == "__main__":
    sys.exit(run_script(main))
