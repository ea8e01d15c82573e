"""Whatever bytes a scenario file holds, loading it gives one line naming the file (a
ScenarioError; `mission` prints it and exits 2), never a traceback."""

from __future__ import annotations

import pytest

from mission.errors import ScenarioError
from mission.scenario.loading import MAX_FILE_BYTES, MAX_MESSAGE, load_scenario
from tests.cli_helpers import ROOT, run_mission

TABLE1 = (ROOT / "mission" / "scenario" / "builtin" / "table1.yaml").read_bytes()

CASES = {  # name: (the file's bytes, words of the error after "<file>: ")
    "UTF-16 (ff fe)": (b"\xff\xfe" + TABLE1.decode().encode("utf-16-le"), "not UTF-8 text (bytes ff fe at offset 0)"),
    "Latin-1": ("name: Sträfling\n".encode("latin-1"), "not UTF-8 text (bytes e4 66 at offset 9)"),
    "binary": (bytes(range(256)), "not UTF-8 text"),
    "NUL bytes": (b"name: a\x00b\n", "not a text file (control character 0x00"),
    "control character": (TABLE1.replace(b"table1", b"tab\x01le1"), "control character 0x01"),
    "empty": (b"", "empty (no scenario fields)"),
    "comments only": (b"# nothing here\n\n", "empty (no scenario fields)"),
    "a scalar": (b"42\n", "expected a mapping of scenario fields"),
    "truncated": (TABLE1[: TABLE1.index(b"{id: 3") + 10], "not valid YAML"),
    "deeply nested": (b"[" * 100_000, "nest"),  # libyaml's "nesting depth", or RecursionError
    "unhashable key": (b"? [1, 2]\n: 3\n", "not valid YAML (line 1: found unhashable key)"),
    "over the size limit": (b"#" * (MAX_FILE_BYTES + 1), "larger than 256 KiB"),
    "a huge line": (TABLE1.replace(b"name: table1", b"name: [" + b"1, " * 80_000 + b"1]"), "name: expected a string, got list"),
    "a huge number": (TABLE1.replace(b"order: 2", b"order: " + b"9" * 200_000), "a value YAML cannot read"),
    "an impossible date": (TABLE1.replace(b"name: table1", b"name: 2024-13-45"), "a value YAML cannot read"),
}  # fmt: skip


@pytest.mark.parametrize("case", CASES, ids=str)
def test_any_bytes_give_one_line_naming_the_file(tmp_path, case):
    data, words = CASES[case]
    path = tmp_path / "bad.yaml"
    path.write_bytes(data)
    with pytest.raises(ScenarioError) as raised:
        load_scenario(str(path))
    message = str(raised.value)
    assert message.startswith(f"{path}: ") or message.startswith("bad.yaml: "), message
    assert words in message, message
    assert "\n" not in message and len(message) <= MAX_MESSAGE


def test_a_utf8_byte_order_mark_is_fine(tmp_path):
    path = tmp_path / "bom.yaml"
    path.write_bytes(b"\xef\xbb\xbf" + TABLE1)
    assert load_scenario(str(path)).to_dict() == load_scenario("table1").to_dict()


@pytest.mark.parametrize("name", ["a\x00b", "x" * 5000])
def test_a_name_no_file_can_have_is_not_a_builtin(name):
    with pytest.raises(ScenarioError, match="not a built-in"):
        load_scenario(name)


def test_cli_prints_one_line_and_exits_2_for_bytes_that_are_not_utf8(tmp_path):
    (tmp_path / "utf16.yaml").write_bytes(CASES["UTF-16 (ff fe)"][0])
    result = run_mission("plan", "--scenario", "utf16.yaml", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr == (
        "mission: error: utf16.yaml: not UTF-8 text (bytes ff fe at offset 0); save it as UTF-8\n"
    )


def test_a_scenario_read_from_a_pipe_is_named_by_its_path(tmp_path):
    """`--scenario <(cat s.yaml)` reads /dev/fd/63: its name alone ("63") would say nothing."""
    import os
    import threading

    fifo = tmp_path / "scenario_pipe"
    os.mkfifo(fifo)
    writer = threading.Thread(target=fifo.write_bytes, args=(b"name: x\ntasks: 3\n",))
    writer.start()
    try:
        with pytest.raises(ScenarioError) as raised:
            load_scenario(str(fifo))
    finally:
        writer.join(timeout=10)
    assert str(raised.value).startswith(f"{fifo}: vehicle: "), raised.value
