"""Counts as messages print them (mission/wording.py)."""

import numpy as np
import pytest

from mission.wording import counted


def test_counts_read_as_words():
    assert counted(1, "task") == "1 task" and counted([1, 2], "task") == "2 tasks"
    assert counted(np.int64(3), "entry", "entries") == "3 entries"  # NumPy's integers too
    assert counted(0, "obstacle") == "0 obstacles"
    with pytest.raises(TypeError):
        counted(2.5, "task")  # a count, not a measure
