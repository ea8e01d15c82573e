"""`mission simulate`: fly a planned mission in closed loop and print its captures.

    mission simulate --scenario table1 [--method evolution] [--disturbance SIGMA] [--record out/mission.html]
    mission simulate --plan out/report.json [--method evolution]    # fly a saved plan
    mission simulate --scenario debris3d --record out/d3d.html --report out/d3d.json
    mission simulate --capture pose            # the base's capture pose counts as the capture

Works for either vehicle (the Diagram is built from the scenario's). By default the manipulator
captures (`--capture arm`, docs/method.md section 11): at each task the base floats free while the
arm reaches, grasps and stows the debris. Prints each capture (task, time, reward; with the arm
also reach time, grasp error and the base's drift) and the total. `--record` writes Meshcat's
standalone HTML replay (no server needed to open it) and `--report` the JSON report
(diagrams/sim_report.py), both atomically; Meshcat binds to localhost on a free port.
Exit status: 0 when every task is captured, 1 when the mission failed (the reason is printed),
2 for a user error (one line `mission: error: ...` on stderr).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from mission.cli.common import (
    add_executor_arguments,
    add_progress_argument,
    add_scenario_argument,
    add_store_arguments,
    check_outputs,
    check_setting_flags,
    fail,
    input_files,
    model_inputs,
    open_executor,
    open_store,
    path_argument,
)
from mission.errors import OutputError, ScenarioError
from mission.planning.methods import METHODS
from mission.reporting.files import ensure_distinct
from mission.scenario.loading import load_scenario, source_name
from mission.scenario.validation import ARM_BASES, CAPTURE_MODES, validate_disturbance


def add_arguments(subparser: argparse.ArgumentParser) -> None:
    add_scenario_argument(subparser, default_text="table1, or the --plan report's own")
    subparser.set_defaults(scenario=None)  # table1, or the report's scenario with --plan
    subparser.add_argument(
        "--method",
        default="evolution",
        choices=METHODS,
        help="how the task order is planned (default: evolution)",
    )
    subparser.add_argument(
        "--disturbance",
        type=float,
        metavar="SIGMA",
        help="random force on the spacecraft: sigma [N] on each force coordinate (Fx, Fy; Fz in "
        "3-D), torque sigma = SIGMA x simulation.disturbance_torque_arm on each attitude "
        "coordinate, held for simulation.disturbance_period seconds (default: the scenario's "
        "simulation.disturbance, 0 in table1 and debris3d)",
    )
    subparser.add_argument(
        "--capture",
        default="arm",
        choices=CAPTURE_MODES,
        help="arm: the manipulator reaches, grasps and stows each piece of debris while the base "
        "floats free; pose: a capture is the base reaching its capture pose (default: arm)",
    )
    subparser.add_argument(
        "--arm-base",
        choices=ARM_BASES,
        help="with arm captures, the base while the arm moves: floating (thrusters off) or held "
        "(thrusters on, holding the pose and cancelling the arm's reaction: for a disturbance) "
        "(default: the scenario's arm.base, floating in the built-in scenarios)",
    )
    subparser.add_argument(
        "--record",
        metavar="PATH",
        type=path_argument,
        help="write the Meshcat replay of the run as standalone HTML",
    )
    subparser.add_argument(
        "--report",
        metavar="PATH",
        type=path_argument,
        help="write the run's JSON report (captures, replans, totals)",
    )
    subparser.add_argument(
        "--plan",
        metavar="REPORT",
        type=path_argument,
        help="fly the --method's plan saved by `mission plan --report REPORT` instead of planning "
        "(the report's scenario unless --scenario is given; replans still solve legs)",
    )
    add_executor_arguments(subparser, what="batches of independent legs")
    add_store_arguments(subparser)
    add_progress_argument(subparser)


def run(args: argparse.Namespace) -> int:
    try:
        check_setting_flags(args)
        name = args.scenario or (None if args.plan else "table1")  # --plan: the report's
        scenario = load_scenario(name) if name else None
        if args.disturbance is not None and scenario is not None:
            validate_disturbance(scenario, args.disturbance, "--disturbance")
        elif args.disturbance is not None and not (  # --plan: its scenario is read later
            math.isfinite(args.disturbance) and args.disturbance >= 0
        ):
            fail(f"--disturbance: must be a finite force >= 0 [N], got {args.disturbance}")
        if args.arm_base is not None and args.capture != "arm":
            fail(
                f"--arm-base {args.arm_base}: only with --capture arm (a pose capture moves no arm)"
            )
        outputs = {"--record": args.record, "--report": args.report}
        models = {} if scenario is None else model_inputs(scenario)  # --plan: checked on load
        inputs = {**input_files(scenario=name, plan=args.plan), **models}  # name: table1 too
        check_outputs(outputs, inputs=inputs, pages=["--record"])
        scenario, result = _simulate(args, scenario)
        _print(result, scenario)
        if args.report:
            from diagrams.sim_report import write_simulation_report

            print(f"report: {write_simulation_report(args.report, result, scenario)}")
    except OSError as error:  # Meshcat's recording is written by Drake
        raise OutputError(
            f"{error.filename or args.record}: cannot write ({error.strerror or error})"
        ) from None
    return 0 if result.complete else 1


def _simulate(args: argparse.Namespace, scenario):
    """Plans (or loads the saved plan) and flies it; the executor is closed at the end."""
    from diagrams.simulate import simulate_mission  # pydrake: after the checks
    from mission.planning.planner import MissionPlanner
    from mission.reporting.saved_plan import load_plan

    plan = None
    if args.plan is not None:
        given = scenario
        scenario, plan = load_plan(args.plan, args.method, scenario=scenario)
        if given is None:  # the report's scenario: its model's files are known only now
            outputs = {"--record": args.record, "--report": args.report}
            ensure_distinct(outputs, model_inputs(scenario))
            if args.disturbance is not None:  # within its thrusters' bound, named by the flag
                validate_disturbance(scenario, args.disturbance, "--disturbance")
    if args.arm_base is not None:  # a closed-loop setting: the plan and its legs stay the same
        scenario = scenario.replace(arm={"base": args.arm_base})
    store = open_store(args, scenario)
    executor = open_executor(args, scenario)
    try:
        planner = MissionPlanner(
            scenario,
            method=args.method,
            progress=not args.no_progress,
            executor=executor,
            store=store,
        )
        result = simulate_mission(
            scenario,
            method=args.method,
            disturbance=args.disturbance,
            record=args.record,
            progress=not args.no_progress,
            planner=planner,
            plan=plan,
            capture=args.capture,
        )
        return scenario, result
    except ScenarioError as error:  # found in flight's set-up (e.g. an arm that cannot grasp)
        where = source_name(args.scenario) if args.scenario else Path(args.plan).name
        raise ScenarioError(f"{where}: {error}") from None
    finally:
        executor.close()


def _print(result, scenario) -> None:
    plan = result.plan
    print(
        f"plan ({result.method}, K = {plan.order}): {' '.join(map(str, plan.sequence))}; "
        f"fine reward {plan.fine_reward:.3f}; planning {result.planning_wall_s:.1f} s"
    )
    arm = {record.task: record for record in result.arm_captures}
    header = f"{'task':>4}  {'time [s]':>9}  {'leg [s]':>8}  {'reward':>8}"
    if result.capture == "arm":
        header += (
            f"  {'reach [s]':>9}  {'grasp [mm]':>10}  {'drift [mm]':>10}  {'turn [deg]':>10}"
            f"  {'phase drift [mm]':>16}"
        )
    print(header)
    for capture in result.captures:
        line = f"{capture.task:>4}  {capture.time:>9.2f}  {capture.leg_time:>8.2f}  {capture.reward:>8.3f}"
        record = arm.get(capture.task)
        if record is not None:
            line += (
                f"  {record.reach_s:>9.2f}  {1e3 * record.grasp_error:>10.2f}"
                f"  {1e3 * record.drift_position:>10.2f}"
                f"  {math.degrees(record.drift_attitude):>10.3f}"
                f"  {1e3 * record.phase_drift_position:>16.2f}"
            )
        print(line)
    captured, total = len(result.captures), len(plan.sequence)
    print(f"total reward {result.total_reward:.3f} ({captured}/{total} captures)")
    replans = [r for r in result.replans if r.succeeded]
    failed = len(result.replans) - len(replans)
    print(
        f"replans {len(replans)}"
        + (f" ({failed} failed)" if failed else "")
        + f"; trajectory solves {result.solves}"
        + (f" ({result.store_hits} from the leg store)" if result.store_hits else "")
        + f"; disturbance sigma {result.disturbance:g} N"
    )
    for line in event_lines(result):
        print(line)
    capture_phase = sum(r.end_time - r.start_time for r in result.arm_captures)
    phases = ""
    if result.capture == "arm":
        phases = f" (arm capture phases {capture_phase:.1f} s, the base {scenario.arm.base})"
    print(f"simulated {result.final_time:.1f} s{phases} in {result.simulation_wall_s:.1f} s wall")
    if result.recording is not None:
        print(f"recording: {result.recording}")
    if not result.complete:
        print(f"mission failed: {result.failure}")


def event_lines(result) -> list[str]:
    """The replans and the arm's aborts of a run, one line each, in the order they happened (an
    abort, then the replan it asks for, at the same time)."""
    events = []
    for record in result.replans:
        outcome = (
            " ".join(map(str, record.sequence)) if record.succeeded else f"failed: {record.failure}"
        )
        events.append(
            (record.time, 1, f"{record.reason:8}  deviation {record.deviation:.3f} m  -> {outcome}")
        )
    events += [(abort.time, 0, f"arm abort: {abort.reason}") for abort in result.arm_aborts]
    return [f"  t = {time:7.2f} s  {text}" for time, _, text in sorted(events, key=lambda e: e[:2])]
