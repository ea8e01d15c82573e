"""The mission Diagram's system names (diagrams/builder.py), so that callers find its systems with
`diagram.GetSubsystemByName(...)`."""

PLANT, SCENE_GRAPH, TRACKER, SUPERVISOR = "plant", "scene_graph", "tracker", "supervisor"
DISTURBANCE, FORCE_ADDER, VISUALIZER = "disturbance", "force_adder", "meshcat_visualizer"
STATE_LOGGER, COMMAND_LOGGER, STATUS_LOGGER = "state_logger", "command_logger", "status_logger"
STATE_SELECTOR, FORCE_SELECTOR = "state_selector", "force_selector"
DEBRIS, DEBRIS_CARRIER = "debris", "debris_carrier"
CAPTURE_SEQUENCER, ARM_CONTROLLER, THRUSTER_SWITCH = (
    "capture_sequencer",
    "arm_controller",
    "thruster_switch",
)
ARM_ACTUATION, PLANT_STATE_LOGGER, ARM_TORQUE_LOGGER = (
    "arm_actuation",
    "plant_state_logger",
    "arm_torque_logger",
)
THRUST_SATURATION, ARM_TORQUE_SATURATION = "thrust_saturation", "arm_torque_saturation"
THRUST_HOLD, ARM_TORQUE_HOLD = "thrust_hold", "arm_torque_hold"
COMMANDED_FORCE_SELECTOR, REACTION_ADDER = "commanded_force_selector", "reaction_adder"
HOLDS = (THRUST_HOLD, ARM_TORQUE_HOLD)  # the ZeroOrderHolds at the control rate
