"""`mission.legs.store_upkeep`: a store's survey and prune, when a path cannot be removed."""

from __future__ import annotations

import errno
from pathlib import Path

import mission.legs.store_upkeep as upkeep

KEPT, OLD, STUCK = "1" * 16, "2" * 16, "3" * 16


def _entry(root, problem: str, bucket: str = "ab", size: int = 100):
    path = root / problem / bucket / (bucket + "0" * 62 + ".json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("x" * size)
    return path


def test_survey_counts_entries_and_sizes_per_problem_largest_first(tmp_path):
    _entry(tmp_path, KEPT, size=100)
    _entry(tmp_path, OLD, "cd", size=300)
    _entry(tmp_path, OLD, "ef", size=300)
    store = upkeep.survey(tmp_path)
    assert [(p.name, p.entries, p.bytes) for p in store.problems] == [(OLD, 2, 600), (KEPT, 1, 100)]
    assert (store.entries, store.bytes, store.foreign) == (3, 700, [])


def test_a_path_that_cannot_be_removed_is_reported_and_the_prune_goes_on(tmp_path, monkeypatch):
    kept, old, stuck = (_entry(tmp_path, name) for name in (KEPT, OLD, STUCK))
    real_unlink = Path.unlink

    def unlink(path, *args, **kwargs):
        if STUCK in str(path):  # e.g. permissions
            raise OSError(errno.EACCES, "Permission denied", str(path))
        real_unlink(path, *args, **kwargs)

    monkeypatch.setattr(Path, "unlink", unlink)
    result = upkeep.prune(upkeep.survey(tmp_path), {KEPT})
    assert sorted(p.name for p in result.removed) == [OLD, STUCK]
    assert result.failed == [(stuck, "Permission denied")]
    assert result.left == []  # a failure, not a file of the user's
    assert kept.exists() and not old.parent.parent.exists() and stuck.exists()


def test_a_prune_removes_only_the_stores_own_files(tmp_path):
    """A note in a removed problem's bucket, and a folder that is no bucket, stay; the problem's
    folder is then reported left, not removed."""
    entry = _entry(tmp_path, OLD)
    note = entry.parent / "notes.txt"
    note.write_text("mine")
    other = tmp_path / STUCK / "zz"
    other.mkdir(parents=True)
    store = upkeep.survey(tmp_path)
    assert sorted(store.foreign) == sorted([note, other])
    assert upkeep.prune(store, set(), dry_run=True).left == [tmp_path / OLD, tmp_path / STUCK]
    result = upkeep.prune(store, set())
    assert not entry.exists() and note.exists() and other.exists()
    assert sorted(result.left) == sorted([tmp_path / OLD, tmp_path / STUCK]) and not result.failed


def test_human_bytes_in_decimal_units():
    assert [upkeep.human_bytes(n) for n in (999, 1000, 5_300_000, 2_000_000_000)] == [
        "999 B",
        "1.0 kB",
        "5.3 MB",
        "2.0 GB",
    ]
