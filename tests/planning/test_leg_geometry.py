"""Keep-out paths: a clear segment is its own path, a blocked one goes round the sphere by
tangent, arc and tangent (hand-computed), in any dimension."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mission.planning.leg_geometry import KeepOuts, keep_out_paths


def test_a_clear_segment_is_its_own_path():
    keep_outs = KeepOuts(np.array([[0.0, 2.0]]), np.array([0.5]))
    paths = keep_out_paths(np.array([[-1.0, 0.0]]), np.array([[1.0, 0.0]]), keep_outs)
    assert paths.length[0] == pytest.approx(2.0)
    assert paths.straight[0] == pytest.approx(2.0)
    np.testing.assert_allclose(paths.waypoint[0], [-1.0, 0.0])
    assert paths.crossed[0] == 0


def _rotation_3d(seed: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q


@pytest.mark.parametrize("dims", [2, 3])
def test_a_segment_through_a_sphere_goes_round_it_by_tangents_and_arc(dims):
    # From (-2, 0) to (2, 0) round a unit circle at the origin: tangents of sqrt(3) each and an
    # arc of pi - 2 acos(1/2) = pi/3.
    p0, p1, center = np.zeros(dims), np.zeros(dims), np.zeros(dims)
    p0[0], p1[0] = -2.0, 2.0
    p1[1] = 1e-9  # off the centre line by a hair: one side is shorter
    if dims == 3:  # the same problem in a rotated, shifted frame
        R, shift = _rotation_3d(0), np.array([0.3, -1.0, 2.0])
        p0, p1, center = R @ p0 + shift, R @ p1 + shift, shift
    paths = keep_out_paths(p0[None], p1[None], KeepOuts(center[None], np.array([1.0])))
    assert paths.length[0] == pytest.approx(2 * math.sqrt(3) + math.pi / 3, rel=1e-6)
    assert paths.crossed[0] == 1
    w = paths.waypoint[0]
    assert np.linalg.norm(w - center) == pytest.approx(1.0)  # on the sphere ...
    assert np.dot(p1 - w, w - center) == pytest.approx(0.0, abs=1e-6)  # ... a tangent to p1


def test_detours_round_several_spheres_add_up_and_the_last_names_the_approach():
    keep_outs = KeepOuts(np.array([[-2.0, 0.0], [2.0, 0.0]]), np.array([1.0, 1.0]))
    p0, p1 = np.array([[-4.0, 0.01]]), np.array([[4.0, 0.01]])
    paths = keep_out_paths(p0, p1, keep_outs)
    alone = [
        keep_out_paths(p0, p1, KeepOuts(keep_outs.centers[i : i + 1], keep_outs.radii[i : i + 1]))
        for i in range(2)
    ]
    assert paths.crossed[0] == 2
    extra = paths.length[0] - paths.straight[0]
    assert extra == pytest.approx(sum(a.length[0] - a.straight[0] for a in alone))
    np.testing.assert_allclose(paths.waypoint[0], alone[1].waypoint[0])  # the one nearest p1
