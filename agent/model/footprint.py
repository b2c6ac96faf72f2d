"""Footprints and contact distances: how close can one object's centre come to another's?

The size-aware frame (agent.model.metric_frame) measures a placement by the *gap* a person
means ("right of", "close to"), not by the centre distance. Along a direction u from the
reference's centre, the target's centre can come no closer than the contact distance s(u):
where the target's footprint, moved along u, first touches the reference's. For convex
footprints R (reference) and T (target) that is where the ray leaves the Minkowski sum
R ⊕ (−T), a convex polygon around the reference's centre.

Footprints are exact for upright boxes (rotated rectangles); round objects (cylinders,
spheres) are regular polygons circumscribing their circle; tilted objects fall back to their
axis-aligned box. Pure numpy; metres; everything horizontal.
"""

from __future__ import annotations

import numpy as np

from agent.core.world import SceneObject, quat_to_matrix

ROUND_SIDES = 32
"""Sides of the polygon standing in for a round footprint (circumscribed: never smaller)."""


def _edge_normals(poly: np.ndarray) -> np.ndarray:
    """(K, 2) outward unit normals of a counter-clockwise polygon's edges."""
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def footprint(obj: SceneObject) -> np.ndarray:
    """(K, 2) corners of the object's footprint relative to its centre, counter-clockwise."""
    rot = quat_to_matrix(obj.orientation)
    upright = abs(rot[2, 2]) > 1.0 - 1e-6
    if not upright:
        lo, hi = obj.aabb()
        hx, hy = (hi[:2] - lo[:2]) / 2.0
        return np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    if obj.shape == "box":
        hx, hy = obj.size[0] / 2.0, obj.size[1] / 2.0
        local = np.array([[hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
        return local @ rot[:2, :2].T
    radius = max(obj.size[:2]) / 2.0 / np.cos(np.pi / ROUND_SIDES)
    a = 2.0 * np.pi * np.arange(ROUND_SIDES) / ROUND_SIDES
    return radius * np.stack([np.cos(a), np.sin(a)], axis=1)


class ContactDistance:
    """s(phi): how far the target's centre is from the reference's when their footprints touch.

    Built once per (reference, target) pair as the half-planes n_i . x <= d_i of R ⊕ (−T):
    the edge normals of a Minkowski sum of convex polygons are those of its terms, and its
    support is the sum of theirs, h(n) = h_R(n) + h_−T(n). Evaluating s at any number of
    azimuths is then one vectorised min.
    """

    def __init__(self, reference: SceneObject, target: SceneObject) -> None:
        r, t = footprint(reference), -footprint(target)
        normals = np.vstack([_edge_normals(r), _edge_normals(t)])
        self.normals = normals
        self.offsets = (normals @ r.T).max(axis=1) + (normals @ t.T).max(axis=1)  # > 0: the origin is inside

    def __call__(self, azimuth: np.ndarray) -> np.ndarray:
        """(N,) contact distances (metres) along world azimuths (N,)."""
        a = np.asarray(azimuth, float).reshape(-1)
        u = np.stack([np.cos(a), np.sin(a)], axis=1)
        along = u @ self.normals.T  # (N, K)
        with np.errstate(divide="ignore"):
            t = np.where(along > 1e-12, self.offsets / np.where(along > 1e-12, along, 1.0), np.inf)
        return t.min(axis=1)
