"""The `mission` command line (also `python -m mission`).

Subcommands are registered from `SUBCOMMANDS`: each names a module that defines
`add_arguments(subparser)` and `run(args) -> int`. `leg` lives here; `plan` and `simulate` are
registered when their modules can be imported.

    mission leg --scenario table1 --chain 5 3 --json out/legs.json

User errors (a bad scenario, an unknown task id, an unwritable path) print one line
`mission: error: ...` to stderr and exit with status 2; a failed leg exits with status 1 after
everything has been printed and written.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from dataclasses import dataclass

from mission.report_io import CliError, ensure_writable, fail, write_json_atomic
from mission.scenario import ScenarioError, load_scenario

__all__ = ["SUBCOMMANDS", "CliError", "Subcommand", "fail", "main"]

PROG = "mission"


@dataclass(frozen=True)
class Subcommand:
    name: str
    module: str  # defines add_arguments(subparser) and run(args) -> int
    help: str
    optional: bool = False  # skipped when the module is not there


SUBCOMMANDS = (
    Subcommand("leg", __name__, "solve a chain of transfers (legs) from the start state"),
    Subcommand("plan", "mission.cli_plan", "plan the task order (see README, Planning)", True),
    Subcommand(
        "simulate", "diagrams.cli_simulate", "simulate a mission (see README, Simulation)", True
    ),
    Subcommand("scenario", "mission.cli_campaign", "write scenarios (random layouts)", True),
    Subcommand(
        "campaign",
        "mission.cli_campaign:campaign",
        "the planning methods on many random layouts (see README, Campaigns)",
        True,
    ),
)


def main(argv: list[str] | None = None) -> int:
    """Runs the command line; returns the exit status: 0 ok, 1 a failed leg or run, 2 user error."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except (CliError, ScenarioError) as error:
        print(f"{PROG}: error: {_one_line(error)}", file=sys.stderr)
        return 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG, description="Multi-target spacecraft mission planning with Drake."
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in SUBCOMMANDS:
        module = _import_subcommand(command)
        if module is None:
            continue
        subparser = subparsers.add_parser(command.name, help=command.help, description=command.help)
        module.add_arguments(subparser)
        subparser.set_defaults(run=module.run)
    return parser


def _import_subcommand(command: Subcommand):
    """The module of `command`; None when an optional module is not there (other errors raise)."""
    if command.module == __name__:
        return sys.modules[__name__]
    name, _, attribute = command.module.partition(":")  # "module:object" names a namespace in it
    try:
        module = importlib.import_module(name)
        return getattr(module, attribute) if attribute else module
    except ModuleNotFoundError as error:
        missing = error.name or ""
        parents = name.split(".")
        own = {".".join(parents[: i + 1]) for i in range(len(parents))}
        if command.optional and missing in own:
            return None
        raise


def _one_line(error: Exception) -> str:
    return " ".join(str(error).split())


# --- mission leg ---------------------------------------------------------------------------------
LEG_COLUMNS = (  # (heading, width, format)
    ("from", 4, "d"),
    ("to", 4, "d"),
    ("TOA [s]", 9, ".3f"),
    ("cost", 9, ".4f"),
    ("reward", 9, ".3f"),
    ("status", 28, "s"),
    ("iterations", 10, "d"),
    ("wall [s]", 8, ".2f"),
)


def add_scenario_argument(subparser: argparse.ArgumentParser) -> None:
    """`--scenario NAME|PATH`, the same for every subcommand."""
    subparser.add_argument(
        "--scenario",
        default="table1",
        metavar="NAME|PATH",
        help="built-in scenario name or YAML file (default: table1)",
    )


def add_store_arguments(subparser: argparse.ArgumentParser) -> None:
    """`--store PATH` and `--no-store`, the same for every subcommand that solves legs."""
    from mission.store import default_store_path

    subparser.add_argument(
        "--store", metavar="PATH", help=f"persistent leg store (default {default_store_path()})"
    )
    subparser.add_argument(
        "--no-store", action="store_true", help="neither read nor write the leg store"
    )


def add_executor_arguments(subparser: argparse.ArgumentParser, *, what: str) -> None:
    """`--workers N` and `--dask local[:N] | tcp://HOST:PORT`."""
    subparser.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help=f"local processes for {what} (default 1: this process)",
    )
    subparser.add_argument(
        "--dask",
        metavar="SPEC",
        help=f"run {what} on Dask: local[:N] starts a LocalCluster of N "
        "workers (2 by default), tcp://HOST:PORT joins a running scheduler",
    )


def open_store(args: argparse.Namespace, scenario):
    """The LegStore the flags ask for, or None with --no-store."""
    from mission.store import LegStore, default_store_path

    if args.no_store:
        if args.store:
            fail("--store and --no-store: give one of them")
        return None
    root = args.store or default_store_path()
    if os.path.exists(root) and not os.path.isdir(root):
        fail(f"--store {root}: is a file, expected a folder")
    return LegStore(root, scenario)


def open_executor(args: argparse.Namespace):
    """The executor the flags ask for (serial, a local pool or Dask); close it when done."""
    from mission.executor import make_executor, parse_dask

    workers = getattr(args, "workers", None)
    if workers is not None and workers < 1:
        fail(f"--workers: must be >= 1, got {workers}")
    if args.dask is not None:
        try:
            address, _ = parse_dask(args.dask)
        except ValueError as error:
            fail(str(error))
        try:
            return make_executor(workers=workers or 1, dask=args.dask)
        except (OSError, TimeoutError) as error:
            fail(f"--dask {address}: cannot connect ({error})")
    return make_executor(workers=workers or 1)


def add_arguments(subparser: argparse.ArgumentParser) -> None:
    add_scenario_argument(subparser)
    add_store_arguments(subparser)
    subparser.add_argument(
        "--chain",
        type=int,
        nargs="+",
        required=True,
        metavar="ID",
        help="task ids visited in order: 0 -> ID1 -> ID2 ..., each leg from the previous arrival",
    )
    subparser.add_argument("--json", metavar="PATH", help="write the scenario and the legs as JSON")


def run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    chain = _checked_chain(args.chain, scenario)
    if args.json:
        ensure_writable(args.json)

    store = open_store(args, scenario)
    from mission.legs import LegCache  # imports pydrake: after the cheap checks

    cache = LegCache(scenario, store=store)
    solver = cache.solver
    nodes = [0, *chain]
    route = " -> ".join(map(str, nodes))
    print(f"scenario {scenario.name}: chain {route} ({_count(len(chain), 'leg')})")
    print(_row([heading for heading, _, _ in LEG_COLUMNS], header=True))
    legs, state = [], solver.start_state()
    for origin, target in zip(nodes[:-1], nodes[1:]):
        leg = cache.solve(state, target)
        legs.append({"from": origin, "to": target, "success": leg.success, **leg.to_dict()})
        print(_leg_row(origin, target, leg), flush=True)
        if not leg.success:
            break
        state = leg.arrival_state
    _print_totals(legs, len(chain))
    if store is not None:
        print(
            f"leg store {store.root}: {cache.store_hits} of {len(legs)} legs read, "
            f"{cache.solves - cache.store_hits} solved"
        )
    if args.json:
        data = {"scenario": scenario.to_dict(), "chain": chain, "legs": legs}
        path = write_json_atomic(args.json, data)
        print(f"wrote {path}")
    return 0 if len(legs) == len(chain) and all(leg["success"] for leg in legs) else 1


def _checked_chain(chain: list[int], scenario) -> list[int]:
    known = set(scenario.task_ids)
    seen: set[int] = set()
    for task_id in chain:
        if task_id not in known:
            fail(
                f"--chain: unknown task id {task_id} in scenario {scenario.name!r} "
                f"(task ids: {', '.join(map(str, scenario.task_ids))})"
            )
        if task_id in seen:
            fail(f"--chain: task id {task_id} is repeated (each task is visited once)")
        seen.add(task_id)
    return list(chain)


def _leg_row(origin: int, target: int, leg) -> str:
    values = (leg.toa, leg.cost, leg.reward, leg.status, leg.iterations, leg.wall_s)
    return _row([origin, target, *values])


def _row(values, *, header: bool = False) -> str:
    cells = []
    for value, (_, width, spec) in zip(values, LEG_COLUMNS):
        text = str(value) if header else format(value, spec)
        cells.append(text.ljust(width) if spec == "s" else text.rjust(width))
    return "  ".join(cells).rstrip()


def _print_totals(legs: list[dict], requested: int) -> None:
    solved = sum(leg["success"] for leg in legs)
    print(
        f"total: {solved}/{requested} legs solved, "
        f"TOA {sum(leg['toa'] for leg in legs):.3f} s, "
        f"cost {sum(leg['cost'] for leg in legs):.4f}, "
        f"reward {sum(leg['reward'] for leg in legs):.3f}, "
        f"{sum(leg['iterations'] for leg in legs)} iterations, "
        f"wall {sum(leg['wall_s'] for leg in legs):.2f} s"
    )
    failed = [leg for leg in legs if not leg["success"]]
    if failed:
        leg, skipped = failed[0], requested - len(legs)
        after = f"; the {_count(skipped, 'leg')} after it not solved" if skipped else ""
        print(f"leg {leg['from']} -> {leg['to']} failed ({leg['status']}){after}")


def _count(number: int, noun: str) -> str:
    return f"{number} {noun}" if number == 1 else f"{number} {noun}s"
