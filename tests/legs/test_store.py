"""The persistent leg store: a second run solves nothing and gives the same plan; bad entries are
reported on stderr and ignored; the key holds the leg problem only."""

import contextlib
import dataclasses
import json
import re

import numpy as np
import pytest

import mission.legs.store
from mission.cli.main import main
from mission.legs.cache import LegCache
from mission.legs.check import CHECK_REVISION
from mission.legs.store import (
    FORMAT,
    LegStore,
    default_store_origin,
    default_store_path,
    leg_digest,
    problem_hash,
)
from mission.planning.planner import MissionPlanner
from mission.scenario.layouts import random_layout
from mission.scenario.loading import load_scenario
from mission.vehicles.models import model_file
from tests.cli_helpers import run_mission
from tests.processes import Running


@pytest.fixture(scope="module")
def scenario():
    return random_layout(tasks=3, obstacles=1, seed=3)[0]


def _plan(scenario, root, *, forbid_solves=False):
    cache = LegCache(scenario, store=LegStore(root, scenario))
    if forbid_solves:

        def refuse(*args, **kwargs):
            raise AssertionError("a leg was solved although it is in the store")

        cache.solver.solve = refuse
    plan = MissionPlanner(scenario, method="evolution", progress=False, cache=cache).plan()
    return plan, cache


def _entries(root):
    return sorted(root.rglob("*.json"))


def test_a_second_plan_against_the_store_solves_no_leg(scenario, tmp_path):
    first, cache = _plan(scenario, tmp_path)
    assert first.store_hits == 0 and first.solves > 0
    assert len(_entries(tmp_path)) == first.solves
    second, cache = _plan(scenario, tmp_path, forbid_solves=True)
    assert second.solves == first.solves  # the verifications the method needed
    assert second.store_hits == second.solves and cache.solve_wall_s == 0
    assert second.sequence == first.sequence
    assert second.fine_reward == first.fine_reward  # bit for bit
    for leg, expected in zip(second.legs, first.legs):
        assert np.array_equal(leg.q, expected.q) and np.array_equal(leg.u, expected.u)
        assert leg.status == expected.status and leg.toa == expected.toa


def test_a_truncated_entry_is_reported_once_and_solved_again(scenario, tmp_path, capsys):
    first, _ = _plan(scenario, tmp_path)
    victim = _entries(tmp_path)[0]
    victim.write_text(victim.read_text()[:100])
    capsys.readouterr()
    second, cache = _plan(scenario, tmp_path)
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(warnings) == 1
    assert str(victim) in warnings[0] and "truncated" in warnings[0]
    assert cache.store.ignored == [victim]
    assert second.store_hits == second.solves - 1
    assert second.fine_reward == first.fine_reward
    json.loads(victim.read_text())  # rewritten whole


def _text(change):
    """A corruption of an entry's JSON data, written back as JSON text."""

    def corrupt(text: str) -> bytes:
        data = json.loads(text)
        change(data)
        return json.dumps(data).encode()

    return corrupt


def _set_knot(name, value):
    def change(data):
        data["leg"][name][3][1] = value

    return change


def _first_number(array: str, literal: str):
    """The first number of the entry's `array` replaced by the JSON text `literal`."""
    pattern = re.compile(rf'("{array}": \[\[)[-+0-9.eE]+')
    return lambda text: pattern.sub(rf"\g<1>{literal}", text, count=1).encode()


CORRUPTIONS = {  # name: (entry text -> bytes written, words of the warning)
    "not UTF-8": (lambda text: b"\xff\xfe" + text.encode(), "not UTF-8"),
    "binary": (lambda text: bytes(range(256)) * 4, "not UTF-8"),
    "empty": (lambda text: b"", "truncated"),
    "a list": (lambda text: b"[1, 2, 3]", "not an object"),
    "NaN in q": (_first_number("q", "NaN"), "non-finite number NaN"),
    "Infinity in v": (_first_number("v", "-Infinity"), "non-finite number -Infinity"),
    "1e999 in u": (_first_number("u", "1e999"), "u holds a non-finite number"),
    "other format": (_text(lambda data: data.update(format=FORMAT + 1)), "format version"),
    "no format": (_text(lambda data: data.pop("format")), "format version"),
    "other problem": (_text(lambda data: data.update(problem="0" * 64)), "foreign"),
    "other target": (_text(lambda data: data.update(target=[9.0, 9.0])), "foreign"),
    "other start": (_text(lambda data: data["start"].__setitem__(0, 1.0)), "foreign"),
    "q of one knot": (_text(lambda data: data["leg"].update(q=[[0.0, 0.0, 0.0]])), "shape"),
    "v too wide": (_text(lambda data: [row.append(0.0) for row in data["leg"]["v"]]), "shape"),
    "ragged u": (_text(lambda data: data["leg"]["u"][2].pop()), "corrupt"),
    "no status": (_text(lambda data: data["leg"].pop("status")), "status"),
    "toa a string": (_text(lambda data: data["leg"].update(toa="25.0")), "toa must be a number"),
    "iterations a float": (_text(lambda data: data["leg"].update(iterations=3.5)), "iterations"),
    "an integer of 5000 digits": (
        lambda text: re.sub(r'"iterations": \d+', '"iterations": ' + "9" * 5000, text).encode(),
        "not valid JSON",
    ),
    "success a string": (_text(lambda data: data["leg"].update(success="true")), "bool"),
    "q of strings": (_text(_set_knot("q", "0.5")), "numbers only"),
    "t not increasing": (_text(lambda data: data["leg"]["t"].reverse()), "does not increase"),
    "toa off its knots": (_text(lambda data: data["leg"].update(toa=-5.0)), "last knot's time"),
    "moved start": (_text(lambda data: data["leg"]["q"][0].__setitem__(0, 5.0)), "start state"),
    "check revision a string": (
        _text(lambda data: data["leg"]["check"].update(revision="2")),
        "check revision '2'",
    ),
    "cost edited": (_text(lambda data: data["leg"].update(cost=-5.0)), "leg_sha256 differs"),
    "u 100 times the bound": (
        _text(lambda data: data["leg"].update(u=[[50.0] * len(r) for r in data["leg"]["u"]])),
        "leg_sha256 differs",
    ),
    "a digit of q": (_text(_set_knot("q", 0.123456)), "leg_sha256 differs"),
    "no leg_sha256": (_text(lambda data: data.pop("leg_sha256")), "leg_sha256 differs"),
    "check revision null": (
        _text(lambda data: data["leg"]["check"].update(revision=None)),
        "check revision None",
    ),
}


@pytest.mark.parametrize("corruption", CORRUPTIONS, ids=str)
def test_an_unusable_entry_gives_one_warning_and_is_solved_again(
    scenario, tmp_path, capsys, corruption
):
    """Whatever an entry holds: one warning naming it, the leg solved again, the entry rewritten."""
    corrupt, reason = CORRUPTIONS[corruption]
    cache = LegCache(scenario, store=LegStore(tmp_path, scenario))
    start = cache.solver.start_state()
    leg = cache.solve(start, 1)
    (path,) = _entries(tmp_path)
    path.write_bytes(corrupt(path.read_text()))
    again = LegCache(scenario, store=LegStore(tmp_path, scenario))
    capsys.readouterr()
    assert np.array_equal(again.solve(start, 1).q, leg.q)
    assert again.store_hits == 0 and again.store.ignored == [path]
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"mission: warning: leg store: {path}: ") and reason in line, line
    third = LegCache(scenario, store=LegStore(tmp_path, scenario))  # rewritten, whole
    assert np.array_equal(third.solve(start, 1).q, leg.q) and third.store_hits == 1
    assert capsys.readouterr().err == ""


def _stored_before_revision_2(path):
    """Rewrites an entry as a store written before the check's revision 2 holds it: figures
    without the velocity errors and without a revision."""
    data = json.loads(path.read_text())
    for name in ("velocity_error", "rate_error", "revision"):
        del data["leg"]["check"][name]
    _write_as_its_writer(path, data)


def _write_as_its_writer(path, data) -> None:
    """Writes an entry's data as a writer of it would (its leg's digest the leg's): a store of
    an earlier revision, not an entry altered on disk."""
    data["leg_sha256"] = leg_digest(data["leg"])
    path.write_text(json.dumps(data))


def test_a_leg_stored_before_todays_check_is_checked_again_not_solved(scenario, tmp_path):
    cache = LegCache(scenario, store=LegStore(tmp_path, scenario))
    start = cache.solver.start_state()
    leg = cache.solve(start, 1)
    (path,) = _entries(tmp_path)
    today = path.read_text()
    _stored_before_revision_2(path)
    again = LegCache(scenario, store=LegStore(tmp_path, scenario))
    again.solver.solve = None  # a solve would fail: the stored leg must serve
    served = again.solve(start, 1)
    assert again.store_hits == 1 and again.store_rechecked == 1
    assert np.array_equal(served.q, leg.q) and served.check == leg.check
    assert path.read_text() == today  # rewritten as a solve now writes it, byte for byte
    third = LegCache(scenario, store=LegStore(tmp_path, scenario))
    assert third.solve(start, 1).toa == leg.toa and third.store_rechecked == 0


def test_a_leg_stored_before_todays_check_that_fails_it_is_solved_again(scenario, tmp_path, capsys):
    cache = LegCache(scenario, store=LegStore(tmp_path, scenario))
    start = cache.solver.start_state()
    leg = cache.solve(start, 1)
    (path,) = _entries(tmp_path)
    data = json.loads(path.read_text())
    data["leg"]["v"][len(leg.t) // 2][0] += 0.01  # the plant does not fly it; positions hold
    path.write_text(json.dumps(data))
    _stored_before_revision_2(path)
    capsys.readouterr()
    again = LegCache(scenario, store=LegStore(tmp_path, scenario))
    assert np.array_equal(again.solve(start, 1).v, leg.v)  # solved again
    assert again.store_hits == 0 and again.store.ignored == [path]
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"mission: warning: leg store: {path}: fails today's check")
    assert "integrated velocities differ" in line and line.endswith("; ignored"), line
    assert json.loads(path.read_text())["leg"]["v"] == leg.v.tolist()  # rewritten


def test_a_failed_leg_stored_before_todays_check_names_todays_first_failure(scenario, tmp_path):
    """A leg the plant missed fails today's check too; served again, its status is the one a
    solve now would give (today's first failure), not the earlier check's."""
    cache = LegCache(scenario, store=LegStore(tmp_path, scenario))
    start = cache.solver.start_state()
    leg = cache.solve(start, 1)
    (path,) = _entries(tmp_path)
    data = json.loads(path.read_text())
    data["leg"]["v"][len(leg.t) // 2][0] += 0.01
    data["leg"].update(success=False, status="Independent_check_failed: (an earlier check's)")
    path.write_text(json.dumps(data))
    _stored_before_revision_2(path)
    again = LegCache(scenario, store=LegStore(tmp_path, scenario))
    again.solver.solve = None  # served from the store
    served = again.solve(start, 1)
    assert again.store_hits == 1 and again.store_rechecked == 1 and not served.success
    assert served.status.startswith("Independent_check_failed: integrated velocities differ")
    assert served.check["revision"] == CHECK_REVISION and not served.check["passed"]
    assert json.loads(path.read_text())["leg"]["status"] == served.status  # rewritten


def test_a_leg_with_non_finite_numbers_is_not_stored(scenario, tmp_path):
    store, cache = LegStore(tmp_path, scenario), LegCache(scenario)
    leg = cache.solve(cache.solver.start_state(), 1)
    store.save(leg.start_state.tolist(), leg.target.tolist(), leg)
    assert len(_entries(tmp_path)) == 1
    broken = dataclasses.replace(leg, success=False, cost=float("nan"))
    store.save(leg.start_state.tolist(), [0.0, 0.0], broken)
    assert len(_entries(tmp_path)) == 1  # the NaN leg was not stored
    store.save(leg.start_state.tolist(), [0.0, 0.0], leg)  # under that key, a finite leg is
    assert len(_entries(tmp_path)) == 2
    elsewhere = leg.q.copy()
    elsewhere[0, 0] += 0.5  # a failed solve's last iterate, off its start: it would not read back
    stray = dataclasses.replace(leg, success=False, q=elsewhere)
    store.save(leg.start_state.tolist(), [1.0, 1.0], stray)
    assert len(_entries(tmp_path)) == 2  # not stored


def test_the_key_is_the_leg_problem_only(scenario):
    planner = dataclasses.replace(scenario.planner, seed=7, xi=0.2)
    simulation = dataclasses.replace(scenario.simulation, disturbance=0.1)
    same = scenario.replace(planner=planner, simulation=simulation, name="other")
    assert problem_hash(same) == problem_hash(scenario)
    other = scenario.replace(bounds=dataclasses.replace(scenario.bounds, force=0.4))
    assert problem_hash(other) != problem_hash(scenario)
    knots = scenario.replace(solver=dataclasses.replace(scenario.solver, knots=21))
    assert problem_hash(knots) != problem_hash(scenario)


def test_a_store_opened_for_another_leg_problem_is_refused(scenario, tmp_path):
    """A notebook's `LegStore(root, a)` handed to a planner of b would serve a's legs as b's."""
    weaker = scenario.replace(bounds=dataclasses.replace(scenario.bounds, force=0.05))
    with pytest.raises(ValueError, match="a LegStore opened for another leg problem"):
        LegCache(weaker, store=LegStore(tmp_path, scenario))
    LegCache(scenario.replace(name="renamed"), store=LegStore(tmp_path, scenario))  # same problem


def test_an_edited_model_file_is_another_leg_problem(scenario, tmp_path):
    """A store kept for months must not serve the legs of a model file edited since: the key holds
    the file's content, not only its path."""
    model = tmp_path / "craft.sdf"
    model.write_bytes(model_file(scenario.spacecraft.model, {}).read_bytes())
    own = scenario.replace(spacecraft=dataclasses.replace(scenario.spacecraft, model=str(model)))
    before = problem_hash(own)
    assert problem_hash(own) == before  # the same file, the same problem
    model.write_text(model.read_text().replace("<sdf", "<!-- edited -->\n<sdf", 1))
    assert problem_hash(own) != before


def test_legs_another_drake_release_solved_are_not_served(scenario, tmp_path, monkeypatch):
    """drake's IPOPT and plant solve the legs: after an upgrade a store kept for months serves
    only the legs this release would give, and says which release solved each entry."""
    cache = LegCache(scenario, store=LegStore(tmp_path, scenario))
    leg = cache.solve(cache.solver.start_state(), 1)
    [entry] = _entries(tmp_path)
    assert json.loads(entry.read_text())["drake"] == mission.legs.store.drake_version()

    def hits() -> int:
        again = LegCache(scenario, store=LegStore(tmp_path, scenario))
        again.solve(leg.start_state, 1)
        return again.store_hits

    assert hits() == 1
    monkeypatch.setattr(mission.legs.store, "drake_version", lambda: "1.99.0")
    assert hits() == 0


def test_a_stored_leg_takes_the_reading_scenarios_reward(scenario, tmp_path):
    cache = LegCache(scenario, store=LegStore(tmp_path, scenario))
    leg = cache.solve(cache.solver.start_state(), 1)
    richer = scenario.replace(reward=dataclasses.replace(scenario.reward, R=200.0))
    again = LegCache(richer, store=LegStore(tmp_path, richer))
    read = again.solve(again.solver.start_state(), 1)
    assert again.store_hits == 1
    assert read.reward == pytest.approx(2 * leg.reward, rel=1e-12)


def test_default_store_is_under_the_cache_directory(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_store_path() == tmp_path / "spacecraft-missions" / "legs"
    assert default_store_origin() == "from XDG_CACHE_HOME"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/cache")  # ignored, as the XDG spec says
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert default_store_path() == tmp_path / "home" / ".cache" / "spacecraft-missions" / "legs"
    assert default_store_origin() == "from HOME"


def test_cli_leg_reads_its_second_run_from_the_store(scenario, tmp_path, capsys):
    path = tmp_path / "layout.yaml"
    path.write_text(random_layout(tasks=3, obstacles=1, seed=3)[1])
    argv = ["leg", "--scenario", str(path), "--chain", "1", "2", "--store", str(tmp_path / "s")]
    assert main(argv) == 0
    assert "0 of 2 legs read, 2 solved" in capsys.readouterr().out
    assert main(argv) == 0
    assert "2 of 2 legs read, 0 solved" in capsys.readouterr().out
    assert main([*argv, "--no-store"]) == 2
    assert "--store and --no-store" in capsys.readouterr().err


def test_cli_plan_reruns_from_the_store(tmp_path):
    path = tmp_path / "layout.yaml"
    path.write_text(random_layout(tasks=3, obstacles=1, seed=3)[1])
    argv = [
        "plan",
        "--scenario",
        str(path),
        "--method",
        "evolution",
        "--no-progress",
        "--store",
        str(tmp_path / "s"),
        "--report",
    ]
    reports = []
    for run in ("first", "second"):
        assert main([*argv, str(tmp_path / f"{run}.json")]) == 0
        reports.append(json.loads((tmp_path / f"{run}.json").read_text())["methods"]["evolution"])
    first, second = reports
    assert first["store_hits"] == 0 and second["store_hits"] == second["solves"] == first["solves"]
    assert second["fine_reward"] == first["fine_reward"]


# --- several processes on one store -------------------------------------------------------------
def _without(data, keys=("wall_s", "store_hits", "evolution_time_ratio_to_nontensor")):
    if isinstance(data, dict):
        return {k: _without(v, keys) for k, v in data.items() if k not in keys}
    if isinstance(data, list):
        return [_without(v, keys) for v in data]
    return data


def _stored(root) -> dict:
    """{entry path relative to the store: its data without the wall time (and the leg's digest,
    which holds it)}."""
    keys = ("wall_s", "leg_sha256")
    return {
        str(p.relative_to(root)): _without(json.loads(p.read_text()), keys) for p in _entries(root)
    }


def test_two_plans_at_once_on_one_store_lose_nothing(scenario, tmp_path):
    path = tmp_path / "layout.yaml"
    path.write_text(random_layout(tasks=3, obstacles=1, seed=3)[1])

    def args(store, report):
        return ["plan", "--scenario", str(path), "--method", "all", "--no-progress",
                "--store", str(tmp_path / store), "--report", str(tmp_path / report)]  # fmt: skip

    alone = run_mission(*args("alone", "alone.json"), cwd=tmp_path)
    assert alone.returncode == 0, alone.stderr
    runs = [Running(*args("shared", f"{name}.json"), cwd=tmp_path) for name in ("a", "b")]
    for run in runs:
        assert run.finish(timeout=600) == 0, run.stderr
        assert "warning" not in run.stderr, run.stderr  # no partial entry was ever read
    reports = {n: json.loads((tmp_path / f"{n}.json").read_text()) for n in ("alone", "a", "b")}
    assert _without(reports["a"]) == _without(reports["b"]) == _without(reports["alone"])
    assert _stored(tmp_path / "shared") == _stored(tmp_path / "alone")
    third = run_mission(*args("shared", "third.json"), cwd=tmp_path)
    assert third.returncode == 0, third.stderr
    for result in json.loads((tmp_path / "third.json").read_text())["methods"].values():
        assert result["store_hits"] == result["solves"]  # every leg was kept


def test_a_dask_campaigns_workers_share_one_store(tmp_path):
    def campaign(name, *extra):
        args = ["campaign", "--tasks", "3", "--obstacles", "1", "--count", "2", "--seed", "5",
                "--methods", "nontensor", "evolution", "--no-progress",
                "--out", str(tmp_path / f"{name}.json"), *extra]  # fmt: skip
        result = run_mission(*args, cwd=tmp_path)
        assert result.returncode == 0 and "warning" not in result.stderr, result.stderr
        return json.loads((tmp_path / f"{name}.json").read_text())["layouts"]

    store = str(tmp_path / "store")
    serial = campaign("serial", "--no-store")
    on_dask = campaign("dask", "--dask", "local:2", "--store", store)
    assert _without(on_dask) == _without(serial)
    for layout in campaign("again", "--store", store):  # from the store alone
        for result in layout["methods"].values():
            assert result["store_hits"] == result["solves"]


def test_a_users_model_keeps_its_legs_where_its_folder_goes(tmp_path):
    """The leg problem counts a model by its content, not its path: the same model and scenario
    copied to another folder (a notebook's temporary one) read the same legs; an edited model
    does not."""
    from tests.vehicles.user_models import PROBE_SDF, planar_scenario, write_model, write_scenario

    hashes = []
    for folder in ("first", "second/deeper"):
        write_model(tmp_path / folder, "probe.sdf", PROBE_SDF)
        path = write_scenario(tmp_path / folder, planar_scenario())
        hashes.append(problem_hash(load_scenario(path)))
    assert hashes[0] == hashes[1]
    write_model(
        tmp_path / "first", "probe.sdf", PROBE_SDF.replace("<mass>6.0</mass>", "<mass>6.5</mass>")
    )
    assert problem_hash(load_scenario(tmp_path / "first" / "scenario.yaml")) != hashes[0]


def test_the_built_in_scenarios_keep_their_stores(monkeypatch):
    """A change of how the leg problem is hashed would orphan every store users keep."""
    monkeypatch.setattr(mission.legs.store, "drake_version", lambda: "1.51.1")  # constraints.txt
    # Changed on purpose: debris3d's solar panels now lie within its body_radius
    # (35cfa95a65481651 before), the spatial legs' revision 2 (LEG_REVISIONS: their sparsity made
    # structural), and FORMAT 4 for every vehicle, since the bounds hold between the nodes
    # (docs/method.md 14.2; 99d639915e7b22a3, d47d5b8b1dce7565 and 7b7dc69f613f3826 before), with
    # which the planar model's stale comment paths were mended (its bytes are in table1's key);
    # and FORMAT 5 with solver.limited_memory_aug_solver "extended", whose legs differ in
    # rounding (14.4; 6ccb31d73acaa975, ee896980a0e51ffa and d04c2f7c72617849 before); and
    # FORMAT 6 with the drake release in the key (701fc874f6f22db2, 96b3ee2610deb826 and
    # 449bdeddf8853384 before)
    assert problem_hash(load_scenario("table1")).startswith("a28a0e0e1526808a")
    assert problem_hash(load_scenario("debris3d")).startswith("747bbc811da0a362")
    assert problem_hash(load_scenario("inspector4")).startswith("27d463595e1e4b3b")


def test_a_link_in_the_store_is_replaced_never_written_through(scenario, tmp_path):
    """A shared store's symbolic link must not make a run overwrite a file elsewhere."""
    first, _ = _plan(scenario, tmp_path / "store")
    victim = _entries(tmp_path / "store")[0]
    outside = tmp_path / "elsewhere.txt"
    outside.write_text("mine")
    victim.unlink()
    victim.symlink_to(outside)
    _plan(scenario, tmp_path / "store")
    assert outside.read_text() == "mine"
    assert not victim.is_symlink() and json.loads(victim.read_text())["format"] == FORMAT


def test_a_store_that_cannot_be_written_warns_once(scenario, tmp_path, capsys, monkeypatch):
    import mission.legs.store as store_module

    @contextlib.contextmanager
    def read_only(path, **options):
        raise store_module.OutputError(f"{path}: cannot write (Read-only file system)")
        yield

    monkeypatch.setattr(store_module, "atomic_path", read_only)
    plan, _ = _plan(scenario, tmp_path)
    assert plan.solves > 1
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(warnings) == 1 and "later failures alike not reported" in warnings[0]


def test_a_folder_in_an_entrys_place_is_reported_once(scenario, tmp_path, capsys):
    _plan(scenario, tmp_path)
    victim = _entries(tmp_path)[0]
    victim.unlink()
    victim.mkdir()
    capsys.readouterr()
    _plan(scenario, tmp_path)
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(warnings) == 1 and str(victim) in warnings[0]


def test_a_store_whose_folder_is_a_file_is_refused_at_once(scenario, tmp_path):
    """Not one warning per leg: the store cannot hold any."""
    afile = tmp_path / "afile"
    afile.write_text("")
    with pytest.raises(NotADirectoryError, match="afile: is a file, expected a leg store folder"):
        LegStore(afile, scenario)
    with pytest.raises(TypeError, match="root: expected a folder path"):
        LegStore(None, scenario)


def test_a_store_of_no_scenario_is_named_as_such(tmp_path):
    with pytest.raises(TypeError, match="scenario: expected a Scenario .* got NoneType"):
        LegStore(tmp_path, None)
