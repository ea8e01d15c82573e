"""`mission scenario random`: a seeded random layout, written as a scenario file.

mission scenario random --tasks 10 --obstacles 3 --seed 0 -o out/random.yaml
mission scenario random --tasks 8 --base my_spacecraft.yaml --seed 0 -o out/mine.yaml
"""

from __future__ import annotations

import argparse

from mission.cli.common import (
    add_layout_arguments,
    check_outputs,
    fail,
    input_files,
    layout_base,
    model_inputs,
    path_argument,
)
from mission.reporting.files import ensure_distinct, write_text_atomic
from mission.scenario.layouts import LayoutError, random_layout
from mission.wording import counted


# --- mission scenario random ---------------------------------------------------------------------
def add_arguments(subparser: argparse.ArgumentParser) -> None:
    actions = subparser.add_subparsers(dest="action", metavar="ACTION", required=True)
    random = actions.add_parser(
        "random", help="write a seeded random layout (valid by construction)"
    )
    add_layout_arguments(random)
    random.add_argument("--seed", type=int, default=0, help="layout seed (default 0)")
    random.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="PATH",
        type=path_argument,
        help="the YAML to write",
    )


def run(args: argparse.Namespace) -> int:
    check_outputs({"-o": args.output}, inputs=input_files(base=args.base))
    try:
        scenario, text = random_layout(
            tasks=args.tasks,
            obstacles=args.obstacles,
            seed=args.seed,
            vehicle=args.vehicle,
            base=layout_base(args),
        )
    except LayoutError as error:
        fail(str(error))
    ensure_distinct({"-o": args.output}, model_inputs(scenario))
    path = write_text_atomic(args.output, text)
    print(
        f"wrote {path}: {scenario.name}, {counted(scenario.tasks, 'task')}, "
        f"{counted(scenario.obstacles, 'obstacle')}"
    )
    return 0
