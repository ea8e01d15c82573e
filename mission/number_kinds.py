"""What the project's inputs count as an integer and as a number: Python's or NumPy's, never a
bool. To Python True is the integer 1; in a scenario, a leg record or a call, `seed: true` is a
mistake, reported as one, not the seed 1."""

from __future__ import annotations

import numpy as np


def is_integer(value) -> bool:
    """An int or a NumPy integer, not a bool."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def is_number(value) -> bool:
    """An int or a float, Python's or NumPy's, not a bool (finite or not: that is the caller's
    rule)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
