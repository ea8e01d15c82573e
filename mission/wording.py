"""How counts read in what the project prints: "1 task", "3 tasks"."""

from __future__ import annotations


def counted(items, noun: str) -> str:
    """`n noun`, the noun plural unless n is 1; `items` is a count or a sized collection."""
    n = items if isinstance(items, int) else len(items)
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"
