"""Checking relations instead of making them true: "is the milk behind the bowl?", "where is the spoon?",
"where would you put the cup left of the plate?".

Pure: the robot's own learned model and the scene in, an answer out. `holds` asks the model the
one test it places by (PlacementModel.accepts; docs/dialogue.md "Is it ... ?", docs/model.md
"One criterion"), so the robot never places what it would then deny.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from agent.core.ports import PlacementModel
from agent.core.world import Demonstration, Scene, SceneObject, Task
from agent.dialogue.replies import objects_phrase, render

MIN_DEMONSTRATIONS = 2
"""A model whose planner has no gate (the paper learner) judges only from this many: one
demonstration gives it no spread of its own, only the augmentation's 1 mm. A gated model (the
default learner) judges from one, through its prior, because it already places from one."""

SETTLING = 0.01
"""Metres: the holds-test's tolerance. The arm reports a placement done only within its place
tolerance (1 cm, sim.config.SimConfig.place_tolerance) of the planned resting position, and the
object settles (mm) when let go; judged with this tolerance, a target the robot placed where its
planner accepted it is still "right of" (benchmarks/bench_holds.py measures how often it would not be)."""

MIDDLE = 0.015
"""Metres: a place this close to the middle of several references is said to be in their middle."""

_OCTANTS = ("right", "right_behind", "behind", "left_behind", "left", "left_front", "front", "right_front")


def holds(model: PlacementModel, task: Task, demonstrations: Sequence[Demonstration], seed: int = 0,
          start: np.ndarray | None = None) -> bool | None:
    """Does the target's position in `task.scene` satisfy the relation, by the learned model?

    True when the model accepts it (`PlacementModel.accepts`, the test its planner places by)
    within SETTLING. `start`: where the target stood before it was last moved, for the
    relations measured from there ("closer", "other side", the azimuth of "close to"); None:
    where it stands now. None when it cannot judge: no demonstrations, or fewer than
    MIN_DEMONSTRATIONS for a model without a gate. Deterministic; `seed` is kept for callers
    (the test draws nothing).
    """
    if not demonstrations or (not gated(model) and len(demonstrations) < MIN_DEMONSTRATIONS):
        return None
    here = task.scene.position(task.target)
    if start is not None:  # the frame of the task as it was set: the target at its start, the rest as they stand
        s = np.asarray(start, float)
        task = Task(task.scene.with_pose(task.target, (float(s[0]), float(s[1]), float(s[2]))), task.relation,
                    task.target, task.references)
    return bool(model.accepts(task, here[None, :], SETTLING)[0])


def gated(model: PlacementModel) -> bool:
    """Does the model's planner place only what `accepts` accepts (a SearchedModel with a gate)?"""
    return model.planning is not None and model.planning.gate is not None


def where_is(scene: Scene, name: str) -> tuple[str, dict[str, object]]:
    """(reply key, fields) saying where `name` is: off the table, on top of something, or near its nearest neighbour."""
    obj = scene.get(name)
    sx, sy = scene.table_size
    x, y, _ = obj.position
    lo, _ = obj.aabb()
    if abs(x) > sx / 2 or abs(y) > sy / 2 or lo[2] < -0.02:
        return "where_off_table", {"target": name}
    others = [o for o in scene.objects if o.name != name]
    other = support(scene, name)
    if other is not None:
        return "where_on_top", {"target": name, "other": other}
    if not others:
        return "where_alone", {"target": name}
    return "where_near", {"target": name} | _from_nearest(x, y, others)


def would_stand(scene: Scene, name: str, position: Sequence[float] | np.ndarray, references: Sequence[str]) -> tuple[str, dict[str, object]]:
    """(reply key, fields) saying where `name` would stand at `position`: on top of what it would rest
    on; with two or more references ("between", "among"), how far and which way from their middle;
    else how far and which way from the nearest of `references` (of the other objects, with none)."""
    x, y, z = (float(v) for v in position)
    moved = scene.with_pose(name, (x, y, z))
    other = support(moved, name)
    if other is not None:
        return "would_on_top", {"target": name, "other": other}
    refs = [r for r in references if r in moved and r != name]
    if len(refs) >= 2:
        cx, cy = (float(v) for v in np.mean([moved.position(r)[:2] for r in refs], axis=0))
        fields: dict[str, object] = {"target": name, "references": objects_phrase(refs)}
        if math.hypot(x - cx, y - cy) < MIDDLE:
            return "would_middle", fields
        return "would_off_middle", fields | _offset(x - cx, y - cy)
    near = [moved.get(r) for r in refs] or [o for o in moved.objects if o.name != name]
    if not near:
        return "would_alone", {"target": name}
    return "would_near", {"target": name} | _from_nearest(x, y, near)


def _from_nearest(x: float, y: float, objects: Sequence[SceneObject]) -> dict[str, object]:
    """The nearest of `objects` to (x, y), the distance in whole centimetres and the direction (its octant)."""
    near = min(objects, key=lambda o: math.hypot(x - o.position[0], y - o.position[1]))
    return {"other": near.name} | _offset(x - near.position[0], y - near.position[1])


def _offset(dx: float, dy: float) -> dict[str, object]:
    """An offset on the table as said: the distance in whole centimetres and the direction (its octant)."""
    octant = int(round(math.atan2(dy, dx) / (math.pi / 4))) % 8
    return {"distance": round(100 * math.hypot(dx, dy)), "direction": _direction(_OCTANTS[octant])}


def _direction(octant: str) -> str:
    return render(f"where_{octant}")


def support(scene: Scene, name: str) -> str | None:
    """The object `name` stands on in `scene` (the highest whose box covers its centre, top within 1 cm
    below its bottom); None: the table."""
    obj = scene.get(name)
    x, y, _ = obj.position
    bottom = obj.aabb()[0][2]
    under = [o for o in scene.objects if o.name != name and _covers(o, x, y)
             and 0.005 < o.aabb()[1][2] <= bottom + 0.01]
    return max(under, key=lambda o: o.aabb()[1][2]).name if under else None


def _covers(o: SceneObject, x: float, y: float) -> bool:
    lo, hi = o.aabb()
    return bool(lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1])
