"""The arm's loop in the mission Diagram (arm captures, docs/method.md 11.3), or the arm locked for
pose captures:

    supervisor.capture_request -> capture_sequencer -> arm_status -> supervisor.arm_status
    supervisor.thrusters -> thruster_switch (PortSwitch: tracker or zero; the base floats free)
    arm.base "held": tracker + arm_controller.base_reaction -> reaction_adder -> thrust_saturation
        (the thrusters stay on and also cancel the arm's reaction)
    capture_sequencer.arm_reference -> arm_controller -> arm_torque_saturation -> arm_torque_hold
        -> plant.actuation
    plant.state -> capture_sequencer.plant_state, arm_controller.state
    thruster_switch -> commanded_force_selector -> arm_controller.applied_generalized_force
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.primitives import Adder, ConstantVectorSource, MatrixGain, Saturation

from diagrams.arm_controller import ArmController
from diagrams.capture_sequencer import ArmCaptureSequencer
from diagrams.carrier import Carrier
from diagrams.command_path import add_hold, add_thrust_saturation
from diagrams.coordinates import vehicle_force_selector
from diagrams.names import (
    ARM_ACTUATION,
    ARM_CONTROLLER,
    ARM_TORQUE_HOLD,
    ARM_TORQUE_SATURATION,
    CAPTURE_SEQUENCER,
    COMMANDED_FORCE_SELECTOR,
    DEBRIS_CARRIER,
    REACTION_ADDER,
    THRUSTER_SWITCH,
)
from diagrams.thruster_switch import add_thruster_switch
from mission.scenario.validation import HELD
from mission.vehicles.grasp import grasp_planner_for


def add_arm_loop(
    builder, scenario, plant, vehicle, debris, supervisor, tracker_port, grasp_planner
):
    """Arm captures: the arm's loop (see the module) and the thruster switch; returns (the
    switched thruster command port, before its hold; the held, saturated arm torque port)."""
    arm = scenario.arm
    held = arm.base == HELD  # the thrusters also cancel the arm's reaction (arm_controller.py)
    to_plant = vehicle_force_selector(vehicle, plant)  # the vehicle's u -> the plant's forces

    # The tool aims at the debris points (the planar ones at the stowed tool's height): the
    # debris system's own, computed once by the scene.
    targets = {task.id: point for task, point in zip(scenario.tasks, debris.task_points)}
    grasp_planner = grasp_planner or grasp_planner_for(scenario, vehicle)
    if grasp_planner.settings.base != arm.base:  # it plans the reach for the base it assumes
        raise ValueError(
            f"grasp_planner: made for arm.base {grasp_planner.settings.base!r}, the scenario "
            f"flies {arm.base!r}"
        )
    sequencer = builder.AddNamedSystem(
        CAPTURE_SEQUENCER, ArmCaptureSequencer(scenario, grasp_planner, targets)
    )
    controller = builder.AddNamedSystem(
        ARM_CONTROLLER,
        ArmController(
            plant,
            vehicle.arm_indices(plant),
            arm.natural_frequency,
            arm.damping_ratio,
            # The controller's own context gets the simulation's mass properties (planar).
            configure_context=lambda p, c: vehicle.prepare_context(p, c, lock_arm=False),
            reaction_map=to_plant.T if held else None,
        ),
    )
    command = tracker_port
    if held:
        adder = builder.AddNamedSystem(REACTION_ADDER, Adder(2, vehicle.num_inputs))
        builder.Connect(tracker_port, adder.get_input_port(0))
        builder.Connect(controller.base_reaction_port, adder.get_input_port(1))
        command = adder.get_output_port()
    switch = add_thruster_switch(builder, THRUSTER_SWITCH, vehicle.num_inputs)
    builder.Connect(add_thrust_saturation(builder, vehicle, command), switch.GetInputPort("on"))
    builder.Connect(supervisor.thrusters_port, switch.get_port_selector_input_port())
    limits = np.asarray(vehicle.joint_torque_limits(plant), float)
    saturation = builder.AddNamedSystem(ARM_TORQUE_SATURATION, Saturation(-limits, limits))
    builder.Connect(plant.get_state_output_port(), sequencer.state_port)
    builder.Connect(plant.get_state_output_port(), controller.state_port)
    builder.Connect(supervisor.capture_request_port, sequencer.request_port)
    builder.Connect(sequencer.arm_status_port, supervisor.arm_status_port)
    builder.Connect(sequencer.arm_reference_port, controller.arm_reference_port)
    builder.Connect(controller.arm_torque_port, saturation.get_input_port())
    arm_torque = add_hold(builder, ARM_TORQUE_HOLD, scenario, saturation.get_output_port())
    builder.Connect(arm_torque, plant.get_actuation_input_port())
    builder.Connect(sequencer.carrier_port, debris.carrier_port)
    # The thrusters' command of this control step in the arm's bias (the thrust hold applies it
    # over the step): the stowed arm holds while they push.
    commanded_force = builder.AddNamedSystem(COMMANDED_FORCE_SELECTOR, MatrixGain(to_plant))
    builder.Connect(switch.get_output_port(), commanded_force.get_input_port())
    builder.Connect(commanded_force.get_output_port(), controller.applied_force_port)
    return switch.get_output_port(), arm_torque


def add_locked_arm(builder, plant, debris) -> None:
    """Pose captures: the arm is locked, its actuators get zero (an actuated plant needs an
    actuation input) and every debris stays at its task point."""
    if plant.num_actuators():
        zero = builder.AddNamedSystem(
            ARM_ACTUATION, ConstantVectorSource(np.zeros(plant.num_actuators()))
        )
        builder.Connect(zero.get_output_port(), plant.get_actuation_input_port())
    tasks = debris.carrier_port.size()
    carrier = builder.AddNamedSystem(
        DEBRIS_CARRIER, ConstantVectorSource(np.full(tasks, float(Carrier.AT_TASK)))
    )
    builder.Connect(carrier.get_output_port(), debris.carrier_port)
