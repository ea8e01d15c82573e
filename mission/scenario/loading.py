"""Reading scenarios: built-in names or YAML files, into the typed dataclasses of
`mission.scenario.types` (with the vehicle's defaults under the file's values), validated once.

Every error is a `ScenarioError`, one line naming the file, the field and the value, whatever
the file holds: bytes that are not UTF-8, binary data, an empty file, one over MAX_FILE_BYTES,
YAML nested too deeply, or a value too long to print (clipped to MAX_MESSAGE characters).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from mission.errors import ScenarioError
from mission.scenario.schema import SchemaError, from_plain
from mission.scenario.types import VEHICLE_DEFAULTS, Scenario
from mission.scenario.validation import validate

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
    text, source = _read(str(name_or_path))
    return parse_scenario(text, source=source)


def parse_scenario(text: str, *, source: str = "<string>") -> Scenario:
    """The validated Scenario of YAML `text`; errors name `source`.

    Raises:
        ScenarioError: one line (values in it clipped to MAX_MESSAGE characters).
    """
    data = _parse_yaml(text, source)
    if data is None:
        raise ScenarioError(f"{source}: empty (no scenario fields)")
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: expected a mapping of scenario fields at the top level")
    try:
        scenario = from_plain(Scenario, with_vehicle_defaults(data))
        validate(scenario, source=source)
    except SchemaError as error:
        raise ScenarioError(_clipped(f"{source}: {error}")) from None
    except ScenarioError as error:
        raise ScenarioError(_clipped(str(error))) from None
    return scenario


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
        raise ScenarioError(_clipped(f"{source}: a value YAML cannot read ({error})")) from None


def _clipped(message: str) -> str:
    """`message`, shortened in the middle to MAX_MESSAGE characters (a value in it may be huge)."""
    if len(message) <= MAX_MESSAGE:
        return message
    return f"{message[: MAX_MESSAGE - 80]} ... {message[-70:]}"


def with_vehicle_defaults(data: dict) -> dict:
    """`data` over the VEHICLE_DEFAULTS of its vehicle (nested mappings merged, data winning)."""
    defaults = VEHICLE_DEFAULTS.get(data.get("vehicle"), {})
    return _merge(defaults, data)


def _merge(base: dict, top: dict) -> dict:
    merged = dict(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            merged[key] = _merge(base[key], value)
        else:
            merged[key] = value
    return merged


class _DuplicateKey(ValueError):
    pass


def _unique_key_loader():
    """A safe loader (libyaml's parser when PyYAML has it: several times faster on large files)
    that rejects a key given twice in one mapping (yaml keeps the last silently)."""
    import yaml

    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's parser when installed

    class UniqueKeyLoader(base):
        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value:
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

    return UniqueKeyLoader


def _read(name_or_path: str) -> tuple[str, str]:
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or _exists(path):
        return read_text_file(path, name_or_path), path.name
    if name_or_path in builtin_names():
        resource = resources.files(BUILTIN_PACKAGE) / "builtin" / f"{name_or_path}.yaml"
        return resource.read_text(), f"{name_or_path}.yaml"
    raise ScenarioError(
        _clipped(
            f"{name_or_path}: no such scenario file, and not a built-in "
            f"(built-ins: {', '.join(builtin_names())})"
        )
    )


def read_text_file(path: Path, shown: str) -> str:
    """The text of a scenario file: at most MAX_FILE_BYTES, UTF-8.

    Raises:
        ScenarioError: one line naming `shown` (the path as given) and what is wrong.
    """
    try:
        with open(path, "rb") as file:
            raw = file.read(MAX_FILE_BYTES + 1)
    except OSError as error:
        raise ScenarioError(f"{shown}: cannot read ({error.strerror or error})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(
            f"{shown}: larger than {MAX_FILE_BYTES // 2**10} KiB, not a scenario file"
        )
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as error:
        found = raw[error.start : error.start + 2].hex(" ")
        raise ScenarioError(
            f"{shown}: not UTF-8 text (bytes {found} at offset {error.start}); save it as UTF-8"
        ) from None


def _exists(path: Path) -> bool:
    try:
        return path.exists()
    except (OSError, ValueError):  # a name too long, or with a NUL byte: no such file
        return False
