"""TrajectoryTracker: feed-forward plus PD feedback, attitude wrap, gain schedule. (Its command is
saturated by the Diagram's `thrust_saturation`: tests/diagrams/test_diagram.py.)"""

import dataclasses
import math

import numpy as np
import pytest

from diagrams.tracker import (
    ATTITUDE_DAMPING,
    ATTITUDE_STIFFNESS,
    CAPTURE_DAMPING,
    CAPTURE_STIFFNESS,
    POSITION_STIFFNESS,
    VELOCITY_DAMPING,
    TrajectoryTracker,
    attitude_gains,
    translation_gains,
)
from mission.scenario.loading import load_scenario
from mission.vehicles.base import wrap_angle
from mission.vehicles.registry import make_vehicle

KP, KD = [0.5, 0.5, 0.2], [4.0, 4.0, 0.3]
KP_HOLD, KD_HOLD = [8.0, 8.0, 0.2], [16.0, 16.0, 0.3]


@pytest.fixture
def tracker():
    return TrajectoryTracker(KP, KD, attitude_indices=[2], kp_hold=KP_HOLD, kd_hold=KD_HOLD)


def evaluate(tracker, reference, state):
    context = tracker.CreateDefaultContext()
    tracker.reference_port.FixValue(context, np.asarray(reference, float))
    tracker.state_port.FixValue(context, np.asarray(state, float))
    return tracker.generalized_force_port.Eval(context)


def test_ports(tracker):
    assert tracker.reference_port.get_name() == "reference" and tracker.reference_port.size() == 9
    assert tracker.state_port.get_name() == "state" and tracker.state_port.size() == 6
    assert tracker.generalized_force_port.get_name() == "generalized_force"
    assert tracker.generalized_force_port.size() == 3


def test_feed_forward_plus_feedback(tracker):
    reference = [1.0, 2.0, 0.5, 0.1, -0.1, 0.05, 0.02, -0.03, 0.004]
    state = [0.9, 2.05, 0.45, 0.12, -0.1, 0.0]
    # By hand: u = u_ff + kp (q_ref - q) + kd (v_ref - v), per axis.
    expected = [
        0.02 + 0.5 * 0.1 + 4.0 * (-0.02),
        -0.03 + 0.5 * (-0.05) + 4.0 * 0.0,
        0.004 + 0.2 * 0.05 + 0.3 * 0.05,
    ]
    np.testing.assert_allclose(evaluate(tracker, reference, state), expected, atol=1e-15)


def test_zero_error_gives_the_feed_forward(tracker):
    reference = [0.3, -0.2, 1.0, 0.05, 0.02, 0.1, 0.1, 0.2, -0.01]
    np.testing.assert_allclose(
        evaluate(tracker, reference, reference[:6]), reference[6:], atol=1e-15
    )


def test_attitude_error_is_wrapped(tracker):
    reference = [0, 0, math.pi - 0.1, 0, 0, 0.01, 0, 0, 0]  # moving: transfer gains
    state = [0, 0, -math.pi + 0.1, 0, 0, 0.01]  # 0.2 rad away across the cut, not 2 pi - 0.2
    u = evaluate(tracker, reference, state)
    assert u[2] == pytest.approx(0.2 * (-0.2))
    # The tracker wraps arrays with the vehicles' wrap_angle, elementwise as it does a float.
    angles = np.array([math.pi, -math.pi, 3 * math.pi / 2, -0.3, 7.0])
    np.testing.assert_array_equal(wrap_angle(angles), [wrap_angle(float(a)) for a in angles])
    np.testing.assert_allclose(
        wrap_angle(angles), [math.pi, math.pi, -math.pi / 2, -0.3, 7.0 - 2 * math.pi]
    )


def test_a_reference_at_rest_uses_the_station_keeping_gains(tracker):
    hold = [1.0, 1.0, 0.0, 0, 0, 0, 0, 0, 0]
    state = [0.99, 1.0, 0.0, 0.001, 0.0, 0.0]
    u = evaluate(tracker, hold, state)
    assert u[0] == pytest.approx(8.0 * 0.01 + 16.0 * (-0.001))
    moving = [1.0, 1.0, 0.0, 0, 0, 0, 1e-9, 0, 0]  # any feed-forward: transfer gains
    u = evaluate(tracker, moving, state)
    assert u[0] == pytest.approx(1e-9 + 0.5 * 0.01 + 4.0 * (-0.001))


def test_gains_come_from_the_scenario():
    """The gains by default scaled to the body: on table1's 12.731 kg and Izz of 0.085 kg m^2
    the planar tuning, 1 N/m, 5 N s/m (8 and 16 holding a pose), 0.2 N m/rad and 0.3 N m s/rad,
    to the last bit."""
    tracker = TrajectoryTracker.from_scenario(load_scenario("table1"))
    np.testing.assert_array_equal(tracker.kp, [1.0, 1.0, 0.2])
    np.testing.assert_array_equal(tracker.kd, [5.0, 5.0, 0.3])
    np.testing.assert_array_equal(tracker.kp_hold, [8.0, 8.0, 0.2])
    np.testing.assert_array_equal(tracker.kd_hold, [16.0, 16.0, 0.3])


def test_translation_gains_scale_with_the_mass_unless_given(debris3d):
    """POSITION_STIFFNESS ... CAPTURE_DAMPING times the body's mass: the planar loops (omega_n
    and zeta) on every body; a scenario's own gains are used as given."""
    vehicle = make_vehicle(debris3d)
    assert vehicle.mass > 15  # 19.7 kg, against the planar default's 12.731
    kp, kd, kp_hold, kd_hold = translation_gains(debris3d.simulation, vehicle)
    assert kp == pytest.approx(POSITION_STIFFNESS * vehicle.mass)
    assert kd == pytest.approx(VELOCITY_DAMPING * vehicle.mass)
    assert kp_hold == pytest.approx(CAPTURE_STIFFNESS * vehicle.mass)
    assert kd_hold == pytest.approx(CAPTURE_DAMPING * vehicle.mass)
    given = dataclasses.replace(
        debris3d.simulation,
        position_gain=2.0,
        velocity_gain=3.0,
        capture_position_gain=4.0,
        capture_velocity_gain=6.0,
    )
    assert translation_gains(given, vehicle) == (2.0, 3.0, 4.0, 6.0)
    tracker = TrajectoryTracker.from_scenario(dataclasses.replace(debris3d, simulation=given))
    np.testing.assert_array_equal(tracker.kp[:3], [2.0] * 3)
    np.testing.assert_array_equal(tracker.kd_hold[:3], [6.0] * 3)


def test_attitude_gains_scale_with_the_inertia_unless_given(debris3d):
    """Per attitude axis, ATTITUDE_STIFFNESS and ATTITUDE_DAMPING times the body's inertia about
    it (one loop, omega_n 1.53 rad/s and zeta 1.15, on every body); a scenario's own gains are
    used as given, on every axis."""
    vehicle = make_vehicle(debris3d)
    kp, kd = attitude_gains(debris3d.simulation, vehicle)
    inertias = vehicle.attitude_inertias
    assert inertias.shape == (3,) and (inertias > 0.4).all()  # 0.52-0.62 kg m^2
    np.testing.assert_allclose(kp, ATTITUDE_STIFFNESS * inertias)
    np.testing.assert_allclose(kd, ATTITUDE_DAMPING * inertias)
    omega = np.sqrt(kp / inertias)
    np.testing.assert_allclose(omega, math.sqrt(0.2 / 0.085))
    np.testing.assert_allclose(kd / (2 * omega * inertias), 0.3 / (2 * math.sqrt(0.2 * 0.085)))
    given = dataclasses.replace(debris3d.simulation, attitude_gain=0.4, angular_rate_gain=0.5)
    kp, kd = attitude_gains(given, vehicle)
    np.testing.assert_array_equal(kp, [0.4] * 3)
    np.testing.assert_array_equal(kd, [0.5] * 3)


def test_rejects_negative_or_non_finite_gains_and_no_coordinates():
    for bad in ([-1, 0, 0], [float("nan"), 1, 1], [float("inf"), 1, 1]):
        with pytest.raises(ValueError, match="needs finite gains >= 0"):
            TrajectoryTracker(bad, KD, attitude_indices=[2])
    with pytest.raises(ValueError, match="at least one coordinate"):
        TrajectoryTracker([], [], attitude_indices=[])
    with pytest.raises(ValueError, match="attitude_indices must be integers"):
        TrajectoryTracker([1, 1, 1], KD, attitude_indices=[1.7])


@pytest.fixture(scope="module")
def debris3d():
    return load_scenario("debris3d")


def test_spatial_tracker_speaks_the_six_coordinates(debris3d):
    tracker = TrajectoryTracker.from_scenario(debris3d)
    assert tracker.reference_port.size() == 18 and tracker.state_port.size() == 12
    assert tracker.generalized_force_port.size() == 6
    sim, vehicle = debris3d.simulation, make_vehicle(debris3d)
    ka, kw = attitude_gains(sim, vehicle)
    kp, _, _, kd_hold = translation_gains(sim, vehicle)
    np.testing.assert_array_equal(tracker.kp, [kp] * 3 + list(ka))
    np.testing.assert_array_equal(tracker.kd_hold, [kd_hold] * 3 + list(kw))
    np.testing.assert_array_equal(tracker.attitude_indices, [3, 4, 5])


def test_spatial_feedback_on_every_coordinate_with_the_yaw_error_wrapped(debris3d):
    tracker = TrajectoryTracker.from_scenario(debris3d)
    sim, vehicle = debris3d.simulation, make_vehicle(debris3d)
    kp, kd, _, _ = translation_gains(sim, vehicle)
    ka, kw = attitude_gains(sim, vehicle)
    q_ref = [1.0, 2.0, -0.5, 0.1, -0.2, math.pi - 0.05]
    v_ref = [0.05, 0.0, -0.02, 0.01, 0.0, 0.02]
    u_ff = [0.1, -0.2, 0.05, 0.01, -0.02, 0.005]
    q = [0.98, 2.01, -0.47, 0.12, -0.25, -math.pi + 0.05]  # yaw 0.1 rad away across the cut
    v = [0.04, 0.01, -0.02, 0.0, 0.01, 0.0]
    expected = [
        0.1 + kp * 0.02 + kd * 0.01,
        -0.2 + kp * (-0.01) + kd * (-0.01),
        0.05 + kp * (-0.03) + kd * 0.0,
        0.01 + ka[0] * (-0.02) + kw[0] * 0.01,
        -0.02 + ka[1] * 0.05 + kw[1] * (-0.01),
        0.005 + ka[2] * (-0.1) + kw[2] * 0.02,
    ]
    u = evaluate(tracker, q_ref + v_ref + u_ff, q + v)
    np.testing.assert_allclose(u, expected, atol=1e-12)


def test_spatial_hold_gains(debris3d):
    tracker = TrajectoryTracker.from_scenario(debris3d)
    sim = debris3d.simulation
    hold = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0] + [0.0] * 12  # a pose at rest: station keeping
    u = evaluate(tracker, hold, [0.0, 0.0, 0.995, 0.0, 0.0, 0.01] + [0.0] * 6)
    vehicle = make_vehicle(debris3d)
    assert u[2] == pytest.approx(translation_gains(sim, vehicle)[2] * 0.005)
    ka, _ = attitude_gains(sim, vehicle)
    assert u[5] == pytest.approx(ka[2] * (-0.01))


def test_inputs_of_another_size_or_not_finite_are_named(tracker):
    n = tracker.num_coordinates
    reference, state = np.zeros(3 * n), np.zeros(2 * n)
    with pytest.raises(ValueError, match=rf"state has shape \(9,\), expected \({2 * n},\)"):
        tracker.control(reference, np.zeros(9))
    with pytest.raises(ValueError, match=rf"reference has shape \(5,\), expected \({3 * n},\)"):
        tracker.control(np.zeros(5), state)
    with pytest.raises(ValueError, match="reference is not finite"):
        tracker.control(np.full(3 * n, np.nan), state)  # else a NaN command reaches the plant
    with pytest.raises(ValueError, match="state is not finite"):
        tracker.control(reference, np.r_[np.inf, np.zeros(2 * n - 1)])


def test_gains_of_another_length_than_kp_are_named():
    with pytest.raises(ValueError, match=r"kd has 2 gains, expected 3 \(one per coordinate"):
        TrajectoryTracker([1, 1, 1], [1, 1], attitude_indices=[2])
    with pytest.raises(ValueError, match=r"kp_hold has 4 gains, expected 2"):
        TrajectoryTracker([1, 1], [1, 1], attitude_indices=[], kp_hold=[[1, 1], [1, 1]])
    with pytest.raises(ValueError, match=r"kd must be numbers, got 'fast'"):
        TrajectoryTracker([1, 1], "fast", attitude_indices=[])
