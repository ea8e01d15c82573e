"""What the inputs count as an integer and a number (mission/number_kinds.py): a bool is neither,
so `seed: true` in a scenario is refused, not read as 1."""

import numpy as np
import pytest

from mission.number_kinds import is_integer, is_number


@pytest.mark.parametrize("value", [0, 7, -3, np.int64(5), np.uint8(2)])
def test_integers(value):
    assert is_integer(value) and is_number(value)


@pytest.mark.parametrize("value", [0.5, float("inf"), np.float32(1.5)])
def test_numbers_that_are_not_integers(value):
    assert is_number(value) and not is_integer(value)


@pytest.mark.parametrize("value", [True, False, np.bool_(True), "3", None, [1], 1 + 0j])
def test_neither(value):
    assert not is_integer(value) and not is_number(value)
