"""The vehicle's coordinates inside a simulation plant.

The supervisor and the tracker speak the vehicle's state x = [q, v] and generalized force u
(n = vehicle.num_positions coordinates: 3 planar, 6 spatial). The simulation plant may carry more
coordinates than the vehicle (both models' arm joints, locked at their stowed angles by
`vehicle.prepare_context` in the pose-capture simulation) and may order the vehicle's own differently (the spatial chain is x, y,
z, yaw, pitch, roll). `vehicle.plant_indices(plant)` says where q's coordinates sit in the plant's
positions, which are also where v's sit in its velocities and u's in its generalized forces. Two
constant selector matrices carry the mapping, as MatrixGain systems in the Diagram:

    x_vehicle = S x_plant      S = vehicle_state_selector(vehicle, plant), (2 n, nq + nv)
    tau_plant = B u            B = vehicle_force_selector(vehicle, plant), (nv, n)

B leaves the extra coordinates' generalized forces at zero (a locked joint ignores them anyway).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from mission.vehicles.base import Vehicle


def _indices(vehicle: Vehicle, plant: MultibodyPlant) -> np.ndarray:
    indices = np.asarray(vehicle.plant_indices(plant), int)
    if indices.shape != (vehicle.num_positions,) or len(set(indices.tolist())) != len(indices):
        raise ValueError(
            f"plant_indices must be {vehicle.num_positions} distinct indices, got {indices}"
        )
    if plant.num_positions() != plant.num_velocities():
        raise ValueError("the simulation plant needs q' = v (as many positions as velocities)")
    return indices


def vehicle_state_selector(vehicle: Vehicle, plant: MultibodyPlant) -> np.ndarray:
    """S (2 n, nq + nv) with [q, v] of the vehicle = S [q_plant, v_plant]."""
    indices = _indices(vehicle, plant)
    n, nq = vehicle.num_positions, plant.num_positions()
    selector = np.zeros((2 * n, nq + plant.num_velocities()))
    selector[np.arange(n), indices] = 1.0
    selector[n + np.arange(n), nq + indices] = 1.0
    return selector


def vehicle_force_selector(vehicle: Vehicle, plant: MultibodyPlant) -> np.ndarray:
    """B (nv, n) with the plant's applied generalized force = B u (zero on extra coordinates)."""
    indices = _indices(vehicle, plant)
    selector = np.zeros((plant.num_velocities(), vehicle.num_inputs))
    selector[indices, np.arange(vehicle.num_inputs)] = 1.0
    return selector


def set_vehicle_state(vehicle: Vehicle, plant: MultibodyPlant, context, state) -> None:
    """Writes the vehicle state [q, v] into the plant's `context`, leaving the other coordinates
    (e.g. the stowed arm set by `vehicle.prepare_context`) as they are."""
    indices = _indices(vehicle, plant)
    state = np.asarray(state, float)
    n = vehicle.num_positions
    q, v = plant.GetPositions(context).copy(), plant.GetVelocities(context).copy()
    q[indices], v[indices] = state[:n], state[n:]
    plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))


def vehicle_state(vehicle: Vehicle, plant: MultibodyPlant, context) -> np.ndarray:
    """The vehicle state [q, v] read from the plant's `context`."""
    return vehicle_state_selector(vehicle, plant) @ plant.GetPositionsAndVelocities(context)
