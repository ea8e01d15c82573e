"""What the subcommands share: the user-error type of the command line, and the arguments and
set-up of the scenario, the leg store and the executor, the same for every subcommand."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from pathlib import Path

from mission.errors import MissionError, OutputError, ScenarioError
from mission.execution.executor import make_executor, parse_dask
from mission.legs.store import LegStore, default_store_origin, default_store_path
from mission.legs.store_upkeep import survey
from mission.reporting.files import ensure_distinct, ensure_writable
from mission.scenario.vehicle_forms import VEHICLES
from mission.vehicles.models import model_files
from mission.wording import counted


class CliError(MissionError):
    """A bad command-line argument; the message is one line naming the argument at fault."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser whose errors are one line, `PROG: error: MESSAGE (see PROG --help)`,
    exit status 2: the usage block argparse prints first pushed the error off a narrow
    terminal's last line, and every other bad input of the project is one line. Subparsers are
    of the same class (argparse makes them of their parent's). Each parser is its namespace's
    default `parser`, so that the innermost one a command line reached names its own --help when
    the command refuses a flag (`mission.cli.main`)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.set_defaults(parser=self)

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def fail(message: str):
    """Raises CliError(message): the command prints `mission: error: <message>` and exits 2."""
    raise CliError(message)


def _named_by_flag(check, path: str, flag: str) -> None:
    """`check(path)`, its OutputError (one line naming the path) as `flag PATH: ...`."""
    try:
        check(path)
    except OutputError as error:
        fail(f"{flag} {error}")


@contextlib.contextmanager
def named_by_file(name_or_path):
    """A ScenarioError found once the legs are set up (a task without room for a capture pose)
    named by the scenario's file, as loading names its errors."""
    from mission.scenario.loading import source_name

    try:
        yield
    except ScenarioError as error:
        raise ScenarioError(f"{source_name(name_or_path)}: {error}") from None


def check_outputs(outputs: dict, *, inputs: dict | None = None, figures=(), pages=()) -> None:
    """Before anything runs, the files a command will write, `{flag: path}` (None: not asked
    for): each flag of `figures` names a format matplotlib writes (`figure_format`), each of
    `pages` a Meshcat recording's .html (`check_recording_name`), no output is another one or
    one of the `inputs` (`ensure_distinct`), and each can be written, its folder created
    (`ensure_writable`). A run then never ends on a path it cannot write.

    Raises:
        CliError, OutputError: one line naming the flag or the path.
    """
    from mission.reporting.files import check_recording_name, figure_format

    for flags, check in ((figures, figure_format), (pages, check_recording_name)):
        for flag in flags:
            if outputs.get(flag):
                _named_by_flag(check, outputs[flag], flag)
    ensure_distinct(outputs, inputs)
    for path in outputs.values():
        if path:
            ensure_writable(path)


def integer_at_least(text: str, minimum: int) -> int:
    """`text` as an integer >= `minimum`, for argparse types (argparse prints the
    ArgumentTypeError of a bad one as one line)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected an integer >= {minimum}, got {text!r}"
        ) from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {value}")
    return value


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1."""
    return integer_at_least(text, 1)


def path_argument(text: str) -> str:
    """An argparse type: a path that is not empty (`--json ""` would write nothing, silently)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a path, got an empty one")
    return text


SCENARIO_ARGUMENTS = ("scenario", "scenarios", "base")  # they take a built-in's name too


def input_files(**flags) -> dict[str, str]:
    """{--flag: path} of a command's inputs that name an existing file, given as `flag=value`
    (a list for a flag given several times: `--flag[i]`; None and empty lists left out); a
    scenario argument's built-in name by its YAML file in the package (an editable install's own
    source): what an output must not overwrite (`ensure_distinct`, `check_outputs`)."""
    from mission.scenario.loading import scenario_file

    files = {}
    for name, value in flags.items():
        values = value if isinstance(value, (list, tuple)) else [value]
        for i, item in enumerate(v for v in values if v):
            path = scenario_file(item) if name in SCENARIO_ARGUMENTS else item
            if path and os.path.isfile(path):
                files[f"--{name}" + (f"[{i}]" if len(values) > 1 else "")] = str(path)
    return files


def model_inputs(scenario) -> dict[str, str]:
    """{what: path} of the files the scenario's spacecraft model reads (its file, the files it
    includes, their meshes: `mission.vehicles.models.model_files`): inputs of every command
    that loads the scenario, which no output may overwrite (`ensure_distinct`)."""
    craft = scenario.spacecraft
    files = model_files(craft.model, dict(craft.packages))
    return {
        "spacecraft.model" if i == 0 else f"a file of spacecraft.model ({path.name})": str(path)
        for i, path in enumerate(files)
    }


def add_scenario_argument(subparser: argparse.ArgumentParser, default_text: str = "table1") -> None:
    """`--scenario NAME|PATH`, the same for every subcommand (`default_text` says what is flown
    without it where that is not table1 alone)."""
    subparser.add_argument(
        "--scenario",
        default="table1",
        metavar="NAME|PATH",
        type=path_argument,
        help=f"built-in scenario name or YAML file (default: {default_text})",
    )


def add_progress_argument(subparser: argparse.ArgumentParser) -> None:
    """`--no-progress`: without it a long run shows a bar in a terminal and a line every
    half-minute in a log (mission.reporting.progress)."""
    subparser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress (by default a bar in a terminal, a line every 30 s in a log)",
    )


def add_store_path_argument(
    subparser: argparse.ArgumentParser, what: str = "persistent leg store"
) -> None:
    """`--store PATH` (default: `default_store_path()`)."""
    subparser.add_argument(
        "--store",
        metavar="PATH",
        type=path_argument,
        help=f"{what} (default {default_store_path()})",
    )


def add_store_arguments(subparser: argparse.ArgumentParser) -> None:
    """`--store PATH` and `--no-store`, the same for every subcommand that solves legs."""
    add_store_path_argument(subparser)
    subparser.add_argument(
        "--no-store", action="store_true", help="neither read nor write the leg store"
    )


def add_executor_arguments(
    subparser: argparse.ArgumentParser,
    *,
    what: str,
    default: str = "the scenario's planner.workers, 1: this process",
) -> None:
    """`--workers N` and `--dask local[:N] | tcp://HOST:PORT`; `default` says what `--workers`
    defaults to (`open_executor`)."""
    subparser.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help=f"local processes for {what} (default: {default})",
    )
    subparser.add_argument(
        "--dask",
        metavar="SPEC",
        help=f"run {what} on Dask: local[:N] starts a LocalCluster of N "
        "workers (2 by default), tcp://HOST:PORT joins a running scheduler",
    )


def check_setting_flags(args: argparse.Namespace) -> None:
    """The leg store's and the executor's flags checked on their own, before a command creates
    anything (an output's folder, the store's): a refused flag leaves no folder behind."""
    if args.no_store and args.store:
        fail("--store and --no-store: give one of them")
    if hasattr(args, "dask"):  # the commands with --workers / --dask
        check_executor_flags(args)


def open_store(args: argparse.Namespace, scenario):
    """The LegStore the flags ask for, or None with --no-store; its folder is created only once
    the setting flags pass (`check_setting_flags`)."""
    check_setting_flags(args)
    if args.no_store:
        return None
    root, named = store_root(args.store)
    ensure_store_folder(root, named=named, or_else="; or give --no-store")
    store = LegStore(root, scenario)
    note_older_formats(store)
    return store


def note_older_formats(store: LegStore) -> None:
    """One note on stderr when none of this scenario's legs are in the store yet and the store
    holds entries of another format or another drake release, which this install does not read:
    after an upgrade that changed the legs (docs/method.md 14.2, 14.3), or of drake, the legs a
    user kept are solved again, and their disk space is theirs to reclaim. (A scenario new to
    the store, an edited one or a campaign's layout, gets the note too: the store cannot tell
    which old legs were its.)"""
    if store.folder.exists():
        return
    problems = survey(store.root).problems
    older = sum(p.entries for p in problems if p.obsolete)
    other_drake = sum(p.entries for p in problems if p.other_drake)
    kinds = []
    if older:
        kinds.append(f"{counted(older, 'entry', 'entries')} of another entry format")
    if other_drake:
        kinds.append(f"{counted(other_drake, 'entry', 'entries')} another drake solved")
    if kinds:
        print(
            f"mission: note: leg store {store.root}: none of this scenario's legs are stored "
            f"yet, and this install reads none of its {' or its '.join(kinds)} "
            "(legs stored before an upgrade are solved again; mission store info lists them, "
            "mission store prune --keep-newer DAYS removes them)",
            file=sys.stderr,
        )


def store_root(store_flag: str | None) -> tuple[str | Path, str]:
    """The leg store's folder, `--store`'s or the default, and how a message names it: the flag
    and its path, or `leg store PATH (the default, from XDG_CACHE_HOME)`, so that an error never
    names a flag the user did not give."""
    if store_flag:
        return store_flag, f"--store {store_flag}"
    root = default_store_path()
    return root, f"leg store {root} (the default, {default_store_origin()})"


def ensure_store_folder(root, *, or_else: str = "", named: str | None = None) -> None:
    """`--store ROOT` made a folder, before anything runs: CliError for a file, or a folder that
    cannot be created (under a file), which would warn at every leg read and keep nothing. A
    folder that exists but is read-only is taken: it serves its legs (LegStore.put warns once
    that it keeps no new ones). The messages begin with `named` (`store_root`; by default
    `--store ROOT`); `or_else` ends the second one (the command's way out)."""
    named = named or f"--store {root}"
    if os.path.exists(root) and not os.path.isdir(root):
        fail(f"{named}: is a file, expected a folder")
    try:
        if os.path.islink(root) and not os.path.exists(root):  # mkdir would say "File exists"
            os.stat(root)  # raises the reason: a loop of symbolic links, a missing target
        Path(root).mkdir(parents=True, exist_ok=True)
    except OSError as error:
        fail(f"{named}: cannot create it ({error.strerror or error}){or_else}")


def check_executor_flags(args: argparse.Namespace) -> None:
    """`--workers N` and `--dask SPEC`: one of them, N >= 1, SPEC one `parse_dask` takes (CliError,
    one line naming the flag, otherwise)."""
    workers = getattr(args, "workers", None)
    if workers is not None and args.dask is not None:
        fail("--workers and --dask: give one of them (--dask local:N for N Dask workers)")
    if workers is not None and workers < 1:
        fail(f"--workers: must be >= 1, got {workers}")
    if args.dask is not None:
        try:
            parse_dask(args.dask)
        except ValueError as error:
            fail(str(error))


def open_executor(args: argparse.Namespace, scenario=None):
    """The executor the flags ask for (serial, a local pool or Dask); close it when done.

    `--workers` defaults to the scenario's planner.workers. The workers are an execution
    setting: they change neither the plan nor the report's scenario (docs/method.md, section 9).
    """
    check_executor_flags(args)
    workers = getattr(args, "workers", None)
    if workers is None and scenario is not None:
        workers = scenario.planner.workers
    if args.dask is not None:
        address, _ = parse_dask(args.dask)
        try:
            return make_executor(workers=workers or 1, dask=args.dask)
        except (OSError, TimeoutError) as error:
            fail(f"--dask {address}: cannot connect ({error})")
    return make_executor(workers=workers or 1)


def add_layout_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--tasks", type=int, default=10, metavar="M", help="tasks (default 10)")
    parser.add_argument(
        "--obstacles", type=int, default=3, metavar="N", help="obstacles (default 3)"
    )
    parser.add_argument(
        "--vehicle",
        choices=VEHICLES,
        help="vehicle of the layouts (default planar, or the base scenario's)",
    )
    parser.add_argument(
        "--base",
        metavar="NAME|PATH",
        type=path_argument,
        help="draw the layouts for this scenario's spacecraft, workspace and settings (a "
        "built-in name or a YAML file: your own spacecraft, say) instead of the vehicle's "
        "defaults; the layouts keep everything of it but its start, tasks and obstacles",
    )


def layout_base(args: argparse.Namespace):
    """The LayoutBase of `--base` (None without it); one that does not load is a one-line error.
    The layouts' vehicle is resolved where they are drawn (`layouts.layout_vehicle`)."""
    from mission.scenario.layout_base import load_layout_base

    return None if args.base is None else load_layout_base(args.base)
