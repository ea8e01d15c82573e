"""The persistent leg store: solved legs on disk, so no run solves a leg another run has solved.

A leg is keyed by
    - the scenario's leg-problem hash: vehicle, spacecraft, capture, bounds, cost, solver,
      obstacles and workspace (everything the trajectory optimisation reads; not the tasks, the
      start, the reward or the planner, GA and simulation settings),
    - its start state, rounded as LegCache rounds it (mission.legs.STATE_DECIMALS),
    - its target position p_WT [m],
and kept as one JSON file `<root>/<problem[:16]>/<key[:2]>/<key>.json` holding the key's parts
and the leg (floats written with repr, so they read back bit for bit). Files are written
atomically (temporary file, fsync, os.replace): a killed run leaves whole entries or none.

The reward is not stored: it is recomputed from the reading scenario's R and alpha, which are not
part of the key. An entry that cannot be read, is truncated, has another format version or a key
that does not match its name is reported in one warning line on stderr and ignored (the leg is
solved again and the entry rewritten), never trusted.

The default root is `$XDG_CACHE_HOME/spacecraft-missions/legs` (`~/.cache/...` without it).
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from pathlib import Path

import numpy as np

from mission.report_io import CliError, atomic_path

FORMAT = 1  # bump when the entry layout or the leg solver's results change
LEG_PROBLEM_FIELDS = (
    "vehicle",
    "spacecraft",
    "capture",
    "bounds",
    "cost",
    "solver",
    "obstacles",
    "workspace",
)
LEG_FIELDS = ("success", "status", "iterations", "toa", "cost", "wall_s", "attempts")


def leg_problem(scenario) -> dict:
    """The scenario's parameters that a leg's trajectory depends on, as plain data."""
    data = scenario.to_dict()
    return {name: data[name] for name in LEG_PROBLEM_FIELDS}


def problem_hash(scenario) -> str:
    """SHA-256 (hex) of the scenario's leg problem; equal for scenarios whose legs are equal."""
    text = json.dumps(leg_problem(scenario), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(f"{FORMAT}:{text}".encode()).hexdigest()


def default_store_path() -> Path:
    """`$XDG_CACHE_HOME/spacecraft-missions/legs`, or `~/.cache/spacecraft-missions/legs`."""
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "spacecraft-missions" / "legs"


class LegStore:
    """Legs of one leg problem in a folder on disk.

    Args:
        root: the store's folder (created on the first write).
        scenario: the scenario whose leg problem this store serves.

    Attributes:
        problem: the leg-problem hash.
        ignored: paths of the entries reported and ignored.
    """

    def __init__(self, root: str | Path, scenario):
        self.root = Path(root)
        self.problem = problem_hash(scenario)
        self.ignored: list[Path] = []

    def path(self, start_key: list[float], target: list[float]) -> Path:
        text = json.dumps([self.problem, start_key, target], separators=(",", ":"))
        key = hashlib.sha256(text.encode()).hexdigest()
        return self.root / self.problem[:16] / key[:2] / f"{key}.json"

    def load(self, start_key: list[float], target: list[float]):
        """The stored LegResult for (rounded start state, target), or None (absent or ignored).

        Its `reward` is a placeholder (0.0): the caller recomputes it from its own scenario.
        """
        path = self.path(start_key, target)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return None
        except OSError as error:
            return self._ignore(path, f"cannot read ({error.strerror or error})")
        try:
            data = json.loads(text)
        except (json.JSONDecodeError, UnicodeDecodeError):
            return self._ignore(path, "corrupt or truncated (not valid JSON)")
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            found = data.get("format") if isinstance(data, dict) else None
            return self._ignore(path, f"format version {found!r}, expected {FORMAT}")
        if (data.get("problem"), data.get("start"), data.get("target")) != (
            self.problem,
            start_key,
            target,
        ):
            return self._ignore(path, "foreign entry (its key does not match its name)")
        try:
            return _leg_from_plain(data["leg"], target, len(start_key) // 2)
        except (KeyError, TypeError, ValueError) as error:
            return self._ignore(path, f"corrupt entry ({type(error).__name__}: {error})")

    def save(self, start_key: list[float], target: list[float], leg) -> None:
        """Writes the leg atomically; a store that cannot be written is reported, not fatal."""
        path = self.path(start_key, target)
        data = {
            "format": FORMAT,
            "problem": self.problem,
            "start": start_key,
            "target": target,
            "leg": _leg_to_plain(leg),
        }
        try:
            with atomic_path(path) as temporary:
                temporary.write_text(json.dumps(data), encoding="utf-8")
        except CliError as error:
            _warn(f"leg store: {error}; leg not stored")

    def _ignore(self, path: Path, reason: str) -> None:
        self.ignored.append(path)
        _warn(f"leg store: {path}: {reason}; ignored")
        return None


def _warn(message: str) -> None:
    print(f"mission: warning: {message}", file=sys.stderr, flush=True)


def _leg_to_plain(leg) -> dict:
    data = {name: getattr(leg, name) for name in LEG_FIELDS}
    data.update({name: getattr(leg, name).tolist() for name in ("t", "q", "v", "u")})
    return data


def _leg_from_plain(data: dict, target: list[float], dofs: int):
    from mission.transfer import LegResult

    t = np.asarray(data["t"], dtype=float)
    arrays = {name: np.asarray(data[name], dtype=float) for name in ("q", "v", "u")}
    if t.ndim != 1 or len(t) < 2:
        raise ValueError(f"t has shape {t.shape}")
    for name, array in arrays.items():
        if array.shape != (len(t), dofs):
            raise ValueError(f"{name} has shape {array.shape}, expected {(len(t), dofs)}")
    success, status = data["success"], data["status"]
    if not isinstance(success, bool) or not isinstance(status, str):
        raise TypeError("success must be a bool and status a string")
    return LegResult(
        success=success,
        status=status,
        iterations=int(data["iterations"]),
        toa=float(data["toa"]),
        cost=float(data["cost"]),
        reward=0.0,
        t=t,
        **arrays,
        wall_s=float(data["wall_s"]),
        attempts=int(data["attempts"]),
        target=np.asarray(target, dtype=float),
    )
