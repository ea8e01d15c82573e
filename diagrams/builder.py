"""The mission Diagram: plant and scene, tracker, supervisor, disturbance, loggers, visualizer.

    supervisor.reference -> tracker -> (+ disturbance) -> force_selector
        -> plant.applied_generalized_force
    plant.state -> state_selector -> tracker.state, supervisor.state, state logger

The supervisor and the tracker speak the vehicle's coordinates (q, v, u with n = 3 planar, 6
spatial); the plant may have more (the spatial model's arm, locked stowed by
`vehicle.prepare_context`) in another order. Two MatrixGain selectors built from
`vehicle.plant_indices(plant)` map between them (diagrams/coordinates.py); for the planar vehicle
they are identities. The static scene is the vehicle's own (diagrams/scene.py, `make_scene`); the
debris is a geometry source of its own (diagrams/debris.py, `DebrisPoses`), following the plant's
body poses by one carrier code per task (for now a constant zero: every debris at its task point).

Built in checklist order (STYLE.md): plant and SceneGraph, models, Finalize, debris, selectors,
controller, supervisor, disturbance, loggers, visualizer. Exported ports, all in the vehicle's
coordinates: `state` ([q, v]), `reference`, `command`, `status`, `generalized_force` (what acts on
the vehicle: command plus disturbance).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import GetIntegrationSchemes
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, LogVectorOutput, MatrixGain

from diagrams.coordinates import vehicle_force_selector, vehicle_state_selector
from diagrams.disturbance import RandomForceDisturbance
from diagrams.scene import make_scene
from diagrams.supervisor import MissionSupervisor
from diagrams.tracker import TrajectoryTracker
from mission.models import configure_parser
from mission.scenario import Scenario, ScenarioError, validate_simulation
from mission.vehicle import make_vehicle

# System names, so that callers find them with diagram.GetSubsystemByName(...).
PLANT, SCENE_GRAPH, TRACKER, SUPERVISOR = "plant", "scene_graph", "tracker", "supervisor"
DISTURBANCE, FORCE_ADDER, VISUALIZER = "disturbance", "force_adder", "meshcat_visualizer"
STATE_LOGGER, COMMAND_LOGGER, STATUS_LOGGER = "state_logger", "command_logger", "status_logger"
STATE_SELECTOR, FORCE_SELECTOR = "state_selector", "force_selector"
DEBRIS, DEBRIS_CARRIER = "debris", "debris_carrier"


def check_simulation(scenario: Scenario) -> None:
    """Validates `scenario.simulation` (again, for scenarios made without `load_scenario` or
    `Scenario.replace`) and the integrator's name, which only pydrake knows."""
    sim = scenario.simulation
    validate_simulation(sim)
    schemes = GetIntegrationSchemes()
    if sim.integrator not in schemes:
        raise ScenarioError(
            f"simulation.integrator: must be one of {', '.join(schemes)}, got {sim.integrator!r}"
        )


def make_mission_diagram(
    scenario: Scenario,
    *,
    plan=None,
    planner=None,
    meshcat: Meshcat | None = None,
    disturbance: float | None = None,
) -> Diagram:
    """Builds the closed-loop mission.

    Args:
        scenario: the mission (tasks, obstacles, bounds, simulation gains and tolerances).
        plan: the MissionPlan to fly; planned with `planner.plan()` when None.
        planner: the MissionPlanner that replans; a default `MissionPlanner(scenario)` when None.
        meshcat: when given, a MeshcatVisualizer is added and the planned path is drawn.
        disturbance: sigma of the random force [N]; `scenario.simulation.disturbance` when None;
            0 adds no disturbance source.

    Returns:
        The Diagram, named `mission_<scenario name>`. The plant's context still needs the vehicle's
        transfer configuration (`vehicle.prepare_context`: mass properties, stowed and locked arm)
        and the start state (`diagrams.coordinates.set_vehicle_state`); `simulate_mission` does
        both.
    """
    check_simulation(scenario)
    sim = scenario.simulation
    sigma = sim.disturbance if disturbance is None else float(disturbance)
    if not (math.isfinite(sigma) and sigma >= 0):
        raise ScenarioError(f"disturbance: must be a finite force >= 0 [N], got {sigma}")
    if planner is None:
        from mission.planner import MissionPlanner  # the planner is heavy; import when needed

        planner = MissionPlanner(scenario)
    if plan is None:
        plan = planner.plan()

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    plant.set_name(PLANT)
    # Free space (docs/method.md): no gravity. On the planar table the bearing carries the weight,
    # which acts along z and so is no generalized force of x, y, theta either way.
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    scene_graph.set_name(SCENE_GRAPH)
    parser = configure_parser(Parser(plant))
    vehicle = make_vehicle(scenario)
    vehicle.add_model(plant, parser)
    scene = make_scene(scenario)
    scene.add_geometry(plant, parser)
    plant.Finalize()

    debris = builder.AddNamedSystem(DEBRIS, scene.make_debris(plant, scene_graph))
    builder.Connect(plant.get_body_poses_output_port(), debris.body_poses_port)
    builder.Connect(debris.geometry_pose_port, scene_graph.get_source_pose_port(debris.source_id))
    carrier = builder.AddNamedSystem(
        DEBRIS_CARRIER, ConstantVectorSource(np.zeros(len(scenario.tasks)))
    )
    builder.Connect(carrier.get_output_port(), debris.carrier_port)

    state_selector = builder.AddNamedSystem(
        STATE_SELECTOR, MatrixGain(vehicle_state_selector(vehicle, plant))
    )
    force_selector = builder.AddNamedSystem(
        FORCE_SELECTOR, MatrixGain(vehicle_force_selector(vehicle, plant))
    )
    builder.Connect(plant.get_state_output_port(), state_selector.get_input_port())
    vehicle_state = state_selector.get_output_port()

    tracker = builder.AddNamedSystem(TRACKER, TrajectoryTracker.from_scenario(scenario))
    supervisor = builder.AddNamedSystem(SUPERVISOR, MissionSupervisor(scenario, plan, planner))
    builder.Connect(vehicle_state, tracker.state_port)
    builder.Connect(vehicle_state, supervisor.state_port)
    builder.Connect(supervisor.reference_port, tracker.reference_port)

    force_port = tracker.generalized_force_port
    if sigma > 0:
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
        builder.Connect(tracker.generalized_force_port, adder.get_input_port(0))
        builder.Connect(source.generalized_force_port, adder.get_input_port(1))
        force_port = adder.get_output_port()
    builder.Connect(force_port, force_selector.get_input_port())
    builder.Connect(
        force_selector.get_output_port(), plant.get_applied_generalized_force_input_port()
    )

    for name, port in (
        (STATE_LOGGER, vehicle_state),
        (COMMAND_LOGGER, tracker.generalized_force_port),
        (STATUS_LOGGER, supervisor.status_port),
    ):
        LogVectorOutput(port, builder, sim.publish_period).set_name(name)

    if meshcat is not None:
        params = MeshcatVisualizerParams(publish_period=sim.publish_period, prefix="visualizer")
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params).set_name(VISUALIZER)
        scene.configure_view(meshcat)
        scene.draw_plan(meshcat, plan)

    builder.ExportOutput(vehicle_state, "state")
    builder.ExportOutput(supervisor.reference_port, "reference")
    builder.ExportOutput(tracker.generalized_force_port, "command")
    builder.ExportOutput(supervisor.status_port, "status")
    builder.ExportOutput(force_port, "generalized_force")
    diagram = builder.Build()
    diagram.set_name(f"mission_{scenario.name}")
    return diagram
