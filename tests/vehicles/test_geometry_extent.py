"""The farthest point of each collision shape from the base's origin, which `Vehicle.check_model`
holds within spacecraft.body_radius (mission/vehicles/geometry_extent.py)."""

from __future__ import annotations

import math

import pytest
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, HalfSpace, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from mission.scenario.loading import load_scenario
from mission.vehicles.geometry_extent import _shape_reach, geometry_extent
from mission.vehicles.model_inspection import model_digest
from mission.vehicles.registry import make_vehicle

AT_ORIGIN = RigidTransform()
OUT_ON_X = RigidTransform([0.3, 0.0, 0.0])


@pytest.mark.parametrize(
    "shape, pose, dims, reach",
    [
        (Sphere(0.1), OUT_ON_X, 3, 0.4),
        (Box(0.2, 0.2, 0.2), AT_ORIGIN, 3, math.sqrt(3) * 0.1),
        (Box(0.2, 0.2, 0.2), AT_ORIGIN, 2, math.sqrt(2) * 0.1),  # the planar vehicle's plane
        (Box(0.2, 0.4, 0.02), OUT_ON_X, 3, math.sqrt(0.4**2 + 0.2**2 + 0.01**2)),
        (Capsule(0.05, 0.2), AT_ORIGIN, 3, 0.15),
        (Cylinder(0.1, 0.2), AT_ORIGIN, 3, math.sqrt(0.1**2 + 0.1**2)),
        (Cylinder(0.1, 0.2), AT_ORIGIN, 2, 0.1),
        (Ellipsoid(0.1, 0.2, 0.3), AT_ORIGIN, 3, math.sqrt(0.14)),  # its box's corner: above
    ],
)
def test_each_shapes_farthest_point(shape, pose, dims, reach):
    assert _shape_reach(shape, pose, dims) == pytest.approx(reach, rel=2e-3)


def test_a_mesh_reaches_as_far_as_its_farthest_vertex(tmp_path):
    obj = tmp_path / "tetra.obj"
    obj.write_text("v 0 0 0\nv 0.5 0 0\nv 0 0.2 0\nv 0 0 0.1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    assert _shape_reach(Convex(str(obj)), OUT_ON_X, 3) == pytest.approx(0.8)


@pytest.mark.parametrize(
    "name, reach, shape",
    [
        ("table1", 0.1414, "hull"),
        ("debris3d", 0.4272, "solar_panel_right"),
        ("inspector4", 0.3766, "elbow_housing"),
    ],
)
def test_the_built_in_spacecraft_lie_within_their_keep_out_radius(name, reach, shape):
    vehicle = make_vehicle(load_scenario(name))
    model = vehicle.model
    found = geometry_extent(model, model_digest(model), vehicle.stowed_arm, vehicle.position_dims)
    assert found[0] == pytest.approx(reach, abs=1e-4) and found[1] == shape
    assert found[0] <= vehicle.body_radius


def test_a_cylinders_reach_is_never_under_estimated():
    """Between two rim samples: a thin disc 0.15 m out, turned so that its farthest point lies
    halfway between two of the polygon's corners."""
    disc = Cylinder(0.3, 0.01)
    pose = RigidTransform(RotationMatrix.MakeZRotation(math.pi / 64), [0.15, 0.0, 0.0])
    true = math.hypot(0.15 + 0.3, 0.005)  # the rim point on the line from the origin
    assert true <= _shape_reach(disc, pose, 3) <= true * 1.0013


def test_a_half_space_has_no_extent():
    with pytest.raises(ValueError, match="HalfSpace has no extent"):
        _shape_reach(HalfSpace(), AT_ORIGIN, 3)
