"""Where a person would put an object they were asked to put at (x, y): there if it is free, else the nearest free spot.

A person does not stack the cup on the plate because the typed coordinates were 2 cm off; they
put it down next to it. Pure geometry over the observed scene: footprints are the objects'
bounding boxes as they stand (an object lying on its side is stood up with about the same footprint).
"""

from __future__ import annotations

import numpy as np

from agent.core.world import Scene

STEP = 0.005
"""Metres between the spots considered."""
CLEARANCE = 0.005
"""Metres of free space kept around the object."""


def free_spot(scene: Scene, name: str, x: float, y: float) -> tuple[float, float] | None:
    """The free spot on the table nearest (x, y) for `name` (x, y itself when free), or None if there is none."""
    obj = scene.get(name)
    lo, hi = obj.aabb()
    hx, hy = (float(v) / 2.0 + CLEARANCE for v in (hi - lo)[:2])
    sx, sy = scene.table_size
    xs = np.arange(-sx / 2 + hx, sx / 2 - hx + 1e-9, STEP)
    ys = np.arange(-sy / 2 + hy, sy / 2 - hy + 1e-9, STEP)
    if len(xs) == 0 or len(ys) == 0:
        return None
    grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    spots = np.vstack([[x, y], grid]) if abs(x) <= sx / 2 - hx and abs(y) <= sy / 2 - hy else grid
    free = np.ones(len(spots), bool)
    for other in scene.objects:
        if other.name == name:
            continue
        olo, ohi = other.aabb()
        free &= ~((spots[:, 0] + hx > olo[0]) & (spots[:, 0] - hx < ohi[0])
                  & (spots[:, 1] + hy > olo[1]) & (spots[:, 1] - hy < ohi[1]))
    if not free.any():
        return None
    candidates = spots[free]
    best = int(np.argmin(np.hypot(candidates[:, 0] - x, candidates[:, 1] - y)))  # first of equals: the typed spot
    return float(candidates[best, 0]), float(candidates[best, 1])
