"""Plain data (from YAML or JSON) to typed dataclasses and back, with field paths in every error.

Drake's `yaml_load_typed` does the same conversion but its messages do not say where the bad value
is (`invalid literal for int()`), which a user editing a 60-line scenario needs; this small
converter keeps the same schema-from-dataclass idea and names the field, e.g. `tasks[2].id`.
"""

from __future__ import annotations

import dataclasses
import types
import typing

from mission.number_kinds import is_integer, is_number


class SchemaError(ValueError):
    """Plain data does not fit the dataclass schema; the message starts with the field path."""


def from_plain(cls: type, data, path: str = ""):
    """Builds `cls` (a dataclass, list[...], dict[str, ...], float, int, str or bool) from plain data.

    Unknown keys, missing required fields and wrong types raise SchemaError naming the field.
    """
    origin = typing.get_origin(cls)
    if isinstance(cls, types.UnionType) or origin is typing.Union:
        return _union_from_plain(cls, data, path)
    if dataclasses.is_dataclass(cls):
        return _dataclass_from_plain(cls, data, path)
    if origin is dict:
        return _dict_from_plain(cls, data, path)
    if origin is list:
        (item_type,) = typing.get_args(cls)
        if not isinstance(data, list):
            raise SchemaError(f"{path or '<top>'}: expected a list, got {_describe(data)}")
        return [from_plain(item_type, item, f"{path}[{i}]") for i, item in enumerate(data)]
    if cls is float:
        if not is_number(data):
            raise SchemaError(f"{path}: expected a number, got {_describe(data)}")
        try:
            return float(data)
        except OverflowError:  # an integer of hundreds of digits
            digits = len(str(abs(data)))
            raise SchemaError(f"{path}: an integer of {digits} digits is too large") from None
    if cls is int:
        if not is_integer(data):
            raise SchemaError(f"{path}: expected an integer, got {_describe(data)}")
        return data
    if cls is str:
        if not isinstance(data, str):
            raise SchemaError(f"{path}: expected a string, got {_describe(data)}")
        return data
    if cls is bool:
        if not isinstance(data, bool):
            raise SchemaError(f"{path}: expected true or false, got {_describe(data)}")
        return data
    raise TypeError(f"unsupported schema type {cls!r} at {path}")


def _refuse_unknown(cls: type, names, path: str) -> None:
    """SchemaError naming the first of `names` that is no field of the dataclass `cls`."""
    fields = [f.name for f in dataclasses.fields(cls)]
    unknown = [name for name in names if name not in fields]
    if unknown:
        where = f"{path}." if path else ""
        raise SchemaError(
            f"{where}{unknown[0]}: unknown field (expected one of {', '.join(fields)})"
        )


def _dataclass_from_plain(cls: type, data, path: str):
    if not isinstance(data, dict):
        raise SchemaError(f"{path or '<top>'}: expected a mapping, got {_describe(data)}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    _refuse_unknown(cls, data, path)
    values = {}
    for name, f in fields.items():
        sub_path = f"{path}.{name}" if path else name
        if name in data:
            values[name] = from_plain(hints[name], data[name], sub_path)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise SchemaError(f"{sub_path}: required field is missing")
    return cls(**values)


def _dict_from_plain(cls, data, path: str) -> dict:
    """dict[str, X]: a mapping with string keys, each value an X (its path `path.key`)."""
    key_type, value_type = typing.get_args(cls)
    if key_type is not str:
        raise TypeError(f"unsupported schema type {cls!r} at {path}: keys must be str")
    if not isinstance(data, dict):
        raise SchemaError(f"{path}: expected a mapping, got {_describe(data)}")
    result = {}
    for key, value in data.items():
        if not isinstance(key, str):
            raise SchemaError(f"{path}: keys must be strings, got {key!r}")
        result[key] = from_plain(value_type, value, f"{path}.{key}")
    return result


def _union_from_plain(cls, data, path: str):
    """`X | None` takes None (YAML `null`) or an X; `X | Y` the first alternative that fits."""
    options = typing.get_args(cls)
    if data is None:
        if type(None) in options:
            return None
        raise SchemaError(f"{path}: must not be null")
    errors = []
    for option in (o for o in options if o is not type(None)):
        try:
            return from_plain(option, data, path)
        except SchemaError as error:
            errors.append(error)
    if len(errors) == 1:
        raise errors[0]
    names = " or ".join(_type_name(o) for o in options if o is not type(None))
    raise SchemaError(f"{path}: expected {names}, got {_describe(data)}")


def _type_name(hint) -> str:
    if typing.get_origin(hint) is list:
        item = typing.get_args(hint)[0]
        plural = {float: "numbers", int: "integers", str: "strings", bool: "trues or falses"}
        return f"a list of {plural.get(item) or _type_name(item) + 's'}"
    if typing.get_origin(hint) is dict:
        return "a mapping"
    return {float: "a number", int: "an integer", str: "a string", bool: "true or false"}.get(
        hint, getattr(hint, "__name__", str(hint))
    )


def _describe(value) -> str:
    if isinstance(value, (dict, list)):
        return type(value).__name__
    return f"{value!r}"


def to_plain(value):
    """Dataclasses (nested), lists and scalars to plain dicts and lists for JSON or YAML; NumPy
    arrays and scalars (a position given as an array in Python) as lists and numbers."""
    if dataclasses.is_dataclass(value):
        return {f.name: to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    if isinstance(value, dict):
        return {key: to_plain(v) for key, v in value.items()}
    if hasattr(value, "tolist") and type(value).__module__ == "numpy":
        return to_plain(value.tolist())
    return value


def merge_plain(base: dict, top: dict) -> dict:
    """`top` over `base`, nested mappings merged, `top` winning."""
    merged = dict(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            merged[key] = merge_plain(base[key], value)
        else:
            merged[key] = value
    return merged


def with_blocks_replaced(instance, changes: dict) -> dict:
    """`changes` of a dataclass's fields, with each dict given for a field that is itself a
    dataclass (a block) made that block with the dict's fields replaced (a partial change).

    Raises:
        SchemaError: a dict naming a field the block lacks.
    """
    changes = dict(changes)
    _refuse_unknown(type(instance), changes, "")
    for name, value in changes.items():
        block = getattr(instance, name, None)
        if isinstance(value, dict) and dataclasses.is_dataclass(block):
            _refuse_unknown(type(block), value, name)
            changes[name] = dataclasses.replace(block, **value)
    return changes


def replaced(instance, changes: dict):
    """A copy of the dataclass `instance` with `changes` (blocks given as dicts changed field by
    field: `with_blocks_replaced`), read back through the schema, so its types are checked as
    plain data's are.

    Raises:
        SchemaError: a value of the wrong type, or a field the dataclass or a block lacks.
    """
    copy = dataclasses.replace(instance, **with_blocks_replaced(instance, changes))
    return from_plain(type(instance), to_plain(copy))
