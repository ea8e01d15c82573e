"""The arm's capture sequencer: the ports and the periodic update around `ArmCaptureLogic`.

The phases (reach -> grasp -> stow, corrections and aborts) are diagrams/arm_logic.py's. This
system holds one immutable `ArmProgress` in declared abstract state, changed by a periodic
unrestricted update every `simulation.supervisor_period` seconds.

Inputs: `plant_state` (the simulation plant's [q, v]), `capture_request` (1: the supervisor's task
id, 0 none). Outputs: `arm_reference` (3 na: q, v, a of the arm joints [rad, rad/s, rad/s^2]),
`carrier` (a `diagrams.carrier.Carrier` code per task, for `DebrisPoses`), `arm_status` (2:
[captures completed, attempts aborted], for the supervisor).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from diagrams.arm_logic import ArmCaptureLogic, ArmPhase, ArmProgress
from mission.vehicles.grasp import GraspPlanner


class ArmCaptureSequencer(LeafSystem):
    """See the module."""

    def __init__(self, scenario, planner: GraspPlanner, targets: dict[int, np.ndarray]):
        """
        Args:
            scenario: the mission; the arm's timing from `scenario.arm`, the update period from
                `scenario.simulation.supervisor_period`.
            planner: plans the reaches (its plant has the simulation plant's positions).
            targets: task id -> the 3-D point p_WT in W the tool aims at [m], one per task.
        """
        super().__init__()
        self.logic = ArmCaptureLogic(scenario, planner, targets)
        plant = planner.plant
        na = len(self.logic.arm_indices)
        self.state_port = self.DeclareVectorInputPort(
            "plant_state", plant.num_positions() + plant.num_velocities()
        )
        self.request_port = self.DeclareVectorInputPort("capture_request", 1)
        self._progress_index = self.DeclareAbstractState(AbstractValue.Make(self.logic.initial()))
        progress_only = {self.abstract_state_ticket(self._progress_index)}
        self.arm_reference_port = self.DeclareVectorOutputPort(
            "arm_reference",
            BasicVector(3 * na),
            self._calc_arm_reference,
            prerequisites_of_calc={self.time_ticket(), *progress_only},
        )
        self.carrier_port = self.DeclareVectorOutputPort(
            "carrier",
            BasicVector(len(self.logic.task_ids)),
            self._calc_carrier,
            prerequisites_of_calc=progress_only,
        )
        self.arm_status_port = self.DeclareVectorOutputPort(
            "arm_status",
            BasicVector(2),
            self._calc_arm_status,
            prerequisites_of_calc=progress_only,
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            scenario.simulation.supervisor_period, 0.0, self._update
        )

    def get_progress(self, context) -> ArmProgress:
        return context.get_abstract_state(self._progress_index).get_value()

    def set_progress(self, context, progress: ArmProgress) -> None:
        context.get_mutable_abstract_state(self._progress_index).set_value(progress)

    # --- framework callbacks -------------------------------------------------------------------
    def _update(self, context, state):
        progress = self.get_progress(context)
        request = self._request(context)
        if progress.phase == ArmPhase.IDLE and not request and not progress.awaiting_clear:
            return EventStatus.DidNothing()
        new = self.logic.step(progress, self.state_port.Eval(context), request, context.get_time())
        if new is progress:
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._progress_index).set_value(new)
        return EventStatus.Succeeded()

    def _request(self, context) -> int:
        """The requested task id (0 none); ValueError for a value that names no task."""
        value = float(self.request_port.Eval(context)[0])
        # a task id is an integer: 1.5 is no request of task 2 (nor a NaN of any)
        request = int(value) if math.isfinite(value) and value == round(value) else None
        if request != 0 and request not in self.logic.targets:
            raise ValueError(
                f"capture_request: {value:g} names no task (0, or one of "
                f"{sorted(self.logic.targets)})"
            )
        return request

    def _calc_arm_reference(self, context, output) -> None:
        output.SetFromVector(self.get_progress(context).reference(context.get_time()))

    def _calc_carrier(self, context, output) -> None:
        output.SetFromVector(np.asarray(self.get_progress(context).carrier, float))

    def _calc_arm_status(self, context, output) -> None:
        progress = self.get_progress(context)
        output.SetFromVector([float(progress.completed), float(len(progress.aborts))])
