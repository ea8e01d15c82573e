"""ThrusterSwitch: passes the tracker's generalized force while on, zero while off."""

import numpy as np
import pytest

from diagrams.thruster_switch import ThrusterSwitch


@pytest.mark.parametrize("on, expected", [(1.0, [0.3, -0.2, 0.05]), (0.0, [0.0, 0.0, 0.0])])
def test_passes_the_force_only_while_on(on, expected):
    switch = ThrusterSwitch(3)
    context = switch.CreateDefaultContext()
    switch.input_port.FixValue(context, [0.3, -0.2, 0.05])
    switch.on_port.FixValue(context, [on])
    np.testing.assert_array_equal(switch.output_port.Eval(context), expected)


def test_sizes_and_bad_size():
    switch = ThrusterSwitch(6)
    assert switch.input_port.size() == 6 and switch.output_port.size() == 6
    assert switch.on_port.size() == 1
    with pytest.raises(ValueError, match="size"):
        ThrusterSwitch(0)
