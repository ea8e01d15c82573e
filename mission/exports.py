"""Lazy public APIs for the package `__init__`s.

A package lists its public names and the modules that define them; a name is imported on first
use. So `import mission.scenario` or the command line's argument parsing stays cheap (no pydrake
until a solver, vehicle or diagram is really used), and importing a package never imports its
siblings.
"""

from __future__ import annotations

import importlib


def lazy_exports(package: str, exports: dict[str, str]):
    """(`__getattr__`, `__dir__`, `__all__`) for a package whose public `exports` are
    {name: defining module}."""

    def __getattr__(name: str):
        if name in exports:
            value = getattr(importlib.import_module(exports[name]), name)
            globals_of_package = importlib.import_module(package).__dict__
            globals_of_package[name] = value  # resolved once
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(exports) | set(importlib.import_module(package).__dict__))

    return __getattr__, __dir__, sorted(exports)
