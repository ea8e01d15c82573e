"""`mission store info | prune` on a store kept for months: a scenario's legs, an old problem's
folder, a killed writer's temporary files and a file that is not the store's."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from mission.legs.store import FORMAT
from tests.cli_helpers import run_mission

OLD_PROBLEM = "0123456789abcdef"  # a leg problem no scenario has now (an edited solver block)
ENTRY = "ab" + "c" * 62 + ".json"


def _store_with_history(tmp_path: Path) -> tuple[Path, list[Path]]:
    """A store with table1's leg start -> 5 (solved), an old problem's entry written 40 days
    ago, a stale and a fresh temporary file beside table1's entry, and a note of the user's."""
    store = tmp_path / "store"
    solved = run_mission(
        "leg", "--scenario", "table1", "--chain", "5", "--store", str(store), cwd=tmp_path
    )
    assert solved.returncode == 0, solved.stderr
    (entry,) = [p for p in store.rglob("*.json")]
    old = store / OLD_PROBLEM / "ab" / ENTRY
    old.parent.mkdir(parents=True)
    old.write_text("{}" * 500)
    forty_days_ago = time.time() - 40 * 86400
    os.utime(old, (forty_days_ago, forty_days_ago))
    stale = entry.parent / f".{entry.name}.k1ll3d.json"
    fresh = entry.parent / f".{entry.name}.wr1t1ng.json"
    for path in (stale, fresh):
        path.write_text("{")
    os.utime(stale, (forty_days_ago, forty_days_ago))
    note = store / "README.txt"
    note.write_text("my legs")
    return store, [entry, old, stale, fresh, note]


def test_info_names_the_scenarios_problems_and_what_is_not_the_stores(tmp_path):
    store, (entry, *_, note) = _store_with_history(tmp_path)
    result = run_mission("store", "info", "--store", str(store), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].startswith(f"leg store {store}: 2 leg problems, 2 entries, ")
    table1 = next(line for line in lines if line.startswith(entry.parent.parent.name))
    assert table1.split()[1] == "1" and "table1 (1 stale temporary file)" in table1
    old = next(line for line in lines if line.startswith(OLD_PROBLEM))
    assert "40.0 days" in old and old.rstrip().endswith("-")  # no scenario uses it
    assert f"not the store's (left alone): {note}" in lines


def test_prune_keeps_the_named_scenarios_legs_and_removes_the_rest(tmp_path):
    store, (entry, old, stale, fresh, note) = _store_with_history(tmp_path)
    dry = run_mission(
        "store", "prune", "--store", str(store), "--keep", "table1", "--dry-run", cwd=tmp_path
    )
    assert dry.returncode == 0, dry.stderr
    assert f"would remove {store / OLD_PROBLEM} (1 entry, 1.0 kB)" in dry.stdout
    assert f"would remove {stale} (a stale temporary file)" in dry.stdout
    assert all(p.exists() for p in (entry, old, stale, fresh, note))

    pruned = run_mission("store", "prune", "--store", str(store), "--keep", "table1", cwd=tmp_path)
    assert pruned.returncode == 0, pruned.stderr
    assert (
        "removed 1 leg problem (1 entry, 1.0 kB) and 1 stale temporary file; kept 1 "
        "(1 entry)" in pruned.stdout
    )
    assert not (store / OLD_PROBLEM).exists() and not stale.exists()
    assert entry.exists() and fresh.exists() and note.exists()  # a writer may still rename it
    rerun = run_mission(
        "leg", "--scenario", "table1", "--chain", "5", "--store", str(store), cwd=tmp_path
    )
    assert "leg store " in rerun.stderr + rerun.stdout
    assert "1 of 1 leg read, 0 solved" in rerun.stderr + rerun.stdout


def test_keep_given_twice_keeps_both_scenarios(tmp_path):
    store, (entry, old, *_) = _store_with_history(tmp_path)
    # a second scenario with legs in the store: table1 with a larger capture distance
    other = tmp_path / "other.yaml"
    text = (Path(__file__).parents[2] / "mission/scenario/builtin/table1.yaml").read_text()
    other.write_text(text.replace("name: table1", "name: other") + "capture: {distance: 0.2}\n")
    solved = run_mission(
        "leg", "--scenario", str(other), "--chain", "5", "--store", str(store), cwd=tmp_path
    )
    assert solved.returncode == 0, solved.stderr
    pruned = run_mission(
        "store", "prune", "--store", str(store), "--keep", "table1", "--keep", str(other),
        cwd=tmp_path,
    )  # fmt: skip
    assert pruned.returncode == 0, pruned.stderr
    assert "removed 1 leg problem " in pruned.stdout and "kept 2 (2 entries)" in pruned.stdout
    assert entry.exists() and not old.exists()


def test_prune_by_age_keeps_what_was_written_lately(tmp_path):
    store, (entry, old, *_) = _store_with_history(tmp_path)
    result = run_mission(
        "store", "prune", "--store", str(store), "--keep-newer", "30", cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    assert entry.exists() and not old.exists()


def test_bad_arguments_are_one_line_errors(tmp_path):
    a_file = tmp_path / "legs.json"
    a_file.write_text("{}")
    cases = [
        (
            ("store", "prune", "--store", str(tmp_path)),
            "give --keep NAME|PATH ... and/or --keep-newer DAYS",
        ),
        (("store", "info", "--store", str(a_file)), f"--store {a_file}: is a file"),
        (
            ("store", "prune", "--keep-newer", "-1", "--store", str(tmp_path)),
            "--keep-newer: must be",
        ),
        (("store", "prune", "--keep", "nosuch", "--store", str(tmp_path)), "nosuch"),
        (  # a mistyped store: not "removed 0 leg problems"
            ("store", "prune", "--keep", "table1", "--store", str(tmp_path / "legz")),
            f"--store {tmp_path / 'legz'}: no such folder, so no leg store to prune",
        ),
    ]
    for args, message in cases:
        result = run_mission(*args, cwd=tmp_path)
        assert result.returncode == 2, (args, result.stderr)
        assert "Traceback" not in result.stderr and result.stderr.count("\n") == 1, result.stderr
        assert message in result.stderr, (args, result.stderr)


@pytest.mark.parametrize(
    "stamp, kind",
    [
        ({"format": FORMAT - 1}, "2 entries of another entry format"),
        ({"format": FORMAT, "drake": "0.9.0"}, "2 entries another drake solved"),
    ],
    ids=["older format", "other drake"],
)
def test_a_store_of_an_older_format_is_noted_once_when_its_legs_are_solved_again(
    tmp_path, stamp, kind
):
    """After an upgrade that changed the legs (a new entry format, or drake), a user's months of
    legs are solved again: the first run of a scenario says so in one note, and the next says
    nothing."""
    import json

    store = tmp_path / "store"
    for bucket in ("ab", "cd"):
        old = store / OLD_PROBLEM / bucket / ENTRY
        old.parent.mkdir(parents=True)
        old.write_text(json.dumps({**stamp, "leg": {}}))
    command = ("leg", "--scenario", "table1", "--chain", "5", "--store", str(store))
    first, second = (run_mission(*command, cwd=tmp_path) for _ in range(2))
    assert first.returncode == second.returncode == 0, first.stderr + second.stderr
    assert first.stderr.splitlines() == [
        f"mission: note: leg store {store}: none of this scenario's legs are stored yet, and "
        f"this install reads none of its {kind} (legs stored before an upgrade are solved "
        "again; mission store info lists them, mission store prune --keep-newer DAYS removes "
        "them)"
    ]
    assert second.stderr == ""  # table1's legs are in the store now


@pytest.mark.parametrize(
    "command, message",
    [
        (
            ("plan", "--method", "nontensor", "--dask", "local", "--workers", "2"),
            "--workers and --dask: give one of them (--dask local:N for N Dask workers)",
        ),
        (
            ("plan", "--method", "nontensor", "--dask", "bogus"),
            "--dask bogus: expected local, local:N or tcp://HOST:PORT",
        ),
        (
            ("plan", "--method", "tensor", "--order", "4"),
            "planner.max_solves: the exhaustive tensor (M = 10, K = 4) needs 36100 solves, "
            "above max_solves = 10000; lower the order or raise --max-solves",
        ),
        (("simulate", "--workers", "0"), "--workers: must be >= 1, got 0"),
        (
            ("campaign", "--tasks", "3", "--count", "1", "--out", "c.json", "--dask", "bogus"),
            "--dask bogus: expected local, local:N or tcp://HOST:PORT",
        ),
    ],
    ids=["workers and dask", "bad dask", "tensor budget", "simulate workers", "campaign dask"],
)
def test_a_refused_flag_leaves_no_store_folder_behind(tmp_path, command, message):
    """Every flag is checked before the store's folder is created (or its note printed)."""
    store = tmp_path / "new" / "legs"
    result = run_mission(*command, "--store", str(store), cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.splitlines() == [f"mission: error: {message}"]
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("dry_run", [False, True], ids=["prune", "dry run"])
def test_a_pruned_folder_holding_a_file_of_the_users_is_one_line_that_keeps_it(tmp_path, dry_run):
    """Its entries go, the folder stays with the file: one line says both, not "removed DIR"
    and then "left the folder DIR"."""
    store = tmp_path / "store"
    entry = store / OLD_PROBLEM / "ab" / ENTRY
    entry.parent.mkdir(parents=True)
    entry.write_text("{}")
    (entry.parent / "notes.txt").write_text("mine")
    result = run_mission(
        "store", "prune", "--store", str(store), "--keep", "table1",
        *(["--dry-run"] if dry_run else []), cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    folder = store / OLD_PROBLEM
    named = [line for line in result.stdout.splitlines() if str(folder) in line]
    verb = "would remove" if dry_run else "removed"
    assert named == [
        f"{verb} the entries of {folder} (1 entry, 2 B), not the folder: it holds files that "
        "are not the store's (`mission store info` lists them)"
    ]
    assert (entry.parent / "notes.txt").exists() and entry.exists() == dry_run


def test_a_folder_whose_entry_cannot_be_removed_is_not_said_to_have_lost_it(
    tmp_path, monkeypatch, capsys
):
    """An entry that stays (permissions) keeps its folder a kept problem: no line says the
    folder's entries were removed, even though it also holds a file of the user's."""
    from mission.cli.main import main

    entry = tmp_path / OLD_PROBLEM / "ab" / ENTRY
    entry.parent.mkdir(parents=True)
    entry.write_text("{}")
    (entry.parent / "notes.txt").write_text("mine")
    real_unlink = Path.unlink

    def unlink(path, *args, **kwargs):
        if path == entry:
            raise OSError(13, "Permission denied", str(path))
        real_unlink(path, *args, **kwargs)

    monkeypatch.setattr(Path, "unlink", unlink)
    status = main(["store", "prune", "--store", str(tmp_path), "--keep", "table1"])
    out, err = capsys.readouterr()
    assert status == 1 and entry.exists()
    assert str(entry.parent.parent) not in out and "kept 1 (1 entry)" in out
    assert err.splitlines() == [
        f"mission: warning: store prune: {entry}: cannot remove (Permission denied)"
    ]
