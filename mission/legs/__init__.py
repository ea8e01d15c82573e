"""One leg (transfer): its result and plain-data form (`result`), the solver with its
verification and refinement (`solver`), the transcriptions (`transcriptions`: Hermite-Simpson and
Radau, the mesh), the constraint residuals (`residuals`), the initial guesses (`guess`) and warm
starts (`warm`), the independent check against the plant (`check`), the per-run cache that counts
solves and chooses warm starts (`cache`) and the persistent leg store (`store`).
"""

from mission.exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "LegResult": "mission.legs.result",
        "TransferSolver": "mission.legs.solver",
        "make_guess": "mission.legs.guess",
        "check_leg": "mission.legs.check",
        "LegChecker": "mission.legs.check",
        "LegCache": "mission.legs.cache",
        "LegStore": "mission.legs.store",
        "default_store_path": "mission.legs.store",
    },
)
