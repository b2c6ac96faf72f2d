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

from functools import cached_property
from typing import cast

import numpy as np

from agent.core.world import SceneObject, quat_to_matrix


def wrap(a: np.ndarray) -> np.ndarray:
    """Angles into [-pi, pi]."""
    return cast(np.ndarray, np.arctan2(np.sin(a), np.cos(a)))

ROUND_SIDES = 32
"""Sides of the polygon standing in for a round footprint (circumscribed: never smaller)."""


def _edge_normals(poly: np.ndarray) -> np.ndarray:
    """(K, 2) outward unit normals of a counter-clockwise polygon's edges."""
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    return cast(np.ndarray, normals / np.linalg.norm(normals, axis=1, keepdims=True))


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
        return cast(np.ndarray, local @ rot[:2, :2].T)
    radius = max(obj.size[:2]) / 2.0 / np.cos(np.pi / ROUND_SIDES)
    a = 2.0 * np.pi * np.arange(ROUND_SIDES) / ROUND_SIDES
    return cast(np.ndarray, radius * np.stack([np.cos(a), np.sin(a)], axis=1))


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
        """(N,) contact distances (metres) along world azimuths (N,): where the ray leaves the
        facet whose corners' azimuths bracket it (the nearest of all facets, as the sum is
        convex around the origin), found by bisection rather than by trying every facet."""
        a = np.asarray(azimuth, float).reshape(-1)
        return self.along(np.cos(a), np.sin(a))

    def along(self, cos: np.ndarray, sin: np.ndarray) -> np.ndarray:
        """`self(a)` from cos(a) and sin(a), which a caller that maps to the world has anyway."""
        corner_angles, facet_nx, facet_ny, facet_d = self._sectors
        k = np.searchsorted(corner_angles, np.arctan2(sin, cos), side="right")  # the facet after corner k - 1
        return cast(np.ndarray, facet_d[k] / (cos * facet_nx[k] + sin * facet_ny[k]))

    @cached_property
    def _sectors(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The corners' azimuths in ascending order, and for each gap between them (cyclic,
        len + 1 entries) the facet there: its normal (x, y) and offset."""
        n, d = self._facets
        corners = self.polygon  # corner i joins facet i and facet i + 1
        angles = np.arctan2(corners[:, 1], corners[:, 0])
        order = np.argsort(angles, kind="stable")
        after = (order + 1) % len(n)  # the facet that follows each corner, counter-clockwise
        facet = np.concatenate([after[-1:], after])  # before the first corner: the last corner's facet
        return angles[order], n[facet, 0], n[facet, 1], d[facet]

    @cached_property
    def _facets(self) -> tuple[np.ndarray, np.ndarray]:
        """The distinct facets of R ⊕ (−T) by the azimuth of their normals: normals (K, 2), offsets (K,)."""
        angles = np.arctan2(self.normals[:, 1], self.normals[:, 0])
        order = np.argsort(angles, kind="stable")
        n, d, a = self.normals[order], self.offsets[order], angles[order]
        keep = np.ones(len(a), bool)
        keep[1:] = np.diff(a) > 1e-9  # parallel facets of R and −T are one facet of the sum
        if keep.sum() > 1 and a[keep][-1] - a[keep][0] > 2 * np.pi - 1e-9:
            keep[np.flatnonzero(keep)[-1]] = False
        return n[keep], d[keep]

    @cached_property
    def polygon(self) -> np.ndarray:
        """(K, 2) corners of R ⊕ (−T), counter-clockwise: where consecutive facets meet."""
        n, d = self._facets
        n2, d2 = np.roll(n, -1, axis=0), np.roll(d, -1)
        det = n[:, 0] * n2[:, 1] - n[:, 1] * n2[:, 0]
        return np.stack([(d * n2[:, 1] - d2 * n[:, 1]) / det, (n[:, 0] * d2 - n2[:, 0] * d) / det], axis=1)

    @cached_property
    def edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The polygon's edge vectors (K, 2), their outward unit normals (K, 2) and offsets (K,)."""
        v = self.polygon
        e = np.roll(v, -1, axis=0) - v
        normal = np.stack([e[:, 1], -e[:, 0]], axis=1) / np.linalg.norm(e, axis=1, keepdims=True)
        return e, normal, np.sum(normal * v, axis=1)

    def gap(self, xy: np.ndarray) -> np.ndarray:
        """(N,) metres between the footprints with the target's centre at xy (N, 2), relative to the
        reference's: the shortest distance (what a person means by the gap) when apart, minus the
        overlap along the ray from the reference's centre when they overlap."""
        p = np.atleast_2d(np.asarray(xy, float))
        v, e = self.polygon, self.edges[0]
        w = p[:, None, :] - v[None, :, :]  # (N, K, 2)
        t = np.clip(np.sum(w * e, axis=2) / np.sum(e * e, axis=1), 0.0, 1.0)
        nearest = np.linalg.norm(w - t[..., None] * e, axis=2).min(axis=1)
        rho = np.hypot(p[:, 0], p[:, 1])
        inside = rho - self(np.arctan2(p[:, 1], p[:, 0]))
        return cast(np.ndarray, np.where(inside > 0.0, nearest, inside))

    def centre_distance(self, azimuth: np.ndarray, gap: np.ndarray) -> np.ndarray:
        """(N,) how far along each azimuth the target's centre is when the gap (see `gap`) is `gap`:
        the ray's exit from R ⊕ (−T) grown by the gap (its facets pushed out, its corners rounded)."""
        a = np.asarray(azimuth, float).reshape(-1)
        g = np.broadcast_to(np.asarray(gap, float), a.shape)
        u = np.stack([np.cos(a), np.sin(a)], axis=1)
        contact = self(a)
        out = np.maximum(contact + np.minimum(g, 0.0), 0.0)
        apart = g > 0.0
        if not apart.any():
            return cast(np.ndarray, out)
        u, g = u[apart], g[apart][:, None]
        v = self.polygon
        e, normal, offset = self.edges
        along = u @ normal.T  # (N, K)
        with np.errstate(divide="ignore", invalid="ignore"):
            t_edge = (offset + g) / np.where(along > 1e-12, along, np.nan)
            hit = t_edge[..., None] * u[:, None, :] - v[None, :, :]
            s = np.sum(hit * e, axis=2) / np.sum(e * e, axis=1)
        t_edge = np.where((along > 1e-12) & (s >= 0.0) & (s <= 1.0), t_edge, -np.inf)
        uv = u @ v.T
        disc = uv**2 - np.sum(v * v, axis=1) + g**2
        t_corner = np.where(disc >= 0.0, uv + np.sqrt(np.maximum(disc, 0.0)), -np.inf)
        out[apart] = np.maximum(np.nanmax(t_edge, axis=1), t_corner.max(axis=1))
        return cast(np.ndarray, out)
