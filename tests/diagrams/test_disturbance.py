"""RandomForceDisturbance: seeded, piecewise constant, the right scale on force and torque."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from diagrams.disturbance import RandomForceDisturbance


def make(sigma=0.05, period=2.0, arm=0.1, seed=0):
    return RandomForceDisturbance(sigma, period=period, torque_arm=arm, seed=seed)


def output_at(system, times):
    context = system.CreateDefaultContext()
    simulator = Simulator(system, context)
    values = []
    for t in times:
        simulator.AdvanceTo(t)
        values.append(system.generalized_force_port.Eval(context).copy())
    return np.array(values)


def test_port():
    system = make()
    assert system.generalized_force_port.get_name() == "generalized_force"
    assert system.generalized_force_port.size() == 3


def test_default_context_holds_the_first_sample():
    system = make()
    context = system.CreateDefaultContext()
    np.testing.assert_array_equal(system.generalized_force_port.Eval(context), system.sample(0))


def test_piecewise_constant_over_each_period():
    system = make(period=2.0)
    values = output_at(system, [0.5, 1.9, 2.1, 3.9, 4.5])
    np.testing.assert_array_equal(values[0], system.sample(0))
    np.testing.assert_array_equal(values[1], system.sample(0))
    np.testing.assert_array_equal(values[2], system.sample(1))
    np.testing.assert_array_equal(values[3], system.sample(1))
    np.testing.assert_array_equal(values[4], system.sample(2))
    assert not np.allclose(values[0], values[2])


def test_seeded():
    np.testing.assert_array_equal(make(seed=3).sample(7), make(seed=3).sample(7))
    assert not np.allclose(make(seed=3).sample(7), make(seed=4).sample(7))


def test_scale_of_force_and_torque():
    sigma, arm = 0.05, 0.1
    system = make(sigma=sigma, arm=arm)
    samples = np.array([system.sample(k) for k in range(4000)])
    std = samples.std(axis=0)
    assert std[0] == pytest.approx(sigma, rel=0.05)
    assert std[1] == pytest.approx(sigma, rel=0.05)
    assert std[2] == pytest.approx(sigma * arm, rel=0.05)
    assert np.abs(samples.mean(axis=0)).max() < 4 * sigma / np.sqrt(4000)


def test_zero_sigma_is_silent():
    np.testing.assert_array_equal(output_at(make(sigma=0.0), [0.0, 3.0]), np.zeros((2, 3)))


def test_a_simulation_started_later_holds_that_periods_sample():
    system = make(period=1.0)
    context = system.CreateDefaultContext()
    context.SetTime(2.5)
    simulator = Simulator(system, context)
    simulator.Initialize()
    np.testing.assert_array_equal(system.generalized_force_port.Eval(context), system.sample(2))
    simulator.AdvanceTo(3.2)
    np.testing.assert_array_equal(system.generalized_force_port.Eval(context), system.sample(3))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"sigma": np.nan},
        {"sigma": np.inf},
        {"sigma": "0.1"},  # a word, not a TypeError from math
        {"arm": np.nan},
        {"period": np.inf},
        {"seed": 1.7},
        {"seed": -1},  # NumPy's generators take seeds >= 0: named here, not at the first sample
    ],
)
def test_rejects_values_that_are_not_finite_or_a_seed_that_is_no_integer(kwargs):
    with pytest.raises(ValueError, match="disturbance needs"):
        make(**kwargs)
    with pytest.raises(ValueError, match="force_dims, torque_dims >= 0"):
        RandomForceDisturbance(0.1, period=1.0, torque_arm=0.1, seed=0, force_dims=-1)


def test_rejects_bad_parameters():
    message = r"disturbance needs finite sigma >= 0, torque_arm >= 0, period > 0; got"
    with pytest.raises(ValueError, match=message + r" -1\.0,"):
        make(sigma=-1.0)
    with pytest.raises(ValueError, match=message + r" .*, 0\.0$"):
        make(period=0.0)


def test_spatial_sizes_force_on_three_axes_and_torque_on_three_angles():
    system = RandomForceDisturbance(
        0.1, period=2.0, torque_arm=0.2, seed=3, force_dims=3, torque_dims=3
    )
    assert system.generalized_force_port.size() == 6
    draw = np.random.default_rng([3, 4]).standard_normal(6)
    np.testing.assert_allclose(
        system.sample(4), np.array([0.1, 0.1, 0.1, 0.02, 0.02, 0.02]) * draw, rtol=1e-15
    )


def test_two_of_them_fit_in_one_diagram():
    """Systems added unnamed get Drake's unique names (a fixed default name would make Build
    exit on the second one)."""
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    for seed in (0, 1):
        builder.AddSystem(make(seed=seed))
    diagram = builder.Build()
    names = [system.get_name() for system in diagram.GetSystems()]
    assert len(set(names)) == 2
