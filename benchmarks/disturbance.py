"""Captures under a disturbance: pose captures, arm captures on a floating base and on a held one.

For each scenario one evolution plan is made (through the leg store, `--store`), then flown at
each `--sigma` of the seeded random disturbance (`simulation.disturbance_seed`) three ways: pose
captures (the base's capture pose is the capture), arm captures with the base floating free
(`arm.base: floating`, the default) and with the base held by the thrusters (`arm.base: held`,
docs/method.md 11.3). Prints per flight the captures, the reward, the replans (regrasps
counted apart), the worst grasp, the largest base drift while the arm reached and the wall time,
and checks at every sigma the pose captures complete:

- the held base completes every capture too, with no regrasp;
- its reward is within 5 % of the pose captures' (the arm's capture phases fly no extra leg).

    python benchmarks/disturbance.py [--scenario table1] [--sigma 0 0.01 0.05 0.1] [--store PATH]

A floating base that drifts off its grasps replans from where it drifted: on `debris3d` each
replan solves spatial legs, so its floating flight at 0.05 N took 3.6 minutes (table1's whole run
takes one).
"""

from __future__ import annotations

import os
import sys

from arguments import (
    add_scenarios_argument,
    check,
    check_within,
    exit_status,
    load_scenarios,
    path_argument,
    script_parser,
)

from diagrams.simulate import simulate_mission
from mission.cli.interrupts import run_script
from mission.legs.store import default_store_path
from mission.planning.planner import MissionPlanner
from mission.scenario.validation import validate_disturbance

REWARD_TOLERANCE = 0.05  # the held base against pose captures
FLIGHTS = (
    ("pose", "pose", None),
    ("arm, floating", "arm", "floating"),
    ("arm, held", "arm", "held"),
)


def fly(scenario, planner, plan, sigma: float, capture: str, base: str | None):
    if base is not None:
        scenario = scenario.replace(arm={"base": base})
    return simulate_mission(
        scenario, planner=planner, plan=plan, capture=capture, disturbance=sigma, progress=False
    )


def line(label: str, result, tasks: int) -> str:
    regrasps = sum(replan.reason == "regrasp" for replan in result.replans)
    arm = result.arm_captures or []
    grasp = f"{1e3 * max(r.grasp_error for r in arm):6.2f}" if arm else "     -"
    drift = f"{1e3 * max(r.drift_position for r in arm):7.2f}" if arm else "      -"
    status = "complete" if result.complete else f"failed: {result.failure}"
    return (
        f"  {label:<14} {len(result.captures):>2}/{tasks:<2} {result.total_reward:9.3f} "
        f"{len(result.replans):>7} {regrasps:>8} {grasp} {drift} {result.simulation_wall_s:7.1f}  "
        f"{status}"
    )


def run_scenario(name: str, scenario, sigmas, store) -> bool:
    print(f"== {name}: planning (evolution) ...", flush=True)
    planner = MissionPlanner(scenario, method="evolution", store=store, progress=False)
    plan = planner.plan()
    tasks = len(plan.sequence)
    print(f"plan {' '.join(map(str, plan.sequence))}; fine reward {plan.fine_reward:.3f}")
    ok = True
    for sigma in sigmas:
        load = " ".join(f"{x:.2f}" for x in os.getloadavg())
        print(f"\nsigma {sigma} N (load average {load})")
        print("  flight         caps    reward  replans regrasps grasp  drift   wall [s]")
        print("                                                   [mm]   [mm]")
        results = {}
        for label, capture, base in FLIGHTS:
            results[label] = fly(scenario, planner, plan, sigma, capture, base)
            print(line(label, results[label], tasks), flush=True)
        pose, held = results["pose"], results["arm, held"]
        if not pose.complete:
            print("  [info] pose captures did not complete: no target at this sigma")
            continue
        regrasps = sum(replan.reason == "regrasp" for replan in held.replans)
        ok &= check(
            f"sigma {sigma}: held base completes without a regrasp",
            held.complete and regrasps == 0,
            f"{len(held.captures)}/{tasks}, {regrasps} regrasps",
        )
        ok &= check_within(
            f"sigma {sigma}: held reward within {100 * REWARD_TOLERANCE:g} % of pose captures",
            held.total_reward,
            pose.total_reward,
            REWARD_TOLERANCE,
        )
    return ok


def main(argv=None) -> int:
    parser = script_parser(__doc__)
    add_scenarios_argument(
        parser,
        ["table1"],
        "built-in names or YAML paths of scenarios with an arm (all loaded first)",
    )
    parser.add_argument(
        "--sigma", nargs="+", type=float, default=[0.0, 0.01, 0.05, 0.1], help="sigmas [N]"
    )
    parser.add_argument(
        "--store", type=path_argument, help="the leg store (default: the user's leg store)"
    )
    args = parser.parse_args(argv)
    scenarios = load_scenarios(args.scenario)
    for name, scenario in scenarios:  # every sigma within every scenario's thrusters, up front
        for sigma in args.sigma:
            validate_disturbance(scenario, sigma, f"--sigma ({name})")
    store = args.store or default_store_path()
    ok = all([run_scenario(name, scenario, args.sigma, store) for name, scenario in scenarios])
    print("\nall targets met" if ok else "\nsome targets missed")
    return exit_status(ok)


if __name__ == "__main__":
    sys.exit(run_script(main))
