"""The digital command path of the mission Diagram (docs/method.md 11.6): a command clipped to its
bounds by Drake's `Saturation`, sampled by a `ZeroOrderHold` every `simulation.control_period`,
and the holds set to their first sample at the start."""

from __future__ import annotations

from pydrake.systems.framework import Diagram
from pydrake.systems.primitives import Saturation, ZeroOrderHold

from diagrams.names import HOLDS, THRUST_SATURATION


def add_thrust_saturation(builder, vehicle, command_port):
    """`command_port` clipped to the vehicle's input bounds; returns the clipped port."""
    saturation = builder.AddNamedSystem(THRUST_SATURATION, Saturation(*vehicle.input_bounds()))
    builder.Connect(command_port, saturation.get_input_port())
    return saturation.get_output_port()


def add_hold(builder, name: str, scenario, port):
    """A ZeroOrderHold named `name` sampling `port` every `simulation.control_period`; returns
    its output port."""
    hold = builder.AddNamedSystem(
        name, ZeroOrderHold(scenario.simulation.control_period, port.size())
    )
    builder.Connect(port, hold.get_input_port())
    return hold.get_output_port()


def initialize_holds(diagram: Diagram, context) -> None:
    """Sets each hold of the Diagram to its input at `context` (the controllers' first sample),
    so that what is logged and applied before their first update is the controllers' command at
    the start, not zero. Call it once the start state is set."""
    for name in HOLDS:
        if diagram.HasSubsystemNamed(name):
            hold = diagram.GetSubsystemByName(name)
            hold_context = hold.GetMyMutableContextFromRoot(context)
            hold.SetVectorState(hold_context, hold.get_input_port().Eval(hold_context))
