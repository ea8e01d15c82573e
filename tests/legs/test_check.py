"""The independent check (mission.legs.check) and the refinement it drives (mission.legs.solver).

The check shares no code with the solver's transcriptions or constraints: it integrates the
vehicle's own MultibodyPlant under the leg's first-order-hold inputs. Here, for both vehicles:
a solved leg passes it from its plain record; a leg with 5 % more thrust, a moved target or a
shortened duration fails it, and so do velocities the plant does not fly; its RK4 is converged
far below the tolerances; a leg on too coarse a mesh is refined until it passes, and with no
refinement allowed it is reported failed with the check's finding, never returned as a success.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mission.legs.check import CHECK_REVISION, LegChecker, check_leg
from mission.legs.integration import integrate_foh
from mission.legs.solver import CHECK_FAILED, TransferSolver
from mission.scenario.loading import load_scenario

TASK = {"table1": 5, "debris3d": 6}  # short legs: 0 -> 5 (table1), 0 -> 6 (debris3d)


@pytest.fixture(scope="module", params=["table1", "debris3d"])
def solved(request):
    """(scenario, checker, leg, start) of one solved leg per vehicle, asked from the scenario's
    start state."""
    scenario = load_scenario(request.param)
    solver = TransferSolver(scenario)
    start = solver.start_state()
    leg = solver.solve(start, scenario.task(TASK[scenario.name]).position)
    assert leg.success, leg.status
    return scenario, solver.checker, leg, start


def test_a_solved_leg_passes_from_its_record(solved):
    scenario, checker, leg, start = solved  # the scenario's start, not the leg's first sample
    target = scenario.task(TASK[scenario.name]).position
    assert check_leg(scenario.to_dict(), leg.to_dict(), start, target, checker) == []
    assert leg.check["passed"] and leg.check["failures"] == []
    assert leg.check["position_error"] <= scenario.solver.check_position_tol
    assert leg.check["attitude_error"] <= scenario.solver.check_attitude_tol
    cone = scenario.capture.cone_half_angle_deg
    assert leg.check["arrival_cone_deg"] <= cone + 0.5


def test_the_check_fails_perturbed_legs(solved):
    """The check can fail: 5 % more thrust, a moved target, a shortened duration, another start."""
    scenario, checker, leg, _ = solved
    plain, record = scenario.to_dict(), leg.to_dict()
    target = np.asarray(scenario.task(TASK[scenario.name]).position, float)
    stronger = dict(record, u=(np.asarray(record["u"]) * 1.05).tolist())
    failures = check_leg(plain, stronger, leg.start_state, target, checker)
    assert any("integrated" in f for f in failures), failures
    moved = check_leg(plain, record, leg.start_state, target + 0.05, checker)
    assert any("capture distance" in f or "line of sight" in f for f in moved), moved
    faster = dict(record, t=(np.asarray(record["t"]) * 0.98).tolist())
    assert check_leg(plain, faster, leg.start_state, target, checker) != []
    elsewhere = np.array(leg.start_state, float)
    elsewhere[0] += 0.01  # asked from 1 cm away: the leg is not that start's
    away = check_leg(plain, record, elsewhere, target, checker)
    assert "the first sample is not the start state" in away, away


def test_a_path_that_diverges_fails_the_check_and_is_refined_first(solved):
    """Inputs the plant cannot follow with a finite state (a model whose composite inertia is
    tiny about an axis, on a user's spacecraft, stopped the run with Drake's C++ failure on the
    non-finite state): the check fails the leg, naming the time, and every figure stored is
    None (JSON has no infinity); the intervals that diverge are the ones refinement splits."""
    scenario, checker, leg, start = solved
    record = leg.to_dict()
    u = np.asarray(record["u"], float)
    middle = len(u) // 2
    u[middle] *= 1e300  # one sample: the two intervals on either side of it diverge
    blown = dict(record, u=u.tolist())
    check = checker.check(blown, start, scenario.task(TASK[scenario.name]).position)
    assert not check.passed and check.failures[0].startswith("the plant's integration diverged")
    assert {check.to_dict()[name] for name in ("position_error", "flown_clearance")} == {None}
    defects = checker.local_defects(record["t"], record["q"], record["v"], u)
    assert np.flatnonzero(np.isinf(defects)).tolist() == [middle - 1, middle]


def test_velocities_the_plant_does_not_fly_fail_the_check(solved):
    """A planned velocity (or rate) 2e-3 off the flown one fails the check though every position
    and attitude holds: a leg's velocities are the plant's too, so its arrival is at rest."""
    scenario, checker, leg, _ = solved
    plain, record = scenario.to_dict(), leg.to_dict()
    target = np.asarray(scenario.task(TASK[scenario.name]).position, float)
    assert leg.check["velocity_error"] <= checker.tol_velocity == 1e-3  # m/s, 1e-3 m per 1 s
    assert leg.check["rate_error"] <= checker.tol_rate == 1e-3
    assert leg.check["revision"] == CHECK_REVISION == 3
    for k, axis in ((len(leg.t) // 2, 0), (len(leg.t) // 2, -1)):
        v = np.array(record["v"])
        v[k, axis] += 2e-3
        failures = check_leg(plain, dict(record, v=v.tolist()), leg.start_state, target, checker)
        kind = "velocities" if axis == 0 else "attitude rates"
        assert [f for f in failures if f.startswith(f"integrated {kind} differ")], failures
        assert not [f for f in failures if "positions" in f or "attitudes " in f], failures


def flown_over_one_interval(start, accelerations):
    """(checker, record, samples) of table1's plant flown from `start` over one 5 s interval
    under the first-order-hold inputs that give it `accelerations` (2 samples x [x, y, theta]),
    its samples the plant's own: a record whose only fault lies between its two samples."""
    checker = LegChecker(load_scenario("table1").to_dict())
    derivatives = checker.plant.derivatives
    per_input = [derivatives(start, unit)[3 + i] for i, unit in enumerate(np.eye(3))]  # 1/m, 1/Izz
    u = np.asarray(accelerations, float) / per_input
    t = np.array([0.0, 5.0])
    samples = integrate_foh(derivatives, t, start, u)[0]
    record = {
        **{"t": t.tolist(), "q": samples[:, :3].tolist(), "v": samples[:, 3:].tolist()},
        **{"u": u.tolist(), "toa": 5.0, "cost": 0.0, "reward": 0.0, "success": False},
    }
    return checker, record, samples


def test_a_path_that_crosses_a_bound_between_its_samples_fails_the_check():
    """Samples inside the workspace, the plant between them 52 mm beyond it: a planar body 1 cm
    below the y bound (1.5 m less the 0.15 m body radius) rising at 5 cm/s and braked at 2 cm/s^2
    over one 5 s interval tops out 6.25 cm higher and is back at 1.34 m at the next sample. (A
    stored table1 leg along the wall did so by 72 mm before the check looked between samples.)"""
    start = np.array([0.0, 1.34, 0.0, 0.0, 0.05, 0.0])
    checker, record, samples = flown_over_one_interval(start, [[0.0, -0.02, 0.0]] * 2)
    assert np.allclose(samples[:, 1], 1.34) and samples[1, 4] == pytest.approx(-0.05)
    failures = checker.check(record, start, [1.0, 1.0]).failures
    crossing = [f for f in failures if f.startswith("integrated path leaves the workspace")]
    assert crossing == ["integrated path leaves the workspace less the body radius by 5.25e-02 m"]
    assert not [f for f in failures if f.startswith("y leaves")], failures  # the samples hold it


def test_a_turn_over_the_rate_bound_between_its_samples_fails_the_check():
    """A turn at 0.49 rad/s, spun up and back by a torque ramp over one 5 s interval, is at 0.49
    rad/s at both samples and 0.515 rad/s between them, over the 0.5 rad/s bound."""
    start = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.49])
    ramp = [[0.0, 0.0, 0.02], [0.0, 0.0, -0.02]]  # rad/s^2
    checker, record, samples = flown_over_one_interval(start, ramp)
    assert np.allclose(samples[:, 5], 0.49)
    failures = checker.check(record, start, [1.0, 1.0]).failures
    crossing = [f for f in failures if f.startswith("integrated path exceeds")]
    assert crossing == ["integrated path exceeds the rate bound by 1.50e-02 rad/s"], failures
    assert not [f for f in failures if f.startswith("rate ")], failures  # the samples hold it


def test_the_integration_is_converged(solved):
    """RK4 in steps of at most SUBSTEP against steps eight times shorter."""
    _, checker, leg, _ = solved
    derivatives = checker.plant.derivatives
    coarse = integrate_foh(derivatives, leg.t, leg.start_state, leg.u)[0]
    fine = integrate_foh(derivatives, leg.t, leg.start_state, leg.u, substep=0.0625)[0]
    assert np.abs(coarse - fine).max() < 1e-3 * min(checker.tol_position, checker.tol_attitude)


def coarse(scenario, **solver):
    return scenario.replace(solver=dataclasses.replace(scenario.solver, knots=7, **solver))


def test_a_leg_on_a_coarse_mesh_is_refined_until_it_passes():
    """Seven Hermite-Simpson knots miss the spatial plant on 0 -> 6 by 2e-3 rad: refined where its
    defect is largest, the leg passes with more knots (unequally spaced)."""
    scenario = coarse(load_scenario("debris3d"))
    solver = TransferSolver(scenario)
    leg = solver.solve(solver.start_state(), scenario.task(6).position)
    assert leg.success and leg.refinements >= 1, leg.status
    assert len(leg.t) > 7 and np.ptp(np.diff(leg.t)) > 1e-6
    assert leg.check["passed"] and leg.check["attitude_error"] <= 1e-3
    plain = scenario.to_dict()
    assert check_leg(plain, leg.to_dict(), leg.start_state, scenario.task(6).position) == []


def test_a_leg_that_keeps_missing_is_reported_failed():
    scenario = coarse(load_scenario("debris3d"), refinements=0, attempts=1)
    solver = TransferSolver(scenario)
    leg = solver.solve(solver.start_state(), scenario.task(6).position)
    assert not leg.success and leg.reward == 0.0
    assert leg.status.startswith(f"{CHECK_FAILED}: integrated attitudes differ"), leg.status
    assert leg.check["passed"] is False and leg.check["attitude_error"] > 1e-3


def test_the_checker_needs_only_plain_data():
    plain = load_scenario("debris3d").to_dict()
    checker = LegChecker(plain)
    assert checker.plant.dims == 3 and checker.plant.n == 6
    assert (checker.tol_position, checker.tol_attitude) == (1e-3, 1e-3)
