"""What the benchmark scripts share about their command lines: counts checked by argparse, the
files a run will write checked before it starts, and one exit status for every script.

Exit status (every script in benchmarks/): 0 when every check and target it prints is met, 1
when one is missed (a `[MISS]` line, a leg that fails, a plan that differs), 2 for bad input (a
one-line error naming the option and the value), 130 / 143 when interrupted.
"""

from __future__ import annotations

import argparse
import math

from mission.cli.common import check_figure_name, path_argument, positive_int
from mission.execution.executor import parse_dask
from mission.reporting.files import ensure_distinct, ensure_writable

__all__ = [
    "check_outputs",
    "dask_spec",
    "description",
    "exit_status",
    "non_negative_int",
    "path_argument",
    "positive_float",
    "positive_int",
]


def description(doc: str) -> str:
    """A script's --help description: the first paragraph of its docstring, whole (its first
    line alone often stops mid-sentence)."""
    return " ".join(doc.strip().split("\n\n")[0].split())


def non_negative_int(text: str) -> int:
    """An argparse type: an integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
    return value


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


def check_outputs(
    files: dict[str, str | None], figures: dict[str, str | None] | None = None
) -> None:
    """Before anything runs: every output `{flag: path}` (None: not asked for) can be written
    (its folder is created), every figure's suffix names a format matplotlib writes, and no two
    outputs are one file. A run of minutes then never ends on a path it cannot write.

    Raises:
        OutputError, CliError: one line naming the flag or the path.
    """
    figures = dict(figures or {})
    for flag, path in figures.items():
        if path is not None:
            check_figure_name(path, flag)
    outputs = {**files, **figures}
    for path in outputs.values():
        if path is not None:
            ensure_writable(path)
    ensure_distinct(outputs)


def exit_status(ok: bool) -> int:
    """0 when every check and target was met, 1 when one was missed."""
    return 0 if ok else 1
