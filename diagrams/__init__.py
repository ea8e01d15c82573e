"""The mission as a Drake Diagram: supervisor, tracker, disturbance, scene, simulation.

from diagrams import simulate_mission
result = simulate_mission(load_scenario("table1"), record="out/mission.html")
"""

from diagrams.builder import check_simulation, make_mission_diagram
from diagrams.disturbance import RandomForceDisturbance
from diagrams.mission_logic import MissionLogic
from diagrams.mission_progress import ActiveLeg, CaptureRecord, MissionProgress, ReplanRecord
from diagrams.scene import PlanarScene, Scene, SpatialScene, make_scene
from diagrams.simulate import SimulationLogs, SimulationResult, simulate_mission, write_text_atomic
from diagrams.supervisor import MissionStatus, MissionSupervisor
from diagrams.tracker import TrajectoryTracker

__all__ = [
    "ActiveLeg",
    "CaptureRecord",
    "MissionLogic",
    "MissionProgress",
    "MissionStatus",
    "MissionSupervisor",
    "PlanarScene",
    "RandomForceDisturbance",
    "ReplanRecord",
    "SimulationLogs",
    "Scene",
    "SimulationResult",
    "SpatialScene",
    "TrajectoryTracker",
    "check_simulation",
    "make_mission_diagram",
    "make_scene",
    "simulate_mission",
    "write_text_atomic",
]
