"""The vehicles by name: `make_vehicle(scenario)` builds the one `scenario.vehicle` names.

A new vehicle implements `mission.vehicles.base.Vehicle` and is registered here; its name must
also be one the scenario accepts (`mission.scenario.vehicle_forms.VEHICLES`).
"""

from __future__ import annotations

from mission.scenario.types import Scenario
from mission.vehicles.base import Vehicle
from mission.vehicles.planar import PlanarVehicle
from mission.vehicles.spatial import SpatialVehicle

VEHICLE_TYPES: dict[str, type[Vehicle]] = {"planar": PlanarVehicle, "spatial": SpatialVehicle}


def make_vehicle(scenario: Scenario) -> Vehicle:
    """The vehicle object for `scenario.vehicle`."""
    try:
        vehicle_type = VEHICLE_TYPES[scenario.vehicle]
    except KeyError:
        raise ValueError(f"vehicle: {scenario.vehicle!r} is not available") from None
    return vehicle_type.from_scenario(scenario)
