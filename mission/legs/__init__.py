"""One leg (transfer): its result and plain-data form (`result`), the solver (`solver`), the
Hermite-Simpson transcription (`transcription`), the constraint residuals (`residuals`), the
initial guesses (`guess`), the independent re-check against the plant (`check`), the per-run cache
that counts solves (`cache`) and the persistent leg store (`store`).
"""

from mission.exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "LegResult": "mission.legs.result",
        "TransferSolver": "mission.legs.solver",
        "HermiteSimpson": "mission.legs.transcription",
        "make_guess": "mission.legs.guess",
        "check_spatial_leg": "mission.legs.check",
        "LegCache": "mission.legs.cache",
        "LegStore": "mission.legs.store",
        "default_store_path": "mission.legs.store",
    },
)
