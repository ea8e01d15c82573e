"""The time-scaled Hermite-Simpson transcription is exact where it should be (mission.legs.transcription).

Hermite-Simpson represents a cubic q(t) exactly: its midpoint interpolant and Simpson's rule are
exact for the cubic q, the quadratic v = q' and the linear a = q''. So a cubic trajectory set as the
program's guess must satisfy every defect binding to rounding, at the nominal duration (s = 1) and
at a stretched one (s != 1, where the scaling V = s v, A = s^2 a, U = s^2 u is what makes it
exact), while a perturbed or quartic trajectory must not.

- Linear strategy (planar, x' = A x + B u with the plant's A, B): u = D q'' is linear in t, so
  its first-order hold is exact too and the linear equalities vanish.
- Inverse-dynamics strategy (spatial): the kinematic defects of q' = V, V' = A vanish for any
  cubic; the inverse-dynamics rows vanish at the knots, and at the midpoints they are what the
  first-order hold of u misses, which is zero when u(t) is linear in t (a fixed, tilted attitude
  with a cubic translation) and the exact mismatch otherwise.
"""

from __future__ import annotations

import numpy as np
import pytest

from mission.legs.solver import TransferSolver
from mission.legs.transcription import (
    HermiteSimpson,
    InverseDynamics,
    LinearDynamics,
    hermite_accelerations,
)
from mission.scenario.loading import load_scenario

KNOTS = 10  # 9 intervals: the spatial residual bindings group 4 + 4 + 1 (a partial last group)
NOMINAL = 30.0  # T0 [s]
BOUNDS = (1.0, 120.0)
EXACT = 1e-10  # relative
STRETCHES = [1.0, 1.25]  # s = T / T0


@pytest.fixture(scope="module")
def planar_dynamics():
    dynamics = TransferSolver(load_scenario("table1")).dynamics
    return LinearDynamics(dynamics.A, dynamics.B)


@pytest.fixture(scope="module")
def rigid_body():
    solver = TransferSolver(load_scenario("debris3d"))
    model = getattr(solver.dynamics, "model", None)
    return model if model is not None else solver.vehicle.rigid_body


def polynomial(coefficients, t):
    """q, q', q'' (n, N) of q_i(t) = sum_k coefficients[i, k] t^k at times t (N,)."""
    powers = np.arange(coefficients.shape[1])
    q = coefficients @ t[None, :] ** powers[:, None]
    v = (coefficients[:, 1:] * powers[1:]) @ t[None, :] ** powers[:-1, None]
    a = (coefficients[:, 2:] * powers[2:] * powers[1:-1]) @ t[None, :] ** powers[:-2, None]
    return q, v, a


def random_coefficients(rng, n: int, degree: int, duration: float, scale: float = 1.0):
    """Coefficients (n, degree + 1) of polynomials of size about `scale` over [0, duration]."""
    return (
        scale * rng.uniform(-1.0, 1.0, (n, degree + 1)) / duration ** np.arange(degree + 1)[None, :]
    )


def guess_vector(leg: HermiteSimpson) -> np.ndarray:
    prog = leg.prog
    return prog.GetInitialGuess(prog.decision_variables())


def relative_defects(leg: HermiteSimpson, z: np.ndarray) -> np.ndarray:
    """Every linear-equality row's |A z - b| over |A| |z| (the size of its terms)."""
    prog, out = leg.prog, []
    for binding in prog.linear_equality_constraints():
        evaluator = binding.evaluator()
        np.testing.assert_array_equal(evaluator.lower_bound(), evaluator.upper_bound())
        value = prog.EvalBinding(binding, z) - evaluator.lower_bound()
        terms = np.abs(evaluator.GetDenseA()) @ np.abs(prog.GetInitialGuess(binding.variables()))
        out.append(np.abs(value) / np.maximum(terms, np.finfo(float).tiny))
    return np.concatenate(out)


# --- linear strategy (planar) ---------------------------------------------------------------


def planar_leg(dynamics, coefficients, stretch: float):
    """The program with the polynomial trajectory (u = D q'') as its guess, and that guess."""
    leg = HermiteSimpson(dynamics, KNOTS, NOMINAL, BOUNDS)
    t = np.linspace(0.0, stretch * NOMINAL, KNOTS)
    q, v, a = polynomial(coefficients, t)
    D = np.linalg.inv(dynamics.B[leg.nq :])  # B = [0; D^-1]
    leg.set_initial_guess(t, np.vstack([q, v]), D @ a)
    return leg


@pytest.mark.parametrize("stretch", STRETCHES)
def test_linear_defects_vanish_on_a_cubic_with_first_order_hold_inputs(planar_dynamics, stretch):
    rng = np.random.default_rng(1)
    coefficients = random_coefficients(rng, 3, 3, stretch * NOMINAL)
    leg = planar_leg(planar_dynamics, coefficients, stretch)
    assert len(leg.prog.linear_equality_constraints()) == KNOTS - 1  # one defect per interval
    z = guess_vector(leg)
    assert not np.isnan(z).any()  # the guess sets every variable
    assert relative_defects(leg, z).max() < EXACT
    # The rest of the bare transcription (duration bounds, S = s^2) holds at the guess as well.
    assert leg.prog.CheckSatisfied(leg.prog.GetAllConstraints(), z, 1e-12)


@pytest.mark.parametrize("stretch", STRETCHES)
def test_linear_defects_detect_a_perturbed_or_quartic_trajectory(planar_dynamics, stretch):
    rng = np.random.default_rng(2)
    duration = stretch * NOMINAL
    leg = planar_leg(planar_dynamics, random_coefficients(rng, 3, 3, duration), stretch)
    z = guess_vector(leg)
    prog = leg.prog
    perturbed = z.copy()
    index = prog.FindDecisionVariableIndex(leg.x[4, KNOTS // 2])  # one knot's y velocity
    perturbed[index] += 1e-4 * stretch
    assert relative_defects(leg, perturbed).max() > 1e-6
    # A quartic is not representable: its u = D q'' is quadratic, not first-order hold.
    quartic = planar_leg(planar_dynamics, random_coefficients(rng, 3, 4, duration), stretch)
    assert relative_defects(quartic, guess_vector(quartic)).max() > 1e-4


# --- inverse-dynamics strategy (spatial) ----------------------------------------------------


def spatial_leg(model, coefficients, stretch: float):
    """The program with the polynomial trajectory as its guess: the accelerations from
    `hermite_accelerations` (the strategy's default), u = the rigid body's inverse dynamics at the
    knots. Returns the leg and the physical (t, q, v, a, u)."""
    leg = HermiteSimpson(InverseDynamics(model), KNOTS, NOMINAL, BOUNDS, position_dims=3)
    t = np.linspace(0.0, stretch * NOMINAL, KNOTS)
    q, v, a = polynomial(coefficients, t)
    u = model.inverse_dynamics(q.T, v.T, a.T).T
    leg.set_initial_guess(t, np.vstack([q, v]), u)
    return leg, (t, q, v, a, u)


def inverse_dynamics_values(leg: HermiteSimpson, z: np.ndarray) -> np.ndarray:
    prog = leg.prog
    bindings = prog.generic_constraints()
    assert len(bindings) == 3  # intervals 0-3, 4-7, 8 (INTERVALS_PER_BINDING = 4)
    for binding in bindings:
        evaluator = binding.evaluator()
        assert np.all(evaluator.lower_bound() == 0) and np.all(evaluator.upper_bound() == 0)
    return np.concatenate([prog.EvalBinding(binding, z) for binding in bindings])


def cubic_with_fixed_attitude(rng, duration):
    """A cubic translation at a fixed, tilted attitude: u(t) = D(q0) q''(t) is linear in t."""
    coefficients = random_coefficients(rng, 6, 3, duration, scale=2.0)
    coefficients[3:, 0] = [0.3, -0.4, 1.1]  # roll, pitch, yaw [rad]
    coefficients[3:, 1:] = 0.0
    return coefficients


def test_hermite_accelerations_are_exact_for_a_cubic():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 12.0, KNOTS)
    coefficients = random_coefficients(rng, 6, 3, 12.0)
    q, v, a = polynomial(coefficients, t)
    knots, mids = hermite_accelerations(t, q, v)
    mid_times = 0.5 * (t[:-1] + t[1:])
    np.testing.assert_allclose(knots, a, rtol=0, atol=1e-12 * np.abs(a).max())
    expected_mids = polynomial(coefficients, mid_times)[2]
    np.testing.assert_allclose(mids, expected_mids, rtol=0, atol=1e-12 * np.abs(a).max())


@pytest.mark.parametrize("stretch", STRETCHES)
def test_inverse_dynamics_rows_and_kinematic_defects_vanish_when_u_is_linear_in_time(
    rigid_body, stretch
):
    rng = np.random.default_rng(4)
    duration = stretch * NOMINAL
    leg, (*_, u) = spatial_leg(rigid_body, cubic_with_fixed_attitude(rng, duration), stretch)
    assert np.abs(u[3:]).max() > 1e-3 * np.abs(u[:3]).max()  # c x f couples in the torques
    z = guess_vector(leg)
    assert not np.isnan(z).any()
    assert len(leg.prog.linear_equality_constraints()) == KNOTS - 1
    assert relative_defects(leg, z).max() < EXACT
    values = inverse_dynamics_values(leg, z)
    assert values.shape == (6 * (2 * KNOTS - 1),)  # every knot and every midpoint
    assert np.abs(values).max() < EXACT * stretch**2 * np.abs(u).max()


@pytest.mark.parametrize("stretch", STRETCHES)
def test_inverse_dynamics_rows_are_the_first_order_hold_mismatch_on_a_turning_cubic(
    rigid_body, stretch
):
    """Every coordinate moving: knot rows vanish, midpoint rows are s^2 (u(t_m) - mean of the two
    knots' u), u(t_m) the inverse dynamics of the exact midpoint state. A wrong midpoint map or
    time scaling changes them."""
    rng = np.random.default_rng(5)
    duration = stretch * NOMINAL
    coefficients = random_coefficients(rng, 6, 3, duration)
    leg, (t, q, v, a, u) = spatial_leg(rigid_body, coefficients, stretch)
    z = guess_vector(leg)
    assert relative_defects(leg, z).max() < EXACT  # kinematics are exact for any cubic
    mid_times = 0.5 * (t[:-1] + t[1:])
    qm, vm, am = polynomial(coefficients, mid_times)
    u_mid = rigid_body.inverse_dynamics(qm.T, vm.T, am.T).T
    mismatch = stretch**2 * (u_mid - 0.5 * (u[:, :-1] + u[:, 1:]))
    scale = stretch**2 * np.abs(u).max()
    assert np.abs(mismatch).max() > 1e-4 * scale  # the turning trajectory's u is not linear
    expected = np.concatenate([np.zeros(u.size), mismatch.T.ravel()])
    values = inverse_dynamics_values(leg, z)
    # Compared as sorted multisets (sorting is 1-Lipschitz in the max norm), so the test does not
    # depend on how the rows are ordered inside and across the bindings.
    np.testing.assert_allclose(np.sort(values), np.sort(expected), rtol=0, atol=EXACT * scale)


def test_inverse_dynamics_rows_detect_a_wrong_input_or_acceleration(rigid_body):
    rng = np.random.default_rng(6)
    leg, (*_, u) = spatial_leg(rigid_body, cubic_with_fixed_attitude(rng, NOMINAL), 1.0)
    z = guess_vector(leg)
    prog, scale = leg.prog, np.abs(u).max()
    for variable in (leg.u[4, 3], leg.a[0, 6], leg.a_mid[2, 8]):
        perturbed = z.copy()
        perturbed[prog.FindDecisionVariableIndex(variable)] += 1e-3 * scale
        assert np.abs(inverse_dynamics_values(leg, perturbed)).max() > 1e-6 * scale
    perturbed = z.copy()
    perturbed[prog.FindDecisionVariableIndex(leg.a[1, 4])] += 1e-4
    assert relative_defects(leg, perturbed).max() > 1e-6  # V' = A no longer holds there
