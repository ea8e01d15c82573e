"""The spatial vehicle's transfer dynamics against the MultibodyPlant: agreement and speed.

Prints, over random states within the bounds, the largest difference between mission.vehicles.rigid_body
and Drake (CalcMassMatrix, CalcBiasTerm, and the AutoDiffXd plant for the Jacobians), the time of
one batched evaluation of u and its Jacobians at the 49 collocation points of a leg against the
same with the AutoDiffXd plant point by point, and the drift of a torque-free tumble of the plant
over 100 s (tests/vehicles/test_rigid_body.py asserts the same with fewer samples).

    python benchmarks/dynamics3d.py [--states 200]
"""

from __future__ import annotations

import sys
import time

import numpy as np
from arguments import script_parser
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

from mission.cli.common import positive_int
from mission.cli.interrupts import run_script
from mission.legs.check import TransferPlant
from mission.scenario.loading import load_scenario
from mission.vehicles.registry import make_vehicle


def random_states(count, rng):
    q = np.hstack(
        [
            rng.uniform(-3, 3, (count, 3)),
            rng.uniform(-1.0, 1.0, (count, 2)),
            rng.uniform(-6, 6, (count, 1)),
        ]
    )
    v = np.hstack([rng.uniform(-0.2, 0.2, (count, 3)), rng.uniform(-0.3, 0.3, (count, 3))])
    return q, v, rng.uniform(-0.1, 0.1, (count, 6))


def plant_terms(plant, context, index, q, v):
    positions = plant.GetPositions(context)
    positions[index] = q
    velocities = np.zeros(plant.num_velocities(), dtype=positions.dtype)
    velocities[index] = v
    plant.SetPositions(context, positions)
    plant.SetVelocities(context, velocities)
    return plant.CalcMassMatrix(context)[np.ix_(index, index)], plant.CalcBiasTerm(context)[index]


def main(argv=None) -> int:
    parser = script_parser(__doc__)
    parser.add_argument("--states", type=positive_int, default=200)
    args = parser.parse_args(argv)
    scenario = load_scenario("debris3d")
    vehicle = make_vehicle(scenario)
    model = vehicle.rigid_body
    plant, context = vehicle.make_transfer_plant()
    index = vehicle.plant_indices(plant)
    plant_ad = plant.ToAutoDiffXd()
    context_ad = plant_ad.CreateDefaultContext()
    context_ad.SetTimeStateAndParametersFrom(context)
    q, v, a = random_states(args.states, np.random.default_rng(0))

    worst = {"D": 0.0, "Cv": 0.0, "du/dq": 0.0, "du/dv": 0.0, "du/da": 0.0}
    u, Jq, Jv, Ja = model.inverse_dynamics_jacobians(q, v, a)
    for j in range(args.states):
        M, bias = plant_terms(plant, context, index, q[j], v[j])
        worst["D"] = max(worst["D"], np.abs(model.mass_matrix(q[j]) - M).max())
        worst["Cv"] = max(worst["Cv"], np.abs(model.bias(q[j], v[j]) - bias).max())
        seeded = InitializeAutoDiff(np.concatenate([q[j], v[j]])).ravel()
        M_ad, bias_ad = plant_terms(plant_ad, context_ad, index, seeded[:6], seeded[6:])
        gradient = ExtractGradient(M_ad @ a[j] + bias_ad)
        worst["du/dq"] = max(worst["du/dq"], np.abs(Jq[j] - gradient[:, :6]).max())
        worst["du/dv"] = max(worst["du/dv"], np.abs(Jv[j] - gradient[:, 6:]).max())
        worst["du/da"] = max(worst["du/da"], np.abs(Ja[j] - ExtractValue(M_ad)).max())
    print(f"agreement with the plant over {args.states} random states (largest difference):")
    for name, value in worst.items():
        print(f"  {name:6s} {value:.2e}")

    points = 49  # knots and midpoints of a 25-knot leg (states of their own: any --states)
    q, v, a = random_states(points, np.random.default_rng(1))
    started = time.perf_counter()
    for _ in range(20):
        model.inverse_dynamics_jacobians(q[:points], v[:points], a[:points])
    ours = (time.perf_counter() - started) / 20
    started = time.perf_counter()
    for j in range(points):
        seeded = InitializeAutoDiff(np.concatenate([q[j], v[j]])).ravel()
        M_ad, bias_ad = plant_terms(plant_ad, context_ad, index, seeded[:6], seeded[6:])
        ExtractGradient(M_ad @ a[j] + bias_ad)
    theirs = time.perf_counter() - started
    print(
        f"u and Jacobians at {points} points: {ours * 1e3:.2f} ms batched (complex step), "
        f"{theirs * 1e3:.1f} ms with the AutoDiffXd plant point by point"
    )

    check = TransferPlant(scenario.to_dict())
    minor = np.linalg.eigh(model.inertia)[1][:, 0]
    x = np.concatenate(
        [[0.1, -0.2, 0.3, 0.0, 0.0, 0.0, 0.02, -0.01, 0.03], 0.3 * minor + [0.0, 0.03, 0.02]]
    )
    energy0, (linear0, angular0) = model.kinetic_energy(x[:6], x[6:]), model.momentum(x[:6], x[6:])
    h, zero, drift = 0.01, np.zeros(6), [0.0, 0.0, 0.0]
    for _ in range(10_000):
        k1 = check.derivatives(x, zero)
        k2 = check.derivatives(x + h / 2 * k1, zero)
        k3 = check.derivatives(x + h / 2 * k2, zero)
        k4 = check.derivatives(x + h * k3, zero)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        linear, angular = model.momentum(x[:6], x[6:])
        drift = [
            max(drift[0], abs(model.kinetic_energy(x[:6], x[6:]) - energy0)),
            max(drift[1], np.abs(linear - linear0).max()),
            max(drift[2], np.abs(angular - angular0).max()),
        ]
    print(
        f"torque-free tumble of the plant, 100 s (RK4, h = 0.01 s; energy {energy0:.4f} J, "
        f"|L| {np.linalg.norm(angular0):.4f} N m s): drift of kinetic energy {drift[0]:.1e} J, "
        f"linear momentum {drift[1]:.1e} N s, angular momentum {drift[2]:.1e} N m s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(run_script(main))
