"""The `mission` command line (also `python -m mission`).

Each subcommand is a module of `mission.cli` that defines `add_arguments(subparser)` and
`run(args) -> int`, registered in `SUBCOMMANDS`:

    mission leg --scenario table1 --chain 5 3 --json out/legs.json
    mission plan --scenario table1 --method all --report out/report.json
    mission simulate --scenario table1 --record out/mission.html
    mission scenario random --tasks 10 --seed 0 -o out/random.yaml
    mission campaign --tasks 10 --count 20 --out out/campaign.json
    mission store info

User errors (a bad scenario, an unknown task id, an unwritable path: any `MissionError`) print one
line `mission: error: ...` to stderr and exit with status 2; a failed leg or run exits with status
1 after everything has been printed and written. A flag argparse refuses is one line too,
`mission plan: error: argument --workers: ... (see mission plan --help)`, status 2. Ctrl-C or SIGTERM prints one line
`mission: interrupted` and exits with status 130 or 143 (`mission.cli.interrupts`).
"""

from __future__ import annotations

import importlib
import itertools
import sys

from mission.cli.common import ArgumentParser
from mission.cli.interrupts import interrupts_deferred, run_interruptibly, user_errors
from mission.cli.streams import readers_may_leave

PROG = "mission"

# (name, module, help); the modules are imported when the parser is built, and pydrake only
# once the arguments are parsed (`_run`: --help and a bad flag stay quick).
SUBCOMMANDS = (
    ("leg", "mission.cli.leg", "solve a chain of transfers (legs) from the start state"),
    ("plan", "mission.cli.plan", "plan the task order (see README, Planning)"),
    ("simulate", "mission.cli.simulate", "simulate a mission (see README, Simulation)"),
    ("scenario", "mission.cli.scenario", "write scenarios (random layouts)"),
    (
        "campaign",
        "mission.cli.campaign",
        "the planning methods on many random layouts (see README, Campaigns)",
    ),
    ("store", "mission.cli.store", "what the leg store holds; prune the leg problems not kept"),
)


def main(argv: list[str] | None = None) -> int:
    """Runs the command line; returns the exit status: 0 ok, 1 a failed leg or run, 2 user error,
    130 or 143 interrupted (SIGINT, SIGTERM)."""
    with readers_may_leave():  # `mission plan ... | head` still writes its report
        return run_interruptibly(_run, argv, on_error=user_errors(PROG))


def _run(argv) -> int:
    parser = build_parser()
    leading = _leading_flags(sys.argv[1:] if argv is None else argv)
    if leading and not any(map(_asks_help, leading)):  # argparse would say COMMAND is missing
        parser.error(f"unrecognized arguments before the command: {' '.join(leading)}")
    args, unknown = parser.parse_known_args(argv)
    if unknown:  # refused by the subcommand's parser, which names its own --help
        args.parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    with interrupts_deferred():  # a signal cutting pydrake's start prints its stack
        import pydrake.common  # noqa: F401
    return int(args.run(args))


def _leading_flags(argv) -> list[str]:
    """The flags before the command: `mission` itself has none but --help."""
    return list(itertools.takewhile(lambda word: word.startswith("-"), argv))


def _asks_help(flag: str) -> bool:
    """-h, --help, or an abbreviation of it that argparse takes (--he)."""
    return flag == "-h" or (len(flag) > 2 and "--help".startswith(flag))


def build_parser() -> ArgumentParser:
    parser = ArgumentParser(
        prog=PROG, description="Multi-target spacecraft mission planning with Drake."
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module_name, help_text in SUBCOMMANDS:
        module = importlib.import_module(module_name)
        subparser = subparsers.add_parser(name, help=help_text, description=help_text)
        module.add_arguments(subparser)
        subparser.set_defaults(run=module.run)
    return parser


if __name__ == "__main__":  # python -m mission.cli.main, the module the entry point names
    raise SystemExit(main())
