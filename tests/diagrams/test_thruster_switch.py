"""The thruster switch: passes the tracker's generalized force while on, zero while off."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import DiagramBuilder

from diagrams.thruster_switch import THRUSTERS_OFF, THRUSTERS_ON, add_thruster_switch


def build(size):
    builder = DiagramBuilder()
    switch = add_thruster_switch(builder, "thruster_switch", size)
    builder.ExportInput(switch.GetInputPort("on"), "force")
    builder.ExportInput(switch.get_port_selector_input_port(), "selector")
    builder.ExportOutput(switch.get_output_port(), "force")
    return builder.Build()


@pytest.mark.parametrize(
    "selector, expected", [(THRUSTERS_ON, [0.3, -0.2, 0.05]), (THRUSTERS_OFF, [0.0, 0.0, 0.0])]
)
def test_passes_the_force_only_while_on(selector, expected):
    diagram = build(3)
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("force").FixValue(context, [0.3, -0.2, 0.05])
    diagram.GetInputPort("selector").FixValue(context, AbstractValue.Make(selector))
    np.testing.assert_array_equal(diagram.GetOutputPort("force").Eval(context), expected)


def test_sizes_and_bad_size():
    diagram = build(6)
    assert diagram.GetInputPort("force").size() == 6
    assert diagram.GetOutputPort("force").size() == 6
    with pytest.raises(ValueError, match="size"):
        add_thruster_switch(DiagramBuilder(), "switch", 0)
