"""Runs a whole mission in closed loop: plan (once, unless a plan is given: a saved one comes from
`mission.reporting.saved_plan.load_plan`), build the Diagram, simulate, optionally record.

result = simulate_mission(load_scenario("table1"), record="out/mission.html")
for capture in result.captures:
    print(capture.task, capture.time, capture.reward)
for arm in result.arm_captures:  # capture="arm" (the default): the arm's phases per capture
    print(arm.task, arm.reach_s, arm.grasp_error, arm.drift_position, arm.drift_attitude)
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig

from diagrams.arm_logic import ArmAbortRecord, ArmCaptureRecord
from diagrams.builder import check_simulation, disturbance_sigma, make_mission_diagram
from diagrams.command_path import initialize_holds
from diagrams.coordinates import set_vehicle_state
from diagrams.mission_logic import mission_horizon
from diagrams.mission_progress import CaptureRecord, ReplanRecord
from diagrams.names import (
    ARM_TORQUE_LOGGER,
    CAPTURE_SEQUENCER,
    COMMAND_LOGGER,
    PLANT,
    PLANT_STATE_LOGGER,
    STATE_LOGGER,
    STATUS_LOGGER,
    SUPERVISOR,
    VISUALIZER,
)
from diagrams.scene import FLOWN_COLOR, make_scene
from diagrams.supervisor import MissionStatus
from mission.interruption import raise_if_received, recording_interrupts
from mission.planning.methods import METHODS
from mission.planning.plan_identity import describe, plan_difference, require_plan_of
from mission.planning.planner import MissionPlanner
from mission.reporting.files import check_recording_name, ensure_writable, write_text_atomic
from mission.reporting.progress import progress_bar
from mission.scenario.types import Scenario
from mission.scenario.validation import validate_capture
from mission.vehicles.grasp import grasp_planner_for
from mission.vehicles.registry import make_vehicle

CHUNK = 1.0  # simulated seconds between progress-bar updates [s]


@dataclass
class SimulationLogs:
    """Logged signals, sampled every `simulation.publish_period`; rows are samples. State and
    command are in the vehicle's coordinates (n = 3 planar, 6 spatial)."""

    t: np.ndarray  # (N,) [s]
    state: np.ndarray  # (N, 2 n) [q, v], e.g. planar [x, y, theta, vx, vy, omega]
    # (N, n) the thrusters' u, e.g. planar [Fx, Fy, tau]: the tracker's output saturated to the
    # input bounds, zero while an arm capture has them off (before the disturbance)
    command: np.ndarray
    status: np.ndarray  # (N, len(MissionStatus fields)), see diagrams.supervisor.MissionStatus
    plant_state: np.ndarray  # (N, nq + nv) the simulation plant's [q, v] (base and arm joints)
    # (N, na) the ArmController's joint torques saturated to the effort limits [N m]; (N, 0)
    # with pose captures
    arm_torque: np.ndarray


@dataclass
class SimulationResult:
    """What `simulate_mission` returns: the plan, what happened, the wall times and the logs."""

    scenario: str
    method: str
    plan: object  # the MissionPlan flown first
    captures: list[CaptureRecord]  # in the order they happened
    total_reward: float  # sum of the captures' rewards
    replans: list[ReplanRecord]
    complete: bool  # every task captured
    failure: str  # why it failed, "" when it did not
    final_time: float  # simulated time at the end [s]
    planning_wall_s: float  # wall time of the initial plan [s]
    simulation_wall_s: float  # wall time of the closed-loop simulation, replans included [s]
    solves: int  # distinct legs the planner solved, replans included
    logs: SimulationLogs = dataclasses.field(repr=False)  # (the arrays; `logs.t` etc.)
    recording: Path | None = None  # the Meshcat HTML written, if any
    disturbance: float = 0.0  # sigma [N]
    capture: str = "arm"  # "arm" (the manipulator captures) or "pose" (the base's pose does)
    arm_captures: list[ArmCaptureRecord] = dataclasses.field(default_factory=list)
    arm_aborts: list[ArmAbortRecord] = dataclasses.field(default_factory=list)  # given-up grasps
    torque_limits: np.ndarray | None = None  # per arm joint [N m] (arm captures)
    store_hits: int = 0  # of the solves, legs read from the leg store

    @property
    def sequence(self) -> list[int]:
        return [capture.task for capture in self.captures]


def simulate_mission(
    scenario: Scenario,
    *,
    method: str = "evolution",
    disturbance: float | None = None,
    record: str | Path | None = None,
    meshcat: Meshcat | None = None,
    progress: bool = True,
    planner=None,
    plan=None,
    capture: str = "arm",
) -> SimulationResult:
    """Plans `scenario` (at most once), then flies the plan in closed loop until it ends.

    Args:
        scenario: the mission.
        method: "nontensor" | "tensor" | "evolution" (ignored when `planner` is given).
        disturbance: sigma of the random force [N]; `scenario.simulation.disturbance` when None.
        record: write Meshcat's standalone HTML replay of the run to this path (atomically).
        meshcat: the Meshcat to draw in and publish the run's replay to; one on localhost and a
            free port is made for `record` when None.
        progress: progress on stderr: a bar in a terminal, a widget in Jupyter, a line every
            30 s in a log (mission.reporting.progress).
        planner: the MissionPlanner that plans (when `plan` is None) and replans in closed loop;
            a new MissionPlanner(scenario, method=method) when None.
        plan: the MissionPlan to fly; `planner.plan()` when None.
        capture: "arm": at each task the manipulator reaches, grasps and stows the debris while
            the base floats free (docs/method.md, section 11); "pose": a capture is the base
            reaching the capture pose (the arm stays locked stowed).

    Returns:
        The SimulationResult. A mission that fails (a task not captured in time, a failed replan)
        returns with complete = False and the reason in `failure`; it never hangs.

    Raises:
        TypeError: a scenario that is no Scenario, a plan that is no MissionPlan.
        ValueError: an unknown method or capture, a planner of another scenario, or a plan of
            other tasks, another start or another vehicle.
        ScenarioError: a disturbance that is not a finite force >= 0 within the thrusters'
            bounds (sigma within `bounds.force`, sigma x `simulation.disturbance_torque_arm`
            within `bounds.torque`), simulation settings that are not valid (an integrator
            pydrake does not know); with arm captures, an arm that grasps no target at d_cap, at
            d_cap + simulation.capture_distance_tol, or that far at the cone's half angle +
            simulation.capture_angle_tol_deg to a side (before anything is planned).
        OutputError: a `record` path that cannot be written, or not named .html (checked
            before anything runs).
    """
    sigma, grasp_planner = _checked_arguments(scenario, method, capture, disturbance, record)
    planner, plan, planning_wall = _plan_once(scenario, method, progress, planner, plan)
    if record is not None and meshcat is None:
        meshcat = Meshcat(MeshcatParams(host="localhost", port=0))  # port 0: a free port
    diagram = make_mission_diagram(
        scenario,
        plan=plan,
        planner=planner,
        meshcat=meshcat,
        disturbance=sigma,
        capture=capture,
        grasp_planner=grasp_planner,
    )
    simulator, context = _make_simulator(scenario, diagram, capture)
    wall, logs, recording = _fly(
        simulator, diagram, scenario, plan, progress, capture, meshcat, record
    )
    return _result(
        scenario,
        diagram,
        context,
        getattr(plan, "method", method),
        plan,
        planner,
        walls=(planning_wall, wall),
        logs=logs,
        recording=recording,
        disturbance=sigma,
        capture=capture,
    )


def _result(scenario, diagram, context, method, plan, planner, *, walls, **flight):
    """The SimulationResult of a finished run: the supervisor's final progress, the arm's
    records, the planner's counts; `walls` (planning, simulation) [s]; `flight` the run's own
    fields (logs, recording, disturbance, capture)."""
    supervisor = diagram.GetSubsystemByName(SUPERVISOR)
    final = supervisor.get_progress(supervisor.GetMyContextFromRoot(context))
    arm_captures, arm_aborts, torque_limits = _arm_records(
        scenario, diagram, context, flight["capture"]
    )
    return SimulationResult(
        scenario=scenario.name,
        method=method,
        plan=plan,
        captures=list(final.captures),
        total_reward=final.reward,
        replans=list(final.replans),
        complete=final.complete,
        failure=final.failure,
        final_time=context.get_time(),
        planning_wall_s=walls[0],
        simulation_wall_s=walls[1],
        solves=int(getattr(planner, "solves", 0)),
        store_hits=int(getattr(getattr(planner, "cache", None), "store_hits", 0)),
        arm_captures=arm_captures,
        arm_aborts=arm_aborts,
        torque_limits=torque_limits,
        **flight,
    )


def _checked_arguments(scenario, method: str, capture: str, disturbance, record):
    """(the disturbance's sigma [N], the arm's GraspPlanner or None with pose captures), once the
    arguments are checked: before the planning and the flight, not after them (a `record` path
    that cannot be written too, and an arm that cannot grasp, which its GraspPlanner refuses)."""
    if method not in METHODS:
        raise ValueError(f"method: must be one of {', '.join(METHODS)}, got {method!r}")
    validate_capture(capture)
    check_simulation(scenario)  # the integrator's name too, which only pydrake knows
    sigma = disturbance_sigma(scenario, disturbance)
    if record is not None:
        check_recording_name(record)
        ensure_writable(record)
    grasp_planner = (
        grasp_planner_for(scenario, make_vehicle(scenario)) if capture == "arm" else None
    )
    return sigma, grasp_planner


def _plan_once(scenario, method: str, progress: bool, planner, plan):
    """(planner, plan, wall time [s]): a new MissionPlanner only when none is given, a plan only
    when none is given. A given planner or plan must be of this scenario (ValueError)."""
    if planner is not None:
        difference = plan_difference(planner.scenario, scenario)
        if difference is not None:
            raise ValueError(
                f"planner: made for another scenario ({planner.scenario.name!r}: "
                f"{describe(difference)})"
            )
    if plan is not None:
        require_plan_of(scenario, plan)
    started = time.perf_counter()
    if planner is None:
        planner = MissionPlanner(scenario, method=method, progress=progress)
    if plan is None:
        plan = planner.plan()
    return planner, plan, time.perf_counter() - started


def _fly(simulator, diagram, scenario, plan, progress: bool, capture: str, meshcat, record):
    """Runs the simulation, recorded in `meshcat` when given (and written to `record`); returns
    (its wall time [s], the logs, the recording's path or None)."""
    visualizer = diagram.GetSubsystemByName(VISUALIZER) if meshcat is not None else None
    started = time.perf_counter()
    if visualizer is not None:
        visualizer.StartRecording(set_transforms_while_recording=False)
    _run(simulator, diagram, scenario, plan, progress, capture)
    wall = time.perf_counter() - started
    logs = _logs(diagram, simulator.get_context())
    recording = None
    if visualizer is not None:
        flown = make_vehicle(scenario).position(logs.state)
        make_scene(scenario).draw_path(meshcat, "flown_path", flown, FLOWN_COLOR)
        visualizer.StopRecording()
        visualizer.PublishRecording()  # the replay, in the live Meshcat too
        if record is not None:
            recording = write_text_atomic(record, meshcat.StaticHtml())
    return wall, logs, recording


def _arm_records(scenario, diagram, context, capture: str):
    """(the arm's capture records, its aborts, the joint torque limits [N m]) of a finished run;
    empty and None with pose captures."""
    if capture != "arm":
        return [], [], None
    sequencer = diagram.GetSubsystemByName(CAPTURE_SEQUENCER)
    arm = sequencer.get_progress(sequencer.GetMyContextFromRoot(context))
    plant = diagram.GetSubsystemByName(PLANT)
    limits = np.asarray(make_vehicle(scenario).joint_torque_limits(plant), float)
    return list(arm.records), list(arm.aborts), limits


def make_simulator(scenario: Scenario, diagram) -> Simulator:
    """A Simulator of `diagram` with the scenario's integrator, largest step and accuracy
    (error control on)."""
    sim = scenario.simulation
    simulator = Simulator(diagram)
    config = SimulatorConfig(
        integration_scheme=sim.integrator,
        max_step_size=sim.max_step,
        accuracy=sim.accuracy,
        use_error_control=True,
    )
    ApplySimulatorConfig(config, simulator)
    return simulator


def _make_simulator(scenario: Scenario, diagram, capture: str):
    simulator = make_simulator(scenario, diagram)
    context = simulator.get_mutable_context()
    plant = diagram.GetSubsystemByName(PLANT)
    plant_context = plant.GetMyMutableContextFromRoot(context)
    vehicle = make_vehicle(scenario)
    # Mass properties and the arm stowed; locked for pose captures, free for the arm's.
    vehicle.prepare_context(plant, plant_context, lock_arm=capture == "pose")
    start = scenario.start
    set_vehicle_state(
        vehicle, plant, plant_context, vehicle.rest_state(start.position, start.attitude)
    )
    initialize_holds(diagram, context)
    return simulator, context


def _run(simulator, diagram, scenario, plan, progress: bool, capture: str) -> None:
    """Advances until the supervisor ends the mission, complete or failed (its update returns
    ReachedTermination), or at the latest to the mission's horizon."""
    supervisor = diagram.GetSubsystemByName(SUPERVISOR)
    context = simulator.get_context()
    horizon = mission_horizon(scenario, plan, capture)
    # The bar's total is the plan's flight time; captures and replans can take it beyond.
    bar = progress_bar(progress, "simulating", round(sum(leg.toa for leg in plan.legs)), "s")
    simulator.Initialize()
    with recording_interrupts():  # a script's or a notebook's Ctrl-C, as the command's
        while context.get_time() < horizon:
            before = context.get_time()
            status = simulator.AdvanceTo(min(before + CHUNK, horizon))
            raise_if_received()  # an interrupt Drake dropped in a callback stops the run here
            if progress:
                _update_bar(bar, supervisor, context, before)
            if status.reason() == status.ReturnReason.kReachedTerminationCondition:
                break
    bar.close()


def _update_bar(bar, supervisor, context, before: float) -> None:
    status = MissionStatus(supervisor.status_port.Eval(supervisor.GetMyContextFromRoot(context)))
    bar.set_postfix(
        done=int(status.tasks_done), reward=f"{status.reward:.1f}", replans=int(status.replans)
    )
    bar.update(context.get_time() - before)


def _logs(diagram, context) -> SimulationLogs:
    def read(name):
        log = diagram.GetSubsystemByName(name).FindLog(context)
        return np.asarray(log.sample_times()), np.asarray(log.data()).T

    t, state = read(STATE_LOGGER)
    _, command = read(COMMAND_LOGGER)
    _, status = read(STATUS_LOGGER)
    _, plant_state = read(PLANT_STATE_LOGGER)
    if diagram.HasSubsystemNamed(ARM_TORQUE_LOGGER):
        _, arm_torque = read(ARM_TORQUE_LOGGER)
    else:
        arm_torque = np.zeros((len(t), 0))
    n = min(len(t), len(command), len(status), len(plant_state), len(arm_torque))
    return SimulationLogs(
        t=t[:n],
        state=state[:n],
        command=command[:n],
        status=status[:n],
        plant_state=plant_state[:n],
        arm_torque=arm_torque[:n],
    )
