"""Multi-target spacecraft mission planning by task effectiveness evaluation tensor evolution.

The package is laid out by concept (docs/architecture.md):

    mission.scenario    scenarios: typed dataclasses, loading, validation, random layouts
    mission.vehicles    the vehicle interface, the planar and spatial vehicles, SDF models, grasps
    mission.legs        one leg: result, solver, transcriptions, residuals, guesses, check, cache, store
    mission.planning    tensors, chain store, tensor evolution, planner, sequencing (GA, exact)
    mission.execution   where legs and layouts run (serial, process pool, Dask), campaigns
    mission.reporting   reports, atomic files, plots, progress bars
    mission.cli         the `mission` command line, one module per subcommand

The names below are the most used ones, imported lazily (so `import mission` loads no pydrake).
"""

from mission.exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "MissionError": "mission.errors",
        "ScenarioError": "mission.errors",
        "load_scenario": "mission.scenario.loading",
        "Scenario": "mission.scenario.types",
        "random_layout": "mission.scenario.layouts",
        "load_layout_base": "mission.scenario.layout_base",
        "make_vehicle": "mission.vehicles.registry",
        "Vehicle": "mission.vehicles.base",
        "PlanarVehicle": "mission.vehicles.planar",
        "SpatialVehicle": "mission.vehicles.spatial",
        "RigidBodyModel": "mission.vehicles.rigid_body",
        "LegResult": "mission.legs.result",
        "TransferSolver": "mission.legs.solver",
        "LegCache": "mission.legs.cache",
        "LegStore": "mission.legs.store",
        "check_leg": "mission.legs.check",
        "METHODS": "mission.planning.methods",
        "MissionPlanner": "mission.planning.planner",
        "MissionPlan": "mission.planning.planner",
        "EffectivenessTensors": "mission.planning.tensors",
        "ChainStore": "mission.planning.chain_store",
        "IterationRecord": "mission.planning.evolution",
        "genetic_algorithm": "mission.planning.genetic",
        "dynamic_programming": "mission.planning.exact",
        "DenseLegRewards": "mission.planning.rewards",
        "make_executor": "mission.execution.executor",
        "run_campaign": "mission.execution.campaign",
        "make_report": "mission.reporting.report",
        "plot_planning": "mission.reporting.plots",
        "plot_convergence": "mission.reporting.plots",
    },
)
