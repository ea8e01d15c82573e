"""The spacecraft block's model fields as the loader reads them (docs/method.md, section 12.1):
paths resolved against the scenario file's folder and kept resolved, this project's models by
their old bare names, the types of `packages`, and the built-in models' defaults per vehicle."""

from __future__ import annotations

import pytest
import yaml

from mission.errors import ScenarioError
from mission.scenario.loading import load_scenario, parse_scenario
from mission.scenario.types import VEHICLE_DEFAULTS, Scenario, builtin_model
from mission.vehicles.models import model_url
from tests.cli_helpers import ROOT

DEBRIS3D = ROOT / "mission" / "scenario" / "builtin" / "debris3d.yaml"


def debris3d_data() -> dict:
    data = yaml.safe_load(DEBRIS3D.read_text())
    data["tasks"] = data["tasks"][:2]
    return data


def test_the_built_in_models_are_named_by_package_url():
    assert builtin_model("planar") == model_url("planar_spacecraft.sdf")
    assert builtin_model("spatial") == model_url("spatial_spacecraft.sdf")
    for name, vehicle in (("table1", "planar"), ("debris3d", "spatial")):
        craft = load_scenario(name).spacecraft
        assert craft.model == builtin_model(vehicle)
        assert craft.packages == {} and craft.mount_frame is None
        assert craft.joint_limits_deg is None and craft.joint_torques is None
    spatial = VEHICLE_DEFAULTS["spatial"]["spacecraft"]
    craft = load_scenario("debris3d").spacecraft
    assert (craft.base_body, craft.arm_joints) == (spatial["base_body"], spatial["arm_joints"])
    assert load_scenario("table1").spacecraft.base_body == "body"


def test_an_old_bare_model_name_means_this_projects_model(tmp_path):
    """Scenarios and reports named the models `spatial_spacecraft.sdf`; they still load, and are
    the same scenario as with the URL."""
    data = debris3d_data()
    data["spacecraft"] = {"model": "spatial_spacecraft.sdf"}
    path = tmp_path / "old.yaml"
    path.write_text(yaml.safe_dump(data))
    old = load_scenario(path)
    assert old.spacecraft.model == model_url("spatial_spacecraft.sdf")
    data["spacecraft"] = {"model": model_url("spatial_spacecraft.sdf")}
    assert parse_scenario(yaml.safe_dump(data)).to_dict() == old.to_dict()


def test_a_file_next_to_the_scenario_wins_over_a_built_in_name(tmp_path):
    """A relative path is the user's file when it is there, even with a built-in model's name."""
    copy = tmp_path / "spatial_spacecraft.sdf"
    copy.write_bytes((ROOT / "sdf_models" / "spatial_spacecraft.sdf").read_bytes())
    data = debris3d_data()
    data["spacecraft"] = {
        "model": "spatial_spacecraft.sdf",
        "base_body": "base",
        "arm_joints": ["shoulder_yaw", "shoulder_pitch", "elbow_pitch"],
        "stowed_joints_deg": [0.0, -80.0, 170.0],
        "body_radius": 0.45,
        "mount_offset": 0.2,
    }
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(data))
    assert load_scenario(path).spacecraft.model == str(copy.resolve())


def test_a_string_scenario_resolves_paths_from_its_folder(tmp_path):
    text = yaml.safe_dump(debris3d_data() | {"spacecraft": {"model": "missing.urdf"}})
    missing = tmp_path / "missing.urdf"
    with pytest.raises(
        ScenarioError, match=rf"^s\.yaml: spacecraft\.model: no such file {missing}$"
    ):
        parse_scenario(text, source="s.yaml", folder=tmp_path)


@pytest.mark.parametrize(
    "packages, message",
    [
        (["vendor"], r"spacecraft\.packages: expected a mapping, got list"),
        ({"vendor": 3}, r"spacecraft\.packages\.vendor: expected a string, got 3"),
        ({"spacecraft_missions": "."}, r"spacecraft\.packages\.spacecraft_missions: this project"),
    ],
)
def test_packages_must_map_names_to_folders(tmp_path, packages, message):
    data = debris3d_data()
    data["spacecraft"] = {"packages": packages}
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match=rf"^p\.yaml: {message}"):
        load_scenario(path)


def test_the_resolved_scenario_round_trips_through_plain_data(tmp_path):
    scenario = load_scenario("inspector4")
    again = Scenario.from_dict(scenario.to_dict(), source="report")
    assert again == scenario
    assert again.spacecraft.mount_offset == pytest.approx(0.28, abs=1e-12)


def test_a_report_written_before_the_model_fields_still_loads():
    """A scenario block of a report from before (bare model name, no base body or arm joints)
    is the same scenario: `mission simulate --plan old_report.json` flies it."""
    debris3d = load_scenario("debris3d")
    old = debris3d.to_dict()
    for key in ("packages", "base_body", "arm_joints", "tool_frame", "mount_frame"):
        del old["spacecraft"][key]
    del old["spacecraft"]["joint_limits_deg"], old["spacecraft"]["joint_torques"]
    old["spacecraft"]["model"] = "spatial_spacecraft.sdf"
    assert Scenario.from_dict(old, source="old report") == debris3d
