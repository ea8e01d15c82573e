"""The learned leg model: the GP recovers a smooth TOA law with an uncertainty that covers its
errors, fits deterministically, and predicts arrival states for both vehicles through the vehicle
interface (no obstacle in the way: the capture pose facing the target from the start)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mission.planning.leg_model import FEATURES, LegModel, TOAModel, held_out_error
from mission.scenario.loading import load_scenario
from mission.vehicles.registry import make_vehicle
from tests.fake_legs import rest_to_rest_leg


def _synthetic(count: int, seed: int):
    rng = np.random.default_rng(seed)
    X = np.zeros((count, len(FEATURES)))
    X[:, 0] = np.sqrt(rng.uniform(0.1, 5.0, count))  # sqrt of the path length
    X[:, 2] = rng.uniform(0.0, math.pi, count)  # turn
    X[:, 6] = rng.uniform(0.7, 1.0, count)
    toa = 27.6 * X[:, 0] + 1.5 * np.sin(X[:, 2]) + rng.normal(0.0, 0.2, count)
    return X, toa


def test_the_gp_recovers_a_smooth_law_with_a_calibrated_uncertainty():
    X, toa = _synthetic(120, 0)
    model = TOAModel().fit(X[:60], toa[:60])
    prediction = model.predict(X[60:])
    error = np.abs(prediction.mean - toa[60:])
    assert np.sqrt(np.mean(error**2)) < 0.35  # noise 0.2 s; the line alone misses by ~1 s
    within_two = np.mean(error <= 2 * prediction.std)
    assert 0.85 <= within_two <= 1.0


def test_a_fit_is_a_deterministic_function_of_the_legs():
    X, toa = _synthetic(50, 1)
    first = TOAModel().fit(X, toa).predict(X[:10])
    second = TOAModel().fit(X.copy(), toa.copy()).predict(X[:10])
    assert first.mean.tobytes() == second.mean.tobytes()
    assert first.std.tobytes() == second.std.tobytes()


@pytest.mark.parametrize("name", ["table1", "debris3d"])
def test_both_vehicles_predict_capture_pose_arrivals_and_learn_their_toa(name):
    scenario = load_scenario(name)
    scenario = scenario.replace(obstacles=[])  # the fake legs fly straight through anything
    vehicle = make_vehicle(scenario)
    x0 = vehicle.rest_state(scenario.start.position, scenario.start.attitude)
    legs, x = [], x0
    for task in scenario.task_ids * 2:  # twenty rest-to-rest legs, TOA = 4 sqrt(L) + 10
        target = np.asarray(scenario.task(task).position, float)
        length = float(np.linalg.norm(target - vehicle.position(x)))
        leg = rest_to_rest_leg(scenario, x, task, 10.0 + 4.0 * math.sqrt(length))
        legs.append(leg)
        x = leg.arrival_state
    model = LegModel.of(scenario, vehicle).fit(legs[:12])
    errors = held_out_error(model, legs[12:], lambda toa: 100 * math.exp(-0.05 * toa))
    dims = vehicle.position_dims
    assert errors["legs"] == 8
    assert errors["arrival_median"] < 1e-9  # the fake legs arrive at that very capture pose
    assert errors["toa_mae"] < 0.5
    prediction = model.predict([legs[12].start_state], [legs[12].target])
    assert prediction.arrival.shape == (1, 2 * vehicle.num_positions)
    assert np.linalg.norm(prediction.arrival[0, :dims] - legs[12].arrival_state[:dims]) < 1e-9
