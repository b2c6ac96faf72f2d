"""Distances between upright objects as Bullet models them, for many pairs at once.

Bullet gives every box and cylinder a collision margin: the shape it collides is an inner
shape (half extents, radius and half height each shrunk by the margin) grown by a ball of the
margin's radius, so edges and corners are rounded; a sphere is a point grown by its radius.
For an upright object the inner shape is a vertical prism (footprint x height interval), and the
distance between two such prisms is sqrt(footprint distance² + height gap²). So the distance
pybullet's `getClosestPoints` reports is that, minus both margins: to 1e-12 m for flat faces and
spheres, and within 2.4e-5 m on a cylinder's curved side, where its GJK stops early (measured).

The feasibility check uses this to settle the (candidate, yaw, object) pairs its bounding boxes
leave open, and asks pybullet only about pairs that are not upright or whose distance lies
within `BAND` of the collision margin, so its verdicts are pybullet's. Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agent.core.world import SceneObject, quat_to_matrix

BULLET_MARGIN = 0.001
"""pybullet's collision margin of box and cylinder shapes, metres (measured: independent of size)."""
BAND = 1e-4
"""Pairs whose distance is this close to the collision margin are left to pybullet, metres."""
UPRIGHT = 1e-9
"""|R[2,2]| at least 1 - this is upright enough to be modelled (a tilt of < 5e-5 rad moves no
point of a 0.5 m object by more than 2.5e-5 m, well inside `BAND`)."""


@dataclass(frozen=True)
class Prisms:
    """Objects as Bullet's rounded prisms: an inner footprint (a rectangle, or a disk when `round`)
    times a height interval, grown by a ball of radius `grow`. Arrays over objects (leading axis).

    A footprint's orientation is the angle of its own x axis (cos, sin): a rectangle is symmetric,
    so an upside-down object (whose xy block is a reflection) has the same footprint.
    """

    x: np.ndarray  # (M,) footprint centre
    y: np.ndarray
    cos: np.ndarray  # (M,) direction of the footprint's x axis
    sin: np.ndarray
    half_x: np.ndarray  # (M,) inner half sides; a disk has its radius in both
    half_y: np.ndarray
    round: np.ndarray  # (M,) bool
    z: np.ndarray  # (M,) height of the inner interval's centre
    half_z: np.ndarray  # (M,) inner half height
    grow: np.ndarray  # (M,)

    def __getitem__(self, index: np.ndarray) -> "Prisms":
        return Prisms(*(getattr(self, f)[index] for f in _FIELDS))


_FIELDS = tuple(Prisms.__dataclass_fields__)


def upright(obj: SceneObject) -> bool:
    """Modelled exactly here (else pybullet decides): spheres, and upright boxes and cylinders
    thick enough for Bullet's margin in every direction (no side under 2 mm, where the inner
    shape this module assumes would vanish)."""
    if obj.shape == "sphere":
        return True
    return min(float(v) for v in obj.size) > 2 * BULLET_MARGIN and abs(quat_to_matrix(obj.orientation)[2, 2]) >= 1.0 - UPRIGHT


def prisms(objects: list[SceneObject]) -> Prisms:
    """The rounded prisms of `objects` at their poses (meaningful where `upright`)."""
    rows = np.array([_prism(o) for o in objects], float).reshape(len(objects), len(_FIELDS))
    columns = [rows[:, i] for i in range(len(_FIELDS))]
    columns[6] = columns[6].astype(bool)
    return Prisms(*columns)


def _prism(obj: SceneObject) -> tuple[float, ...]:
    sx, sy, sz = (float(v) for v in obj.size)
    cx, cy, cz = (float(v) for v in obj.position)
    if obj.shape == "sphere":
        return cx, cy, 1.0, 0.0, 0.0, 0.0, 1.0, cz, 0.0, max(sx, sy, sz) / 2.0
    m = BULLET_MARGIN
    axis = quat_to_matrix(obj.orientation)[:2, 0]
    c, s = axis / max(float(np.hypot(*axis)), 1e-12)
    if obj.shape == "cylinder":
        r = max(sx, sy) / 2.0 - m
        return cx, cy, c, s, r, r, 1.0, cz, sz / 2.0 - m, m
    return cx, cy, c, s, sx / 2.0 - m, sy / 2.0 - m, 0.0, cz, sz / 2.0 - m, m


def turned(target: Prisms, yaws: np.ndarray) -> Prisms:
    """One target (a 1-object `Prisms`) turned by each of K extra yaws about its centre."""
    k = len(yaws)
    c, s = np.cos(yaws), np.sin(yaws)
    rows = {f: np.repeat(getattr(target, f), k) for f in _FIELDS}
    rows["cos"], rows["sin"] = c * target.cos[0] - s * target.sin[0], s * target.cos[0] + c * target.sin[0]
    return Prisms(**rows)


def core(prisms: Prisms) -> Prisms:
    """The upright cylinders inside the prisms at any yaw about their centres: the inner
    footprint's inscribed disk, same height, same growth."""
    radius = np.minimum(prisms.half_x, prisms.half_y)
    return Prisms(prisms.x, prisms.y, np.ones_like(prisms.cos), np.zeros_like(prisms.sin), radius, radius,
                  np.ones_like(prisms.round), prisms.z, prisms.half_z, prisms.grow)


def distance(a: Prisms, x: np.ndarray, y: np.ndarray, z: np.ndarray, b: Prisms,
             cutoff: float = np.inf) -> np.ndarray:
    """Bullet's distance between pairs: prism a[i] moved to (x[i], y[i], z[i]), and prism b[i].

    All arguments are aligned over the pairs (P,); negative when they interpenetrate (then only
    the sign is meaningful). A distance beyond `cutoff` may come back as a lower bound of it
    (still beyond the cutoff), which spares the exact work for pairs that are clearly apart.
    """
    flat = np.zeros(len(x))
    # Everything in a's frame: b's centre at (dx, dy), b's x axis at angle phi.
    ex, ey = b.x - x, b.y - y
    dx, dy = a.cos * ex + a.sin * ey, a.cos * ey - a.sin * ex
    both = a.round & b.round
    if both.any():
        flat[both] = np.maximum(0.0, np.hypot(dx[both], dy[both]) - a.half_x[both] - b.half_x[both])
    disk = b.round & ~a.round  # b's centre to rectangle a, less b's radius
    if disk.any():
        flat[disk] = np.maximum(0.0, _to_rect(dx[disk], dy[disk], a.half_x[disk], a.half_y[disk]) - b.half_x[disk])
    disk = a.round & ~b.round  # a's centre to rectangle b, in b's frame
    if disk.any():
        bx, by = b.cos[disk] * -ex[disk] + b.sin[disk] * -ey[disk], b.cos[disk] * -ey[disk] - b.sin[disk] * -ex[disk]
        flat[disk] = np.maximum(0.0, _to_rect(bx, by, b.half_x[disk], b.half_y[disk]) - a.half_x[disk])
    boxes = ~a.round & ~b.round
    if boxes.any():
        c = a.cos[boxes] * b.cos[boxes] + a.sin[boxes] * b.sin[boxes]
        s = a.cos[boxes] * b.sin[boxes] - a.sin[boxes] * b.cos[boxes]
        gap_z = np.maximum(0.0, np.abs(z[boxes] - b.z[boxes]) - a.half_z[boxes] - b.half_z[boxes])
        flat_cutoff = np.sqrt(np.maximum((cutoff + a.grow[boxes] + b.grow[boxes]) ** 2 - gap_z**2, 0.0))
        flat[boxes] = _rect_rect(dx[boxes], dy[boxes], c, s, a.half_x[boxes], a.half_y[boxes],
                                 b.half_x[boxes], b.half_y[boxes], flat_cutoff)
    gap_z = np.maximum(0.0, np.abs(z - b.z) - a.half_z - b.half_z)
    return np.hypot(flat, gap_z) - a.grow - b.grow


def _to_rect(px: np.ndarray, py: np.ndarray, hx: np.ndarray, hy: np.ndarray) -> np.ndarray:
    """Distance from points to the centred, axis-aligned rectangles [-hx, hx] x [-hy, hy]."""
    return np.hypot(np.maximum(np.abs(px) - hx, 0.0), np.maximum(np.abs(py) - hy, 0.0))


def _rect_rect(dx: np.ndarray, dy: np.ndarray, c: np.ndarray, s: np.ndarray, ax: np.ndarray, ay: np.ndarray,
               bx: np.ndarray, by: np.ndarray, cutoff: np.ndarray | float = np.inf) -> np.ndarray:
    """Distance between rectangle a (centred, axis-aligned, half sides ax, ay) and rectangle b
    (centre dx, dy; x axis (c, s); half sides bx, by). 0 if no edge normal separates them, else
    the nearest corner of either to the other: exact for disjoint convex polygons. Pairs whose
    widest separation along an edge normal (a lower bound) exceeds `cutoff` get that bound."""
    ac, as_ = np.abs(c), np.abs(s)
    # b's centre in b's frame, seen from a's centre: rotate (dx, dy) by -phi
    ux, uy = c * dx + s * dy, c * dy - s * dx
    apart = np.maximum(
        np.maximum(np.abs(dx) - ax - bx * ac - by * as_, np.abs(dy) - ay - bx * as_ - by * ac),
        np.maximum(np.abs(ux) - bx - ax * ac - ay * as_, np.abs(uy) - by - ax * as_ - ay * ac),
    )
    out = np.maximum(apart, 0.0)
    exact = (apart > 0.0) & (apart <= cutoff)
    if not exact.any():
        return out
    dx, dy, c, s, ux, uy, ax, ay, bx, by = (v[exact] for v in np.broadcast_arrays(dx, dy, c, s, ux, uy, ax, ay, bx, by))
    best = np.full(len(dx), np.inf)
    for sx, sy in ((1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)):
        # a corner of b, in a's frame; a corner of a, in b's frame (a's centre is at (-ux, -uy) there)
        px, py = dx + sx * bx * c - sy * by * s, dy + sx * bx * s + sy * by * c
        qx, qy = -ux + sx * ax * c + sy * ay * s, -uy - sx * ax * s + sy * ay * c
        best = np.minimum(best, np.minimum(_to_rect(px, py, ax, ay), _to_rect(qx, qy, bx, by)))
    out[exact] = best
    return out
