"""How counts read in what the project prints: "1 task", "3 tasks", "1 entry", "2 entries"."""

from __future__ import annotations

import operator


def counted(items, noun: str, plural: str | None = None) -> str:
    """`n noun`, in the plural (`plural`, else noun + "s") unless n is 1; `items` is a count
    (any integer, NumPy's too) or a sized collection."""
    n = len(items) if hasattr(items, "__len__") else operator.index(items)
    return f"{n} {noun}" if n == 1 else f"{n} {plural or noun + 's'}"
