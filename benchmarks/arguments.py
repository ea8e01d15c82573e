"""What the benchmark scripts share about their command lines: counts checked by argparse, the
files a run will write checked before it starts, and one exit status for every script.

Exit status (every script in benchmarks/): 0 when every check and target it prints is met, 1
when one is missed (a `[MISS]` line, a leg that fails, a plan that differs), 2 for bad input (a
one-line error naming the option and the value), 130 / 143 when interrupted.
"""

from __future__ import annotations

import argparse
import math

from mission.cli.common import (
    ArgumentParser,
    check_outputs,
    input_files,
    integer_at_least,
    path_argument,
    positive_int,
)
from mission.execution.executor import parse_dask

__all__ = [
    "ArgumentParser",
    "add_scenarios_argument",
    "check",
    "check_outputs",
    "check_within",
    "dask_spec",
    "description",
    "exit_status",
    "input_files",
    "load_scenarios",
    "non_negative_int",
    "path_argument",
    "positive_float",
    "positive_int",
    "script_parser",
]


def description(doc: str) -> str:
    """A script's --help description: the first paragraph of its docstring, whole (its first
    line alone often stops mid-sentence)."""
    return " ".join(doc.strip().split("\n\n")[0].split())


def script_parser(doc: str) -> ArgumentParser:
    """A script's parser: its docstring's first paragraph as the description, and errors of one
    line (`mission.cli.common.ArgumentParser`)."""
    return ArgumentParser(description=description(doc))


def add_scenarios_argument(parser, default: list[str], help_text: str) -> None:
    """`--scenario NAME|PATH ...`, one or more scenarios (`load_scenarios` reads them)."""
    parser.add_argument(
        "--scenario", nargs="+", default=default, type=path_argument, help=help_text
    )


def load_scenarios(names) -> list[tuple[str, object]]:
    """(name, Scenario) of each of `names`, all loaded before any is run: a bad name fails at once."""
    from mission.scenario.loading import load_scenario

    return [(name, load_scenario(name)) for name in names]


def non_negative_int(text: str) -> int:
    """An argparse type: an integer >= 0."""
    return integer_at_least(text, 0)


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text}")
    return value


def dask_spec(text: str) -> str:
    """An argparse type: `local`, `local:N` or `tcp://HOST:PORT` (as `mission --dask`)."""
    try:
        parse_dask(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error).removeprefix(f"--dask {text}: ")) from None
    return text


def check(label: str, ok: bool, detail: str) -> bool:
    """Prints a target's line, `[PASS]` or `[MISS]`; returns `ok` (for `ok &= check(...)`)."""
    print(f"  [{'PASS' if ok else 'MISS'}] {label}: {detail}")
    return ok


def check_within(label: str, value: float, reference: float, tolerance: float) -> bool:
    """`check` that `value` is within `tolerance` (a share) of `reference`, either way, printed as
    `value vs reference (value / reference in %)`."""
    return check(
        label,
        abs(value / reference - 1.0) <= tolerance,
        f"{value:.3f} vs {reference:.3f} ({100 * value / reference:.2f} %)",
    )


def exit_status(ok: bool) -> int:
    """0 when every check and target was met, 1 when one was missed."""
    return 0 if ok else 1
