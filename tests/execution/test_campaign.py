"""Campaigns: an interrupted campaign, restarted, ends with the results of an uninterrupted one;
the output is never half-written; a file of another campaign is refused."""

import dataclasses
import json

import numpy as np
import pytest

from mission.cli.main import main
from mission.execution.campaign import CampaignError, CampaignSpec, run_campaign
from mission.execution.campaign_summary import format_summary, plot_campaign

SPEC = CampaignSpec(
    tasks=3,
    obstacles=1,
    count=3,
    seed=5,
    methods=("nontensor", "evolution"),
    overrides={"solver": {"knots": 15}},
)


def _without_times(data):
    layouts = json.loads(json.dumps(data["layouts"]))
    for layout in layouts:
        for result in layout["methods"].values():
            del result["wall_s"]
    return layouts


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    return run_campaign(SPEC, tmp_path_factory.mktemp("whole") / "campaign.json")


def test_an_interrupted_campaign_resumes_to_the_same_results(uninterrupted, tmp_path):
    out = tmp_path / "campaign.json"
    seen = []

    def interrupt(layout):
        seen.append(layout["index"])
        raise KeyboardInterrupt  # as Ctrl-C after the first layout was written

    with pytest.raises(KeyboardInterrupt):
        run_campaign(SPEC, out, on_layout=interrupt)
    saved = json.loads(out.read_text())
    assert [layout["index"] for layout in saved["layouts"]] == seen == [0]

    ran = []
    resumed = run_campaign(SPEC, out, on_layout=lambda layout: ran.append(layout["index"]))
    assert ran == [1, 2]  # layout 0 was not run again
    assert _without_times(resumed) == _without_times(uninterrupted)
    assert json.loads(out.read_text()) == resumed
    assert run_campaign(SPEC, out, on_layout=lambda layout: ran.append(-1)) == resumed
    assert ran == [1, 2]


def test_a_resume_never_drops_finished_layouts_or_reads_non_numbers(uninterrupted, tmp_path):
    out = tmp_path / "campaign.json"
    out.write_text(json.dumps(uninterrupted))
    fewer = dataclasses.replace(SPEC, count=2)
    with pytest.raises(
        CampaignError,
        match=r"holds layouts up to index 2 \(seed 7\), beyond "
        r"--count 2; give --count 3 or more to resume it, or another --out",
    ):
        run_campaign(fewer, out)
    assert json.loads(out.read_text()) == uninterrupted  # the file untouched
    text = json.dumps(uninterrupted).replace('"solves": ', '"solves": NaN, "x": ', 1)
    out.write_text(text)
    with pytest.raises(CampaignError, match="cannot resume from it .NaN is not a number"):
        run_campaign(SPEC, out)
    out.write_text(
        json.dumps(uninterrupted).replace('"solves": ', '"solves": ' + "9" * 5000 + ', "x": ', 1)
    )
    with pytest.raises(CampaignError, match="cannot resume from it"):
        run_campaign(SPEC, out)


def test_summary_relative_rewards_and_plot(uninterrupted, tmp_path):
    for layout in uninterrupted["layouts"]:
        rewards = {m: r["fine_reward"] for m, r in layout["methods"].items()}
        best = max(rewards.values())
        for method, result in layout["methods"].items():
            assert result["relative_reward"] == pytest.approx(rewards[method] / best)
        assert max(r["relative_reward"] for r in layout["methods"].values()) == 1.0
    table = format_summary(uninterrupted)
    assert table.splitlines()[0].startswith("3 layouts (planar, ")
    # Each method's row: the median, min and max of its layouts' relative rewards and solves.
    # (the rows after the header and its rule, one per method; an "evolution / tensor" line may
    # follow them)
    lines = table.splitlines()[3 : 3 + len(SPEC.methods)]
    rows = {line.split()[0]: line.split()[1:] for line in lines}
    assert set(rows) == set(SPEC.methods)
    for method in SPEC.methods:
        relative = [
            layout["methods"][method]["relative_reward"] for layout in uninterrupted["layouts"]
        ]
        solves = [layout["methods"][method]["solves"] for layout in uninterrupted["layouts"]]
        expected = [np.median(relative), min(relative), max(relative)]
        assert [float(x) for x in rows[method][:3]] == pytest.approx(expected, abs=5e-5)
        assert [float(x) for x in rows[method][3:6]] == pytest.approx(
            [np.median(solves), min(solves), max(solves)], abs=0.5
        )
    path = plot_campaign(uninterrupted, tmp_path / "campaign.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_evolution_records_its_models_online_error(tmp_path):
    """Each layout keeps the learned model's error on the legs it predicted before solving them:
    what the campaign benchmark pools into the model's held-out error."""
    spec = CampaignSpec(
        tasks=5, obstacles=1, count=1, seed=5, methods=SPEC.methods, overrides=SPEC.overrides
    )
    for layout in run_campaign(spec, tmp_path / "campaign.json")["layouts"]:
        evolution = layout["methods"]["evolution"]
        errors = {k: v for k, v in evolution["model_error"].items() if k != "scales"}
        assert errors, layout["name"]
        # The first iteration's M legs were predicted by the geometric estimate (the model had
        # no leg to learn from), so they are not the model's errors.
        assert sum(e["legs"] for e in errors.values()) <= evolution["solves"] - spec.tasks
        for e in errors.values():
            # a held-out error is never exactly 0 (a model scored on legs it was fitted to can
            # be), and these legs' TOAs are 5-60 s: an error of 10 s would be no model at all
            assert e["legs"] >= 1 and 0.0 < e["toa_mae"] < 10.0
            assert 0.0 <= e["within_1_sigma"] <= e["within_2_sigma"] <= 1.0
        assert "model_error" not in layout["methods"]["nontensor"]


def test_an_output_of_another_campaign_is_refused(uninterrupted, tmp_path):
    out = tmp_path / "campaign.json"
    out.write_text(json.dumps(uninterrupted))
    other = CampaignSpec(tasks=3, obstacles=1, count=3, seed=6)
    with pytest.raises(CampaignError, match="other settings") as refused:
        run_campaign(other, out)
    # the settings that differ, named, the file's value first: not the whole header
    assert f"seed {SPEC.seed}, not 6" in str(refused.value) and "vehicle" not in str(refused.value)


def _edited(data, edit):
    data = json.loads(json.dumps(data))
    edit(data)
    return data


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d.update(layouts=3), "layouts: expected a list"),
        (lambda d: d["layouts"].__setitem__(0, 5), r"layouts\[0\]: expected a mapping"),
        (lambda d: d["layouts"][0].pop("index"), r"layouts\[0\]: index: expected an integer"),
        (lambda d: d["layouts"][1].update(index="x"), r"layouts\[1\]: index: expected an"),
        (
            lambda d: d["layouts"][0].update(seed="abc"),
            "seed: layout 0 of this campaign has seed 5",
        ),
        (
            lambda d: d["layouts"][2]["methods"]["evolution"].pop("fine_reward"),
            r"layouts\[2\]: methods.evolution.fine_reward: expected a number, got None",
        ),
        (lambda d: d["layouts"][0]["methods"].pop("nontensor"), "methods.nontensor: missing"),
    ],
)
def test_an_output_that_is_not_a_whole_campaign_file_is_one_error(
    uninterrupted, tmp_path, edit, message
):
    out = tmp_path / "campaign.json"
    out.write_text(json.dumps(_edited(uninterrupted, edit)))
    with pytest.raises(CampaignError, match=message) as raised:
        run_campaign(SPEC, out)
    assert str(raised.value).startswith(f"--out {out}: ") and "\n" not in str(raised.value)


def test_cli_rejects_bad_arguments_in_one_line(tmp_path, capsys):
    out = str(tmp_path / "c.json")
    assert main(["campaign", "--count", "0", "--out", out]) == 2
    assert main(["campaign", "--tasks", "500", "--out", out]) == 2
    assert main(["campaign", "--dask", "nowhere", "--out", out, "--no-store"]) == 2
    assert main(["campaign", "--planner-workers", "2", "--workers", "2", "--out", out]) == 2
    assert main(["campaign", "--vehicle", "spatial", "--tasks", "60", "--out", out]) == 2
    assert main(["campaign", "--count", "99999999999999999999", "--out", out]) == 2  # a typo
    lines = capsys.readouterr().err.splitlines()
    assert [line.split(":")[1].strip() for line in lines] == ["error"] * 6
    assert "--count" in lines[0] and "--tasks 500" in lines[1] and "--dask nowhere" in lines[2]
    assert lines[3].startswith("mission: error: --planner-workers: the layouts then run one")
    assert "needs 208920 solves per layout, above planner.max_solves = 10000" in lines[4]
    assert lines[5].startswith("mission: error: --count: must be from 1 to 10000 (the output is")


def test_a_spatial_campaign_runs_through_the_same_code_and_says_its_vehicle(tmp_path):
    spatial = CampaignSpec(
        tasks=2, obstacles=1, count=1, seed=3, methods=("nontensor", "evolution"), vehicle="spatial"
    )
    out = tmp_path / "spatial.json"
    data = run_campaign(spatial, out)
    (layout,) = data["layouts"]
    assert data["campaign"]["vehicle"] == "spatial" and layout["name"].endswith("-spatial")
    assert all(result["success"] for result in layout["methods"].values())
    assert format_summary(data).startswith("1 layout (spatial, 2 tasks, 1 obstacle)")
    planar = CampaignSpec(tasks=2, obstacles=1, count=1, seed=3, methods=spatial.methods)
    with pytest.raises(CampaignError, match=r"other settings \(vehicle spatial, not planar\); use"):
        run_campaign(planar, out)  # the same numbers on the other vehicle: another campaign


def test_a_layout_that_cannot_be_drawn_is_refused_before_any_is_planned(tmp_path, capsys):
    """Eight obstacles fit in some seeds' workspaces and not in others: layout 0 (seed 9501)
    draws, layout 1 (seed 9502) does not. The campaign must say so at once, in one line, rather
    than plan layout 0 and stop with a worker's traceback."""
    out = tmp_path / "dense.json"
    arguments = ["campaign", "--obstacles", "8", "--count", "3", "--seed", "9501"]
    status = main([*arguments, "--methods", "nontensor", "--no-store", "--out", str(out)])
    assert status == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("mission: error: layout 1 (seed 9502): --obstacles 8: no room for")
    assert not out.exists()
    dense = CampaignSpec(tasks=10, obstacles=8, count=3, seed=9501, methods=("nontensor",))
    with pytest.raises(CampaignError, match=r"layout 1 \(seed 9502\)"):
        run_campaign(dense, out)
    assert not out.exists()
    assert main(["campaign", "--obstacles", "-1", "--out", str(out)]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line == "mission: error: --obstacles: must be >= 0, got -1"


@pytest.mark.parametrize(
    "settings, message",
    [
        ({"methods": ()}, "methods: one or more of nontensor, tensor, evolution, got []"),
        ({"methods": ("nontensor", "greedy")}, "methods: one or more of"),
        ({"count": 0}, "count: must be an integer from 1 to 10000 (the output is rewritten"),
        ({"count": 1.5}, "count: must be an integer from 1 to 10000"),
        ({"count": 10_001}, "count: must be an integer from 1 to 10000"),
    ],
)
def test_a_spec_that_cannot_run_is_refused_when_made(settings, message):
    with pytest.raises(CampaignError) as raised:
        CampaignSpec(tasks=3, obstacles=1, **settings)
    assert str(raised.value) == message or str(raised.value).startswith(message)


def test_one_method_may_be_named_by_itself_and_overrides_name_real_fields(tmp_path):
    assert CampaignSpec(tasks=3, obstacles=1, methods="nontensor").methods == ("nontensor",)
    for overrides, message in (
        ({"foo": {"a": 1}}, "overrides: expected {block: {field: value}}.*; got 'foo'"),
        ({"solver": 5}, "overrides: expected {block: {field: value}}.*; got 'solver': 5"),
        ({"bounds": {"forse": 1}}, r"overrides: .*bounds\.forse: unknown field \(expected one"),
    ):
        spec = CampaignSpec(
            tasks=3, obstacles=1, count=1, methods=("nontensor",), overrides=overrides
        )
        with pytest.raises(CampaignError, match=message):
            run_campaign(spec, tmp_path / "c.json")
        assert not (tmp_path / "c.json").exists()


def test_a_layout_whose_tensor_failed_gives_no_ratio_and_no_error():
    """A tensor plan that failed on every leg earns 0: no evolution / tensor ratio of it."""
    from mission.execution.campaign_summary import summarise

    def layout(tensor_reward):
        record = {"relative_reward": 1.0, "fine_reward": 300.0, "solves": 40, "wall_s": 9.0}
        tensor = dict(record, fine_reward=tensor_reward, solves=827, success=tensor_reward > 0)
        return {"methods": {"tensor": tensor, "evolution": dict(record, success=True)}}

    failed = summarise([layout(0.0)])
    assert "evolution_vs_tensor" not in failed and failed["tensor"]["failed_layouts"] == 1
    mixed = summarise([layout(0.0), layout(250.0)])
    assert mixed["evolution_vs_tensor"]["reward"]["median"] == pytest.approx(1.2)


def test_the_table_names_the_layout_where_the_evolution_is_lowest_against_the_tensor():
    """The layout to look at first: the seed of the lowest evolution / tensor reward below 1,
    which `mission scenario random --seed` draws again."""
    from mission.execution.campaign_summary import summarise

    def layout(seed, evolution_reward):
        record = {"relative_reward": 1.0, "fine_reward": 300.0, "solves": 40, "wall_s": 9.0}
        tensor = dict(record, solves=827, success=True)
        evolution = dict(record, fine_reward=evolution_reward, success=True)
        return {"seed": seed, "methods": {"tensor": tensor, "evolution": evolution}}

    layouts = [layout(7, 303.0), layout(8, 291.0), layout(9, 300.0)]
    data = {
        "campaign": {"tasks": 10, "obstacles": 3},
        "layouts": layouts,
        "summary": summarise(layouts),
    }
    assert (
        format_summary(data)
        .splitlines()[-1]
        .startswith("evolution / tensor: fine reward median 100.00 %, min 97.00 % (seed 8); ")
    )
    del data["summary"]["evolution_vs_tensor"]["reward"]["min_seed"]  # an output of before
    assert "min 97.00 %; solves" in format_summary(data)
    at_least_the_tensor = [layout(7, 303.0), layout(9, 300.0)]
    data.update(layouts=at_least_the_tensor, summary=summarise(at_least_the_tensor))
    assert "min 100.00 %; solves" in format_summary(data)  # no layout to look at


def test_layouts_run_here_show_their_planners_progress_and_pool_layouts_do_not(
    tmp_path, monkeypatch
):
    """A layout takes minutes: run in this process (layouts one after another), its planners'
    bars show beneath the campaign's; in a pool worker they would write over each other."""
    from mission.execution import campaign as campaign_module

    class ElsewhereExecutor:  # stands for a pool or Dask: layouts "elsewhere" (here, in turn)
        description = "elsewhere"

        def map(self, function, jobs):
            for job in jobs:
                yield job, function(*job)

    shown = []

    class Recording(campaign_module.MissionPlanner):
        def __init__(self, *args, progress=False, **kwargs):
            shown.append(progress)
            super().__init__(*args, progress=progress, **kwargs)

    monkeypatch.setattr(campaign_module, "MissionPlanner", Recording)
    spec = CampaignSpec(tasks=2, obstacles=1, count=1, seed=3, methods=("nontensor",))
    run_campaign(spec, tmp_path / "here.json", progress=True)
    assert shown == [True]
    run_campaign(spec, tmp_path / "elsewhere.json", progress=True, executor=ElsewhereExecutor())
    assert shown == [True, False]


def test_a_failed_leg_is_named_with_its_layout_method_and_status(tmp_path, capsys):
    """As `mission plan` names its failed legs: exit 1 and a line saying where and why."""
    base = tmp_path / "stingy.yaml"
    base.write_text(
        "name: stingy\nvehicle: planar\nstart: {position: [-1.8, 0.0], attitude: 0.0}\n"
        "tasks:\n  - {id: 1, position: [1.0, 0.5]}\n"
        "solver: {max_iter: 1, attempts: 1}\n"
    )
    out = str(tmp_path / "c.json")
    arguments = ["campaign", "--base", str(base), "--tasks", "2", "--obstacles", "1"]
    status = main(
        [*arguments, "--count", "1", "--methods", "nontensor", "--no-store", "--out", out]
    )
    assert status == 1
    lines = capsys.readouterr().out.splitlines()
    assert "warning: layout 0 (seed 0) nontensor: a leg failed (Max_iteration_exceeded)" in lines
