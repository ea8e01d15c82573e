"""`mission plan`: plan a scenario with one, several or all methods and print the paper's comparison.

mission plan --scenario table1 --method all --report out/report.json --plot out/plan.png
mission plan --scenario my.yaml --method nontensor evolution   # without the exhaustive tensor
"""

from __future__ import annotations

import argparse
import dataclasses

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
    named_by_file,
    open_executor,
    open_store,
    path_argument,
)
from mission.errors import ScenarioError
from mission.planning.methods import METHODS
from mission.reporting.files import (
    convergence_path,
    write_json_atomic,
)
from mission.scenario.loading import load_scenario
from mission.scenario.planner_rules import ESTIMATES
from mission.scenario.validation import validate
from mission.wording import counted

METHOD_CHOICES = (*METHODS, "all")


def add_arguments(subparser: argparse.ArgumentParser) -> None:
    add_scenario_argument(subparser)
    subparser.add_argument(
        "--method",
        nargs="+",
        default=["all"],
        choices=METHOD_CHOICES,
        metavar="METHOD",
        help=f"planning methods ({', '.join(METHODS)}), one or more, or all three in turn "
        "(default: all)",
    )
    subparser.add_argument(
        "--report", metavar="PATH", type=path_argument, help="write the JSON report here"
    )
    subparser.add_argument(
        "--plot",
        metavar="PATH",
        type=path_argument,
        help="write the trajectories and bars, in the format the suffix names (.png, .pdf, .svg, "
        "...); with the evolution also the convergence figure (plan.png: plan_convergence.png)",
    )
    subparser.add_argument(
        "--order", type=int, metavar="K", help="tensor order (scenario's default)"
    )
    subparser.add_argument("--seed", type=int, metavar="N", help="GA seed (scenario's default)")
    subparser.add_argument(
        "--sequencer",
        choices=("ga", "dp"),
        help="GA (paper) or exact DP (at most 14 tasks; needs --estimate geometric)",
    )
    subparser.add_argument(
        "--estimate",
        choices=ESTIMATES,
        help="what the evolution predicts unsolved legs with: the learned leg model or the "
        "paper's geometric estimate and loop (scenario's default, learned)",
    )
    add_executor_arguments(subparser, what="batches of independent legs")
    add_store_arguments(subparser)
    subparser.add_argument(
        "--max-solves",
        type=int,
        metavar="N",
        help="refuse an exhaustive tensor above N solves (scenario's default)",
    )
    subparser.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="print the evolution's history, one row per iteration",
    )
    add_progress_argument(subparser)


def chosen_methods(names: list[str]) -> tuple[str, ...]:
    """The methods asked for, in the paper's order (METHODS), each once; "all" means all three."""
    return METHODS if "all" in names else tuple(m for m in METHODS if m in names)


def _scenario_with_overrides(args):
    scenario = load_scenario(args.scenario)
    planner = scenario.planner
    changes = {
        k: v
        for k, v in (
            ("order", args.order),
            ("seed", args.seed),
            ("sequencer", args.sequencer),
            ("estimate", args.estimate),
            ("max_solves", args.max_solves),
        )
        if v is not None
    }
    if changes:
        scenario = dataclasses.replace(scenario, planner=dataclasses.replace(planner, **changes))
        try:
            validate(scenario, source="flags")
        except ScenarioError as error:  # named by the flag at fault, not the scenario "(modified)"
            message = str(error).removeprefix("flags: ")
            field = message.split(":", 1)[0].removeprefix("planner.")
            flags = {key: f"--{key.replace('_', '-')} {value}" for key, value in changes.items()}
            fail(f"{flags.get(field) or ' '.join(flags.values())}: {message}")
    return scenario


def run(args: argparse.Namespace) -> int:
    scenario = _scenario_with_overrides(args)
    check_setting_flags(args)
    if "tensor" in chosen_methods(args.method):
        _state_tensor_budget(scenario)
    # the convergence figure is written beside --plot when the evolution runs
    evolution = "evolution" in chosen_methods(args.method)
    convergence = convergence_path(args.plot) if args.plot and evolution else None
    outputs = {
        "--report": args.report,
        "--plot": args.plot,
        "--plot's convergence figure": convergence,
    }
    check_outputs(
        outputs,
        inputs={**input_files(scenario=args.scenario), **model_inputs(scenario)},
        figures=["--plot"],
    )

    store = open_store(args, scenario)
    executor = open_executor(args, scenario)
    try:
        return _plan(args, scenario, executor, store)
    finally:
        executor.close()


def _state_tensor_budget(scenario) -> None:
    """The exhaustive tensor's solve count, printed, and refused above max_solves, before
    anything runs or is created."""
    from mission.planning.planner import check_tensor_budget, exhaustive_solves

    order = scenario.planner.order
    entries = counted(exhaustive_solves(scenario, order), "entry", "entries")
    print(
        f"tensor: {entries} to solve up front (max_solves {scenario.planner.max_solves})",
        flush=True,
    )
    try:
        check_tensor_budget(scenario, order)
    except ValueError as error:
        fail(str(error))


def _plan(args, scenario, executor, store) -> int:
    from mission.planning.planner import MissionPlanner
    from mission.reporting.report import format_history, format_table, make_report

    methods = chosen_methods(args.method)
    with named_by_file(args.scenario):  # a task no leg can end at
        planners = {
            m: MissionPlanner(
                scenario,
                method=m,
                progress=not args.no_progress,
                executor=executor,
                store=store,
            )
            for m in methods
        }
    print(
        f"scenario {scenario.name}: {counted(scenario.tasks, 'task')}, order K = "
        f"{scenario.planner.order}, xi = {scenario.planner.xi} m, "
        f"sequencer {scenario.planner.sequencer}",
        flush=True,
    )
    plans = {}
    for method, planner in planners.items():
        try:
            plan = planner.plan()
        except ValueError as error:  # a dense view that does not fit (the DP sequencer)
            fail(f"{method}: {error}")
        plans[method] = plan
        stored = f" ({plan.store_hits} from the store)" if store is not None else ""
        rechecked = planner.cache.store_rechecked
        if rechecked:  # a store kept from before a stronger check: said, since it takes time
            stored = (
                f" ({plan.store_hits} from the store, {rechecked} of them stored before today's "
                "check and checked again)"
            )
        print(
            f"  {method}: fine reward {plan.fine_reward:.3f}, "
            f"{counted(plan.solves, 'solve')}{stored}, {plan.wall_s:.1f} s",
            flush=True,
        )
    print()
    print(format_table(plans))
    if args.verbose and "evolution" in plans and plans["evolution"].history:
        print(
            f"\nevolution history (K = {plans['evolution'].order}, xi = {scenario.planner.xi} m):"
        )
        print(format_history(plans["evolution"]))
    if args.report:
        print(f"wrote {write_json_atomic(args.report, make_report(scenario, plans))}")
    if args.plot:
        from mission.reporting.plots import plot_convergence, plot_planning

        print(f"wrote {plot_planning(scenario, plans, args.plot)}")
        if "evolution" in plans:
            path = convergence_path(args.plot)
            print(f"wrote {plot_convergence(plans['evolution'], path, plans.get('tensor'))}")
    return 0 if all(plan.success for plan in plans.values()) else 1
