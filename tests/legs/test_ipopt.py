"""IPOPT as the leg solver runs it (mission/legs/ipopt.py): the scenario's solver block reaches it."""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest
from pydrake.solvers import MathematicalProgram

from mission.legs.ipopt import ipopt_options, make_ipopt, run_ipopt, status_name
from mission.scenario.types import Solver
from mission.scenario.validation import AUG_SOLVERS, MU_STRATEGIES


def test_the_solver_blocks_ipopt_fields_reach_ipopt():
    """A user's solver block, not IPOPT's defaults, is what the leg solves with."""
    solver = Solver(
        tol=2e-6,
        acceptable_iter=4,
        max_iter=77,
        mu_strategy="adaptive",
        spral_nemin=8,
        limited_memory_max_history=3,
        limited_memory_aug_solver="sherman-morrison",
    )
    ipopt = make_ipopt()
    options = ipopt_options(ipopt, solver).options[ipopt.solver_id().name()]
    for field in (
        "tol",
        "acceptable_iter",
        "max_iter",
        "mu_strategy",
        "spral_nemin",
        "limited_memory_max_history",
        "limited_memory_aug_solver",
    ):
        assert options[field] == getattr(solver, field), field
    assert options["constr_viol_tol"] == solver.constraint_tol


def _curved_program() -> MathematicalProgram:
    """min (x - 1)^2 + (y - 2)^2 on the unit disc, the disc as a callback (limited-memory
    Hessian, as a leg's residuals are): the optimum is (1, 2) / sqrt(5)."""
    prog = MathematicalProgram()
    z = prog.NewContinuousVariables(2, "z")
    prog.AddQuadraticCost((z[0] - 1) ** 2 + (z[1] - 2) ** 2)
    prog.AddConstraint(lambda v: [1 - v[0] ** 2 - v[1] ** 2], [0.0], [np.inf], z)
    prog.SetInitialGuess(z, [0.1, 0.1])
    return prog


@pytest.mark.parametrize("aug_solver", AUG_SOLVERS)
@pytest.mark.parametrize("mu_strategy", MU_STRATEGIES)
def test_every_value_the_scenario_accepts_ipopt_accepts(aug_solver, mu_strategy):
    """Validation lets these values through, so this IPOPT build must solve with each of them
    (an option value IPOPT rejects would fail every leg with an option error)."""
    solver = dataclasses.replace(
        Solver(), limited_memory_aug_solver=aug_solver, mu_strategy=mu_strategy
    )
    ipopt = make_ipopt()
    prog = _curved_program()
    result, iterations = run_ipopt(ipopt, prog, solver)
    assert result.is_success(), status_name(result)
    assert iterations > 0
    np.testing.assert_allclose(
        result.GetSolution(prog.decision_variables()), np.array([1.0, 2.0]) / np.sqrt(5), atol=1e-4
    )


@pytest.mark.parametrize("in_memory", [True, False], ids=["in-memory file", "temporary folder"])
def test_the_iterations_are_read_with_or_without_an_in_memory_file(in_memory, monkeypatch):
    """The iteration count comes back through IPOPT's output file both where the file is an
    in-memory one (Linux) and where it is a temporary folder's (elsewhere)."""
    if not in_memory:
        monkeypatch.delattr(os, "memfd_create", raising=False)
    elif not hasattr(os, "memfd_create"):
        pytest.skip("no in-memory files on this system")
    prog = _curved_program()
    result, iterations = run_ipopt(make_ipopt(), prog, Solver())
    assert result.is_success(), status_name(result)
    assert iterations > 0
