"""Every constraint residual's Jacobian is right, sparse where it says, and reaches IPOPT intact.

For each residual (capture and cone of both vehicles, the spatial inverse dynamics, the
energy-time cost), at seeded random points in the range a leg visits:
- `values_and_jacobian` against central finite differences of its own values (none of these
  residuals is complex-safe at its interface, so the complex step is not available here; the
  finite differences are independent of the analytic and complex-step Jacobians under test);
- the declared `sparsity()` holds every nonzero of the analytic and of the finite-difference
  Jacobian (IPOPT never sees the entries outside it);
- `autodiff` on AutoDiffXd input with a non-identity seed gradient G returns the same values
  and J G (what a binding whose variables are not the solver's own gets), and with the identity
  seed returns J itself (the shortcut the solvers take).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

from mission.legs.residuals import EnergyTimeCost, InverseDynamicsResidual
from mission.legs.solver import TransferSolver
from mission.legs.transcriptions.base import foh_energy_weights
from mission.legs.transcriptions.hermite_simpson import midpoint_weights
from mission.scenario.loading import load_scenario
from mission.vehicles.registry import make_vehicle

try:  # the capture-and-cone residuals may move next to the vehicles
    from mission.vehicles.constraints import ArrivalResidual, SpatialArrivalResidual
except ImportError:
    from mission.legs.residuals import ArrivalResidual, SpatialArrivalResidual

POINTS = 4  # random points per residual
FD_STEP = 1e-6
JACOBIAN_RTOL = 1e-6  # relative to the Jacobian's largest entry
ROUNDING = 1e-12  # relative: entries below this are rounding, not structure


@pytest.fixture(scope="module")
def planar():
    return make_vehicle(load_scenario("table1"))


@pytest.fixture(scope="module")
def spatial():
    return make_vehicle(load_scenario("debris3d"))


@pytest.fixture(scope="module")
def rigid_body():
    solver = TransferSolver(load_scenario("debris3d"))
    model = getattr(solver.dynamics, "model", None)
    return model if model is not None else solver.vehicle.rigid_body


# --- residuals and the random points they are checked at -------------------------------------

P_WT_PLANAR = np.array([1.11, 0.65])  # table1 task 1
P_WT_SPATIAL = np.array([-1.10, -2.46, -0.65])  # debris3d task 1


def planar_arrival(planar, rng):
    """Poses within 0.3 m and 0.5 rad of a capture pose of task 1: where the cone is active."""
    count = 4
    residual = ArrivalResidual(planar, P_WT_PLANAR, count)
    capture = planar.capture_pose(P_WT_PLANAR, 0.7)
    spread = np.array([0.3, 0.3, 0.5])
    z = (capture + spread * rng.uniform(-1, 1, (count, 3))).ravel()
    return residual, z


def spatial_arrival(spatial, rng):
    count = 3
    residual = SpatialArrivalResidual(spatial, P_WT_SPATIAL, count)
    capture = spatial.capture_pose(P_WT_SPATIAL, (0.4, -0.3))
    spread = np.array([0.3, 0.3, 0.3, 0.5, 0.5, 0.5])
    z = (capture + spread * rng.uniform(-1, 1, (count, 6))).ravel()
    return residual, z


def inverse_dynamics(rigid_body, rng, *, final: bool):
    """Hermite-Simpson: three intervals (unequal steps) of knot values [q, V, A, U] and midpoint
    accelerations, all in [-1, 1] (attitudes within 57 deg, rates and forces of a leg's size)."""
    weights = midpoint_weights([1.7, 2.3, 1.1], final=final)
    residual = InverseDynamicsResidual(rigid_body, weights)
    return residual, rng.uniform(-1, 1, residual.num_variables)


def collocation_inverse_dynamics(rigid_body, rng):
    """Radau: five collocation points, each with its own [q, V, A, U]."""
    residual = InverseDynamicsResidual(rigid_body, np.eye(4 * 5))
    return residual, rng.uniform(-1, 1, residual.num_variables)


def energy_time(rng):
    residual = EnergyTimeCost(foh_energy_weights(np.full(6, 25.0 / 6)), 25.0, 0.01, num_inputs=6)
    z = np.concatenate([[rng.uniform(0.5, 2.0)], rng.uniform(-1, 1, 7 * 6)])
    return residual, z


CASES = [
    "planar arrival",
    "spatial arrival",
    "inverse dynamics",
    "inverse dynamics final",
    "collocation inverse dynamics",
    "cost",
]


@pytest.fixture(params=CASES)
def residual_points(request, planar, spatial, rigid_body):
    """(residual, [z at POINTS seeded random points])."""
    rng = np.random.default_rng(CASES.index(request.param))
    make = {
        "planar arrival": lambda: planar_arrival(planar, rng),
        "spatial arrival": lambda: spatial_arrival(spatial, rng),
        "inverse dynamics": lambda: inverse_dynamics(rigid_body, rng, final=False),
        "inverse dynamics final": lambda: inverse_dynamics(rigid_body, rng, final=True),
        "collocation inverse dynamics": lambda: collocation_inverse_dynamics(rigid_body, rng),
        "cost": lambda: energy_time(rng),
    }[request.param]
    pairs = [make() for _ in range(POINTS)]
    return pairs[0][0], [z for _, z in pairs]


def central_differences(residual, z) -> np.ndarray:
    columns = []
    for i in range(len(z)):
        step = FD_STEP * max(1.0, abs(z[i]))
        plus, minus = z.copy(), z.copy()
        plus[i] += step
        minus[i] -= step
        difference = residual.values_and_jacobian(plus)[0] - residual.values_and_jacobian(minus)[0]
        columns.append(difference / (2 * step))
    return np.array(columns).T


def pattern(residual) -> np.ndarray:
    mask = np.zeros((residual.num_values, residual.num_variables), dtype=bool)
    rows, cols = np.array(residual.sparsity()).T
    mask[rows, cols] = True
    return mask


# --- tests ------------------------------------------------------------------------------------


def test_jacobian_matches_central_differences(residual_points):
    residual, points = residual_points
    for z in points:
        values, jacobian = residual.values_and_jacobian(z)
        assert values.shape == (residual.num_values,)
        assert jacobian.shape == (residual.num_values, residual.num_variables)
        scale = np.abs(jacobian).max()
        assert scale > 0
        np.testing.assert_allclose(
            jacobian, central_differences(residual, z), rtol=0, atol=JACOBIAN_RTOL * scale
        )


def test_values_alone_equal_the_values_with_the_jacobian(residual_points):
    """Solvers ask for the values alone (`autodiff` on doubles) in line searches; some residuals
    compute them apart from the Jacobian."""
    residual, points = residual_points
    for z in points:
        np.testing.assert_allclose(
            residual.autodiff(z), residual.values_and_jacobian(z)[0], rtol=1e-14, atol=1e-14
        )


def test_sparsity_pattern_contains_every_nonzero(residual_points):
    """Outside the pattern the Jacobian is zero up to rounding: the complex step leaves entries
    of 1e-16 relative at structural zeros (e.g. capture distance against roll, which turns about
    the line of sight), so "nonzero" means above ROUNDING of the largest entry."""
    residual, points = residual_points
    mask = pattern(residual)
    assert not mask.all() or residual.num_values == 1  # a pattern that says something
    for z in points:
        jacobian = residual.values_and_jacobian(z)[1]
        scale = np.abs(jacobian).max()
        outside = (np.abs(jacobian) > ROUNDING * scale) & ~mask
        assert not outside.any(), f"nonzeros outside sparsity(): {np.argwhere(outside)[:5]}"
        numeric = np.abs(central_differences(residual, z)) > 1e-8 * scale
        assert not (numeric & ~mask).any(), np.argwhere(numeric & ~mask)[:5]


def test_autodiff_applies_the_chain_rule_to_the_seed_gradient(residual_points):
    residual, points = residual_points
    rng = np.random.default_rng(7)
    for z in points:
        values, jacobian = residual.values_and_jacobian(z)
        for seed in (
            rng.normal(size=(len(z), len(z))),  # square, not the identity
            rng.normal(size=(len(z), 5)),  # fewer derivatives than variables
            2.0 * np.eye(len(z)),  # diagonal, not the identity
            np.eye(len(z)) + np.eye(len(z), k=1),  # the identity's diagonal and more
        ):
            out = residual.autodiff(InitializeAutoDiff(z, seed))
            np.testing.assert_allclose(ExtractValue(out).ravel(), values, rtol=1e-14, atol=1e-14)
            gradient = ExtractGradient(out)
            assert gradient.shape == (residual.num_values, seed.shape[1])
            np.testing.assert_allclose(
                gradient, jacobian @ seed, rtol=1e-12, atol=1e-12 * np.abs(jacobian).max()
            )
        identity = ExtractGradient(residual.autodiff(InitializeAutoDiff(z)))
        np.testing.assert_allclose(identity, jacobian, rtol=1e-14, atol=0)


# --- what the arrival values mean ------------------------------------------------------------


def values_at(residual, z) -> np.ndarray:
    return residual.values_and_jacobian(np.asarray(z, float))[0]


def test_planar_arrival_is_zero_at_the_capture_pose_and_negative_outside_the_cone(planar):
    heading = 0.7
    capture = planar.capture_pose(P_WT_PLANAR, heading)
    residual = ArrivalResidual(planar, P_WT_PLANAR, 1)
    values = values_at(residual, capture)
    tan_phi = math.tan(planar.cone_half_angle)
    np.testing.assert_allclose(values, [0.0, tan_phi, tan_phi], atol=1e-12)
    for sign in (1, -1):  # turned by 1.5 phi_max about the mount: one cone side is violated
        turned = capture.copy()
        turned[2] += sign * 1.5 * planar.cone_half_angle
        assert min(values_at(residual, turned)[1:]) < 0


def test_spatial_arrival_is_zero_at_the_capture_pose_and_negative_outside_the_cone(spatial):
    capture = spatial.capture_pose(P_WT_SPATIAL, (0.4, -0.3))
    residual = SpatialArrivalResidual(spatial, P_WT_SPATIAL, 1)
    tan_phi = math.tan(spatial.cone_half_angle)
    np.testing.assert_allclose(values_at(residual, capture), [0.0, 1.0, tan_phi**2], atol=1e-12)
    for axis in (4, 5):  # pitch, yaw by 1.5 phi_max
        turned = capture.copy()
        turned[axis] += 1.5 * spatial.cone_half_angle
        assert values_at(residual, turned)[2] < 0


def test_the_inverse_dynamics_pattern_is_the_same_whichever_leg_asks_first(rigid_body):
    """The pattern is cached per structure: probed on the first leg's weights, it made every
    later leg of the process (a pool worker's) depend on which leg came first."""
    short = InverseDynamicsResidual(rigid_body, midpoint_weights([0.5, 0.7, 0.4], final=False))
    long = InverseDynamicsResidual(rigid_body, midpoint_weights([9.0, 12.0, 7.0], final=False))
    InverseDynamicsResidual._patterns.clear()
    first = short.sparsity()
    InverseDynamicsResidual._patterns.clear()
    assert long.sparsity() == first
