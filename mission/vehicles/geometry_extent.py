"""How far the stowed spacecraft's collision geometry reaches from the base's origin.

The obstacles' keep-out zones and every leg's clearance hold the spacecraft only within
`spacecraft.body_radius` of the base's origin, so all of its collision geometry (the hull, the
solar panels, the stowed arm) must lie within it (`Vehicle.check_model`). On the model
inspection's own plant and SceneGraph (the model parsed once, `inspect_model`), each shape's
farthest point is found in the base frame with the arm at its stowed angles: exactly for spheres, boxes, capsules and meshes (their
convex hulls); for cylinders from the 64 corners of a polygon drawn about each rim (an
over-estimate by at most 0.12 % of the radius, never an under-estimate), and for ellipsoids from
their bounding box's corners (an over-estimate). A half space or a shape of no known extent is
refused.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Mesh, Sphere
from pydrake.multibody.tree import BodyIndex

from mission.errors import ScenarioError
from mission.vehicles.model_inspection import inspect_model, stowed_context
from mission.vehicles.spacecraft_model import ModelSpec

RIM_POINTS = 64  # corners of the polygon drawn about a cylinder's rim (it holds the rim)


@functools.lru_cache(maxsize=32)
def geometry_extent(spec: ModelSpec, digest: str, stowed_arm, dims: int) -> tuple[float, str]:
    """(the largest distance [m] from the base body's origin, over its first `dims` axes, of a
    point of the spacecraft's collision geometry with the arm at its stowed angles `stowed_arm`
    ((joint, angle [rad]) pairs); that geometry's name), or (0.0, "") for a model without
    collision geometry; cached per model, content (`digest`: the key only) and stowed angles."""
    del digest
    plant, context = stowed_context(spec, stowed_arm)  # the inspection's plant, which has it
    base = plant.GetBodyByName(spec.base_body).body_frame()
    inspector = inspect_model(spec).scene_graph.model_inspector()
    farthest = (0.0, "")
    for index in range(plant.num_bodies()):  # (the world body holds none of the model's)
        body = plant.get_body(BodyIndex(index))
        X_AB = plant.CalcRelativeTransform(context, base, body.body_frame())
        for geometry in plant.GetCollisionGeometriesForBody(body):
            X_AG = X_AB @ inspector.GetPoseInFrame(geometry)
            name = inspector.GetName(geometry).rpartition("::")[2]  # not the model's scope
            try:
                reach = _shape_reach(inspector.GetShape(geometry), X_AG, dims)
            except ValueError as error:
                raise ScenarioError(f"spacecraft.model: {spec.name}: {error} ('{name}')") from None
            farthest = max(farthest, (reach, name))
    return farthest


def _shape_reach(shape, X_AG, dims: int) -> float:
    """The largest |p[:dims]| over the points p (in frame A) of `shape` posed at X_AG."""

    def farthest(points_G) -> float:
        points_A = X_AG.multiply(np.asarray(points_G, float).T).T
        return float(np.linalg.norm(points_A[:, :dims], axis=1).max())

    if isinstance(shape, Sphere):
        return farthest([[0.0, 0.0, 0.0]]) + shape.radius()
    if isinstance(shape, Capsule):  # a segment swept by a sphere: its ends are the farthest
        half = shape.length() / 2
        return farthest([[0.0, 0.0, -half], [0.0, 0.0, half]]) + shape.radius()
    if isinstance(shape, Box):
        half = np.array([shape.width(), shape.depth(), shape.height()]) / 2
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        return farthest(signs * half)
    if isinstance(shape, Cylinder):  # the farthest point of a convex polygon is a corner
        angles = np.linspace(0.0, 2 * math.pi, RIM_POINTS, endpoint=False)
        circumscribed = shape.radius() / math.cos(math.pi / RIM_POINTS)
        rim = np.column_stack([np.cos(angles), np.sin(angles)]) * circumscribed
        half = shape.length() / 2
        return farthest(
            np.vstack([np.column_stack([rim, np.full(RIM_POINTS, z)]) for z in (-half, half)])
        )
    if isinstance(shape, (Mesh, Convex)):
        hull = shape.GetConvexHull()
        return farthest([hull.vertex(i) for i in range(hull.num_vertices())])
    # an ellipsoid, or a shape this list does not know: the corners of its bounding box
    half = np.array(_bounding_half_widths(shape))
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    return farthest(signs * half)


def _bounding_half_widths(shape) -> tuple[float, float, float]:
    """Half-widths of a box about the geometry frame's origin that holds `shape`."""
    if hasattr(shape, "a"):  # Ellipsoid(a, b, c)
        return shape.a(), shape.b(), shape.c()
    raise ValueError(
        f"a collision shape of type {type(shape).__name__} has no extent the keep-out radius "
        "could hold"
    )
