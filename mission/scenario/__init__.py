"""Scenarios: typed dataclasses read from YAML (`types`, every field with its unit and default),
loading (`loading`: built-in names and files), the rules checked once at load time (`validation`),
the plain-data schema (`schema`), seeded random layouts (`layouts`, drawn for a base scenario
with `layout_base`) and the built-in YAML (`builtin/`).
"""

from mission.exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "Scenario": "mission.scenario.types",
        "Start": "mission.scenario.types",
        "Task": "mission.scenario.types",
        "Obstacle": "mission.scenario.types",
        "Reward": "mission.scenario.types",
        "Workspace": "mission.scenario.types",
        "Spacecraft": "mission.scenario.types",
        "Capture": "mission.scenario.types",
        "Arm": "mission.scenario.types",
        "Bounds": "mission.scenario.types",
        "Cost": "mission.scenario.types",
        "Solver": "mission.scenario.types",
        "GeneticAlgorithm": "mission.scenario.planner_block",
        "Planner": "mission.scenario.planner_block",
        "Simulation": "mission.scenario.types",
        "VEHICLE_DEFAULTS": "mission.scenario.types",
        "VEHICLES": "mission.scenario.vehicle_forms",
        "validate": "mission.scenario.validation",
        "ScenarioError": "mission.errors",
        "load_scenario": "mission.scenario.loading",
        "parse_scenario": "mission.scenario.loading",
        "builtin_names": "mission.scenario.loading",
        "random_layout": "mission.scenario.layouts",
        "LayoutError": "mission.scenario.layouts",
        "LayoutBase": "mission.scenario.layout_base",
        "load_layout_base": "mission.scenario.layout_base",
    },
)
