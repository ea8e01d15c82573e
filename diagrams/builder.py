"""The mission Diagram: plant and scene, tracker, supervisor, arm, disturbance, loggers, visualizer.

    supervisor.reference -> tracker -> thrust_saturation -> thruster_switch -> thrust_hold
        -> (+ disturbance) -> force_selector -> plant.applied_generalized_force
    plant.state -> state_selector -> tracker.state, supervisor.state, state logger

With arm captures (`capture="arm"`, the default; docs/method.md, section 11) the arm joints are
free in the simulation plant and more systems close the arm's loop (diagrams/arm_loop.py). With
pose captures the arm is locked stowed and its actuation is a constant zero (and there is no
thruster switch).

The controllers are digital (docs/method.md, section 11.6): the two holds (`thrust_hold`,
`arm_torque_hold`, Drake ZeroOrderHolds of period `simulation.control_period`) sample the
tracker's and the arm controller's outputs, and so the supervisor's and the sequencer's
references, once per control step and hold them until the next; between two steps the
integrator sees the plant and C++ systems only. The arm controller's bias takes the thrusters'
command of the same step (before its hold: what the hold applies over the step), not the
disturbance, which no controller knows.

The supervisor and the tracker speak the vehicle's coordinates (q, v, u with n = 3 planar, 6
spatial); the plant has more (the arm's joints, stowed by `vehicle.prepare_context`: locked for
pose captures, free for the arm's) and, spatial, in another order. Two MatrixGain selectors built
from `vehicle.plant_indices(plant)` map between them (diagrams/coordinates.py). The thrusters'
command and the arm's torques are clipped to their bounds by Drake `Saturation` systems (the
vehicle's input bounds, the arm joints' effort limits). The static scene is the vehicle's own
(diagrams/scene.py, `make_scene`); the debris is a geometry source of its own (diagrams/debris.py,
`DebrisPoses`), following the plant's body poses by one carrier code per task (diagrams/carrier.py;
the capture sequencer's, or all `Carrier.AT_TASK` with pose captures).

The builder only builds: the caller plans and passes the plan and the planner that replans.
Built in checklist order: plant and SceneGraph, models, Finalize, debris, selectors, controllers
and their holds, supervisor, disturbance, loggers, visualizer. `command_path.initialize_holds`
sets the holds to their first sample at the start (else they hold zero until their first
update). Exported ports, all in the vehicle's coordinates: `state` ([q, v]), `reference`, `command`, `status`, `generalized_force` (what acts on
the vehicle: command plus disturbance).
"""

from __future__ import annotations

from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import GetIntegrationSchemes
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, LogVectorOutput, MatrixGain

from diagrams.arm_loop import add_arm_loop, add_locked_arm
from diagrams.command_path import add_hold, add_thrust_saturation
from diagrams.coordinates import vehicle_force_selector, vehicle_state_selector
from diagrams.disturbance import RandomForceDisturbance
from diagrams.names import (
    ARM_TORQUE_LOGGER,
    COMMAND_LOGGER,
    DEBRIS,
    DISTURBANCE,
    FORCE_ADDER,
    FORCE_SELECTOR,
    PLANT,
    PLANT_STATE_LOGGER,
    SCENE_GRAPH,
    STATE_LOGGER,
    STATE_SELECTOR,
    STATUS_LOGGER,
    SUPERVISOR,
    THRUST_HOLD,
    TRACKER,
    VISUALIZER,
)
from diagrams.scene import make_scene
from diagrams.supervisor import MissionSupervisor
from diagrams.tracker import TrajectoryTracker
from mission.errors import ScenarioError
from mission.planning.plan_identity import require_plan_of
from mission.scenario.loading import require_scenario
from mission.scenario.types import Scenario
from mission.scenario.validation import (
    validate_capture,
    validate_disturbance,
    validate_simulation,
)
from mission.vehicles.grasp import GraspPlanner
from mission.vehicles.models import configure_parser
from mission.vehicles.registry import make_vehicle


def check_simulation(scenario: Scenario) -> None:
    """Validates `scenario.simulation` (again, for scenarios made without `load_scenario` or
    `Scenario.replace`) and the integrator's name, which only pydrake knows."""
    require_scenario(scenario)
    sim = scenario.simulation
    validate_simulation(sim)
    schemes = GetIntegrationSchemes()
    if sim.integrator not in schemes:
        raise ScenarioError(
            f"simulation.integrator: must be one of {', '.join(schemes)}, got {sim.integrator!r}"
        )


def disturbance_sigma(scenario: Scenario, disturbance: float | None) -> float:
    """The random force's sigma [N]: `disturbance`, or `scenario.simulation.disturbance` when
    None; raises ScenarioError unless it is finite, >= 0 and within the thrusters' bounds
    (`mission.scenario.validation.validate_disturbance`), before anything is planned."""
    sigma = scenario.simulation.disturbance if disturbance is None else disturbance
    validate_disturbance(scenario, sigma, "disturbance")
    return float(sigma) + 0.0  # -0.0 prints as 0


def make_mission_diagram(
    scenario: Scenario,
    *,
    plan,
    planner,
    meshcat: Meshcat | None = None,
    disturbance: float | None = None,
    capture: str = "arm",
    grasp_planner: GraspPlanner | None = None,
) -> Diagram:
    """Builds the closed-loop mission; plans nothing (the caller plans, `simulate_mission` does).

    Args:
        scenario: the mission (tasks, obstacles, bounds, simulation gains and tolerances).
        plan: the MissionPlan to fly (e.g. `planner.plan()`).
        planner: what the supervisor replans with in closed loop (a MissionPlanner: it needs
            `replan(state, remaining)`).
        meshcat: when given, a MeshcatVisualizer is added and the planned path is drawn.
        disturbance: sigma of the random force [N]; `scenario.simulation.disturbance` when None;
            0 adds no disturbance source.
        capture: "arm" (the manipulator captures, the base floats free meanwhile) or "pose" (a
            capture is the base reaching the capture pose; the arm stays locked).
        grasp_planner: the arm's GraspPlanner (`grasp_planner_for(scenario, vehicle)` when None;
            `simulate_mission` makes it before planning, so that an arm that cannot grasp is
            refused before the planning's wait).

    Raises:
        TypeError: no MissionPlan (or no Scenario).
        ValueError: a plan that does not visit every task of the scenario from its start, or of
            another vehicle or layout (`mission.planning.plan_identity.plan_mismatch`).

    Returns:
        The Diagram, named `mission_<scenario name>`. The plant's context still needs the vehicle's
        transfer configuration (`vehicle.prepare_context`: mass properties, stowed and locked arm)
        and the start state (`diagrams.coordinates.set_vehicle_state`); `simulate_mission` does
        both.
    """
    check_simulation(scenario)
    validate_capture(capture)
    require_plan_of(scenario, plan)  # every task from its start: one left out is never flown
    sigma = disturbance_sigma(scenario, disturbance)
    builder = DiagramBuilder()
    vehicle = make_vehicle(scenario)
    plant, scene_graph, scene, debris = _add_plant_scene_and_debris(builder, scenario, vehicle)
    vehicle_state, force_selector = _add_selectors(builder, vehicle, plant)
    supervisor, tracker_port = _add_tracking(
        builder, scenario, vehicle, plan, planner, capture, vehicle_state
    )
    if capture == "arm":
        command_port, arm_torque_port = add_arm_loop(
            builder, scenario, plant, vehicle, debris, supervisor, tracker_port, grasp_planner
        )
    else:
        command_port, arm_torque_port = add_thrust_saturation(builder, vehicle, tracker_port), None
        add_locked_arm(builder, plant, debris)
    command_port = add_hold(builder, THRUST_HOLD, scenario, command_port)
    force_port = _add_disturbance(builder, scenario, vehicle, sigma, command_port)
    builder.Connect(force_port, force_selector.get_input_port())

    loggers = {
        STATE_LOGGER: vehicle_state,
        COMMAND_LOGGER: command_port,
        STATUS_LOGGER: supervisor.status_port,
        PLANT_STATE_LOGGER: plant.get_state_output_port(),
        ARM_TORQUE_LOGGER: arm_torque_port,  # None with pose captures: no logger
    }
    _add_loggers(builder, scenario, loggers)
    if meshcat is not None:
        _add_visualizer(builder, scenario, scene, scene_graph, meshcat, plan)

    builder.ExportOutput(vehicle_state, "state")
    builder.ExportOutput(supervisor.reference_port, "reference")
    builder.ExportOutput(command_port, "command")
    builder.ExportOutput(supervisor.status_port, "status")
    builder.ExportOutput(force_port, "generalized_force")
    diagram = builder.Build()
    diagram.set_name(f"mission_{scenario.name}")
    return diagram


def add_simulation_plant(builder, vehicle):
    """The continuous plant of the vehicle (no gravity, no collision geometry) and its
    SceneGraph, named, before Finalize; returns (plant, scene_graph). The mission's plant, and
    what `benchmarks/captures.py` times alone."""
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    plant.set_name(PLANT)
    # Free space (docs/method.md): no gravity. On the planar table the bearing carries the weight,
    # which acts along z and so is no generalized force of x, y, theta either way.
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    scene_graph.set_name(SCENE_GRAPH)
    parser = configure_parser(Parser(plant))
    # No contact is modelled (free space; the grasp IK keeps the arm off the base on its own
    # plant), so the simulation plant carries no collision geometry (mission.vehicles.models).
    vehicle.add_model(plant, parser, collision=False)
    return plant, scene_graph


def _add_plant_scene_and_debris(builder, scenario, vehicle):
    """The continuous plant of the vehicle (no gravity, no collision geometry), the static scene
    in SceneGraph, Finalize, then the debris geometry following the plant's body poses; returns
    (plant, scene_graph, scene, debris)."""
    plant, scene_graph = add_simulation_plant(builder, vehicle)
    scene = make_scene(scenario)
    scene.add_geometry(plant)
    plant.Finalize()
    debris = builder.AddNamedSystem(DEBRIS, scene.make_debris(plant, scene_graph))
    builder.Connect(plant.get_body_poses_output_port(), debris.body_poses_port)
    builder.Connect(debris.geometry_pose_port, scene_graph.get_source_pose_port(debris.source_id))
    return plant, scene_graph, scene, debris


def _add_selectors(builder, vehicle, plant):
    """The MatrixGains between the plant's state and generalized force and the vehicle's
    (diagrams/coordinates.py), the force selector feeding the plant; returns (the vehicle state
    port, the force selector)."""
    state_selector = builder.AddNamedSystem(
        STATE_SELECTOR, MatrixGain(vehicle_state_selector(vehicle, plant))
    )
    force_selector = builder.AddNamedSystem(
        FORCE_SELECTOR, MatrixGain(vehicle_force_selector(vehicle, plant))
    )
    builder.Connect(plant.get_state_output_port(), state_selector.get_input_port())
    builder.Connect(
        force_selector.get_output_port(), plant.get_applied_generalized_force_input_port()
    )
    return state_selector.get_output_port(), force_selector


def _add_tracking(builder, scenario, vehicle, plan, planner, capture, vehicle_state):
    """The tracker and the supervisor, on the vehicle's state; returns (the supervisor, the
    tracker's command port)."""
    tracker = builder.AddNamedSystem(TRACKER, TrajectoryTracker.from_scenario(scenario))
    supervisor = builder.AddNamedSystem(
        SUPERVISOR, MissionSupervisor(scenario, plan, planner, capture=capture)
    )
    builder.Connect(vehicle_state, tracker.state_port)
    builder.Connect(vehicle_state, supervisor.state_port)
    builder.Connect(supervisor.reference_port, tracker.reference_port)
    return supervisor, tracker.generalized_force_port


def _add_disturbance(builder, scenario, vehicle, sigma: float, command_port):
    """The random force summed into the command when sigma > 0; returns the total force port."""
    if sigma == 0:
        return command_port
    sim = scenario.simulation
    source = builder.AddNamedSystem(
        DISTURBANCE,
        RandomForceDisturbance(
            sigma,
            period=sim.disturbance_period,
            torque_arm=sim.disturbance_torque_arm,
            seed=sim.disturbance_seed,
            force_dims=vehicle.position_dims,
            torque_dims=len(vehicle.attitude_indices),
        ),
    )
    adder = builder.AddNamedSystem(FORCE_ADDER, Adder(2, vehicle.num_inputs))
    builder.Connect(command_port, adder.get_input_port(0))
    builder.Connect(source.generalized_force_port, adder.get_input_port(1))
    return adder.get_output_port()


def _add_loggers(builder, scenario, ports: dict) -> None:
    """A VectorLogSink at the publish period on each named port (none for a port of None)."""
    for name, port in ports.items():
        if port is not None:
            LogVectorOutput(port, builder, scenario.simulation.publish_period).set_name(name)


def _add_visualizer(builder, scenario, scene, scene_graph, meshcat, plan) -> None:
    sim = scenario.simulation
    period = sim.publish_period if sim.meshcat_period is None else sim.meshcat_period
    params = MeshcatVisualizerParams(publish_period=period, prefix="visualizer")
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params).set_name(VISUALIZER)
    scene.configure_view(meshcat)
    scene.draw_plan(meshcat, plan)
