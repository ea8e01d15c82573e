"""How a scenario reads for each vehicle: the shape of its positions and attitude, and which
fields its model supplies. The scenario layer's view of a vehicle (validation and random
layouts ask `FORMS[scenario.vehicle]`, never the vehicle's name); the vehicles themselves are
`mission.vehicles`, and a new one adds its form here (docs/architecture.md).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class VehicleForm:
    coordinates: tuple[str, ...]  # the position coordinates, p_WB = q[:dims]
    attitude: tuple[str, ...]  # the attitude angles [rad]: one is a scalar in the YAML
    tilted: tuple[str, ...]  # the angles bounds.tilt_deg limits (none: no tilt bound)
    mass_from_model: bool  # the composite's mass and inertia are the model's, not the scenario's
    layout_suffix: str  # appended to a random layout's name

    @property
    def dims(self) -> int:
        return len(self.coordinates)

    @property
    def position_text(self) -> str:
        """The coordinates as messages name them: [x, y] or [x, y, z]."""
        return "[" + ", ".join(self.coordinates) + "]"

    @property
    def attitude_text(self) -> str:
        """The attitude as messages name it: theta or [roll, pitch, yaw]."""
        names = ", ".join(self.attitude)
        return names if len(self.attitude) == 1 else f"[{names}]"

    @property
    def zero_attitude(self) -> str:
        """The attitude at rest as YAML text: 0.0 or [0.0, 0.0, 0.0]."""
        zeros = ", ".join("0.0" for _ in self.attitude)
        return zeros if len(self.attitude) == 1 else f"[{zeros}]"


FORMS = {
    # the air bearing: the plane, its heading theta; the scenario gives the composite's mass and
    # Izz (docs/method.md, section 2)
    "planar": VehicleForm(
        coordinates=("x", "y"),
        attitude=("theta",),
        tilted=(),
        mass_from_model=False,
        layout_suffix="",
    ),
    # free flight: roll and pitch within bounds.tilt_deg, away from the roll-pitch-yaw
    # singularity; mass properties from the model (section 10)
    "spatial": VehicleForm(
        coordinates=("x", "y", "z"),
        attitude=("roll", "pitch", "yaw"),
        tilted=("roll", "pitch"),
        mass_from_model=True,
        layout_suffix="-spatial",
    ),
}
VEHICLES = tuple(FORMS)
