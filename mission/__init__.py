"""Multi-target spacecraft mission planning by task effectiveness evaluation tensor evolution.

Public API (imported lazily, so `mission` loads without pydrake until one of these is used):

    load_scenario, Scenario, ScenarioError          scenarios (mission.scenario)
    make_vehicle, Vehicle                           the vehicle interface (mission.vehicle)
    PlanarVehicle, SpatialVehicle                   the two vehicles (.planar_vehicle, .spatial_vehicle)
    RigidBodyModel                                  the spatial transfer dynamics (mission.rigid_body)
    check_spatial_leg                               independent re-check of a spatial leg (mission.leg_check)
    TransferSolver, LegResult                       one leg, Hermite-Simpson + IPOPT (mission.transfer)
    LegCache                                        counted, never-repeated solves (mission.legs)
    EffectivenessTensors                            EASPT_K, ETUPT_K, Lambda_K (mission.tensors)
    ChainStore                                      sparse entries by chain (mission.chain_store)
    genetic_algorithm, dynamic_programming          sequencing (mission.sequencing)
    DenseLegRewards                                 a dense W as a leg-reward model (sequencing)
    MissionPlanner, MissionPlan, METHODS            the three planning methods (mission.planner)
    IterationRecord                                 one evolution iteration (mission.evolution)
    make_report, plot_planning, plot_convergence    report and figures (mission.report, .plots)
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "load_scenario": "mission.scenario",
    "Scenario": "mission.scenario",
    "ScenarioError": "mission.scenario",
    "make_vehicle": "mission.vehicle",
    "Vehicle": "mission.vehicle",
    "PlanarVehicle": "mission.planar_vehicle",
    "SpatialVehicle": "mission.spatial_vehicle",
    "RigidBodyModel": "mission.rigid_body",
    "check_spatial_leg": "mission.leg_check",
    "TransferSolver": "mission.transfer",
    "LegResult": "mission.transfer",
    "LegCache": "mission.legs",
    "EffectivenessTensors": "mission.tensors",
    "ChainStore": "mission.chain_store",
    "DenseLegRewards": "mission.sequencing",
    "IterationRecord": "mission.evolution",
    "plot_convergence": "mission.plots",
    "genetic_algorithm": "mission.sequencing",
    "dynamic_programming": "mission.sequencing",
    "MissionPlanner": "mission.planner",
    "MissionPlan": "mission.planner",
    "METHODS": "mission.planner",
    "make_report": "mission.report",
    "plot_planning": "mission.plots",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'mission' has no attribute {name!r}")
