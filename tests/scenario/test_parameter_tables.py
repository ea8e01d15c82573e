"""The parameter tables of `docs/method.md` (section 7, the planner's and the simulation's, and
11.1, the arm block's) are the code's defaults: every value a table gives is what a scenario file
that leaves the field out gets, and every field a scenario file can set is in a table. A default
changed in `mission/scenario/types.py` or `planner_block.py` without its table, or a field added
without a row, fails here.

The tables give the planar vehicle's defaults in their value column (the spatial vehicle's, where
they differ, are in the meaning column's words and are checked by the spatial loading tests).
"""

from __future__ import annotations

import dataclasses
import math
import re

import pytest

from mission.scenario.loading import _parse_yaml, parse_scenario
from tests.cli_helpers import ROOT
from tests.scenario.test_loading import MINIMAL_YAML, field_value

METHOD = ROOT / "docs" / "method.md"
# a table row whose first cell names scenario fields: "| solver.tol, acceptable_tol | 1e-5, 1e-3 |"
ROW = re.compile(r"^\| ([a-z_]+\.[A-Za-z_.]+(?:, [A-Za-z_.]+)*) \| (.+?) \| .+\|$", re.M)
# the layout itself, which every file gives (section 3.2), not a default
LAYOUT = {"name", "vehicle", "start.position", "tasks", "obstacles"}


def table_rows() -> list[tuple[str, str]]:
    """(field, the value's text) of every parameter row; "solver.tol, acceptable_tol" with
    "1e-5, 1e-3" gives two, the second field in the first one's block, and one value for
    several fields is each one's ("null (scaled to the body)")."""
    rows = []
    for names, values in ROW.findall(METHOD.read_text(encoding="utf-8")):
        fields = names.split(", ")
        block = fields[0].rsplit(".", 1)[0]
        fields = [f if "." in f else f"{block}.{f}" for f in fields]
        texts = _top_level_items(values) if len(fields) > 1 else [values]
        texts = texts * len(fields) if len(texts) == 1 else texts
        assert len(texts) == len(fields), f"{names}: {len(fields)} fields, values {values!r}"
        rows += zip(fields, texts)
    return rows


def _top_level_items(text: str) -> list[str]:
    """ "[-3, 3], [-1.5, 1.5]" -> ["[-3, 3]", "[-1.5, 1.5]"]: commas outside brackets."""
    items, depth, current = [], 0, ""
    for char in text:
        depth += (char in "[{") - (char in "]}")
        if char == "," and depth == 0:
            items.append(current.strip())
            current = ""
        else:
            current += char
    return [*items, current.strip()]


def documented_value(text: str):
    """The value a cell states, read as a scenario file's value is ("[160, -160, 160]", "null",
    "false", "{}", "ga", "1e-3"), a note in parentheses after it dropped ("null (scaled to the
    body)")."""
    return _parse_yaml(re.sub(r"\s+\(.*\)$", "", text), "docs/method.md")


def default_value(scenario, field: str):
    value = field_value(scenario, tuple(field.split(".")))
    return list(value) if isinstance(value, tuple) else value


def same(documented, actual) -> bool:
    if isinstance(documented, list) and isinstance(actual, list):
        return len(documented) == len(actual) and all(map(same, documented, actual))
    numbers = (int, float)
    if isinstance(documented, numbers) and isinstance(actual, numbers):
        both_bool = isinstance(documented, bool) == isinstance(actual, bool)
        return both_bool and math.isclose(documented, actual, rel_tol=1e-12, abs_tol=1e-15)
    return documented == actual


def scenario_fields(value, prefix: str = "") -> set[str]:
    """The dotted names of the scenario's settable fields (a block's fields, not the block)."""
    fields = set()
    for field in dataclasses.fields(value):
        name = f"{prefix}{field.name}"
        inner = getattr(value, field.name)
        if dataclasses.is_dataclass(inner) and not isinstance(inner, type):
            fields |= scenario_fields(inner, f"{name}.")
        else:
            fields.add(name)
    return fields


ROWS = table_rows()  # read once, for the parametrisation and the tests


@pytest.fixture(scope="module")
def default_scenario():
    return parse_scenario(MINIMAL_YAML)


def test_the_tables_hold_every_field_once():
    fields = [field for field, _ in ROWS]
    assert len(fields) > 80  # the three tables were found
    assert len(fields) == len(set(fields)), sorted(f for f in fields if fields.count(f) > 1)


@pytest.mark.parametrize("field, text", ROWS, ids=[field for field, _ in ROWS])
def test_every_documented_default_is_the_codes(default_scenario, field, text):
    documented = documented_value(text)
    actual = default_value(default_scenario, field)
    assert same(documented, actual), f"docs/method.md gives {field} = {text}, the code {actual!r}"


def test_every_field_a_scenario_can_set_has_a_row(default_scenario):
    documented = {field for field, _ in ROWS}
    missing = scenario_fields(default_scenario) - documented - LAYOUT
    assert not missing, f"fields without a row in docs/method.md's tables: {sorted(missing)}"
