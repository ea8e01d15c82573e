"""Random layouts for a base scenario (mission/scenario/layout_base.py): a user's own spacecraft
and settings, kept by every layout drawn for it, in files that load from any folder."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

from mission.cli.main import main
from mission.execution.campaign import CampaignError, CampaignSpec, run_campaign
from mission.scenario.layout_base import load_layout_base
from mission.scenario.layouts import RULES, LayoutError, random_layout
from mission.scenario.loading import load_scenario
from mission.vehicles.models import models_dir
from mission.vehicles.registry import make_vehicle

KEPT = (
    "spacecraft",
    "workspace",
    "bounds",
    "capture",
    "cost",
    "reward",
    "solver",
    "planner",
    "arm",
)


@pytest.fixture(scope="module")
def inspector_base():
    return load_layout_base("inspector4")


def own_spacecraft(folder, *, alpha: float = 0.05):
    """A scenario file of a user's own spacecraft (the inspector's URDF copied beside it, named by
    a relative path) with settings of its own; returns its path."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(models_dir() / "inspector_spacecraft.urdf", folder / "my_craft.urdf")
    builtin = load_scenario("inspector4").spacecraft
    path = folder / "mine.yaml"
    path.write_text(
        "name: mine\n"
        "vehicle: spatial\n"
        "spacecraft:\n"
        "  model: my_craft.urdf\n"
        f"  base_body: {builtin.base_body}\n"
        f"  arm_joints: {list(builtin.arm_joints)}\n"
        f"  tool_frame: {builtin.tool_frame}\n"
        f"  mount_frame: {builtin.mount_frame}\n"
        f"  stowed_joints_deg: {list(builtin.stowed_joints_deg)}\n"
        "  body_radius: 0.42\n"
        "start: {position: [0.0, 0.0, 0.0], attitude: [0.0, 0.0, 0.0]}\n"
        "tasks:\n  - {id: 1, position: [1.5, 0.5, 0.0]}\n  - {id: 2, position: [-1.5, 0.5, 0.0]}\n"
        f"reward: {{R: 50.0, alpha: {alpha}}}\n"
        "solver: {knots: 21}\n"
    )
    return path


@pytest.mark.parametrize("seed", range(4))
def test_a_layout_for_a_base_keeps_its_spacecraft_and_settings(inspector_base, seed, tmp_path):
    scenario, text = random_layout(tasks=6, obstacles=3, seed=seed, base=inspector_base)
    path = tmp_path / "layout.yaml"
    path.write_text(text)
    assert load_scenario(path).to_dict() == scenario.to_dict()  # validated as a hand-written file
    base = inspector_base.scenario
    assert scenario.name == f"inspector4-m6-o3-s{seed}" and scenario.vehicle == "spatial"
    for field in KEPT:
        assert getattr(scenario, field) == getattr(base, field), field
    # the base's body (0.40 m, not the spatial default's 0.45) and reach (mount 0.28 m) decide
    # where the keep-outs, the start and the capture poses may be
    r = base.spacecraft.body_radius
    box = np.array(
        [[lo + r, hi - r] for lo, hi in (base.workspace.x, base.workspace.y, base.workspace.z)]
    )
    shells = [(np.array(o.center), scenario.keep_out_radius(o)) for o in scenario.obstacles]
    for (center, shell), obstacle in zip(shells, scenario.obstacles):
        assert shell == pytest.approx(obstacle.radius + r + base.spacecraft.margin)
        assert np.all(center - shell - RULES["spatial"].gap >= box[:, 0] - 1e-9)
        assert np.all(center + shell + RULES["spatial"].gap <= box[:, 1] + 1e-9)
    vehicle = make_vehicle(scenario)
    limit = math.radians(base.bounds.tilt_deg - 5.0)
    headings = [
        (y, p) for y in np.linspace(-math.pi, math.pi, 36) for p in np.linspace(-limit, limit, 9)
    ]
    for task in scenario.tasks:  # some capture pose of the base's own vehicle is free
        poses = [vehicle.capture_pose(task.position, heading) for heading in headings]
        assert any(
            np.all((box[:, 0] <= q[:3]) & (q[:3] <= box[:, 1]))
            and all(np.linalg.norm(q[:3] - c) >= shell for c, shell in shells)
            for q in poses
        ), task


def test_a_layout_of_your_own_model_loads_from_any_folder(tmp_path, monkeypatch):
    base = load_layout_base(own_spacecraft(tmp_path / "craft"))
    scenario, text = random_layout(tasks=4, obstacles=2, seed=7, base=base)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "layout.yaml").write_text(text)
    monkeypatch.chdir(elsewhere)  # neither the base's folder nor the layout's matters
    loaded = load_scenario("layout.yaml")
    assert loaded.to_dict() == scenario.to_dict()
    assert loaded.spacecraft.model == str((tmp_path / "craft" / "my_craft.urdf").resolve())
    assert (loaded.spacecraft.body_radius, loaded.solver.knots, loaded.reward.R) == (0.42, 21, 50.0)
    assert loaded.name == "mine-m4-o2-s7" and len(loaded.tasks) == 4


def test_the_vehicle_is_the_base_s(inspector_base):
    with pytest.raises(
        LayoutError, match="--vehicle planar: the base scenario inspector4 is spatial"
    ):
        random_layout(tasks=3, obstacles=1, seed=0, vehicle="planar", base=inspector_base)
    scenario, _ = random_layout(
        tasks=3, obstacles=1, seed=0, vehicle="spatial", base=inspector_base
    )
    assert scenario.spacecraft == inspector_base.scenario.spacecraft


def test_fewer_tasks_than_the_base_s_order_are_refused_naming_the_flag(inspector_base):
    with pytest.raises(LayoutError) as raised:
        random_layout(tasks=1, obstacles=1, seed=0, base=inspector_base)
    assert str(raised.value) == (
        "--tasks 1: the base scenario inspector4 plans at planner.order = 2; give at least 2 tasks"
    )


def test_cli_draws_for_a_base_and_refuses_one_that_does_not_load(tmp_path, capsys):
    out = tmp_path / "layout.yaml"
    base = own_spacecraft(tmp_path / "craft")
    arguments = ["scenario", "random", "--tasks", "3", "--obstacles", "1", "--seed", "2"]
    assert main([*arguments, "--base", str(base), "-o", str(out)]) == 0
    assert load_scenario(out).spacecraft.body_radius == 0.42
    capsys.readouterr()
    assert (
        main([*arguments, "--base", str(tmp_path / "none.yaml"), "-o", str(tmp_path / "x.yaml")])
        == 2
    )
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("mission: error: ") and "none.yaml: cannot read" in line
    assert not (tmp_path / "x.yaml").exists()


def test_a_campaign_for_a_base_is_not_resumed_on_a_changed_base(tmp_path):
    path = tmp_path / "base" / "mine.yaml"
    path.parent.mkdir()
    path.write_text(
        "name: mine\nvehicle: planar\nstart: {position: [0.0, 0.0]}\ntasks:\n  - {id: 1, position: [1.0, 0.5]}\n"
        "  - {id: 2, position: [-1.0, 0.5]}\n"
        "reward: {R: 100.0, alpha: 0.05}\nsolver: {knots: 15}\n"
    )
    spec = CampaignSpec(
        tasks=2, obstacles=1, count=1, seed=3, methods=("nontensor",), base=load_layout_base(path)
    )
    out = tmp_path / "campaign.json"
    data = run_campaign(spec, out)
    assert data["campaign"]["base"] == {"name": "mine", "digest": spec.base.digest()}
    (layout,) = data["layouts"]
    assert layout["name"] == "mine-m2-o1-s3" and layout["methods"]["nontensor"]["success"]
    path.write_text(path.read_text().replace("alpha: 0.05", "alpha: 0.02"))
    changed = CampaignSpec(**{**spec.__dict__, "base": load_layout_base(path)})
    with pytest.raises(
        CampaignError, match=r"other settings \(base: digest \w{12}\.\.\., not \w{12}\.\.\.\); use"
    ):
        run_campaign(changed, out)  # the base's settings changed: named, not the whole header
    without = CampaignSpec(**{**spec.__dict__, "base": None})
    with pytest.raises(CampaignError, match=r"\(base name mine, digest \w{12}\.\.\. only in the"):
        run_campaign(without, out)  # the base's name in full, the digest cut


def test_a_campaign_refuses_a_vehicle_that_is_not_its_base_s(tmp_path, capsys):
    out = tmp_path / "campaign.json"
    arguments = ["campaign", "--base", "inspector4", "--vehicle", "planar", "--out", str(out)]
    assert main([*arguments, "--count", "1", "--no-store"]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line == (
        "mission: error: --vehicle planar: the base scenario inspector4 is spatial; "
        "leave --vehicle out or give a planar base"
    )
    assert not out.exists()


def test_a_base_named_in_words_gives_layouts_that_load(tmp_path):
    path = tmp_path / "my folder" / "base.yaml"
    path.parent.mkdir()
    path.write_text(
        'name: "Mk II: the #2 craft"\nvehicle: planar\nstart: {position: [0.0, 0.0]}\n'
        "tasks:\n  - {id: 1, position: [1.0, 0.5]}\n  - {id: 2, position: [-1.0, 0.5]}\n"
    )
    scenario, text = random_layout(tasks=3, obstacles=1, seed=1, base=load_layout_base(path))
    assert scenario.name == "Mk II: the #2 craft-m3-o1-s1"
    out = tmp_path / "layout.yaml"
    out.write_text(text)
    assert load_scenario(out).name == scenario.name
    assert text.splitlines()[0].endswith(f"--seed 1 --base '{path}'")  # a command to copy


def test_a_base_is_its_model_s_content_not_its_folder(tmp_path):
    """A campaign is resumed on the same model moved elsewhere, not on an edited model (its
    layouts would be flown with two spacecraft under one header)."""
    digest = load_layout_base(own_spacecraft(tmp_path / "a")).digest()
    assert load_layout_base(own_spacecraft(tmp_path / "b")).digest() == digest  # moved
    model = tmp_path / "b" / "my_craft.urdf"
    heavier = model.read_text().replace('<mass value="', '<mass value="1', 1)
    assert heavier != model.read_text()
    model.write_text(heavier)
    assert load_layout_base(tmp_path / "b" / "mine.yaml").digest() != digest
