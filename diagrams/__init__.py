"""The mission as a Drake Diagram: supervisor, tracker, disturbance, scene, simulation.

from diagrams import simulate_mission
result = simulate_mission(load_scenario("table1"), record="out/mission.html")
"""

from diagrams.builder import check_simulation, make_mission_diagram
from diagrams.disturbance import RandomForceDisturbance
from diagrams.scene import PlanarScene, Scene, SpatialScene, make_scene
from diagrams.simulate import SimulationLogs, SimulationResult, simulate_mission, write_text_atomic
from diagrams.supervisor import (
    ActiveLeg,
    CaptureRecord,
    MissionProgress,
    MissionStatus,
    MissionSupervisor,
    ReplanRecord,
)
from diagrams.tracker import TrajectoryTracker

__all__ = [
    "ActiveLeg",
    "CaptureRecord",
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
