"""The learned estimate's table of predicted legs: its optimistic rewards are summed once per
change and always follow the arrays, which change only inside `writing()`."""

from __future__ import annotations

import numpy as np
import pytest

from mission.planning.predicted_legs import PredictedLegs


def test_optimistic_rewards_follow_every_write_and_a_write_outside_the_block_is_refused():
    legs = PredictedLegs((3, 4), state_size=6)
    with legs.writing():
        legs.mean[:] = 1.0
        legs.bonus[:] = 0.5
        legs.wide_bonus[:] = 2.0
    np.testing.assert_array_equal(legs.rewards(True), 1.5)
    np.testing.assert_array_equal(legs.rewards(True, wide=True), 3.0)
    assert legs.rewards(True) is legs.rewards(True)  # summed once
    with legs.writing():
        legs.bonus[1, 2] = 4.0
        legs.wide_bonus = np.zeros((3, 4))  # replaced, as a recalibration does
    assert legs.rewards(True)[1, 2] == 5.0 and legs.rewards(True)[0, 0] == 1.5
    np.testing.assert_array_equal(legs.rewards(True, wide=True), 1.0)
    with pytest.raises(ValueError, match="read-only"):
        legs.mean[0, 0] = 9.0
    with pytest.raises(ValueError, match="read-only"):
        legs.wide_bonus[0, 0] = 9.0  # the replacing array is locked too
    with pytest.raises(ValueError, match="read-only"):
        legs.rewards(True)[0, 0] = 9.0


def test_grown_rows_are_zero_and_the_sums_follow():
    legs = PredictedLegs((2, 3), state_size=4)
    with legs.writing():
        legs.mean[:] = 1.0
    assert legs.rewards(True).shape == (2, 3)
    legs.grow(5)
    assert legs.rewards(True).shape == (5, 3) and legs.arrival.shape == (5, 3, 4)
    np.testing.assert_array_equal(legs.rewards(True)[2:], 0.0)
    with pytest.raises(ValueError, match="read-only"):
        legs.toa[4, 0] = 1.0
