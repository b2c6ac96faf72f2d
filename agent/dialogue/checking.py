"""Checking relations instead of making them true: "is the milk behind the bowl?", "where is the spoon?".

Pure: the robot's own learned model and the scene in, an answer out. `holds` compares how
probable the target's position is under the model with how probable the robot's own
demonstrations of the relation are under it (docs/dialogue.md: how the threshold is chosen).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from agent.core.ports import PlacementModel
from agent.core.world import Demonstration, Scene, SceneObject, Task
from agent.dialogue.replies import render

MIN_DEMONSTRATIONS = 2
"""With one demonstration the model has no spread of its own (only the augmentation's), so no threshold."""

_OCTANTS = ("right", "right_behind", "behind", "left_behind", "left", "left_front", "front", "right_front")


SAMPLES = 1000
"""Positions drawn from the model to find its typical region."""
COVERAGE = 0.95
"""The typical region holds this share of what the model itself would propose."""


def holds(model: PlacementModel, task: Task, demonstrations: Sequence[Demonstration], seed: int = 0) -> bool | None:
    """Does the target's position in `task.scene` satisfy the relation, by the learned model?

    True when its log density reaches the threshold: the lower of (a) the least probable of
    the demonstrations the model was learned from (each read in its own scene), so everything
    the person showed counts, and (b) the density above which lie COVERAGE of the positions the
    model proposes for this task (its highest-density region). None with fewer than
    MIN_DEMONSTRATIONS demonstrations. Deterministic: the samples take `seed`.
    """
    if len(demonstrations) < MIN_DEMONSTRATIONS:
        return None
    shown = min(float(model.log_density(d.task, d.target_final_position[None, :])[0]) for d in demonstrations)
    proposed = model.propose(task, SAMPLES, np.random.default_rng(seed))
    typical = float(np.quantile(model.log_density(task, proposed), 1.0 - COVERAGE))
    here = float(model.log_density(task, task.scene.position(task.target)[None, :])[0])
    return here >= min(shown, typical)


def where_is(scene: Scene, name: str) -> tuple[str, dict[str, object]]:
    """(reply key, fields) saying where `name` is: off the table, on top of something, or near its nearest neighbour."""
    obj = scene.get(name)
    sx, sy = scene.table_size
    x, y, _ = obj.position
    lo, _ = obj.aabb()
    if abs(x) > sx / 2 or abs(y) > sy / 2 or lo[2] < -0.02:
        return "where_off_table", {"target": name}
    others = [o for o in scene.objects if o.name != name]
    under = [o for o in others if _covers(o, x, y) and o.aabb()[1][2] <= lo[2] + 0.01 and o.aabb()[1][2] > 0.005]
    if under:
        return "where_on_top", {"target": name, "other": max(under, key=lambda o: o.aabb()[1][2]).name}
    if not others:
        return "where_alone", {"target": name}
    near = min(others, key=lambda o: math.hypot(x - o.position[0], y - o.position[1]))
    dx, dy = x - near.position[0], y - near.position[1]
    octant = int(round(math.atan2(dy, dx) / (math.pi / 4))) % 8
    return "where_near", {"target": name, "other": near.name, "distance": round(100 * math.hypot(dx, dy)),
                          "direction": _direction(_OCTANTS[octant])}


def _direction(octant: str) -> str:
    return render(f"where_{octant}")


def _covers(o: SceneObject, x: float, y: float) -> bool:
    lo, hi = o.aabb()
    return bool(lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1])
