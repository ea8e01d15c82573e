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


def test_the_command_counts_as_removed_only_what_it_removed(tmp_path, monkeypatch, capsys):
    """A store it may not write to (a read-only mount): nothing is said to be removed."""
    from mission.cli.main import main

    stuck = _entry(tmp_path, STUCK)
    removable = _entry(tmp_path, OLD)

    def unlink(path, *args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system", str(path))

    monkeypatch.setattr(Path, "unlink", unlink)
    assert main(["store", "prune", "--store", str(tmp_path), "--keep", "table1"]) == 1
    out, err = capsys.readouterr()
    assert "removed 0 leg problems (0 entries, 0 B)" in out and "kept 2" in out
    assert f"removed {tmp_path}" not in out
    assert err.count("cannot remove (Read-only file system)") == 2
    assert stuck.exists() and removable.exists()


def test_a_folder_of_an_older_entry_format_is_named_so_and_not_kept_for_its_age(tmp_path, capsys):
    import json

    from mission.cli.main import main
    from mission.legs.store import FORMAT

    old = _entry(tmp_path, OLD)
    old.write_text(json.dumps({"format": FORMAT - 1, "leg": {}}))
    current = _entry(tmp_path, KEPT)
    current.write_text(json.dumps({"format": FORMAT, "leg": {}}))
    store = upkeep.survey(tmp_path)
    assert {p.name: p.obsolete for p in store.problems} == {OLD: True, KEPT: False}
    assert main(["store", "info", "--store", str(tmp_path)]) == 0
    [line] = [x for x in capsys.readouterr().out.splitlines() if x.startswith(OLD)]
    assert f"(entry format {FORMAT - 1}, not this version's {FORMAT}: unread)" in line
    assert main(["store", "prune", "--store", str(tmp_path), "--keep-newer", "30"]) == 0
    assert not old.exists() and current.exists()


def test_a_folder_another_drake_solved_is_named_so_and_kept_by_age(tmp_path, capsys):
    """Another install (another venv, another drake) may still read it: only age removes it."""
    import json

    from mission.cli.main import main
    from mission.legs.store import FORMAT, drake_version

    other = _entry(tmp_path, OLD)
    other.write_text(json.dumps({"format": FORMAT, "drake": "0.9.0", "leg": {}}))
    current = _entry(tmp_path, KEPT)
    current.write_text(json.dumps({"format": FORMAT, "drake": drake_version(), "leg": {}}))
    store = upkeep.survey(tmp_path)
    assert {p.name: p.other_drake for p in store.problems} == {OLD: True, KEPT: False}
    assert not any(p.obsolete for p in store.problems)
    assert main(["store", "info", "--store", str(tmp_path)]) == 0
    [line] = [x for x in capsys.readouterr().out.splitlines() if x.startswith(OLD)]
    assert f"(solved by drake 0.9.0, not this {drake_version()}: unread)" in line
    assert main(["store", "prune", "--store", str(tmp_path), "--keep-newer", "30"]) == 0
    assert other.exists() and current.exists()
    assert main(["store", "prune", "--store", str(tmp_path), "--keep-newer", "0"]) == 0
    assert not other.exists() and not current.exists()
