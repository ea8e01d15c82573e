"""The persistent leg store: solved legs on disk, so no run solves a leg another run has solved.

A leg is keyed by
    - the scenario's leg-problem hash: vehicle, spacecraft, capture, bounds, cost, solver,
      obstacles and workspace (everything the trajectory optimisation reads; not the tasks, the
      start, the reward or the planner, GA and simulation settings),
    - its start state, rounded as LegCache rounds it (mission.legs.cache.STATE_DECIMALS),
    - its target position p_WT [m],
    - its warm start: "cold", or the content hash of the solved leg it started from
      (mission.legs.cache.leg_id), so that a store hit is the leg a solve would give,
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

from mission.errors import OutputError
from mission.legs.result import LegResult
from mission.reporting.files import atomic_path

FORMAT = 2  # bump when the entry layout or the leg solver's results change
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
# the leg's scalar fields an entry holds (not the reward: see the module docstring)
STORED_FIELDS = (
    "success",
    "status",
    "iterations",
    "toa",
    "cost",
    "wall_s",
    "attempts",
    "guess",
    "refinements",
    "check",
)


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

    def path(self, start_key: list[float], target: list[float], warm: str = "cold") -> Path:
        text = json.dumps([self.problem, start_key, target, warm], separators=(",", ":"))
        key = hashlib.sha256(text.encode()).hexdigest()
        return self.root / self.problem[:16] / key[:2] / f"{key}.json"

    def load(self, start_key: list[float], target: list[float], *, warm: str = "cold"):
        """The stored LegResult for (rounded start state, target, warm start id), or None (absent
        or ignored).

        Its `reward` is a placeholder (0.0): the caller recomputes it from its own scenario.
        """
        path = self.path(start_key, target, warm)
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
        if (data.get("problem"), data.get("start"), data.get("target"), data.get("warm")) != (
            self.problem,
            start_key,
            target,
            warm,
        ):
            return self._ignore(path, "foreign entry (its key does not match its name)")
        try:
            leg = LegResult.from_dict(data["leg"], target)
            if leg.q.shape[1] != len(start_key) // 2:
                raise ValueError(
                    f"q has {leg.q.shape[1]} columns, the start state {len(start_key)}"
                )
        except (KeyError, TypeError, ValueError) as error:
            return self._ignore(path, f"corrupt entry ({type(error).__name__}: {error})")
        return leg

    def save(self, start_key: list[float], target: list[float], leg, *, warm: str = "cold") -> None:
        """Writes the leg atomically; a store that cannot be written is reported, not fatal."""
        path = self.path(start_key, target, warm)
        data = {
            "format": FORMAT,
            "problem": self.problem,
            "start": start_key,
            "target": target,
            "warm": warm,
            "leg": leg.to_dict(STORED_FIELDS),
        }
        try:
            with atomic_path(path) as temporary:
                temporary.write_text(json.dumps(data), encoding="utf-8")
        except OutputError as error:
            _warn(f"leg store: {error}; leg not stored")

    def _ignore(self, path: Path, reason: str) -> None:
        self.ignored.append(path)
        _warn(f"leg store: {path}: {reason}; ignored")
        return None


def _warn(message: str) -> None:
    print(f"mission: warning: {message}", file=sys.stderr, flush=True)
