"""The scenario random layouts are drawn for: your spacecraft, workspace and settings (`--base`).

    base = load_layout_base("inspector4")      # a built-in name, or a scenario file of your own
    scenario, text = random_layout(tasks=8, obstacles=3, seed=0, base=base)

Without a base, a layout is drawn for the vehicle's defaults (mission/scenario/types.py,
VEHICLE_DEFAULTS). With one, the layout keeps every field of the base scenario but its name,
start, tasks and obstacles: the spacecraft model and its parts, the workspace, bounds, capture,
cost, reward, solver, planner, arm and simulation blocks. The rules of mission/scenario/layouts.py
then read the base's workspace, body radius, margin, mount offset, capture distance and tilt
bound; the obstacle radii, the gaps and the spacing are the vehicle's `RULES`.

The YAML a layout writes holds the base file's own mapping (the fields it gives; the others
take their defaults, as in the base) with the model's paths made absolute, so that the written
file loads the same scenario from any folder.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from mission.scenario.loading import load_scenario_data
from mission.scenario.types import Scenario
from mission.vehicles.models import portable_spacecraft, spacecraft_digest

# What a layout draws; "vehicle" is the base's, written by the layout itself.
LAYOUT_FIELDS = ("name", "vehicle", "start", "tasks", "obstacles")


@dataclass(frozen=True)
class LayoutBase:
    """A validated scenario and the settings of its file that a layout drawn for it keeps."""

    scenario: Scenario
    settings: dict  # the file's mapping less LAYOUT_FIELDS, model paths absolute (plain data)
    source: str = ""  # the built-in name or the path as given (for the layouts' comment line)

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def vehicle(self) -> str:
        return self.scenario.vehicle

    def digest(self) -> str:
        """SHA-256 (hex) of the kept settings and of the spacecraft's model: what identifies the
        base in a campaign's output, so that a campaign is not resumed on a base file, or a
        model file, that has changed since. The model counts by its content and file name, not
        its folder, as in the leg store (`portable_spacecraft`)."""
        settings = dict(self.settings)
        if isinstance(settings.get("spacecraft"), dict):
            settings["spacecraft"] = portable_spacecraft(settings["spacecraft"])
        identity = {
            "settings": settings,
            "model_sha256": spacecraft_digest(self.scenario.spacecraft),
        }
        text = json.dumps(identity, sort_keys=True, separators=(",", ":"), default=str)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    def header(self) -> dict:
        return {"name": self.name, "digest": self.digest()}

    def settings_yaml(self) -> str:
        """The kept settings as YAML block lines (empty when the base gives none)."""
        import yaml  # local: only needed when writing a layout

        if not self.settings:
            return ""
        return yaml.safe_dump(self.settings, sort_keys=False, default_flow_style=None, width=100)


def load_layout_base(name_or_path: str | Path) -> LayoutBase:
    """The base of a built-in scenario's name or a scenario file's path.

    Raises:
        ScenarioError: the scenario does not load (one line naming the file and the field).
    """
    scenario, data = load_scenario_data(name_or_path)
    settings = {key: value for key, value in data.items() if key not in LAYOUT_FIELDS}
    return LayoutBase(scenario, settings, str(name_or_path))


__all__ = ["LAYOUT_FIELDS", "LayoutBase", "load_layout_base"]
