"""The mission supervisor: the ports and the periodic update around `MissionLogic`.

The rules (capture, advance, replan, fail) are diagrams/mission_logic.py's, the values they move
diagrams/mission_progress.py's. This system holds, in declared abstract state, changed only by a
periodic unrestricted update every `simulation.supervisor_period` seconds:
- `progress`: the current `MissionProgress`. It is immutable: an update that changes something
  stores a new one (so copying a context, which Drake does around every unrestricted update,
  costs nothing).
- `planner`: the `MissionPlanner` (tensors, Lambda, GA, solved legs), held through a
  `SharedHandle`: contexts cloned from one another share it. It is a cache that only learns (a leg
  or tensor entry, once solved, is reused), and copying its solver's MultibodyPlant and IPOPT at
  every update would cost more than the simulation.

Ports, for a vehicle with n coordinates (3 planar, 6 spatial): input `state` (2 n) = [q, v];
outputs `reference` (3 n) = [q_ref, v_ref, u_ff] (the active leg at the time since it started:
q a cubic Hermite through the knots' q and v, v its derivative, u_ff first-order hold; after the
leg's TOA the arrival at rest with zero feed-forward) and `status` (`MissionStatus`). Arm captures
add the input `arm_status` (the capture sequencer's [captures completed, attempts aborted]) and the
outputs `thrusters` (the thruster switch's selector: THRUSTERS_OFF while the base floats free,
never with arm.base held) and `capture_request` (1: the task the arm should capture, 0 none).

Once the mission is over (complete or failed) the update returns
`EventStatus.ReachedTermination`: a Simulator's AdvanceTo stops there (diagrams/simulate.py needs
no per-step monitor).
"""

from __future__ import annotations

import math

from pydrake.common.containers import namedview
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from diagrams.mission_logic import MissionLogic
from diagrams.mission_progress import MissionProgress
from diagrams.thruster_switch import THRUSTERS_OFF, THRUSTERS_ON
from mission.number_kinds import is_number
from mission.planning.plan_identity import plan_mismatch
from mission.scenario.types import Scenario

MissionStatus = namedview(
    "MissionStatus",
    [
        "task",  # id of the task being approached; 0 when none is (complete or failed)
        "tasks_done",  # captures so far
        "reward",  # sum of the captures' rewards so far
        "replans",  # successful replans so far (arrival and tracking triggers)
        "complete",  # 1 once every task is captured
        "failed",  # 1 once the mission has failed (see MissionProgress.failure)
        "tracking_error",  # ||p - p_ref|| [m]
        "leg_time",  # time since the active leg started [s]
        "solves",  # distinct legs the planner has solved so far
        "capturing",  # id of the task the arm is capturing; 0 when none is
    ],
)


STATUS_FIELDS = MissionStatus.get_fields()


class SharedHandle:
    """Holds an object in abstract state by reference: copies of a context share the object."""

    def __init__(self, value):
        self.value = value

    def __deepcopy__(self, memo):
        return self


class MissionSupervisor(LeafSystem):
    """Input `state` (2 n); outputs `reference` (3 n) and `status` (`MissionStatus`); with arm
    captures also input `arm_status` (2) and outputs `thrusters`, `capture_request` (1). See the
    module."""

    def __init__(
        self, scenario: Scenario, plan, planner, *, start_time: float = 0.0, capture: str = "pose"
    ):
        """
        Args:
            scenario: the mission; tolerances, xi, reward and timing from it.
            plan: the MissionPlan to fly first; its legs[0] starts at `start_time`.
            planner: the MissionPlanner that made it (replan(state, remaining)).
            start_time: simulation time of the plan's start [s].
            capture: "pose" (a capture is the base reaching the capture pose) or "arm" (then the
                arm captures: the arm's phase until the `arm_status` input reports it done).
        """
        super().__init__()
        if not callable(getattr(planner, "replan", None)):  # else it fails at the first replan
            raise TypeError(
                "planner: needs replan(state, remaining) -> MissionPlan (a MissionPlanner), got "
                f"{type(planner).__name__}"
            )
        if not (is_number(start_time) and math.isfinite(start_time)):
            raise ValueError(f"start_time: must be a finite time [s], got {start_time!r}")
        mismatch = plan_mismatch(plan, scenario, all_tasks=False) if hasattr(plan, "legs") else ""
        if mismatch:  # (its tasks may be those remaining, after a replan)
            raise ValueError(mismatch)
        self.logic = MissionLogic(scenario, capture)
        n = self.logic.num_coordinates
        self.state_port = self.DeclareVectorInputPort("state", 2 * n)
        initial = self.logic.begin(plan, float(start_time))
        self._progress_index = self.DeclareAbstractState(AbstractValue.Make(initial))
        self._planner_index = self.DeclareAbstractState(AbstractValue.Make(SharedHandle(planner)))
        progress_only = {self.abstract_state_ticket(self._progress_index)}
        self.reference_port = self.DeclareVectorOutputPort(
            "reference",
            BasicVector(3 * n),
            self._calc_reference,
            prerequisites_of_calc={self.time_ticket(), *progress_only},
        )
        # The status reads time, the progress, the planner's count and the state input: declared,
        # so that no other change (the holds' updates, say) invalidates it.
        self.status_port = self.DeclareVectorOutputPort(
            "status",
            BasicVector(len(STATUS_FIELDS)),
            self._calc_status,
            prerequisites_of_calc={
                self.time_ticket(),
                *progress_only,
                self.abstract_state_ticket(self._planner_index),
                self.input_port_ticket(self.state_port.get_index()),
            },
        )
        self.arm_status_port = None
        if self.logic.capture_mode == "arm":
            self._declare_arm_ports(progress_only)
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            scenario.simulation.supervisor_period, 0.0, self._update
        )

    def _declare_arm_ports(self, progress_only: set) -> None:
        self.arm_status_port = self.DeclareVectorInputPort("arm_status", 2)
        self.thrusters_port = self.DeclareAbstractOutputPort(
            "thrusters",
            lambda: AbstractValue.Make(THRUSTERS_ON),
            lambda context, output: output.set_value(
                THRUSTERS_ON
                if self.logic.thrusters_on(self.get_progress(context))
                else THRUSTERS_OFF
            ),
            prerequisites_of_calc=progress_only,
        )
        self.capture_request_port = self.DeclareVectorOutputPort(
            "capture_request",
            BasicVector(1),
            lambda context, output: output.SetFromVector(
                [float(self.get_progress(context).capture_request)]
            ),
            prerequisites_of_calc=progress_only,
        )

    # --- reading the context -------------------------------------------------------------------
    def get_progress(self, context) -> MissionProgress:
        return context.get_abstract_state(self._progress_index).get_value()

    def set_progress(self, context, progress: MissionProgress) -> None:
        context.get_mutable_abstract_state(self._progress_index).set_value(progress)

    def get_planner(self, context):
        return context.get_abstract_state(self._planner_index).get_value().value

    # --- framework callbacks -------------------------------------------------------------------
    def _update(self, context, state):
        progress = self.get_progress(context)
        if progress.active is None:
            return self._over(progress)
        arm_status = None if self.arm_status_port is None else self.arm_status_port.Eval(context)
        new = self.logic.step(
            progress,
            self.get_planner(context),
            self.state_port.Eval(context),
            context.get_time(),
            arm_status,
        )
        if new is progress:
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._progress_index).set_value(new)
        return EventStatus.Succeeded() if new.active is not None else self._over(new)

    def _over(self, progress: MissionProgress):
        """The mission is over: the simulation may stop."""
        reason = f"mission failed: {progress.failure}" if progress.failure else "mission complete"
        return EventStatus.ReachedTermination(self, reason)

    def _calc_reference(self, context, output) -> None:
        output.SetFromVector(self.get_progress(context).reference(context.get_time()))

    def _calc_status(self, context, output) -> None:
        # Logged every publish period: the fields by name, into the vector in one call (a
        # namedview's attribute writes cost more than the rest of this).
        progress = self.get_progress(context)
        active = progress.active
        reference = self.reference_port.Eval(context)  # cached: the tracker's sample read it
        status = {
            "task": active.task if active else 0,
            "tasks_done": len(progress.done),
            "reward": progress.reward,
            "replans": progress.successful_replans,
            "complete": float(progress.complete),
            "failed": float(bool(progress.failure)),
            "tracking_error": self.logic.deviation(self.state_port.Eval(context), reference),
            "leg_time": context.get_time() - active.start_time if active else 0.0,
            "solves": getattr(self.get_planner(context), "solves", 0),
            "capturing": progress.capturing,
        }
        output.SetFromVector([status[field] for field in STATUS_FIELDS])
