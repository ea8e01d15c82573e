"""The software a result was computed with: the drake release (its IPOPT and plant solve the
legs, so it is part of the leg store's key) and the versions a report records beside its
numbers, so that a plan compared months later says what made it."""

from __future__ import annotations

import functools
import importlib.metadata
import platform


@functools.cache
def drake_version() -> str:
    """The installed drake's release ("unknown" for a build from source, which names none)."""
    return _version("drake")


def software_versions() -> dict[str, str]:
    """{"spacecraft-missions", "drake", "numpy", "python"}: what a report or a leg file records."""
    return {
        "spacecraft-missions": _version("spacecraft-missions"),
        "drake": drake_version(),
        "numpy": _version("numpy"),
        "python": platform.python_version(),
    }


def _version(distribution: str) -> str:
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"
