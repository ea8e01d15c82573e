"""Reading scenarios: built-in names or YAML files, into the typed dataclasses of
`mission.scenario.types` (with the vehicle's defaults under the file's values), validated once.

Every error is a `ScenarioError`, one line naming the file, the field and the value, whatever
the file holds: bytes that are not UTF-8, binary data, an empty file, one over MAX_FILE_BYTES,
YAML nested too deeply, or a value too long to print (clipped to MAX_MESSAGE characters).
"""

from __future__ import annotations

import dataclasses
import re
import sys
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
MAX_FILE_BYTES = 2**18  # a scenario file is a few kB; 256 KiB holds thousands of tasks
MAX_MESSAGE = 400  # characters of an error line (a huge value in a file is clipped)


def builtin_names() -> list[str]:
    folder = resources.files(BUILTIN_PACKAGE) / "builtin"
    return sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Loads a built-in scenario by name, or a YAML file by path, and validates it.

    Raises:
        ScenarioError: naming the file, the field and the value at fault.
    """
    return load_scenario_data(name_or_path)[0]


def load_scenario_data(name_or_path: str | Path) -> tuple[Scenario, dict]:
    """`load_scenario`'s Scenario and the mapping its file gives, with spacecraft.model and
    spacecraft.packages absolute: what a file written in another folder needs to hold to load the
    same scenario (its other fields take their defaults there as here).

    Raises:
        ScenarioError: as `load_scenario`.
    """
    text, source = _read(str(name_or_path))
    data = _scenario_mapping(text, source, _folder(str(name_or_path)))
    return _validated(data, source), data


def parse_scenario(text: str, *, source: str = "<string>", folder: Path | None = None) -> Scenario:
    """The validated Scenario of YAML `text`; errors name `source`. Its relative paths
    (spacecraft.model and spacecraft.packages) start from `folder` (the scenario file's; the
    current directory when None).

    Raises:
        ScenarioError: one line (values in it clipped to MAX_MESSAGE characters).
    """
    return _validated(_scenario_mapping(text, source, folder), source)


def _scenario_mapping(text: str, source: str, folder: Path | None) -> dict:
    """The mapping YAML `text` gives, its model paths resolved against `folder`."""
    data = _parse_yaml(text, source)
    if data is None:
        raise ScenarioError(f"{source}: empty (no scenario fields)")
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: expected a mapping of scenario fields at the top level")
    return _with_model_paths(data, folder, source)


def _validated(data: dict, source: str) -> Scenario:
    """The Scenario of a mapping (the vehicle's defaults under it), validated; `data` is only
    read (the Scenario's lists and mappings are its own)."""
    try:
        scenario = _order_within_tasks(from_plain(Scenario, with_vehicle_defaults(data)), data)
        validate(scenario, source=source)
        _check_vehicle_model(scenario, source)
    except SchemaError as error:
        raise ScenarioError(_clipped(f"{source}: {error}")) from None
    except ScenarioError as error:
        raise ScenarioError(_clipped(str(error))) from None
    return scenario


def _check_vehicle_model(scenario: Scenario, source: str) -> None:
    """What the vehicle needs of its model beyond the validation's model inspection
    (`Vehicle.check_model`: the stowed arm inside `body_radius`, a mass matrix that is not
    singular, the planar composite's mass and Izz above the stowed arm's), refused here so that
    the message names the file. (Validation cannot ask the vehicles: they import
    the scenario types, which validate.) Imported here: the vehicles load pydrake, which the
    command line's argument parsing does not (docs/architecture.md)."""
    from mission.vehicles.registry import make_vehicle

    try:
        make_vehicle(scenario).check_model()
    except ScenarioError as error:
        raise ScenarioError(f"{source}: {error}") from None


def _order_within_tasks(scenario: Scenario, data: dict) -> Scenario:
    """The default order K (2) lowered to the number of tasks M when the file gives no order and
    has fewer tasks (one task: K = 1, its only chain); an order the file gives stays, and is
    refused above M."""
    planner = data.get("planner")
    if isinstance(planner, dict) and "order" in planner:
        return scenario
    if not 0 < len(scenario.tasks) < scenario.planner.order:
        return scenario
    order = dataclasses.replace(scenario.planner, order=len(scenario.tasks))
    return dataclasses.replace(scenario, planner=order)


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
    if not craft["model"].strip():  # else the scenario's own folder, "neither SDF nor URDF"
        raise ScenarioError(f"{source}: spacecraft.model: empty; name an SDF or URDF file")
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


def _parse_yaml(text: str, source: str):
    import yaml  # local: only needed when reading files

    try:
        return yaml.load(text, Loader=_unique_key_loader())
    except _DuplicateKey as error:
        raise ScenarioError(_clipped(f"{source}: {error}")) from None
    except yaml.reader.ReaderError as error:  # a control character: binary data
        code = error.character if isinstance(error.character, int) else ord(error.character)
        raise ScenarioError(
            f"{source}: not a text file (control character 0x{code:02x} at position "
            f"{error.position})"
        ) from None
    except yaml.YAMLError as error:
        mark, problem = getattr(error, "problem_mark", None), getattr(error, "problem", None)
        where = f"line {mark.line + 1}" if mark else "?"
        raise ScenarioError(
            _clipped(f"{source}: not valid YAML ({where}{f': {problem}' if problem else ''})")
        ) from None
    except RecursionError:
        raise ScenarioError(f"{source}: not a scenario (nested too deeply)") from None
    except ValueError as error:  # e.g. an integer of 5000 digits, a date 2024-13-45
        reason = str(error)
        if "int_max_str_digits" in reason:  # Python's advice is for programmers, not the file
            reason = f"a number of more than {sys.get_int_max_str_digits()} digits"
        raise ScenarioError(_clipped(f"{source}: a value YAML cannot read ({reason})")) from None


def _clipped(message: str) -> str:
    """`message`, shortened in the middle to MAX_MESSAGE characters (a value in it may be huge)."""
    if len(message) <= MAX_MESSAGE:
        return message
    return f"{message[: MAX_MESSAGE - 80]} ... {message[-70:]}"


class _DuplicateKey(ValueError):
    pass


def _unique_key_loader():
    """A safe loader (libyaml's parser when PyYAML has it: several times faster on large files)
    that rejects a key given twice in one mapping (yaml keeps the last silently)."""
    import yaml

    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's parser when installed

    class UniqueKeyLoader(base):
        pass

        def construct_mapping(self, node, deep=False):
            # the mapping's own keys: a merge (`<<: *anchor`) may give one of them again, and
            # the own one wins, as YAML means it
            own = [pair for pair in node.value if pair[0].tag != "tag:yaml.org,2002:merge"]
            self.flatten_mapping(node)
            seen = set()
            for key_node, _ in own:
                key = self.construct_object(key_node, deep=deep)
                try:
                    repeated = key in seen
                except TypeError:  # unhashable (a list as a key): yaml's own error says so
                    break
                if repeated:
                    line = key_node.start_mark.line + 1
                    raise _DuplicateKey(f"{key}: given twice (line {line})")
                seen.add(key)
            return super().construct_mapping(node, deep=deep)

    _read_numbers_as_written(UniqueKeyLoader)
    return UniqueKeyLoader


INT_TAG, FLOAT_TAG = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
# Numbers as YAML 1.2 (and every user) reads them, not YAML 1.1's: 2.5e2 and 1e-6 are numbers
# (1.1: strings unless the exponent is signed and a dot comes first), 010 is ten (1.1: octal 8),
# 1:30 is text (1.1: 90, base 60). Octal and hex need their prefix (0o17, 0x1f); digits may be
# grouped with _ as before.
INTEGER = re.compile(r"^[-+]?[0-9][0-9_]*$|^0o[0-7]+$|^0x[0-9a-fA-F]+$")
FLOAT = re.compile(
    r"^[-+]?(\.[0-9][0-9_]*|[0-9][0-9_]*(\.[0-9_]*)?)([eE][-+]?[0-9]+)?$"
    r"|^[-+]?\.(inf|Inf|INF)$|^\.(nan|NaN|NAN)$"
)


def _read_numbers_as_written(loader) -> None:
    """Replaces the loader's YAML 1.1 number resolvers and integer constructor by YAML 1.2's."""
    loader.yaml_implicit_resolvers = {
        first: [(tag, rule) for tag, rule in rules if tag not in (INT_TAG, FLOAT_TAG)]
        for first, rules in loader.yaml_implicit_resolvers.items()
    }
    loader.add_implicit_resolver(INT_TAG, INTEGER, list("-+0123456789"))
    loader.add_implicit_resolver(FLOAT_TAG, FLOAT, list("-+0123456789."))
    loader.add_constructor(INT_TAG, _construct_integer)


def _construct_integer(loader, node) -> int:
    text = loader.construct_scalar(node).replace("_", "")
    if text[:2] in ("0o", "0x"):
        return int(text, 0)
    return int(text, 10)  # a leading zero is a decimal's (010 is ten)


def _folder(name_or_path: str) -> Path:
    """Where the relative paths of the scenario `_read` reads start from: its file's folder, or
    the built-in scenarios' folder."""
    path = Path(name_or_path)
    if _names_a_file(name_or_path):
        return path.resolve().parent
    return Path(str(resources.files(BUILTIN_PACKAGE) / "builtin"))


def source_name(name_or_path: str | Path) -> str:
    """How errors name a scenario given as `name_or_path`: a file's name (`s.yaml`), a
    built-in's file (`table1.yaml`), or the path as given where the name alone says nothing (a
    pipe such as `<(cat s.yaml)`, /dev/fd/63)."""
    name_or_path = str(name_or_path)
    if not _names_a_file(name_or_path):
        return f"{name_or_path}.yaml" if name_or_path in builtin_names() else name_or_path
    path = Path(name_or_path)
    try:
        regular = path.is_file() and not path.is_char_device() and not path.is_fifo()
    except OSError:
        regular = False
    return path.name if regular or not _exists(path) else name_or_path


def scenario_file(name_or_path: str | Path) -> Path | None:
    """The file a --scenario value is read from: the path, or a built-in's own YAML file in the
    installed package (which an output must not overwrite either); None when it names neither."""
    name_or_path = str(name_or_path)
    if _names_a_file(name_or_path):
        return Path(name_or_path)
    if name_or_path in builtin_names():
        return Path(str(resources.files(BUILTIN_PACKAGE) / "builtin" / f"{name_or_path}.yaml"))
    return None


def _read(name_or_path: str) -> tuple[str, str]:
    path = Path(name_or_path)
    if _names_a_file(name_or_path):
        return read_text_file(path, name_or_path), source_name(name_or_path)
    if name_or_path in builtin_names():
        resource = resources.files(BUILTIN_PACKAGE) / "builtin" / f"{name_or_path}.yaml"
        return resource.read_text(), source_name(name_or_path)
    raise ScenarioError(
        _clipped(
            f"{name_or_path}: no such scenario file, and not a built-in "
            f"(built-ins: {', '.join(builtin_names())})"
        )
    )


def read_text_file(path: Path, shown: str, *, limit: int | None = MAX_FILE_BYTES) -> str:
    """The text of a file the user gave: UTF-8, at most `limit` bytes (a scenario file's
    MAX_FILE_BYTES by default; None: any size, for a saved plan's report).

    Raises:
        ScenarioError: one line naming `shown` (the path as given) and what is wrong.
    """
    try:
        with open(path, "rb") as file:
            raw = file.read(-1 if limit is None else limit + 1)
    except OSError as error:
        raise ScenarioError(f"{shown}: cannot read ({error.strerror or error})") from None
    if limit is not None and len(raw) > limit:
        raise ScenarioError(f"{shown}: larger than {limit // 2**10} KiB, not a scenario file")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as error:
        found = raw[error.start : error.start + 2].hex(" ")
        raise ScenarioError(
            f"{shown}: not UTF-8 text (bytes {found} at offset {error.start}); save it as UTF-8"
        ) from None


def _names_a_file(name_or_path: str) -> bool:
    """Whether a --scenario value names a file rather than a built-in: a YAML suffix, or a path
    that exists, unless it is a folder sharing a built-in's name (a run's output folder
    `table1/` does not hide the built-in; a file does, as the user named it)."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        return True
    return _exists(path) and not (name_or_path in builtin_names() and path.is_dir())


def _exists(path: Path) -> bool:
    try:
        return path.exists()
    except (OSError, ValueError):  # a name too long, or with a NUL byte: no such file
        return False


def require_scenario(value, name: str = "scenario") -> None:
    """TypeError naming `name` unless `value` is a Scenario: an API given None or a file name
    would otherwise fail on its first attribute."""
    if not isinstance(value, Scenario):
        raise TypeError(
            f"{name}: expected a Scenario (mission.scenario.loading.load_scenario), got "
            f"{type(value).__name__}"
        )
