"""The transcriptions of a leg, behind one interface (`base.Transcription`): Hermite-Simpson
(`hermite_simpson`) and Legendre-Gauss-Radau collocation in segments (`radau`), each with its
dynamics strategies per transfer model; the mesh and its refinement (`mesh`).

`transcription_class(name)` maps the scenario's `solver.transcription` (the names of
mission.scenario.validation.TRANSCRIPTIONS) to its class; a new transcription implements
`base.Transcription` and registers here.
"""

from __future__ import annotations

import importlib

from mission.exports import lazy_exports

_CLASSES = {
    "hermite_simpson": ("mission.legs.transcriptions.hermite_simpson", "HermiteSimpson"),
    "radau": ("mission.legs.transcriptions.radau", "Radau"),
}

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "Transcription": "mission.legs.transcriptions.base",
        "HermiteSimpson": "mission.legs.transcriptions.hermite_simpson",
        "Radau": "mission.legs.transcriptions.radau",
        "Mesh": "mission.legs.transcriptions.mesh",
    },
)
__all__ = [*__all__, "transcription_class"]


def transcription_class(name: str):
    """The Transcription subclass of a `solver.transcription` name."""
    try:
        module, attribute = _CLASSES[name]
    except KeyError:
        raise ValueError(f"unknown transcription {name!r} (known: {', '.join(_CLASSES)})") from None
    return getattr(importlib.import_module(module), attribute)
