"""`mission campaign`: the planning methods on many random layouts.

    mission campaign --tasks 10 --obstacles 3 --count 20 --seed 0 --dask local:2 \\
        --out out/campaign.json --plot out/campaign.png
    mission campaign --base my_spacecraft.yaml --tasks 8 --count 8 --out out/mine.json
"""

from __future__ import annotations

import argparse

from mission.cli.common import (
    add_executor_arguments,
    add_layout_arguments,
    add_progress_argument,
    add_store_arguments,
    check_outputs,
    check_setting_flags,
    fail,
    input_files,
    layout_base,
    model_inputs,
    open_executor,
    open_store,
    path_argument,
)
from mission.planning.methods import METHODS
from mission.reporting.files import ensure_distinct
from mission.wording import counted


# --- mission campaign ----------------------------------------------------------------------------
def add_arguments(subparser: argparse.ArgumentParser) -> None:

    add_layout_arguments(subparser)
    subparser.add_argument("--count", type=int, default=20, help="layouts (default 20)")
    subparser.add_argument(
        "--seed", type=int, default=0, help="layout i has seed SEED + i (default 0)"
    )
    subparser.add_argument(
        "--methods",
        nargs="+",
        choices=METHODS,
        default=list(METHODS),
        help="methods run on every layout (default: all three)",
    )
    subparser.add_argument(
        "--out",
        required=True,
        metavar="PATH",
        type=path_argument,
        help="campaign JSON, rewritten after each layout; resumed if present",
    )
    subparser.add_argument(
        "--plot",
        metavar="PATH",
        type=path_argument,
        help="box plots per method, in the format the suffix names (.png, .pdf, .svg, ...)",
    )
    add_progress_argument(subparser)
    # A campaign has no one scenario whose planner.workers could choose: one layout at a time.
    add_executor_arguments(
        subparser, what="the layouts (one layout per job)", default="1, one layout at a time"
    )
    subparser.add_argument(
        "--planner-workers",
        type=int,
        default=1,
        metavar="N",
        help="local processes of each planner, the layouts one after another (default 1)",
    )
    add_store_arguments(subparser)


def run(args: argparse.Namespace) -> int:
    from mission.execution.campaign import (
        MAX_LAYOUTS,
        CampaignSpec,
        check_budget,
        draw_layouts,
        run_campaign,
    )
    from mission.execution.campaign_summary import format_summary

    if not 1 <= args.count <= MAX_LAYOUTS:
        fail(
            f"--count: must be from 1 to {MAX_LAYOUTS} (the output is rewritten after each "
            f"layout; split a larger campaign by --seed), got {str(args.count):.30}"
        )
    _check_planner_workers(args)
    check_setting_flags(args)
    outputs = {"--out": args.out, "--plot": args.plot}
    check_outputs(outputs, inputs=input_files(base=args.base), figures=["--plot"])
    methods = tuple(m for m in METHODS if m in args.methods)
    base = layout_base(args)
    spec = CampaignSpec(
        tasks=args.tasks,
        obstacles=args.obstacles,
        count=args.count,
        seed=args.seed,
        methods=methods,
        vehicle=args.vehicle,  # None: the base's, or planar (CampaignSpec resolves it)
        base=base,
    )
    # Every layout drawn before the store and the workers open: bad counts, and a layout that
    # cannot be drawn, fail here in one line (so run_campaign need not draw them again).
    first = draw_layouts(spec, range(spec.count), progress=not args.no_progress)
    ensure_distinct(outputs, model_inputs(first))
    check_budget(spec, first)
    store = open_store(args, first)
    executor = open_executor(args)
    try:
        print(
            f"campaign: {counted(spec.count, f'{spec.vehicle} layout')}"
            f"{'' if base is None else f' for {base.name}'} of {counted(spec.tasks, 'task')} and "
            f"{counted(spec.obstacles, 'obstacle')} (seeds {spec.seed}..{spec.seed + spec.count - 1}), methods "
            f"{', '.join(methods)}, on {executor.description}",
            flush=True,
        )
        data = run_campaign(
            spec,
            args.out,
            executor=executor,
            store_root=None if store is None else store.root,
            progress=not args.no_progress,
            planner_workers=args.planner_workers,
            drawn=True,  # above, before the store and the workers opened
        )
    finally:  # an interrupt (mission.cli.interrupts) stops the workers here
        executor.close()
    print(format_summary(data))
    print(f"wrote {args.out}")
    if args.plot:
        from mission.execution.campaign_summary import plot_campaign

        print(f"wrote {plot_campaign(data, args.plot)}")
    failures = [
        f"warning: layout {layout['index']} (seed {layout['seed']}) {method}: a leg failed "
        f"({', '.join(result['failed_statuses']) or 'no status'})"
        for layout in data["layouts"]
        for method, result in layout["methods"].items()
        if not result["success"]
    ]
    for line in failures:  # as `mission plan` names its failed legs
        print(line)
    return 1 if failures else 0


def _check_planner_workers(args: argparse.Namespace) -> None:
    if args.planner_workers < 1:
        fail(f"--planner-workers: must be >= 1, got {args.planner_workers}")
    if args.planner_workers > 1 and (args.workers or args.dask):
        fail("--planner-workers: the layouts then run one after another; drop --workers / --dask")
