"""Switches the base thrusters on and off: the tracker's generalized force, or zero.

During an arm capture the base floats free (docs/method.md, section 11): the supervisor's
`thrusters` output selects the zero input, so the only forces on the base are the arm's reaction
(and a disturbance, which is added after this switch: the environment does not stop pushing when
the thrusters stop).

The switch is Drake's PortSwitch (C++: it runs at every derivative evaluation, where a Python
system would cost about 10 us each) with two inputs in a fixed order, "off" (wired to a constant
zero) and "on" (the tracker's force); its selector input takes the InputPortIndex THRUSTERS_OFF or
THRUSTERS_ON, which the supervisor outputs.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder, InputPortIndex
from pydrake.systems.primitives import ConstantVectorSource, PortSwitch

# The switch's input port indices: PortSwitch's selector is its input 0, then "off" and "on".
THRUSTERS_OFF, THRUSTERS_ON = InputPortIndex(1), InputPortIndex(2)


def add_thruster_switch(builder: DiagramBuilder, name: str, size: int) -> PortSwitch:
    """Adds the switch named `name` for a generalized force of `size`, its "off" input wired to
    zero; connect the force to its "on" input and the selector to get_port_selector_input_port()."""
    if size < 1:
        raise ValueError(f"the thruster switch needs size >= 1, got {size}")
    switch = builder.AddNamedSystem(name, PortSwitch(size))
    off = switch.DeclareInputPort("off")
    on = switch.DeclareInputPort("on")
    if (off.get_index(), on.get_index()) != (THRUSTERS_OFF, THRUSTERS_ON):
        raise RuntimeError("PortSwitch numbers its inputs differently than this module assumes")
    zero = builder.AddNamedSystem(f"{name}_zero", ConstantVectorSource(np.zeros(size)))
    builder.Connect(zero.get_output_port(), off)
    return switch
