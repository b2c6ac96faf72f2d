"""Pure maths of a mouse drag in pybullet's window: pixel -> ray, ray -> point, and how to carry.

sim/drag.py does the pybullet I/O (mouse events, ray tests, the carrying constraint) and
calls these. Pixels are window pixels, x to the right and y down from the top-left corner;
lengths are metres in the world frame of formats.md; quaternions are [x, y, z, w]. No
pybullet here.
"""

from __future__ import annotations

from typing import Sequence, cast

import numpy as np

from agent.core.world import Quat, Scene, SceneObject, quat_to_matrix
from sim import geometry

LIFT = 0.02
"""Metres a carried object's bottom is held above whatever would be under it, so it passes over
the table and low neighbours instead of pushing them along, and drops this far when let go."""


def gl_matrix(values: Sequence[float]) -> np.ndarray:
    """(4, 4) matrix of the 16 floats pybullet gives for view and projection matrices (column-major, OpenGL)."""
    return np.asarray(values, float).reshape(4, 4).T


def pixel_ray(pixel: tuple[float, float], size: tuple[int, int], view: Sequence[float],
              projection: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """The ray (origin on the near plane, unit direction) through window pixel `pixel` of a `size` (w, h) view.

    Unprojects the pixel's normalised device coordinates on the near and far clip planes
    through the inverse of projection @ view, so it holds for any camera pybullet reports.
    """
    (px, py), (w, h) = pixel, size
    ndc_x, ndc_y = 2.0 * px / w - 1.0, 1.0 - 2.0 * py / h  # pixel rows grow downwards, NDC y upwards
    inverse = np.linalg.inv(gl_matrix(projection) @ gl_matrix(view))
    near, far = (inverse @ np.array([ndc_x, ndc_y, z, 1.0]) for z in (-1.0, 1.0))
    near, far = near[:3] / near[3], far[:3] / far[3]
    direction = far - near
    return near, direction / np.linalg.norm(direction)


def ray_plane(origin: np.ndarray, direction: np.ndarray, z: float) -> np.ndarray | None:
    """Where the ray meets the horizontal plane at height `z` (3,), or None if it never does (parallel, or behind)."""
    dz = float(direction[2])
    if abs(dz) < 1e-9:
        return None
    t = (z - float(origin[2])) / dz
    if t <= 0.0:
        return None
    return np.asarray(origin, float) + t * np.asarray(direction, float)


def _quat_from_matrix(r: np.ndarray) -> tuple[float, float, float, float]:
    """[x, y, z, w] of a rotation matrix (Shepperd's method: divide by the largest of the four terms)."""
    t = np.trace(r)
    if t > 0:
        s = 2.0 * np.sqrt(1.0 + t)
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = [0.0, 0.0, 0.0, (r[k, j] - r[j, k]) / s]
        q[i], q[j], q[k] = s / 4, (r[j, i] + r[i, j]) / s, (r[k, i] + r[i, k]) / s
    u = np.asarray(q, float)
    return cast(Quat, tuple(float(v) for v in u / np.linalg.norm(u)))


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector `a` onto unit vector `b` (Rodrigues); a must not be -b."""
    v, c = np.cross(a, b), float(a @ b)
    k = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + k + k @ k / (1.0 + c)


def upright(current: Sequence[float], reference: Sequence[float]) -> tuple[float, float, float, float]:
    """The orientation to carry an object in: `current`, stood up by the smallest turn, its yaw kept.

    "Up" is the object's own axis that points straight up in `reference` (its orientation in the
    scene, standing as the person set it up). An object upside down (that axis within ~8° of
    straight down) has no smallest turn; it is given `reference` itself.
    """
    up = quat_to_matrix(cast(Quat, tuple(reference))).T @ np.array([0.0, 0.0, 1.0])
    rot = quat_to_matrix(cast(Quat, tuple(current)))
    now = rot @ up
    if now[2] < -0.99:
        return cast(Quat, tuple(float(v) for v in reference))
    return _quat_from_matrix(_rotation_between(now / np.linalg.norm(now), np.array([0.0, 0.0, 1.0])) @ rot)


def carry_height(scene: Scene, name: str, xy: Sequence[float], lift: float = LIFT) -> float:
    """The centre height at which `name` (upright, at `xy`) is carried: its bottom `lift` above the
    table top and above every other object its footprint box would overlap there.

    Over the floor beyond the table's edge it is still carried at table height, so letting go
    there drops it to the floor, as dropping it would in a kitchen.
    """
    obj: SceneObject = scene.get(name)
    half = geometry.shape_half_extents(obj)
    lo, hi = np.asarray(xy, float) - half[:2], np.asarray(xy, float) + half[:2]
    top = 0.0
    for other in scene.objects:
        if other.name == name:
            continue
        olo, ohi = geometry.aabb(other)
        if np.all(olo[:2] < hi) and np.all(lo < ohi[:2]):
            top = max(top, float(ohi[2]))
    return top + lift + float(half[2])
