"""Reading scenarios: built-in names or YAML files, into the typed dataclasses of
`mission.scenario.types` (with the vehicle's defaults under the file's values), validated once.

Every error is a `ScenarioError` naming the file, the field and the value.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from mission.errors import ScenarioError
from mission.scenario.schema import SchemaError, from_plain
from mission.scenario.types import (
    OWN_MODEL_FIELDS,
    Scenario,
    builtin_model,
    with_vehicle_defaults,
)
from mission.scenario.validation import validate
from mission.vehicles.models import model_file, resolve_packages, resolve_reference

BUILTIN_PACKAGE = "mission.scenario"  # the built-in scenarios are its builtin/*.yaml


def builtin_names() -> list[str]:
    folder = resources.files(BUILTIN_PACKAGE) / "builtin"
    return sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Loads a built-in scenario by name, or a YAML file by path, and validates it.

    Raises:
        ScenarioError: naming the file, the field and the value at fault.
    """
    text, source = _read(str(name_or_path))
    return parse_scenario(text, source=source, folder=_folder(str(name_or_path)))


def parse_scenario(text: str, *, source: str = "<string>", folder: Path | None = None) -> Scenario:
    """The validated Scenario of YAML `text`; its relative paths (spacecraft.model and
    spacecraft.packages) start from `folder` (the scenario file's; the current directory when
    None)."""
    import yaml  # local: only needed when reading files

    try:
        data = yaml.load(text, Loader=_unique_key_loader())
    except _DuplicateKey as error:
        raise ScenarioError(f"{source}: {error}") from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "?"
        raise ScenarioError(f"{source}: not valid YAML ({where})") from None
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: expected a mapping of scenario fields at the top level")
    data = _with_model_paths(data, folder, source)
    try:
        scenario = from_plain(Scenario, with_vehicle_defaults(data))
    except SchemaError as error:
        raise ScenarioError(f"{source}: {error}") from None
    validate(scenario, source=source)
    return scenario


def _with_model_paths(data: dict, folder: Path | None, source: str) -> dict:
    """`data` with spacecraft.model and spacecraft.packages resolved against `folder`
    (mission.vehicles.models.resolve_reference). A model other than the vehicle's own must come
    with the fields that describe it (OWN_MODEL_FIELDS, and mount_offset or mount_frame): nothing
    of the built-in model is assumed of it; given only a mount_frame, the mount offset is the
    frame's (mount_offset null, filled in by validation)."""
    craft = data.get("spacecraft")
    if not isinstance(craft, dict):
        return data
    craft = dict(craft)
    packages = craft.get("packages", {})
    if not (isinstance(packages, dict) and all(isinstance(p, str) for p in packages.values())):
        return data  # not a mapping of folders: the schema says so
    if packages:
        packages = craft["packages"] = resolve_packages(packages, folder)
    if not isinstance(craft.get("model"), str):
        return {**data, "spacecraft": craft}
    craft["model"] = resolve_reference(craft["model"], folder)
    try:  # a model that is not there says so before any field it would need
        model_file(craft["model"], packages)
    except ScenarioError as error:
        raise ScenarioError(f"{source}: {error}") from None
    vehicle = data.get("vehicle")
    if vehicle in OWN_MODEL_FIELDS and craft["model"] != builtin_model(vehicle):
        required = OWN_MODEL_FIELDS[vehicle]
        missing = [key for key in required if key not in craft]
        if "mount_offset" not in craft and "mount_frame" not in craft:
            missing.append("mount_offset")
        if missing:
            raise ScenarioError(
                f"{source}: spacecraft.{missing[0]}: required with a model of your own "
                f"({craft['model']}): give {', '.join(required)} and mount_offset or mount_frame"
            )
        craft.setdefault("mount_offset", None)
    return {**data, "spacecraft": craft}


class _DuplicateKey(ValueError):
    pass


def _unique_key_loader():
    """A SafeLoader that rejects a key given twice in one mapping (yaml keeps the last silently)."""
    import yaml

    class UniqueKeyLoader(yaml.SafeLoader):
        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=deep)
                if key in seen:
                    line = key_node.start_mark.line + 1
                    raise _DuplicateKey(f"{key}: given twice (line {line})")
                seen.add(key)
            return super().construct_mapping(node, deep=deep)

    return UniqueKeyLoader


def _folder(name_or_path: str) -> Path:
    """Where the relative paths of the scenario `_read` reads start from: its file's folder, or
    the built-in scenarios' folder."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        return path.resolve().parent
    return Path(str(resources.files(BUILTIN_PACKAGE) / "builtin"))


def _read(name_or_path: str) -> tuple[str, str]:
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        try:
            return path.read_text(), path.name
        except OSError as error:
            raise ScenarioError(f"{name_or_path}: cannot read ({error.strerror})") from None
    if name_or_path in builtin_names():
        resource = resources.files(BUILTIN_PACKAGE) / "builtin" / f"{name_or_path}.yaml"
        return resource.read_text(), f"{name_or_path}.yaml"
    raise ScenarioError(
        f"{name_or_path}: no such scenario file, and not a built-in "
        f"(built-ins: {', '.join(builtin_names())})"
    )
