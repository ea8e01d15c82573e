"""The spatial vehicle's transfer dynamics (mission.vehicles.rigid_body) against Drake's MultibodyPlant.

The solver evaluates D(q) q'' + C(q, q') q' and its Jacobians from the composite's mass properties
with the complex step; here they are compared with the plant's own CalcMassMatrix, CalcBiasTerm
and, for the Jacobians, the AutoDiffXd plant, at random states (docs/method.md, section 10).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

from mission.legs.check import TransferPlant
from mission.scenario.loading import load_scenario
from mission.vehicles.registry import make_vehicle

TOL = 1e-9


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("debris3d")


@pytest.fixture(scope="module")
def vehicle(scenario):
    return make_vehicle(scenario)


@pytest.fixture(scope="module")
def plant_and_context(vehicle):
    return vehicle.make_transfer_plant()


def random_states(count, seed=0):
    """Attitudes within the tilt bound, rates and accelerations of the size transfers use."""
    rng = np.random.default_rng(seed)
    q = np.hstack(
        [
            rng.uniform(-3, 3, (count, 3)),
            rng.uniform(-1.0, 1.0, (count, 2)),
            rng.uniform(-6, 6, (count, 1)),
        ]
    )
    v = np.hstack([rng.uniform(-0.2, 0.2, (count, 3)), rng.uniform(-0.3, 0.3, (count, 3))])
    a = rng.uniform(-0.1, 0.1, (count, 6))
    return q, v, a


def set_base_state(plant, context, index, q, v):
    positions = plant.GetPositions(context)
    positions[index] = q
    velocities = np.zeros(plant.num_velocities())
    velocities[index] = v
    plant.SetPositions(context, positions)
    plant.SetVelocities(context, velocities)


def test_composite_mass_properties_come_from_the_model(vehicle):
    body = vehicle.rigid_body
    assert body.mass == pytest.approx(18.0 + 0.8 + 0.6 + 0.3, abs=1e-12)  # base + arm links
    # The stowed arm sits in front of the +x face and above the centre: the offset is real.
    assert body.com[0] > 0.01 and body.com[2] > 0.0
    assert np.allclose(body.inertia, body.inertia.T) and np.all(
        np.linalg.eigvalsh(body.inertia) > 0
    )


def test_mass_matrix_and_bias_equal_the_plants(vehicle, plant_and_context):
    plant, context = plant_and_context
    index = vehicle.plant_indices(plant)
    model = vehicle.rigid_body
    for q, v, _ in zip(*random_states(20)):
        set_base_state(plant, context, index, q, v)
        M = plant.CalcMassMatrix(context)[np.ix_(index, index)]
        bias = plant.CalcBiasTerm(context)[index]
        assert np.abs(model.mass_matrix(q) - M).max() < TOL
        assert np.abs(model.bias(q, v) - bias).max() < TOL


def test_inverse_dynamics_jacobians_equal_the_autodiff_plants(vehicle, plant_and_context):
    plant, context = plant_and_context
    plant_ad = plant.ToAutoDiffXd()
    context_ad = plant_ad.CreateDefaultContext()
    context_ad.SetTimeStateAndParametersFrom(context)
    index = vehicle.plant_indices(plant)
    q, v, a = random_states(8, seed=1)
    u, Jq, Jv, Ja = vehicle.rigid_body.inverse_dynamics_jacobians(q, v, a)
    for j in range(len(q)):
        seeded = InitializeAutoDiff(np.concatenate([q[j], v[j]])).ravel()
        positions = np.array(
            [
                context_ad.get_continuous_state_vector().GetAtIndex(i)
                for i in range(plant.num_positions())
            ],
            dtype=object,
        )
        velocities = np.array([0.0 * seeded[0]] * plant.num_velocities(), dtype=object)
        positions[index], velocities[index] = seeded[:6], seeded[6:]
        plant_ad.SetPositions(context_ad, positions)
        plant_ad.SetVelocities(context_ad, velocities)
        M = plant_ad.CalcMassMatrix(context_ad)[np.ix_(index, index)]
        generalized = M @ a[j] + plant_ad.CalcBiasTerm(context_ad)[index]
        value, gradient = ExtractValue(generalized).ravel(), ExtractGradient(generalized)
        assert np.abs(u[j] - value).max() < TOL
        assert np.abs(Jq[j] - gradient[:, :6]).max() < TOL
        assert np.abs(Jv[j] - gradient[:, 6:]).max() < TOL
        assert np.abs(Ja[j] - ExtractValue(M)).max() < TOL


def rk4(f, x, h, steps):
    states = [x]
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        states.append(x)
    return np.array(states)


def test_torque_free_tumbling_conserves_momentum_and_energy(scenario, vehicle):
    """The plant's base, free of forces, tumbles for 100 s: its kinetic energy and its linear and
    angular momentum (about the world origin) stay at their initial values to 1e-8."""
    plant = TransferPlant(scenario.to_dict())
    zero = np.zeros(6)
    # Spin about the composite's minor principal axis (stable; at zero attitude the rates are the
    # body angular velocity), perturbed about the others so it nutates: pitch stays below 80 deg.
    inertia = vehicle.rigid_body.inertia
    minor = np.linalg.eigh(inertia)[1][:, 0]
    rates = 0.3 * minor + np.array([0.0, 0.03, 0.02])
    x0 = np.concatenate([[0.1, -0.2, 0.3, 0.0, 0.0, 0.0, 0.02, -0.01, 0.03], rates])
    states = rk4(lambda x: plant.derivatives(x, zero), x0, 0.01, 10_000)
    pitch = np.abs(states[:, 4]).max()
    assert pitch < math.radians(80), "the tumble must stay away from the pitch singularity"
    model = vehicle.rigid_body
    energy = np.array([model.kinetic_energy(x[:6], x[6:]) for x in states[::100]])
    momenta = [model.momentum(x[:6], x[6:]) for x in states[::100]]
    linear = np.array([m[0] for m in momenta])
    angular = np.array([m[1] for m in momenta])
    assert energy[0] > 1e-3 and np.linalg.norm(angular[0]) > 1e-2  # it really tumbles
    assert np.abs(energy - energy[0]).max() < 1e-8
    assert np.abs(linear - linear[0]).max() < 1e-8
    assert np.abs(angular - angular[0]).max() < 1e-8
    # The model's momentum is the plant's (Drake's spatial momentum about the world origin).
    check = TransferPlant(scenario.to_dict())
    x = states[-1]
    set_base_state(check.plant, check.context, check.index, x[:6], x[6:])
    L_WS_W = check.plant.CalcSpatialMomentumInWorldAboutPoint(check.context, np.zeros(3))
    assert np.abs(L_WS_W.translational() - linear[-1]).max() < 1e-12
    assert np.abs(L_WS_W.rotational() - angular[-1]).max() < 1e-12
