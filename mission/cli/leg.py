"""`mission leg`: solve a chain of legs from the start state, each from the previous arrival.

mission leg --scenario table1 --chain 5 3 --json out/legs.json
"""

from __future__ import annotations

import argparse

from mission.cli.common import (
    add_scenario_argument,
    add_store_arguments,
    check_outputs,
    check_setting_flags,
    fail,
    input_files,
    model_inputs,
    named_by_file,
    open_store,
    path_argument,
)
from mission.reporting.files import write_json_atomic
from mission.reporting.versions import software_versions
from mission.scenario.loading import load_scenario
from mission.vehicles.models import spacecraft_digest
from mission.wording import counted

# --- mission leg ---------------------------------------------------------------------------------
LEG_COLUMNS = (  # (heading, width, format)
    ("from", 4, "d"),
    ("to", 4, "d"),
    ("TOA [s]", 9, ".3f"),
    ("cost", 9, ".4f"),
    ("reward", 9, ".3f"),
    ("status", 28, "s"),
    ("iterations", 10, "d"),
    ("solve [s]", 9, ".2f"),  # the leg's solve (a stored leg's: when it was solved)
)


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
    subparser.add_argument(
        "--json", metavar="PATH", type=path_argument, help="write the scenario and the legs as JSON"
    )


def run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    chain = _checked_chain(args.chain, scenario)
    check_setting_flags(args)
    check_outputs(
        {"--json": args.json},
        inputs={**input_files(scenario=args.scenario), **model_inputs(scenario)},
    )

    store = open_store(args, scenario)
    from mission.legs.cache import LegCache
    from mission.legs.capture_room import check_capture_room

    cache = LegCache(scenario, store=store)
    solver = cache.solver
    with named_by_file(args.scenario):  # a task of the chain no leg can end at
        check_capture_room(scenario, solver.vehicle, chain)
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
            f"leg store {store.root}: {cache.store_hits} of {counted(legs, 'leg')} read, "
            f"{cache.solves - cache.store_hits} solved"
        )
    if args.json:
        digest = spacecraft_digest(scenario.spacecraft)  # what a re-check needs unchanged
        data = {
            "scenario": scenario.to_dict(),
            "model_sha256": digest,
            "software": software_versions(),
            "chain": chain,
            "legs": legs,
        }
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
        f"solve time {sum(leg['wall_s'] for leg in legs):.2f} s"
    )
    failed = [leg for leg in legs if not leg["success"]]
    if failed:
        leg, skipped = failed[0], requested - len(legs)
        after = f"; the {_count(skipped, 'leg')} after it not solved" if skipped else ""
        print(f"leg {leg['from']} -> {leg['to']} failed ({leg['status']}){after}")


def _count(number: int, noun: str) -> str:
    return f"{number} {noun}" if number == 1 else f"{number} {noun}s"
