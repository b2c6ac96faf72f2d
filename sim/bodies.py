"""Scene objects as pybullet bodies, and the table they stand on.

The world frame of formats.md is pybullet's frame here: the table top is z = 0, so poses
cross the boundary unchanged. A body's base position is its bounding-box centre (primitive
shapes have their inertial frame at the geometric centre).
"""

from __future__ import annotations

from typing import cast

import numpy as np
import pybullet as p

from agent.core.world import Quat, SceneObject, Vec3
from sim.client import BulletClient

TABLE_THICKNESS = 0.04
TABLE_HEIGHT = 0.72
"""Height of the table top above the floor (the floor catches dropped objects)."""
DENSITY = 400.0
"""kg/m³ of the objects' bounding volume: light household things, 0.05–1 kg."""


def shape_arguments(obj: SceneObject) -> tuple[int, dict[str, object], dict[str, object]]:
    """(geometry type, collision-shape kwargs, visual-shape kwargs); note the cylinder's height/length split."""
    sx, sy, sz = (float(v) for v in obj.size)
    if obj.shape == "box":
        return p.GEOM_BOX, {"halfExtents": [sx / 2, sy / 2, sz / 2]}, {"halfExtents": [sx / 2, sy / 2, sz / 2]}
    if obj.shape == "cylinder":
        r = max(sx, sy) / 2
        return p.GEOM_CYLINDER, {"radius": r, "height": sz}, {"radius": r, "length": sz}
    if obj.shape == "sphere":
        r = max(sx, sy, sz) / 2
        return p.GEOM_SPHERE, {"radius": r}, {"radius": r}
    raise ValueError(f"unknown shape {obj.shape!r}")


def mass_of(obj: SceneObject) -> float:
    return float(np.clip(DENSITY * float(np.prod(obj.size)), 0.05, 1.0))


def create_object(c: BulletClient, obj: SceneObject, *, static: bool = False, visual: bool = True) -> int:
    """A body for `obj` at its pose: dynamic (the world) or static collision-only (feasibility ghosts)."""
    geom, col_kw, vis_kw = shape_arguments(obj)
    col = c.createCollisionShape(geom, **col_kw)
    vis = -1
    if visual:
        rgba = list(obj.color or (0.6, 0.6, 0.6)) + [1.0]
        vis = c.createVisualShape(geom, rgbaColor=rgba, **vis_kw)
    body = c.createMultiBody(
        baseMass=0.0 if static else mass_of(obj),
        baseCollisionShapeIndex=col,
        baseVisualShapeIndex=vis,
        basePosition=list(obj.position),
        baseOrientation=list(obj.orientation),
    )
    if not static:
        c.changeDynamics(
            body, -1, lateralFriction=0.8, spinningFriction=0.002,
            rollingFriction=0.002 if obj.shape == "sphere" else 0.0005,
        )
    return body


def create_table(c: BulletClient, size: tuple[float, float]) -> list[int]:
    """The table top (top face at z = 0) and four legs down to the floor; all static."""
    sx, sy = size
    half_top = [sx / 2, sy / 2, TABLE_THICKNESS / 2]
    top = c.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=c.createCollisionShape(p.GEOM_BOX, halfExtents=half_top),
        baseVisualShapeIndex=c.createVisualShape(p.GEOM_BOX, halfExtents=half_top, rgbaColor=[0.72, 0.56, 0.38, 1]),
        basePosition=[0.0, 0.0, -TABLE_THICKNESS / 2],
    )
    ids = [top]
    leg_half = [0.025, 0.025, (TABLE_HEIGHT - TABLE_THICKNESS) / 2]
    leg_vis = c.createVisualShape(p.GEOM_BOX, halfExtents=leg_half, rgbaColor=[0.55, 0.42, 0.28, 1])
    for fx in (-1, 1):
        for fy in (-1, 1):
            ids.append(
                c.createMultiBody(
                    baseMass=0.0, baseVisualShapeIndex=leg_vis,
                    basePosition=[fx * (sx / 2 - 0.05), fy * (sy / 2 - 0.05), -TABLE_THICKNESS - leg_half[2]],
                )
            )
    return ids


def create_floor(c: BulletClient) -> int:
    return c.loadURDF("plane.urdf", basePosition=[0.0, 0.0, -TABLE_HEIGHT])


def pose_of(c: BulletClient, body: int) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    pos, orn = c.getBasePositionAndOrientation(body)
    return cast(Vec3, tuple(float(v) for v in pos)), cast(Quat, tuple(float(v) for v in orn))
