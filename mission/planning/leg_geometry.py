"""The straight-line geometry of a leg around the keep-out spheres (docs/method.md, section 4.4).

A leg's time of arrival is set mostly by the length of the path its body centre flies: with the
bounds rarely active, the energy-time optimum of a rest-to-rest transfer of length L has
TOA = sqrt(6 m L / sqrt(w_T)), so TOA grows with sqrt(L). The path is the straight segment from the
start to the capture point where it is clear, and around each keep-out sphere (circle, planar)
it crosses: two tangents and the arc between them, in the plane through the segment and the
sphere's centre. The same construction gives the direction the body approaches its target from:
from the last tangent point (or the start) towards the target.

Everything here works in any dimension (2 planar, 3 spatial) and on batches of legs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class KeepOuts:
    """The keep-out spheres the body centre must stay out of."""

    centers: np.ndarray  # (O, d) [m]
    radii: np.ndarray  # (O,) keep-out radii r_obs + r_body + margin [m]

    @classmethod
    def of(cls, scenario) -> KeepOuts:
        dims = len(scenario.start.position)
        centers = np.array([o.center for o in scenario.obstacles], float).reshape(-1, dims)
        radii = np.array([scenario.keep_out_radius(o) for o in scenario.obstacles], float)
        return cls(centers, radii)


@dataclass(frozen=True)
class Paths:
    """Keep-out paths of a batch of N segments."""

    straight: np.ndarray  # (N,) segment lengths [m]
    length: np.ndarray  # (N,) path lengths around the keep-outs crossed [m]
    waypoint: np.ndarray  # (N, d) the last point before the final straight approach
    crossed: np.ndarray  # (N,) keep-outs the straight segment crosses


def keep_out_paths(p0: np.ndarray, p1: np.ndarray, keep_outs: KeepOuts) -> Paths:
    """Path lengths from each p0 to each p1 (N, d) around the keep-outs their segments cross.

    Each crossed sphere adds its own detour (tangent, arc, tangent, in the plane of the segment
    and the centre, the shorter way round) independently of the others; the waypoint is the
    tangent point where the path leaves the sphere crossed nearest the segment's end.
    """
    p0, p1 = np.atleast_2d(np.asarray(p0, float)), np.atleast_2d(np.asarray(p1, float))
    segment = p1 - p0
    straight = np.linalg.norm(segment, axis=1)
    extra = np.zeros(len(p0))
    waypoint, last = p0.copy(), np.full(len(p0), -1.0)
    crossed = np.zeros(len(p0), dtype=int)
    squared = np.maximum(straight**2, 1e-24)
    for center, radius in zip(keep_outs.centers, keep_outs.radii):
        a, b = p0 - center, p1 - center
        t = np.clip(-np.einsum("ij,ij->i", a, segment) / squared, 0.0, 1.0)
        closest = np.linalg.norm(a + t[:, None] * segment, axis=1)
        detour, tangent = _detour(a, b, radius, straight)
        blocked = (closest < radius) & (detour > 0)
        extra += np.where(blocked, detour, 0.0)
        crossed += blocked
        later = blocked & (t > last)
        waypoint[later] = center + tangent[later]
        last = np.where(later, t, last)
    return Paths(straight, straight + extra, waypoint, crossed)


def _detour(a: np.ndarray, b: np.ndarray, radius: float, straight: np.ndarray):
    """Extra length of going round one sphere from a to b (both relative to its centre), and the
    tangent point (relative to the centre) where the path leaves it towards b."""
    na = np.maximum(np.linalg.norm(a, axis=1), radius)
    nb = np.maximum(np.linalg.norm(b, axis=1), radius)
    cos_ab = np.einsum("ij,ij->i", a, b) / np.maximum(
        np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-24
    )
    angle = np.arccos(np.clip(cos_ab, -1.0, 1.0))
    leave_a, leave_b = np.arccos(radius / na), np.arccos(radius / nb)
    arc = np.maximum(angle - leave_a - leave_b, 0.0)
    length = np.sqrt(na**2 - radius**2) + np.sqrt(nb**2 - radius**2) + radius * arc
    e1 = b / nb[:, None]
    e2 = _perpendicular(a - np.einsum("ij,ij->i", a, e1)[:, None] * e1, e1)
    tangent = radius * (np.cos(leave_b)[:, None] * e1 + np.sin(leave_b)[:, None] * e2)
    return np.maximum(length - straight, 0.0), tangent


def _perpendicular(v: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """v normalised; where v vanishes (the segment through the centre), a fixed unit vector
    perpendicular to `axis` (the world axis least along it, orthogonalised)."""
    norm = np.linalg.norm(v, axis=1)
    out = v / np.maximum(norm, 1e-12)[:, None]
    degenerate = norm < 1e-9
    if degenerate.any():
        ax = axis[degenerate]
        pick = np.eye(ax.shape[1])[np.argmin(np.abs(ax), axis=1)]
        pick -= np.einsum("ij,ij->i", pick, ax)[:, None] * ax
        out[degenerate] = pick / np.linalg.norm(pick, axis=1)[:, None]
    return out
