"""Switches the base thrusters on and off: u_out = u if on > 0.5 else 0.

During an arm capture the base floats free (docs/method.md, section 11): the supervisor's
`thrusters` output turns the tracker's generalized force off, so the only forces on the base are
the arm's reaction (and a disturbance, which is added after this switch: the environment does not
stop pushing when the thrusters stop).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class ThrusterSwitch(LeafSystem):
    """Inputs `generalized_force` (n) and `on` (1); output `generalized_force` (n)."""

    def __init__(self, size: int):
        super().__init__()
        if size < 1:
            raise ValueError(f"ThrusterSwitch needs size >= 1, got {size}")
        self.input_port = self.DeclareVectorInputPort("generalized_force", size)
        self.on_port = self.DeclareVectorInputPort("on", 1)
        self.output_port = self.DeclareVectorOutputPort(
            "generalized_force", BasicVector(size), self._calc
        )

    def _calc(self, context, output) -> None:
        if self.on_port.Eval(context)[0] > 0.5:
            output.SetFromVector(self.input_port.Eval(context))
        else:
            output.SetFromVector(np.zeros(self.input_port.size()))
