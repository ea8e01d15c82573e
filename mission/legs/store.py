"""The persistent leg store: solved legs on disk, so no run solves a leg another run has solved.

A leg is keyed by
    - the scenario's leg-problem hash: vehicle, spacecraft, capture, bounds, cost, solver,
      obstacles and workspace (everything the trajectory optimisation reads; not the tasks, the
      start, the reward or the planner, GA and simulation settings), the SHA-256 of the
      spacecraft's model file and the drake release, so that a store kept for months never
      serves the legs of a model file since edited, nor those another drake solved,
    - its start state, rounded as LegCache rounds it (mission.legs.cache.STATE_DECIMALS),
    - its target position p_WT [m],
    - its warm start: "cold", or the content hash of the solved leg it started from
      (mission.legs.cache.leg_id), so that a store hit is the leg a solve would give,
and kept as one JSON file `<root>/<problem[:16]>/<key[:2]>/<key>.json` holding the key's parts
and the leg (floats written with repr, so they read back bit for bit). Files are written
atomically (a temporary file of a unique name in the entry's folder, fsync, os.replace): a killed
run leaves whole entries or none, and any number of processes (two `mission plan` runs, a Dask
campaign's workers) can read and write one store at the same time; a reader sees an entry whole
or not at all, and two writers of one entry write the same leg (the solver is deterministic).

The reward is not stored: it is recomputed from the reading scenario's R and alpha, which are not
part of the key. An entry that cannot be used is reported in one warning line on stderr and
ignored (the leg is solved again and the entry rewritten), never trusted: one that cannot be read,
is not UTF-8, not strict JSON (truncated, or holding NaN or Infinity) or larger than any entry,
has another format version or a key that does not match its name, or whose leg has a missing
field, a wrong type, a wrong shape, a non-finite number (`LegResult.from_dict`) or a first knot
that is not the key's start state, or that parses and yet is not the leg written (its SHA-256,
`leg_sha256`, differs: a digit of it altered on disk, a cost edited). A leg that would not read
back is not stored: its own numbers not finite, or its first knot not its start (a failed
solve's last iterate). A leg whose check
figures come from an earlier revision of the check is checked again by its reader
(mission.legs.cache) and rewritten, or reported (`reject`) and solved again if it fails.

The default root is `$XDG_CACHE_HOME/spacecraft-missions/legs` (`~/.cache/...` without it).
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from pathlib import Path

from mission.errors import OutputError
from mission.legs.check import check_revision
from mission.legs.result import LegResult
from mission.number_kinds import is_integer
from mission.reporting.files import atomic_path
from mission.reporting.versions import drake_version
from mission.scenario.loading import require_scenario
from mission.vehicles.models import portable_spacecraft, spacecraft_digest

# bump when the entry layout or every vehicle's leg results change (6: entries name their drake
# release and hold their leg's SHA-256)
FORMAT = 6
# A vehicle's own revision of its legs, bumped when only its legs change (so the others' stores
# keep theirs). spatial 2: the inverse dynamics' sparsity made structural (docs/method.md 9);
# the legs stored before depended on the process that solved them.
LEG_REVISIONS = {"spatial": 2}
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
# The layout `<root>/<problem[:PROBLEM_DIGITS]>/<key[:BUCKET_DIGITS]>/<key>.json` (hex digits)
PROBLEM_DIGITS = 16
BUCKET_DIGITS = 2
MAX_ENTRY_BYTES = 16 * 2**20  # an entry is tens of kB; a larger file is not one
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
    """The scenario's parameters that a leg's trajectory depends on, as plain data, and the
    SHA-256 of the spacecraft's model (`spacecraft_digest`: its file and the files it includes).
    The model is what its content is, not where it lies: a model given by path counts by its file
    name, and the package folders by their names, so a user's model folder copied or moved (a
    notebook's temporary folder) keeps its legs. This project's models, package URLs without
    folders, count as they always did."""
    data = scenario.to_dict()
    problem = {name: data[name] for name in LEG_PROBLEM_FIELDS}
    problem["spacecraft"] = portable_spacecraft(problem["spacecraft"])
    problem["model_sha256"] = spacecraft_digest(scenario.spacecraft)
    if scenario.vehicle in LEG_REVISIONS:  # (absent before a vehicle's first revision)
        problem["leg_revision"] = LEG_REVISIONS[scenario.vehicle]
    # IPOPT, its linear solver and the plant's evaluations are drake's: another release may
    # solve a leg to other numbers, so a store kept across an upgrade serves none of its legs
    problem["drake"] = drake_version()
    return problem


def problem_hash(scenario) -> str:
    """SHA-256 (hex) of the scenario's leg problem; equal for scenarios whose legs are equal."""
    text = json.dumps(leg_problem(scenario), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(f"{FORMAT}:{text}".encode()).hexdigest()


def problem_folder(problem: str) -> str:
    """The folder name of a leg-problem hash's entries."""
    return problem[:PROBLEM_DIGITS]


def default_store_path() -> Path:
    """`$XDG_CACHE_HOME/spacecraft-missions/legs`, or `~/.cache/spacecraft-missions/legs` when
    it is unset or relative (the XDG specification: a relative value is ignored, so the store
    does not move with the current folder)."""
    return Path(_xdg_cache_home() or Path.home() / ".cache") / "spacecraft-missions" / "legs"


def default_store_origin() -> str:
    """What chose `default_store_path()`, for a message about a store no flag named."""
    return "from XDG_CACHE_HOME" if _xdg_cache_home() else "from HOME"


def _xdg_cache_home() -> str | None:
    """$XDG_CACHE_HOME when it is set and absolute, else None."""
    cache = os.environ.get("XDG_CACHE_HOME", "")
    return cache if os.path.isabs(cache) else None


class LegStore:
    """Legs of one leg problem in a folder on disk.

    Args:
        root: the store's folder (created on the first write; a file there is refused:
            NotADirectoryError).
        scenario: the scenario whose leg problem this store serves.

    Attributes:
        problem: the leg-problem hash.
        ignored: paths of the entries reported and ignored.
    """

    def __init__(self, root: str | Path, scenario):
        if not isinstance(root, (str, os.PathLike)):
            raise TypeError(f"root: expected a folder path, got {type(root).__name__}")
        require_scenario(scenario)
        self.root = Path(root)
        if self.root.exists() and not self.root.is_dir():  # every entry would be a warning
            raise NotADirectoryError(f"{self.root}: is a file, expected a leg store folder")
        self.problem = problem_hash(scenario)
        self.ignored: list[Path] = []
        self._write_failure = ""  # the reason of the last write that failed (reported once)

    @property
    def folder(self) -> Path:
        """This leg problem's folder of entries (made by the first write)."""
        return self.root / problem_folder(self.problem)

    def path(self, start_key: list[float], target: list[float], warm: str = "cold") -> Path:
        text = json.dumps([self.problem, start_key, target, warm], separators=(",", ":"))
        key = hashlib.sha256(text.encode()).hexdigest()
        return self.folder / key[:BUCKET_DIGITS] / f"{key}.json"

    def load(self, start_key: list[float], target: list[float], *, warm: str = "cold"):
        """The stored LegResult for (rounded start state, target, warm start id), or None (absent
        or ignored).

        Its `reward` is a placeholder (0.0): the caller recomputes it from its own scenario. An
        entry that cannot be used is reported in one warning line and ignored (None).
        """
        path = self.path(start_key, target, warm)
        try:
            data = read_entry(path)
            self._check_key(data, start_key, target, warm)
            leg = entry_leg(data, start_key, target)
            if data.get("leg_sha256") != leg_digest(data["leg"]):  # valid, yet not as written
                raise UnusableEntry("its leg is not the one written (leg_sha256 differs: edited?)")
            return leg
        except FileNotFoundError:
            return None
        except UnusableEntry as reason:
            return self._ignore(path, str(reason))

    def _check_key(self, data: dict, start_key: list[float], target: list[float], warm: str):
        if data.get("format") != FORMAT:
            raise UnusableEntry(f"format version {data.get('format')!r:.40}, expected {FORMAT}")
        key = (data.get("problem"), data.get("start"), data.get("target"), data.get("warm"))
        if key != (self.problem, start_key, target, warm):
            raise UnusableEntry("foreign entry (its key does not match its name)")

    def save(self, start_key: list[float], target: list[float], leg, *, warm: str = "cold") -> None:
        """Writes the leg atomically (a unique temporary file renamed over the entry, so that
        concurrent writers and readers never meet a partial entry); a store that cannot be
        written is reported, not fatal. A leg that would not read back is not stored: one with
        a non-finite number, or a failed solve's last iterate whose first knot is not its start."""
        if not leg.starts_at(start_key):
            return
        path = self.path(start_key, target, warm)
        fields = leg.to_dict(STORED_FIELDS)
        try:
            digest = leg_digest(fields)
        except ValueError:  # NaN or inf in a failed solve's numbers: it would never read back
            return
        data = {
            "format": FORMAT,
            "drake": drake_version(),  # for `mission store info` (the problem hash holds it)
            "problem": self.problem,
            "start": start_key,
            "target": target,
            "warm": warm,
            "leg_sha256": digest,
            "leg": fields,
        }
        text = json.dumps(data, allow_nan=False)
        try:
            # a link in the store is replaced, never written through: a shared store's links
            # must not make a run overwrite a file elsewhere
            with atomic_path(path, follow_links=False) as temporary:
                temporary.write_text(text, encoding="utf-8")
        except OutputError as error:
            if path in self.ignored:  # what is in its place was reported when it was read
                return
            # a store that cannot be written (read-only, full) fails the same way at every leg:
            # said once per reason, not once per leg
            reason = str(error).rpartition("(")[2]
            if reason != self._write_failure:
                _warn(f"leg store: {error}; leg not stored (later failures alike not reported)")
            self._write_failure = reason

    def reject(self, start_key: list[float], target: list[float], reason: str, *, warm="cold"):
        """Reports a stored leg that its reader cannot use (e.g. it fails today's check) in one
        warning line, as a corrupt entry is; returns None (the leg is then solved again)."""
        return self._ignore(self.path(start_key, target, warm), reason)

    def _ignore(self, path: Path, reason: str) -> None:
        self.ignored.append(path)
        _warn(f"leg store: {path}: {reason}; ignored")
        return None


class UnusableEntry(ValueError):
    """A store entry that cannot be used; the message says why (one line)."""


def read_entry(path: Path) -> dict:
    """The JSON object of an entry file: strict UTF-8 and strict JSON (no NaN or Infinity).

    Raises:
        FileNotFoundError: there is no entry.
        UnusableEntry: it cannot be read, is not UTF-8, not JSON (e.g. truncated) or not an object.
    """
    try:
        with open(path, "rb") as file:
            raw = file.read(MAX_ENTRY_BYTES + 1)
    except FileNotFoundError:
        raise
    except OSError as error:
        raise UnusableEntry(f"cannot read ({error.strerror or error})") from None
    if len(raw) > MAX_ENTRY_BYTES:
        raise UnusableEntry(f"corrupt entry (larger than {MAX_ENTRY_BYTES} bytes)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise UnusableEntry(f"not UTF-8 text (byte {error.start})") from None
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except UnusableEntry:  # a non-finite number, named
        raise
    except (ValueError, RecursionError):  # ValueError: JSONDecodeError, or an integer too long
        raise UnusableEntry("corrupt or truncated (not valid JSON)") from None
    if not isinstance(data, dict):
        raise UnusableEntry(f"corrupt entry (a JSON {type(data).__name__}, not an object)")
    return data


def entry_leg(data: dict, start_key: list[float], target: list[float]) -> LegResult:
    """The leg of an entry whose key matched: shapes, types and numbers checked, and its first
    knot at the key's start state.

    Raises:
        UnusableEntry: naming the field at fault.
    """
    try:
        leg = LegResult.from_dict(data["leg"], target)
    except (KeyError, TypeError, ValueError) as error:
        raise UnusableEntry(f"corrupt entry ({type(error).__name__}: {error})") from None
    if leg.q.shape[1] != len(start_key) // 2:
        raise UnusableEntry(
            f"corrupt entry (q has {leg.q.shape[1]} columns, the start state {len(start_key)})"
        )
    if not leg.starts_at(start_key):
        raise UnusableEntry("corrupt entry (its first knot is not the key's start state)")
    revision = check_revision(leg.check)
    if not is_integer(revision) or revision < 1:
        raise UnusableEntry(f"corrupt entry (check revision {revision!r:.40}, not an integer >= 1)")
    return leg


def leg_digest(fields: dict) -> str:
    """SHA-256 of an entry's leg as canonical JSON (floats by repr, so it reads back the same):
    an entry altered on disk that still parses, a digit of q changed or a cost edited, is not the
    leg its writer solved and checked, and is not served.

    Raises:
        ValueError: a non-finite number (such a leg is not stored).
    """
    text = json.dumps(fields, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _reject_constant(name: str):
    raise UnusableEntry(f"corrupt entry (non-finite number {name})")


def _warn(message: str) -> None:
    print(f"mission: warning: {message}", file=sys.stderr, flush=True)
