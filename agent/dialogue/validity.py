"""Is a demonstration fit to learn from? Pure geometry over the scene at command time and at the cue.

A wrong sample is worse than none: one demonstration that fell off the table turned "in front
of" into "74 cm away, behind it". So before anything is learned the target must rest, upright
as it was picked, on the table (or on its reference, for relations that stack), inside the
table, not interpenetrating another object, and not absurdly far from its references. The
bound on distance comes from the scene itself, never from a constant tuned to our data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agent.core.relations import stacks
from agent.core.world import Scene, SceneObject, quat_to_matrix, references_aabb

_ROUND = frozenset({"cylinder", "sphere"})


@dataclass(frozen=True)
class ValidityConfig:
    tilt: float = math.radians(10)
    """The target counts as tipped over beyond this angle between its up axis at pick and at the cue."""
    rest: float = 0.01
    """Metres between the target's bottom and its support: more is hovering or resting on something else."""
    overlap: float = 0.005
    """Metres two bounding boxes may interpenetrate along every axis (contact and physics noise)."""


@dataclass(frozen=True)
class Problem:
    """Why a demonstration cannot be learned: a reply key (templates/responses.toml) and its fields."""

    key: str
    fields: dict[str, object]


def far_bound(scene: Scene) -> float:
    """The farthest a target may sensibly end from its references, in metres.

    The larger of the table's half diagonal and the largest distance between two objects of the
    scene at command time: whatever the person wants, it lies within the scene they set up.
    """
    sx, sy = scene.table_size
    centres = np.array([o.position[:2] for o in scene.objects], float).reshape(-1, 2)
    spread = float(np.max(np.linalg.norm(centres[:, None] - centres[None], axis=-1))) if len(centres) else 0.0
    return max(math.hypot(sx, sy) / 2.0, spread)


def demonstration_problem(before: Scene, now: Scene, relation: str, target: str, references: tuple[str, ...],
                          config: ValidityConfig = ValidityConfig()) -> Problem | None:
    """The first thing wrong with the target's pose `now` as a demonstration, or None if it is valid.

    `before` is the scene when the command was given (the target as it was picked up); `now`
    is the scene at the cue.
    """
    obj, start = now.get(target), before.get(target)
    sx, sy = now.table_size
    x, y, _ = obj.position
    lo, hi = obj.aabb()
    if abs(x) > sx / 2 or abs(y) > sy / 2 or hi[2] < -config.rest:
        return Problem("invalid_off_table", {"target": target})
    if _tilt(start, obj) > config.tilt:
        return Problem("invalid_tipped", {"target": target})
    support = _support(now, relation, target, references)
    if support is not None and not _over(support, obj):
        return Problem("invalid_not_on", {"target": target, "support": support.name})
    support_top = 0.0 if support is None else float(support.aabb()[1][2])
    if abs(float(lo[2]) - support_top) > config.rest:
        below = _below(now, obj)
        if below is not None and float(lo[2]) > config.rest:
            return Problem("invalid_stacked", {"target": target, "other": below.name})
        return Problem("invalid_not_resting", {"target": target})
    for other in now.objects:
        if other.name != target and (support is None or other.name != support.name) and _overlap(obj, other) > config.overlap:
            return Problem("invalid_collision", {"target": target, "other": other.name})
    rlo, rhi = references_aabb(now, references)
    distance = float(np.hypot(*(obj.position[:2] - (rlo[:2] + rhi[:2]) / 2.0)))
    bound = far_bound(before)
    if distance > bound:
        return Problem("invalid_too_far", {"target": target, "distance": round(100 * distance),
                                           "bound": round(100 * bound)})
    return None


def _tilt(a: SceneObject, b: SceneObject) -> float:
    """Angle between the objects' up axes (a turn about the vertical is no tilt)."""
    za, zb = quat_to_matrix(a.orientation)[:, 2], quat_to_matrix(b.orientation)[:, 2]
    return math.acos(float(np.clip(za @ zb, -1.0, 1.0)))


def _support(scene: Scene, relation: str, target: str, references: tuple[str, ...]) -> SceneObject | None:
    return scene.get(references[0]) if stacks(relation) and references else None


def _over(support: SceneObject, obj: SceneObject) -> bool:
    slo, shi = support.aabb()
    x, y = obj.position[:2]
    return bool(slo[0] <= x <= shi[0] and slo[1] <= y <= shi[1])


def _below(scene: Scene, obj: SceneObject) -> SceneObject | None:
    """The object under `obj`'s centre whose top is nearest to `obj`'s bottom, if any."""
    lo = obj.aabb()[0]
    under = [o for o in scene.objects if o.name != obj.name and _over(o, obj) and o.aabb()[1][2] <= lo[2] + 0.01]
    return max(under, key=lambda o: o.aabb()[1][2], default=None)


def _overlap(a: SceneObject, b: SceneObject) -> float:
    """How deep two upright objects interpenetrate (<= 0: apart): the smaller of the vertical
    overlap of their boxes and the horizontal overlap of their footprints (circles for cylinders)."""
    alo, ahi = a.aabb()
    blo, bhi = b.aabb()
    vertical = float(min(ahi[2], bhi[2]) - max(alo[2], blo[2]))
    round_a, round_b = a.shape in _ROUND, b.shape in _ROUND
    if not round_a and not round_b:
        horizontal = float(np.min(np.minimum(ahi[:2], bhi[:2]) - np.maximum(alo[:2], blo[:2])))
    elif round_a and round_b:
        horizontal = (a.size[0] + b.size[0]) / 2.0 - float(np.hypot(*np.subtract(a.position[:2], b.position[:2])))
    else:
        circle, box = (a, b) if round_a else (b, a)
        lo, hi = box.aabb()
        nearest = np.clip(circle.position[:2], lo[:2], hi[:2])
        horizontal = circle.size[0] / 2.0 - float(np.hypot(*(np.asarray(circle.position[:2]) - nearest)))
    return min(vertical, horizontal)
