"""`mission store info | prune`: what a leg store holds, and removing the leg problems not kept.

mission store info [--store PATH] [--scenario NAME|PATH ...]
mission store prune [--store PATH] [--keep NAME|PATH ...] [--keep-newer DAYS] [--dry-run]
    (at least one of --keep and --keep-newer)

The store is a cache (mission/legs/store.py): a removed leg is solved again when a run needs it.
"""

from __future__ import annotations

import argparse
import os
import sys

from mission.cli.common import add_store_path_argument, fail, path_argument, store_root
from mission.legs.store import FORMAT
from mission.reporting.versions import drake_version
from mission.wording import counted


def add_arguments(subparser: argparse.ArgumentParser) -> None:
    actions = subparser.add_subparsers(dest="action", metavar="ACTION", required=True)
    _add_action(
        actions,
        "info",
        "the store's leg problems: entries, size, newest entry, scenarios using them",
        "--scenario",
        "also name the problems of these scenarios (the built-in ones are always named)",
    )
    prune = _add_action(
        actions,
        "prune",
        "remove the leg problems that no kept scenario uses (their legs re-solve); give at "
        "least one of --keep and --keep-newer",
        "--keep",
        "scenarios (built-in names or YAML files) whose legs to keep",
    )
    prune.add_argument(
        "--keep-newer",
        type=float,
        metavar="DAYS",
        help="also keep every problem with an entry written in the last DAYS days",
    )
    prune.add_argument("--dry-run", action="store_true", help="list what would be removed")


def _add_action(actions, name: str, help_text: str, scenarios_flag: str, scenarios_help: str):
    """An action's parser with `--store PATH` and a list of scenarios."""
    parser = actions.add_parser(name, help=help_text, description=help_text)
    add_store_path_argument(parser, "the leg store")
    parser.add_argument(
        scenarios_flag,
        nargs="+",
        action="extend",  # given twice, both lists count
        default=[],
        metavar="NAME|PATH",
        type=path_argument,
        help=scenarios_help,
    )
    return parser


def run(args: argparse.Namespace) -> int:
    from mission.legs.store_upkeep import survey

    root, named = store_root(args.store)
    if args.action == "prune" and not os.path.exists(root):  # a mistyped path: nothing to do
        fail(f"{named}: no such folder, so no leg store to prune")
    try:
        store = survey(root)
    except NotADirectoryError:
        fail(f"{named}: is a file, expected a leg store folder")
    except OSError as error:
        fail(f"{named}: cannot read ({error.strerror or error})")
    if args.action == "info":
        return _info(store, args.scenario)
    return _prune(store, args)


def _folders_of(scenarios: list[str]) -> dict[str, str]:
    """Scenario (as given) -> the folder of its leg problem in a store."""
    from mission.legs.store import problem_folder, problem_hash
    from mission.scenario.loading import load_scenario

    return {name: problem_folder(problem_hash(load_scenario(name))) for name in scenarios}


def _info(store, scenarios: list[str]) -> int:
    from mission.legs.store_upkeep import age_days, human_bytes
    from mission.scenario.loading import builtin_names

    users: dict[str, list[str]] = {}  # folder -> the scenarios whose legs it holds
    for name, folder in _folders_of([*builtin_names(), *scenarios]).items():
        users.setdefault(folder, []).append(name)
    print(
        f"leg store {store.root}: {counted(store.problems, 'leg problem')}, "
        f"{entries(store.entries)}, {human_bytes(store.bytes)}"
    )
    if store.problems:
        print(f"{'problem':<16}  {'entries':>7}  {'size':>9}  {'newest entry':>12}  scenarios")
    for problem in store.problems:
        newest = f"{age_days(problem.newest):.1f} days" if problem.entries else "-"
        named = ", ".join(users.get(problem.name, [])) or "-"
        if problem.obsolete:
            named = f"- (entry format {problem.format!r:.20}, not this version's {FORMAT}: unread)"
        elif problem.other_drake:
            named = f"- (solved by drake {problem.drake!s:.20}, not this {drake_version()}: unread)"
        leftovers = ""
        if problem.temporaries:
            leftovers = f" ({counted(problem.temporaries, 'stale temporary file')})"
        print(
            f"{problem.name:<16}  {problem.entries:>7}  {human_bytes(problem.bytes):>9}  "
            f"{newest:>12}  {named}{leftovers}"
        )
    for path in store.foreign:
        print(f"not the store's (left alone): {path}")
    return 0


def entries(n: int) -> str:
    return counted(n, "entry", "entries")


def _removal_line(problem, verb: str, *, left: bool) -> str:
    """One line per removed problem: its folder, or its entries only when the folder stays for
    files that are not the store's."""
    from mission.legs.store_upkeep import human_bytes

    size = f"({entries(problem.entries)}, {human_bytes(problem.bytes)})"
    if not left:
        return f"{verb} {problem.path} {size}"
    return (
        f"{verb} the entries of {problem.path} {size}, not the folder: it holds files that are "
        "not the store's (`mission store info` lists them)"
    )


def _prune(store, args) -> int:
    from mission.legs.store_upkeep import age_days, human_bytes, prune

    if not args.keep and args.keep_newer is None:
        fail("store prune: give --keep NAME|PATH ... and/or --keep-newer DAYS (what to keep)")
    if args.keep_newer is not None and not args.keep_newer >= 0:
        fail(f"--keep-newer: must be a number of days >= 0, got {args.keep_newer}")
    folders = _folders_of(args.keep)
    keep = set(folders.values())
    if args.keep_newer is not None:
        keep |= {  # recent, and of this version's entry format (it reads no other)
            p.name
            for p in store.problems
            if p.entries and age_days(p.newest) <= args.keep_newer and not p.obsolete
        }
    result = prune(store, keep, dry_run=args.dry_run)
    # what failed stays: counted as kept, never as removed
    failed = [path for path, _ in result.failed]
    stayed = {p.name for p in result.removed if any(p.path in f.parents for f in failed)}
    removed = [p for p in result.removed if p.name not in stayed]
    temporaries = [path for path in result.temporaries if path not in failed]
    verb = "would remove" if args.dry_run else "removed"
    for problem in removed:
        print(_removal_line(problem, verb, left=problem.path in result.left))
    for path in temporaries:
        print(f"{verb} {path} (a stale temporary file)")
    kept = [p for p in store.problems if p.name in keep or p.name in stayed]
    print(
        f"{verb} {counted(removed, 'leg problem')} ({entries(sum(p.entries for p in removed))}, "
        f"{human_bytes(sum(p.bytes for p in removed))}) and "
        f"{counted(temporaries, 'stale temporary file')}; kept {len(kept)} "
        f"({entries(sum(p.entries for p in kept))})"
    )
    for path, reason in result.failed:
        print(f"mission: warning: store prune: {path}: cannot remove ({reason})", file=sys.stderr)
    stored = {p.name for p in store.problems}
    for name, folder in folders.items():
        if folder not in stored:
            print(f"  {name}: no legs stored")
    return 1 if result.failed else 0
