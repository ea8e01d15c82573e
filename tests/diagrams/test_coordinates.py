"""The vehicle's coordinates inside the simulation plant: selectors and state writing."""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from diagrams.coordinates import (
    set_vehicle_state,
    vehicle_force_selector,
    vehicle_state,
    vehicle_state_selector,
)
from mission.scenario.loading import load_scenario
from mission.vehicles.registry import make_vehicle

BASE_JOINTS = ("base_x", "base_y", "base_z", "base_roll", "base_pitch", "base_yaw")
ARM_JOINTS = ("shoulder_yaw", "shoulder_pitch", "elbow_pitch")


@pytest.fixture(scope="module")
def spatial():
    vehicle = make_vehicle(load_scenario("debris3d"))
    plant = MultibodyPlant(time_step=0.0)
    vehicle.add_model(plant)
    plant.Finalize()
    return vehicle, plant


def test_the_state_selector_reads_q_and_v_in_the_vehicle_order(spatial):
    vehicle, plant = spatial
    context = plant.CreateDefaultContext()
    q = np.array([1.0, -2.0, 0.5, 0.1, -0.2, 2.5])
    v = np.array([0.01, 0.02, -0.03, 0.04, -0.05, 0.06])
    positions, velocities = plant.GetPositions(context), plant.GetVelocities(context)
    for name, position, rate in zip(BASE_JOINTS, q, v):  # placed by joint name
        joint = plant.GetJointByName(name)
        positions[joint.position_start()] = position
        velocities[joint.velocity_start()] = rate
    plant.SetPositionsAndVelocities(context, np.concatenate([positions, velocities]))
    selector = vehicle_state_selector(vehicle, plant)
    assert selector.shape == (12, 18)
    np.testing.assert_array_equal(selector @ plant.GetPositionsAndVelocities(context), [*q, *v])


def test_the_force_selector_drives_the_base_joints_and_leaves_the_arm_alone(spatial):
    vehicle, plant = spatial
    selector = vehicle_force_selector(vehicle, plant)
    assert selector.shape == (9, 6)
    u = np.arange(1.0, 7.0)
    tau = selector @ u
    for name, value in zip(BASE_JOINTS, u):
        assert tau[plant.GetJointByName(name).velocity_start()] == value
    for name in ARM_JOINTS:
        assert tau[plant.GetJointByName(name).velocity_start()] == 0.0


def test_setting_the_vehicle_state_keeps_the_stowed_arm(spatial):
    vehicle, plant = spatial
    context = plant.CreateDefaultContext()
    vehicle.prepare_context(plant, context)
    state = vehicle.rest_state([0.5, 0.2, -0.3], [0.1, 0.0, -1.0])
    set_vehicle_state(vehicle, plant, context, state)
    np.testing.assert_array_equal(vehicle_state(vehicle, plant, context), state)
    for name, angle in zip(ARM_JOINTS, vehicle.stowed_joints):
        assert plant.GetJointByName(name).get_angle(context) == angle


def test_the_planar_selectors_pick_the_planar_joint_and_skip_the_arm():
    vehicle = make_vehicle(load_scenario("table1"))
    plant = MultibodyPlant(time_step=0.0)
    vehicle.add_model(plant)
    plant.Finalize()
    assert plant.num_positions() == 6  # x, y, theta, then shoulder, elbow, wrist
    eye = np.eye(12)
    np.testing.assert_array_equal(vehicle_state_selector(vehicle, plant), eye[[0, 1, 2, 6, 7, 8]])
    np.testing.assert_array_equal(vehicle_force_selector(vehicle, plant), np.eye(6)[:, :3])
    context = plant.CreateDefaultContext()
    vehicle.prepare_context(plant, context)
    state = vehicle.rest_state([0.5, -0.2], 1.0)
    set_vehicle_state(vehicle, plant, context, state)
    np.testing.assert_array_equal(vehicle_state(vehicle, plant, context), state)
    np.testing.assert_array_equal(plant.GetPositions(context)[3:], vehicle.stowed_joints)
