"""The time-scaled transcriptions are exact where they should be (mission.legs.transcriptions).

Both transcriptions represent a cubic q(t) with a first-order-hold input exactly:
- Hermite-Simpson: its midpoint interpolant and Simpson's rule are exact for the cubic q, the
  quadratic v = q' and the linear a = q'';
- Radau (degree >= 3): the segment polynomial holds the cubic q and the quadratic v, and the input
  is linear on each segment, which a globally linear u = D q'' is.
So a cubic trajectory set as the program's guess must satisfy every defect binding to rounding, at
the nominal duration (s = 1) and at a stretched one (s != 1, where the scaling V = s v,
A = s^2 a, U = s^2 u is what makes it exact), on equal and on refined (unequal) meshes, while a
perturbed or quartic trajectory must not.

- Linear strategy (planar, x' = A x + B u with the plant's A, B): the linear equalities vanish.
- Inverse-dynamics strategy (spatial): the kinematic defects of q' = V, V' = A vanish for any
  cubic; the inverse-dynamics rows vanish at the knots (Hermite-Simpson) and collocation points
  (Radau), and Hermite-Simpson's midpoint rows are what the first-order hold of u misses, which is
  zero when u(t) is linear in t (a fixed, tilted attitude with a cubic translation).
"""

from __future__ import annotations

import numpy as np
import pytest

from mission.legs.solver import TransferSolver
from mission.legs.transcriptions import hermite_simpson, radau
from mission.legs.transcriptions.mesh import Mesh, cone_first_node
from mission.legs.transcriptions.radau import differentiation_matrix, lgr_points, support_points
from mission.scenario.loading import load_scenario

NOMINAL = 30.0  # T0 [s]
BOUNDS = (1.0, 120.0)
EXACT = 1e-10  # relative
STRETCHES = [1.0, 1.25]  # s = T / T0
# 9 Hermite-Simpson intervals (the spatial residual bindings group 4 + 4 + 1), one split twice as
# a refinement would; 3 Radau segments of degree 3 and 4 with one split.
MESHES = {
    "hermite_simpson": [Mesh.uniform(9), Mesh.uniform(9).split([2, 7]).split([3])],
    "radau": [Mesh.uniform(3, 3), Mesh.uniform(3, 4).split([1])],
}
CASES = [(name, mesh) for name, meshes in MESHES.items() for mesh in meshes]
MODULES = {"hermite_simpson": hermite_simpson, "radau": radau}


@pytest.fixture(scope="module")
def planar_model():
    return TransferSolver(load_scenario("table1")).model


@pytest.fixture(scope="module")
def rigid_body():
    return TransferSolver(load_scenario("debris3d")).model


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


def guess_vector(leg) -> np.ndarray:
    prog = leg.prog
    return prog.GetInitialGuess(prog.decision_variables())


def relative_defects(leg, z: np.ndarray) -> np.ndarray:
    """Every linear-equality row's |A z - b| over |A| |z| (the size of its terms)."""
    prog, out = leg.prog, []
    for binding in prog.linear_equality_constraints():
        evaluator = binding.evaluator()
        np.testing.assert_array_equal(evaluator.lower_bound(), evaluator.upper_bound())
        value = prog.EvalBinding(binding, z) - evaluator.lower_bound()
        terms = np.abs(evaluator.GetDenseA()) @ np.abs(prog.GetInitialGuess(binding.variables()))
        out.append(np.abs(value) / np.maximum(terms, np.finfo(float).tiny))
    return np.concatenate(out)


def make_leg(name, mesh, dynamics, position_dims=2):
    cls = {"hermite_simpson": hermite_simpson.HermiteSimpson, "radau": radau.Radau}[name]
    return cls(dynamics, mesh, NOMINAL, BOUNDS, position_dims=position_dims)


# --- the Radau node set -----------------------------------------------------------------------


@pytest.mark.parametrize("degree", [3, 4, 5, 7])
def test_lgr_points_and_differentiation_matrix(degree):
    points = lgr_points(degree)
    assert points[0] == -1.0 and np.all(np.diff(points) > 0) and points[-1] < 1.0
    # the roots of P_d-1 + P_d
    values = np.polynomial.legendre.legval(points, [0.0] * (degree - 1) + [1.0, 1.0])
    np.testing.assert_allclose(values, 0.0, atol=1e-12)
    D, x = differentiation_matrix(degree), support_points(degree)
    for power in range(degree + 1):  # exact for every polynomial of the segment's degree
        expected = power * x[:degree] ** (power - 1) if power else np.zeros(degree)
        np.testing.assert_allclose(D @ x**power, expected, atol=1e-12)


@pytest.mark.parametrize("name, mesh", CASES)
def test_nodes_and_the_cone_start_follow_the_mesh(name, mesh, planar_model):
    leg = make_leg(name, mesh, MODULES[name].dynamics_strategy(planar_model))
    fractions = leg.fractions
    assert fractions[0] == 0.0 and fractions[-1] == 1.0 and np.all(np.diff(fractions) > 0)
    expected = mesh.intervals + 1 if name == "hermite_simpson" else mesh.intervals * mesh.degree + 1
    assert leg.num_nodes == expected == leg.x.shape[1] == leg.u.shape[1]
    first = cone_first_node(fractions, 0.3)
    assert fractions[first] <= 0.7 < fractions[first + 1]


# --- linear strategy (planar) ---------------------------------------------------------------


def planar_leg(name, mesh, model, coefficients, stretch: float):
    """The program with the polynomial trajectory (u = D q'') as its guess."""
    leg = make_leg(name, mesh, MODULES[name].dynamics_strategy(model))
    t = leg.fractions * stretch * NOMINAL
    q, v, a = polynomial(coefficients, t)
    D = np.linalg.inv(model.B[leg.nq :])  # B = [0; D^-1]
    leg.set_initial_guess(t, np.vstack([q, v]), D @ a)
    return leg


@pytest.mark.parametrize("stretch", STRETCHES)
@pytest.mark.parametrize("name, mesh", CASES)
def test_linear_defects_vanish_on_a_cubic(name, mesh, planar_model, stretch):
    rng = np.random.default_rng(1)
    coefficients = random_coefficients(rng, 3, 3, stretch * NOMINAL)
    leg = planar_leg(name, mesh, planar_model, coefficients, stretch)
    z = guess_vector(leg)
    assert not np.isnan(z).any()  # the guess sets every variable
    assert relative_defects(leg, z).max() < EXACT
    # The rest of the bare transcription (duration bounds, S = s^2) holds at the guess as well.
    assert leg.prog.CheckSatisfied(leg.prog.GetAllConstraints(), z, 1e-12)


@pytest.mark.parametrize("stretch", STRETCHES)
@pytest.mark.parametrize("name, mesh", CASES)
def test_linear_defects_detect_a_perturbed_or_quartic_trajectory(name, mesh, planar_model, stretch):
    rng = np.random.default_rng(2)
    duration = stretch * NOMINAL
    leg = planar_leg(name, mesh, planar_model, random_coefficients(rng, 3, 3, duration), stretch)
    z = guess_vector(leg)
    perturbed = z.copy()
    index = leg.prog.FindDecisionVariableIndex(leg.x[4, leg.num_nodes // 2])  # a y velocity
    perturbed[index] += 1e-4 * stretch
    assert relative_defects(leg, perturbed).max() > 1e-6
    # A quartic is not representable: its u = D q'' is quadratic, not first-order hold.
    quartic = planar_leg(
        name, mesh, planar_model, random_coefficients(rng, 3, 4, duration), stretch
    )
    assert relative_defects(quartic, guess_vector(quartic)).max() > 1e-4


# --- inverse-dynamics strategy (spatial) ----------------------------------------------------


def spatial_leg(name, mesh, model, coefficients, stretch: float):
    """The program with the polynomial trajectory as its guess (accelerations from the samples'
    cubic Hermite, exact for a cubic; u = the rigid body's inverse dynamics at the nodes)."""
    leg = make_leg(name, mesh, MODULES[name].dynamics_strategy(model), position_dims=3)
    t = leg.fractions * stretch * NOMINAL
    q, v, a = polynomial(coefficients, t)
    u = model.inverse_dynamics(q.T, v.T, a.T).T
    leg.set_initial_guess(t, np.vstack([q, v]), u)
    return leg, (t, q, v, a, u)


def inverse_dynamics_values(leg, z: np.ndarray) -> np.ndarray:
    prog = leg.prog
    bindings = prog.generic_constraints()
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


@pytest.mark.parametrize("stretch", STRETCHES)
@pytest.mark.parametrize("name, mesh", CASES)
def test_inverse_dynamics_rows_and_defects_vanish_when_u_is_linear_in_time(
    name, mesh, rigid_body, stretch
):
    rng = np.random.default_rng(4)
    duration = stretch * NOMINAL
    leg, (*_, u) = spatial_leg(
        name, mesh, rigid_body, cubic_with_fixed_attitude(rng, duration), stretch
    )
    assert np.abs(u[3:]).max() > 1e-3 * np.abs(u[:3]).max()  # c x f couples in the torques
    z = guess_vector(leg)
    assert not np.isnan(z).any()
    assert relative_defects(leg, z).max() < EXACT
    values = inverse_dynamics_values(leg, z)
    points = 2 * leg.num_nodes - 1 if name == "hermite_simpson" else leg.num_nodes - 1
    assert values.shape == (6 * points,)  # knots and midpoints, or the collocation points
    assert np.abs(values).max() < EXACT * stretch**2 * np.abs(u).max()


@pytest.mark.parametrize("stretch", STRETCHES)
def test_hermite_simpson_midpoint_rows_are_the_first_order_hold_mismatch(rigid_body, stretch):
    """Every coordinate moving: knot rows vanish, midpoint rows are s^2 (u(t_m) - mean of the two
    knots' u), u(t_m) the inverse dynamics of the exact midpoint state. A wrong midpoint map or
    time scaling changes them (on unequal steps too)."""
    rng = np.random.default_rng(5)
    coefficients = random_coefficients(rng, 6, 3, stretch * NOMINAL)
    mesh = MESHES["hermite_simpson"][1]
    leg, (t, q, v, a, u) = spatial_leg("hermite_simpson", mesh, rigid_body, coefficients, stretch)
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


@pytest.mark.parametrize("name, mesh", CASES)
def test_inverse_dynamics_rows_detect_a_wrong_input_or_acceleration(name, mesh, rigid_body):
    rng = np.random.default_rng(6)
    leg, (*_, u) = spatial_leg(name, mesh, rigid_body, cubic_with_fixed_attitude(rng, NOMINAL), 1)
    z = guess_vector(leg)
    prog, scale = leg.prog, np.abs(u).max()
    for variable in (leg.u[4, 3], leg.a[0, 6]):
        perturbed = z.copy()
        perturbed[prog.FindDecisionVariableIndex(variable)] += 1e-3 * scale
        assert np.abs(inverse_dynamics_values(leg, perturbed)).max() > 1e-6 * scale
    perturbed = z.copy()
    perturbed[prog.FindDecisionVariableIndex(leg.a[1, 4])] += 1e-4
    assert relative_defects(leg, perturbed).max() > 1e-6  # V' = A no longer holds there


# --- the path between nodes, the clearance terms and the cost -------------------------------


TAUS = np.array([0.0, 0.3, 0.5, 0.9])  # fractions of a node interval
STRETCH = 1.25  # the cubic's duration over the nominal one: s


def cubic_between_nodes(name, mesh, planar_model, seed: int):
    """A planar leg guessed on a random cubic of duration STRETCH x NOMINAL: (leg, node times t,
    node states x = [q; v] (6, P), and the cubic's states (P - 1, len(TAUS), 6) at TAUS of every
    node interval)."""
    coefficients = random_coefficients(np.random.default_rng(seed), 3, 3, STRETCH * NOMINAL)
    leg = planar_leg(name, mesh, planar_model, coefficients, STRETCH)
    t = leg.fractions * STRETCH * NOMINAL
    q, v, _ = polynomial(coefficients, t)
    between = t[:-1, None] + TAUS[None, :] * np.diff(t)[:, None]
    exact_q, exact_v, _ = polynomial(coefficients, between.ravel())
    exact = np.vstack([exact_q, exact_v]).T.reshape(len(t) - 1, len(TAUS), 6)
    return leg, t, np.vstack([q, v]), exact


@pytest.mark.parametrize("name, mesh", CASES)
def test_path_and_clearance_terms_reproduce_a_cubic_between_the_nodes(name, mesh, planar_model):
    """The path the active set samples (the positions of `path_states`, from physical nodes) and
    the linear map the clearance constraints use (`position_terms`, on the scaled variables) are
    the same cubic."""
    leg, t, x, exact = cubic_between_nodes(name, mesh, planar_model, seed=8)
    path = leg.path_states(mesh, t, x, TAUS)[..., :2]
    np.testing.assert_allclose(path, exact[..., :2], atol=1e-12)
    for k in (0, leg.num_nodes // 2, leg.num_nodes - 2):
        terms, variables = leg.position_terms(k, 0.3)
        np.testing.assert_allclose(terms @ leg.prog.GetInitialGuess(variables), exact[k, 1, :2])


@pytest.mark.parametrize("name, mesh", CASES)
def test_states_and_bound_terms_between_the_nodes_follow_the_cubic(name, mesh, planar_model):
    """Every state between the nodes, as the active set samples it (`path_states`: positions,
    attitude and velocities) and as a bound sample binds it (`state_terms`, scaled: s v for a
    velocity), is the cubic's: the bounds between nodes hold where the path is."""
    leg, t, x, exact = cubic_between_nodes(name, mesh, planar_model, seed=9)
    np.testing.assert_allclose(leg.path_states(mesh, t, x, TAUS), exact, atol=1e-12)
    scale = np.r_[np.ones(3), np.full(3, STRETCH)]  # the variables hold V = s v
    for k in (0, leg.num_nodes // 2, leg.num_nodes - 2):
        for row in range(6):
            terms, variables = leg.state_terms(k, 0.3, row)
            value = terms @ leg.prog.GetInitialGuess(variables)
            assert value == pytest.approx(scale[row] * exact[k, 1, row], abs=1e-10)


@pytest.mark.parametrize("name, mesh", CASES)
def test_energy_weights_integrate_a_first_order_hold_exactly(name, mesh, planar_model):
    leg = make_leg(name, mesh, MODULES[name].dynamics_strategy(planar_model))
    t = leg.fractions * NOMINAL
    u = np.sin(t / 7.0)  # any node values: the hold between them is what is integrated
    fine = np.linspace(0.0, NOMINAL, 200_001)
    held = np.interp(fine, t, u)
    expected = np.sum((held[1:] ** 2 + held[:-1] ** 2) / 2 * np.diff(fine))
    assert u @ leg.energy_weights() @ u == pytest.approx(expected, rel=1e-8)


def test_mesh_refinement_splits_the_worst_intervals():
    mesh = Mesh.uniform(4, 3)
    refined = mesh.refined([0.1, 1.0, 0.3, 0.2])
    np.testing.assert_allclose(refined.breaks, [0.0, 0.25, 0.375, 0.5, 0.625, 0.75, 1.0])
    assert refined.degree == 3
    # Radau refines segments from their node intervals' defects (degree 3: three per segment).
    segments = radau.Radau.refined_mesh(mesh, np.repeat([0.0, 0.0, 0.0, 2.0], 3))
    np.testing.assert_allclose(segments.breaks, [0.0, 0.25, 0.5, 0.75, 0.875, 1.0])
