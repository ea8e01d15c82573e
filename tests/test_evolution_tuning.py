"""The tuning harness (benchmarks/evolution_tuning.py, docs/method.md 13.4 and 13.7): its summary
and its JSON for the runs a user makes without a tensor reference."""

from __future__ import annotations

import importlib
import json
import sys

import pytest

from tests.cli_helpers import ROOT


@pytest.fixture(scope="module")
def tuning():
    sys.path.insert(0, str(ROOT / "benchmarks"))  # the harness imports its sibling `campaign`
    try:
        yield importlib.import_module("evolution_tuning")
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))


def _row(label: str, reward: float, solves: int, tensor: float | None, chains: int) -> dict:
    return {
        "label": label,
        "tensor": {"fine_reward": tensor, "solves": chains},
        "fine_reward": reward,
        "solves": solves,
        "reward_fraction": reward / tensor if tensor else None,
        "solves_fraction": solves / chains,
    }


def test_a_run_without_tensors_summarises_its_built_in_scenarios(tuning):
    """`--no-tensor --scenarios debris3d`: the scenario's line gives its reward and solves (it
    divided by the missing tensor reward, after every layout had run)."""
    data = {
        "overrides": {},
        "rows": [
            _row("seed 300", 127.053, 21, None, 400),
            _row("seed 301", 135.273, 52, None, 400),
            _row("debris3d", 235.315, 70, None, 820),
        ],
    }
    text = tuning.summary(data)
    assert "random layouts (2): solves / the tensor's chains median 9.1 %" in text
    assert "debris3d: reward 235.315, solves 70" in text


def test_a_run_with_tensors_gives_each_scenario_against_its_tensor(tuning):
    data = {"overrides": {}, "rows": [_row("table1", 449.196, 54, 408.852, 827)]}
    assert "table1: reward 449.196 (109.87 % of the tensor's 408.852), solves 54 (6.5 %)" in (
        tuning.summary(data)
    )


def test_the_json_is_written_before_the_summary(tuning, tmp_path, monkeypatch):
    """The runs are the expensive part: a summary that fails must not lose them."""
    data = {"overrides": {}, "rows": [_row("seed 0", 288.559, 31, 289.735, 827)]}
    monkeypatch.setattr(tuning, "run", lambda args, scenarios: data)

    def failing_summary(data):
        raise RuntimeError("summary")

    monkeypatch.setattr(tuning, "summary", failing_summary)
    out = tmp_path / "tuning.json"
    with pytest.raises(RuntimeError, match="summary"):
        tuning.main(["--store", str(tmp_path / "store"), "--seeds", "0", "--json", str(out)])
    assert json.loads(out.read_text(encoding="utf-8")) == data
