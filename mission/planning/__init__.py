"""Planning the task order: the methods (`methods`), the effectiveness tensors (`tensors`) over
the sparse chain store (`chain_store`), tensor evolution (`evolution`), the planner that runs a
method (`planner`), and sequencing on leg-reward models (`rewards`, the genetic algorithm
`genetic`, the exact `exact`).
"""

from mission.exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "METHODS": "mission.planning.methods",
        "MissionPlanner": "mission.planning.planner",
        "MissionPlan": "mission.planning.planner",
        "SolveBudgetError": "mission.planning.planner",
        "EffectivenessTensors": "mission.planning.tensors",
        "DenseTensorTooLarge": "mission.planning.tensors",
        "ChainStore": "mission.planning.chain_store",
        "IterationRecord": "mission.planning.evolution",
        "genetic_algorithm": "mission.planning.genetic",
        "dynamic_programming": "mission.planning.exact",
        "brute_force": "mission.planning.exact",
        "DenseLegRewards": "mission.planning.rewards",
        "SequenceResult": "mission.planning.rewards",
        "sequence_rewards": "mission.planning.rewards",
    },
)
