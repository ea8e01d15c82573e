"""Initial guesses (mission.legs.guess.make_guess): where they start and end, their time grid, their
dynamic consistency and their detours.

What guess.py promises, checked for both vehicles on several targets and retry variants:
- the guess starts exactly at x0 (its velocity too) and ends at rest at the vehicle's capture pose
  of the target: ||r_ct|| = d_cap with the line of sight on the body axis;
- the knots are equally spaced over a duration within the bounds (clipped to them);
- u is the vehicle's inverse dynamics of the knots' q, v and q'' of the C2 spline through them,
  so the guess satisfies the transcription's Hermite-Simpson defects exactly (planar: all of them;
  spatial: the kinematic ones; the inverse-dynamics rows only at the knots);
- the path stays out of the keep-out zones, and the detour variants side = +1 / -1 pass a
  blocking obstacle on opposite sides (+1 on the left in the plane).
"""

from __future__ import annotations

import numpy as np
import pytest

from mission.legs.guess import make_guess
from mission.legs.residuals import clearance_ratios, hermite_positions
from mission.legs.solver import TransferSolver
from mission.legs.transcriptions.base import HermiteSamples
from mission.legs.transcriptions.hermite_simpson import HermiteSimpson
from mission.legs.transcriptions.mesh import Mesh
from mission.scenario.loading import load_scenario

KNOTS = 25
ROUNDING = 1e-12  # relative
VARIANTS = [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)]  # (side, turn), as the solver retries


@pytest.fixture(scope="module", params=["table1", "debris3d"])
def setting(request):
    """(scenario, solver, keep-out circles or spheres)."""
    scenario = load_scenario(request.param)
    solver = TransferSolver(scenario)
    circles = [
        (np.asarray(o.center, float), scenario.keep_out_radius(o)) for o in scenario.obstacles
    ]
    return scenario, solver, circles


def guess_for(setting, task_id, *, x0=None, side=0, turn=0, duration_bounds=None):
    scenario, solver, circles = setting
    vehicle = solver.vehicle
    x0 = vehicle.rest_state(scenario.start.position, scenario.start.attitude) if x0 is None else x0
    return make_guess(
        vehicle,
        x0,
        scenario.task(task_id).position,
        circles,
        knots=KNOTS,
        time_weight=scenario.cost.time_weight,
        duration_bounds=duration_bounds or scenario.bounds.duration,
        side=side,
        turn=turn,
    )


def moving_start(setting):
    """The scenario's start with a velocity (a leg that follows a capture not yet at rest)."""
    scenario, solver, _ = setting
    vehicle = solver.vehicle
    x0 = vehicle.rest_state(scenario.start.position, scenario.start.attitude)
    x0[vehicle.num_positions :] = np.linspace(-0.02, 0.03, vehicle.num_velocities)
    return x0


@pytest.mark.parametrize("side, turn", VARIANTS)
@pytest.mark.parametrize("task_id", [1, 4, 5])
def test_guess_starts_at_x0_and_ends_at_rest_at_the_capture_pose(setting, task_id, side, turn):
    scenario, solver, circles = setting
    vehicle = solver.vehicle
    nq = vehicle.num_positions
    p_WT = np.asarray(scenario.task(task_id).position, float)
    at_rest = vehicle.rest_state(scenario.start.position, scenario.start.attitude)
    for x0 in (at_rest, moving_start(setting)):
        guess = guess_for(setting, task_id, x0=x0, side=side, turn=turn)
        assert guess.x.shape == (2 * nq, KNOTS) and guess.u.shape == (nq, KNOTS)
        np.testing.assert_array_equal(guess.x[:, 0], x0)  # exactly, velocity included
        np.testing.assert_array_equal(guess.x[nq:, -1], 0.0)  # at rest
        distance, angle = vehicle.sight(guess.x[:nq, -1], p_WT)
        assert distance == pytest.approx(vehicle.capture_distance, abs=1e-12)
        assert angle < 1e-9  # the target on the line of sight
        capture = vehicle.capture_pose(p_WT, guess.heading)
        position = np.arange(vehicle.position_dims)
        np.testing.assert_allclose(guess.x[position, -1], capture[position], atol=1e-12)
        # clear of every keep-out zone, between the knots too (the transcription's path)
        step = guess.t[1] - guess.t[0]
        taus = np.linspace(0, 1, 11)
        path = hermite_positions(guess.x[:nq].T, guess.x[nq:].T, step, taus, dims=len(position))
        assert clearance_ratios(path, circles).min() > 1.0


@pytest.mark.parametrize("task_id", [1, 9])
def test_knots_are_equally_spaced_over_a_duration_within_the_bounds(setting, task_id):
    scenario = setting[0]
    lower, upper = scenario.bounds.duration
    guess = guess_for(setting, task_id)
    assert lower <= guess.duration <= upper
    assert guess.t[0] == 0.0 and guess.t[-1] == pytest.approx(guess.duration, rel=ROUNDING)
    steps = np.diff(guess.t)
    np.testing.assert_allclose(steps, guess.duration / (KNOTS - 1), rtol=ROUNDING)
    # The energy-time optimum is clipped to the bounds on either side.
    assert 10.0 < guess.duration < 60.0
    for bounds, expected in (((1.0, 10.0), 10.0), ((60.0, 120.0), 60.0)):
        clipped = guess_for(setting, task_id, duration_bounds=bounds)
        assert clipped.duration == expected and clipped.t[-1] == pytest.approx(expected)
        np.testing.assert_allclose(np.diff(clipped.t), expected / (KNOTS - 1), rtol=ROUNDING)


@pytest.mark.parametrize("side, turn", VARIANTS[:3])
def test_guess_inputs_are_the_inverse_dynamics_of_its_c2_spline(setting, side, turn):
    """u = inverse_dynamics(q, v, q'') at the knots, q'' of the spline through the knots, which
    is C2 (both cubics meeting at a knot have the same q'' there)."""
    solver = setting[1]
    vehicle, nq = solver.vehicle, solver.vehicle.num_positions
    for x0 in (None, moving_start(setting)):
        guess = guess_for(setting, 1, x0=x0, side=side, turn=turn)
        q, v, h = guess.x[:nq], guess.x[nq:], guess.t[1] - guess.t[0]
        slope = (q[:, 1:] - q[:, :-1]) / h
        left = (6 * slope - 4 * v[:, :-1] - 2 * v[:, 1:]) / h  # q'' at each interval's start
        right = (-6 * slope + 2 * v[:, :-1] + 4 * v[:, 1:]) / h  # and at its end
        scale = np.abs(left).max()
        np.testing.assert_allclose(right[:, :-1], left[:, 1:], rtol=0, atol=1e-9 * scale)
        accelerations = HermiteSamples(guess.t, guess.x, guess.u).accelerations(guess.t)
        expected = vehicle.inverse_dynamics(q, v, accelerations)
        np.testing.assert_allclose(guess.u, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


def defects(leg: HermiteSimpson):
    """Linear-equality rows |A z - b| relative to |A| |z|, and the generic rows, at the guess."""
    prog = leg.prog
    z = prog.GetInitialGuess(prog.decision_variables())
    assert not np.isnan(z).any()
    linear = []
    for binding in prog.linear_equality_constraints():
        A = binding.evaluator().GetDenseA()
        terms = np.abs(A) @ np.abs(prog.GetInitialGuess(binding.variables()))
        value = prog.EvalBinding(binding, z) - binding.evaluator().lower_bound()
        linear.append(np.abs(value) / np.maximum(terms, np.finfo(float).tiny))
    generic = [prog.EvalBinding(b, z) for b in prog.generic_constraints()]
    return np.concatenate(linear), (np.concatenate(generic) if generic else np.zeros(0))


@pytest.mark.parametrize("side", [0, 1, -1])
def test_guess_satisfies_the_transcription_defects(setting, side):
    """Planar: every defect vanishes (the guess has no dynamics error). Spatial: the kinematic
    defects vanish; the inverse dynamics holds at the knots and is off only at the midpoints,
    by less than a percent of the largest input (first-order hold of a nonlinear u)."""
    scenario, solver, _ = setting
    vehicle = solver.vehicle
    guess = guess_for(setting, 1, side=side)
    leg = HermiteSimpson(
        solver.dynamics,
        Mesh.uniform(KNOTS - 1),
        guess.duration,
        scenario.bounds.duration,
        position_dims=vehicle.position_dims,
    )
    leg.set_initial_guess(guess.t, guess.x, guess.u)
    linear, generic = defects(leg)
    assert linear.max() < 1e-10
    if vehicle.position_dims == 2:
        assert generic.size == 0
        return
    u_max = np.abs(guess.u).max()
    assert np.abs(generic).max() < 1e-2 * u_max
    knot_rows = leg.u.shape[1] * vehicle.num_inputs  # the knots' rows: all but the midpoints'
    assert generic.size == knot_rows + (KNOTS - 1) * vehicle.num_inputs
    assert np.sort(np.abs(generic))[:knot_rows].max() < ROUNDING * 1e3 * u_max


BLOCKED = {"table1": 1, "debris3d": 10}  # a target whose straight route crosses a keep-out zone


def closest_approach(guess, vehicle, center):
    """The path point (knots and 20 samples per interval) closest to an obstacle centre."""
    nq = vehicle.num_positions
    path = hermite_positions(
        guess.x[:nq].T,
        guess.x[nq:].T,
        guess.t[1] - guess.t[0],
        np.linspace(0, 1, 21),
        dims=vehicle.position_dims,
    ).reshape(-1, vehicle.position_dims)
    return path[np.argmin(np.linalg.norm(path - center, axis=1))]


def test_detour_variants_pass_the_blocking_obstacle_on_opposite_sides(setting):
    scenario, solver, circles = setting
    vehicle = solver.vehicle
    task_id = BLOCKED[scenario.name]
    start = np.asarray(scenario.start.position, float)
    p_WT = np.asarray(scenario.task(task_id).position, float)
    direction = p_WT - start
    # the keep-out zone that the straight line to the target enters
    along = [np.clip((c - start) @ direction / (direction @ direction), 0, 1) for c, _ in circles]
    gaps = [np.linalg.norm(start + s * direction - c) - r for s, (c, r) in zip(along, circles)]
    assert min(gaps) < 0, "the test needs a target behind an obstacle"
    center = circles[int(np.argmin(gaps))][0]
    if vehicle.position_dims == 2:
        normal = np.array([-direction[1], direction[0]])  # left of the straight line
    else:
        normal = np.cross(direction, [0.0, 0.0, 1.0])  # the 3-D detour's horizontal normal
    offsets = {}
    for side in (1, -1):
        guess = guess_for(setting, task_id, side=side)
        offsets[side] = float((closest_approach(guess, vehicle, center) - center) @ normal)
        assert clearance_ratios(guess.x[: vehicle.position_dims].T, circles).min() > 1.0
    assert offsets[1] * offsets[-1] < 0, offsets
    if vehicle.position_dims == 2:
        assert offsets[1] > 0  # +1 is the left
