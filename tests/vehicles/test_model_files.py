"""The files a spacecraft model reads (mission/vehicles/models.py): a relative <include> read
against the including file, the store's key following an edited included part, and no output
of a command written over the model or its meshes (docs/method.md, section 12.5)."""

from __future__ import annotations

import pytest

from mission.scenario.loading import load_scenario
from mission.vehicles.models import MODELS_DIR, model_digest, model_files
from mission.vehicles.registry import make_vehicle
from tests.cli_helpers import run_mission
from tests.vehicles.user_models import PROBE_SDF, planar_scenario, write_model, write_scenario

DECK = PROBE_SDF[
    PROBE_SDF.index('    <link name="deck">') : PROBE_SDF.index('    <link name="link_a">')
]


def split_probe(folder, deck_mass: float = 6.0):
    """The planar probe with its deck in parts/deck.sdf, included by a relative URI."""
    part = DECK.replace("<mass>6.0</mass>", f"<mass>{deck_mass}</mass>")
    write_model(
        folder,
        "parts/deck.sdf",
        f'<?xml version="1.0"?>\n<sdf version="1.9"><model name="deck_part">\n{part}'
        "</model></sdf>\n",
    )
    main = PROBE_SDF.replace(
        DECK, '    <include merge="true"><uri>parts/deck.sdf</uri></include>\n'
    )
    write_model(folder, "probe.sdf", main)
    return write_scenario(folder, planar_scenario())


def test_a_relative_include_is_read_against_the_including_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path.parent)  # not the model's folder
    scenario = load_scenario(split_probe(tmp_path))
    vehicle = make_vehicle(scenario)
    plant, _ = vehicle.make_transfer_plant()
    assert plant.GetBodyByName("deck").default_mass() == 6.0  # the included part's


def test_editing_an_included_part_changes_the_models_digest(tmp_path):
    scenario = load_scenario(split_probe(tmp_path))
    craft = scenario.spacecraft
    before = model_digest(craft.model, dict(craft.packages))
    split_probe(tmp_path, deck_mass=9.0)
    assert model_digest(craft.model, dict(craft.packages)) != before
    assert [p.name for p in model_files(craft.model, dict(craft.packages))] == [
        "probe.sdf",
        "deck.sdf",
    ]


def test_a_model_without_includes_keeps_its_files_digest(tmp_path):
    """The store's keys of every model without includes are what they were."""
    import hashlib

    path = write_model(tmp_path, "probe.sdf", PROBE_SDF)
    assert model_digest(str(path), {}) == hashlib.sha256(path.read_bytes()).hexdigest()


def test_an_output_over_the_model_or_its_parts_is_refused_before_solving(tmp_path):
    split_probe(tmp_path)
    original = (tmp_path / "parts" / "deck.sdf").read_text()
    for target in ("probe.sdf", "parts/deck.sdf"):
        result = run_mission(
            "leg", "--scenario", "scenario.yaml", "--chain", "1", "--no-store", "--json", target,
            cwd=tmp_path,
        )  # fmt: skip
        assert result.returncode == 2, result.stderr
        assert result.stdout == ""
        assert f"mission: error: --json {target}: the same file as " in result.stderr
    assert (tmp_path / "parts" / "deck.sdf").read_text() == original


def test_a_relative_include_inside_an_included_file_is_refused(tmp_path):
    """Drake would read it against the working directory, not the file the digest covers."""
    import pytest

    from mission.errors import ScenarioError

    split_probe(tmp_path)
    part = (tmp_path / "parts" / "deck.sdf").read_text()
    (tmp_path / "parts" / "deck.sdf").write_text(
        part.replace("</model></sdf>", "<include><uri>sub/extra.sdf</uri></include></model></sdf>")
    )
    with pytest.raises(
        ScenarioError, match="deck.sdf, which probe.sdf includes, includes sub/extra.sdf"
    ):
        load_scenario(tmp_path / "scenario.yaml")


@pytest.mark.parametrize("collision, visual", [(True, True), (False, True), (True, False)])
def test_the_parsed_text_keeps_the_files_line_numbers(tmp_path, collision, visual):
    """Drake's messages quote line numbers of the text it parses: comments and the elements a
    plant leaves out keep their line breaks, so the lines are the file's."""
    from mission.vehicles.model_text import model_text

    for name in ("spatial_spacecraft.sdf", "planar_spacecraft.sdf", "inspector_spacecraft.urdf"):
        path = MODELS_DIR / name
        text = model_text(path, collision=collision, visual=visual)

        def starts(lines):
            return [
                i for i, line in enumerate(lines) if "<joint name=" in line or "<link name=" in line
            ]

        assert starts(text.splitlines()) == starts(path.read_text().splitlines()), name
        assert ("<collision" in text) == collision and ("<visual" in text) == visual


def test_a_comment_inside_a_value_is_not_part_of_it(tmp_path):
    """Comments are kept for their lines, but not inside a value: `<uri><!-- hull -->t.obj</uri>`
    would leave Drake the empty first part (and no file:// URL)."""
    from mission.vehicles.model_text import model_text

    mesh = tmp_path / "hull.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    model = tmp_path / "m.sdf"
    model.write_text(
        '<?xml version="1.0"?>\n<sdf version="1.9"><model name="m"><link name="b">\n'
        "<pose>1 0 0 <!-- roll, pitch, yaw: --> 0 0 0</pose>\n"
        "<visual name='v'><geometry><mesh><uri><!-- the hull -->hull.obj</uri></mesh></geometry>"
        "</visual></link></model></sdf>\n"
    )
    text = model_text(model, collision=True)
    assert f"<uri>{mesh.as_uri()}</uri>" in text
    assert "<pose>1 0 0  0 0 0</pose>" in text
