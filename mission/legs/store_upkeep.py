"""Keeping a leg store for months: what it holds, and removing the leg problems no longer used.

A store (mission/legs/store.py) has one folder per leg problem, named by the first 16 hex digits
of the problem's hash, holding entries `<2 hex>/<64 hex>.json`. A scenario whose solver block,
obstacles or model file changed, a random layout of a campaign, an entry format of an older
version of this project, another drake release: each is another problem, and its folder stays until it is removed. This
module reads the folders (`survey`) and removes the entries of the problem folders that none of
the scenarios a user keeps would read, and then the folders themselves when nothing else is in
them (`prune`), together with the temporary files a killed writer left behind.

Only what the store's layout names is touched: folders of 16 hex digits, their 2-hex subfolders,
entry files and writers' temporary files. Anything else under the store's root is reported and
left alone.
"""

from __future__ import annotations

import re
import stat
import time
from dataclasses import dataclass, field
from pathlib import Path

from mission.legs.store import (
    BUCKET_DIGITS,
    FORMAT,
    PROBLEM_DIGITS,
    UnusableEntry,
    read_entry,
)
from mission.reporting.files import temporary_name_pattern
from mission.reporting.versions import drake_version

PROBLEM_FOLDER = re.compile(f"[0-9a-f]{{{PROBLEM_DIGITS}}}")
BUCKET_FOLDER = re.compile(f"[0-9a-f]{{{BUCKET_DIGITS}}}")
ENTRY_NAME = r"[0-9a-f]{64}\.json"  # a SHA-256 key
ENTRY_FILE = re.compile(ENTRY_NAME)
TEMPORARY_FILE = re.compile(temporary_name_pattern(ENTRY_NAME, ".json"))  # a writer's
# A temporary file this old is a killed writer's, not one being written now (an entry is written
# in milliseconds); younger ones are left for the writer to rename.
STALE_TEMPORARY_S = 3600.0


@dataclass
class ProblemFolder:
    """One leg problem's folder in a store."""

    name: str  # the problem hash's first 16 hex digits
    path: Path
    entries: int = 0
    bytes: int = 0  # entries and temporary files
    newest: float = 0.0  # the newest entry's modification time (POSIX seconds; 0 when none)
    temporaries: list[Path] = field(default_factory=list)  # killed writers' leftovers
    format: object = None  # the newest entry's "format" (FORMAT: this version's; None: unread)
    drake: object = None  # the drake release that solved the newest entry (None: unread)

    @property
    def obsolete(self) -> bool:
        """Its newest entry is of another entry format: this version reads none of them (an
        entry that does not read at all is corrupt, not obsolete: a run says so and rewrites
        it)."""
        return self.format is not None and self.format != FORMAT

    @property
    def other_drake(self) -> bool:
        """Its legs are of this entry format but were solved by another drake release: this
        install reads none of them (another install, with that drake, may)."""
        return self.format == FORMAT and self.drake != drake_version()


@dataclass
class StoreSurvey:
    """A store's problem folders and whatever else its root holds."""

    root: Path
    problems: list[ProblemFolder]
    foreign: list[Path]  # paths that are not the store's (left alone)

    @property
    def entries(self) -> int:
        return sum(p.entries for p in self.problems)

    @property
    def bytes(self) -> int:
        return sum(p.bytes for p in self.problems)


def survey(root: str | Path) -> StoreSurvey:
    """The problem folders under `root` (largest first), their entries, sizes and leftovers.

    Raises:
        NotADirectoryError: `root` exists and is not a folder.
    """
    root = Path(root)
    if root.exists() and not root.is_dir():
        raise NotADirectoryError(f"{root}: is a file, expected a leg store folder")
    problems, foreign = [], []
    for child in sorted(root.iterdir()) if root.is_dir() else ():
        if child.is_dir() and PROBLEM_FOLDER.fullmatch(child.name):
            problems.append(_read_problem(child, foreign))
        else:
            foreign.append(child)
    problems.sort(key=lambda p: (-p.bytes, p.name))
    return StoreSurvey(root, problems, foreign)


def _read_problem(folder: Path, foreign: list[Path]) -> ProblemFolder:
    problem = ProblemFolder(folder.name, folder)
    newest = None
    for bucket in _listing(folder):
        if not (bucket.is_dir() and BUCKET_FOLDER.fullmatch(bucket.name)):
            foreign.append(bucket)
            continue
        for path in _listing(bucket):
            try:
                status = path.stat()  # the one system call per file
            except FileNotFoundError:  # renamed or removed by a concurrent writer
                continue
            regular = stat.S_ISREG(status.st_mode)
            if regular and ENTRY_FILE.fullmatch(path.name):
                problem.entries += 1
                problem.bytes += status.st_size
                if status.st_mtime >= problem.newest:
                    problem.newest, newest = status.st_mtime, path
            elif regular and TEMPORARY_FILE.fullmatch(path.name):
                problem.bytes += status.st_size
                if time.time() - status.st_mtime > STALE_TEMPORARY_S:
                    problem.temporaries.append(path)
            else:
                foreign.append(path)
    problem.format, problem.drake = _entry_stamp(newest)
    return problem


@dataclass
class PruneResult:
    """What a prune removed (or, dry, would remove): the problem folders and the stale temporary
    files of the folders kept; what it could not remove, with why; and the removed problems'
    folders that stay because they hold files that are not the store's (`StoreSurvey.foreign`)."""

    removed: list[ProblemFolder]
    temporaries: list[Path] = field(default_factory=list)
    failed: list[tuple[Path, str]] = field(default_factory=list)
    left: list[Path] = field(default_factory=list)


def prune(store: StoreSurvey, keep: set[str], *, dry_run: bool = False) -> PruneResult:
    """Removes every problem folder whose name is not in `keep` (16-hex-digit prefixes of the
    problem hashes to keep), and the stale temporary files of the folders kept. Entries are
    removed bucket by bucket and the folder last, so an interrupted prune leaves a store whose
    remaining entries are whole; a path that cannot be removed (a concurrent writer's new file,
    permissions) is reported in `failed` and the prune goes on."""
    removed = [p for p in store.problems if p.name not in keep]
    result = PruneResult(
        removed,
        [path for p in store.problems if p.name in keep for path in p.temporaries],
        left=[p.path for p in removed if any(p.path in f.parents for f in store.foreign)],
    )
    if dry_run:
        return result
    for problem in result.removed:
        for bucket in _listing(problem.path):
            if bucket.is_dir() and BUCKET_FOLDER.fullmatch(bucket.name):
                for path in _listing(bucket):
                    if _is_the_stores(path):
                        _unlink(path, result)
                _remove_if_empty(bucket)
        _remove_if_empty(problem.path)
    for path in result.temporaries:
        _unlink(path, result)
    return result


def _entry_stamp(path: Path | None) -> tuple[object, object]:
    """An entry's "format" and "drake" fields (None: no entry, or one that does not read)."""
    if path is None:
        return None, None
    try:
        data = read_entry(path)
    except (OSError, UnusableEntry):
        return None, None
    return data.get("format"), data.get("drake")


def _is_the_stores(path: Path) -> bool:
    """An entry file or a writer's temporary file (anything else in a bucket is left alone)."""
    name = path.name
    return path.is_file() and bool(ENTRY_FILE.fullmatch(name) or TEMPORARY_FILE.fullmatch(name))


def _unlink(path: Path, result: PruneResult) -> None:
    try:
        path.unlink(missing_ok=True)
    except OSError as error:
        result.failed.append((path, error.strerror or str(error)))


def _listing(folder: Path) -> list[Path]:
    """The folder's children, sorted; none when a concurrent prune removed it meanwhile."""
    try:
        return sorted(folder.iterdir())
    except FileNotFoundError:
        return []


def _remove_if_empty(folder: Path) -> None:
    try:
        folder.rmdir()
    except OSError:  # it holds files that are not the store's: left alone (survey lists them)
        pass


def human_bytes(count: int) -> str:
    """1234567 -> '1.2 MB' (decimal units, as `du --si`)."""
    if count < 1000:
        return f"{count} B"
    value, unit = count / 1000, "kB"
    for larger in ("MB", "GB", "TB"):
        if value < 1000:
            break
        value, unit = value / 1000, larger
    return f"{value:.1f} {unit}"


def age_days(mtime: float, now: float | None = None) -> float:
    """Days since `mtime` (POSIX seconds)."""
    return ((time.time() if now is None else now) - mtime) / 86400.0
