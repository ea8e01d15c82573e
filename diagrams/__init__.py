"""The mission as a Drake Diagram: supervisor, tracker, arm, disturbance, scene, simulation.

    from diagrams import simulate_mission
    result = simulate_mission(load_scenario("table1"), record="out/mission.html")

The mission's and the arm's rules are plain Python (`mission_progress`, `mission_logic`,
`arm_logic`, `carrier`); each LeafSystem (`supervisor`, `capture_sequencer`, `tracker`,
`arm_controller`, `debris`, `disturbance`) is a shell of ports and events around its logic;
`builder` wires them, `simulate` plans and runs them. The names below are imported lazily (so
`import diagrams.mission_logic` loads no Diagram plumbing).
"""

from mission.exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        # the mission's progress and rules
        "ActiveLeg": "diagrams.mission_progress",
        "CaptureRecord": "diagrams.mission_progress",
        "MissionProgress": "diagrams.mission_progress",
        "ReplanRecord": "diagrams.mission_progress",
        "MissionLogic": "diagrams.mission_logic",
        "capture_timeout": "diagrams.mission_logic",
        "mission_horizon": "diagrams.mission_logic",
        # the arm's capture phases and the debris carrier codes
        "ArmAbortRecord": "diagrams.arm_logic",
        "ArmCaptureLogic": "diagrams.arm_logic",
        "ArmCaptureRecord": "diagrams.arm_logic",
        "ArmPhase": "diagrams.arm_logic",
        "ArmProgress": "diagrams.arm_logic",
        "Carrier": "diagrams.carrier",
        # the systems
        "MissionStatus": "diagrams.supervisor",
        "MissionSupervisor": "diagrams.supervisor",
        "ArmCaptureSequencer": "diagrams.capture_sequencer",
        "ArmController": "diagrams.arm_controller",
        "TrajectoryTracker": "diagrams.tracker",
        "DebrisPoses": "diagrams.debris",
        "RandomForceDisturbance": "diagrams.disturbance",
        "PlanarScene": "diagrams.scene",
        "Scene": "diagrams.scene",
        "SpatialScene": "diagrams.scene",
        "make_scene": "diagrams.scene",
        # building and running the Diagram
        "check_simulation": "diagrams.builder",
        "make_mission_diagram": "diagrams.builder",
        "SimulationLogs": "diagrams.simulate",
        "SimulationResult": "diagrams.simulate",
        "simulate_mission": "diagrams.simulate",
    },
)
