"""Why the robot could not do a task it has a model for, in one sentence, from the planner's rejection reasons
(`why_infeasible`: nothing was free; `why_untypical`: free places exist, but none passes the model's test).

"Sorry, I cannot do it" teaches the person nothing; "every place I considered collides with
the cereal box" tells them what to show. Pure: the candidates and their reasons in, a reply
key and its fields out.
"""

from __future__ import annotations

from collections import Counter
from typing import Sequence

import numpy as np

from agent.core.ports import Reason
from agent.core.world import Task


def why_infeasible(task: Task, candidates: np.ndarray, reasons: Sequence[Reason]) -> tuple[str, dict[str, object]]:
    """(reply key, fields) naming the commonest rejection, and for collisions the object most often hit."""
    codes = [r.value for r in reasons]
    rejected = [(i, c) for i, c in enumerate(codes) if c != "ok"]
    if not rejected:
        return "why_unknown", {}
    counts = Counter(c for _, c in rejected)
    code, n = counts.most_common(1)[0]
    quantifier = "every" if n == len(codes) else "most" if 2 * n > len(codes) else "many"
    if code == "collision":
        hit = Counter(_nearest_other(task, np.asarray(candidates[i], float)) for i, c in rejected if c == "collision")
        other, k = hit.most_common(1)[0]
        return f"why_collision_{quantifier if k == n else 'many'}", {"other": other}
    if code == "off_table" and quantifier == "every":
        return "why_off_table_every", {}
    if code in ("off_table", "unreachable", "unstable"):
        return f"why_{code}", {}
    return "why_unknown", {}


def why_untypical(task: Task, candidates: np.ndarray, reasons: Sequence[Reason],
                  accepted: np.ndarray) -> tuple[str, dict[str, object]]:
    """(reply key, fields) saying why no feasible place passes the model's test: what stops the
    places it accepts (`accepted`, PlacementModel.accepts per candidate), or that none was free.
    For collisions, the object those places hit most often."""
    typical = [i for i, r in enumerate(reasons) if bool(accepted[i]) and r is not Reason.OK]
    if not typical:
        return "untypical_none", {}
    code = Counter(reasons[i].value for i in typical).most_common(1)[0][0]
    if code == "collision":
        hit = Counter(_nearest_other(task, np.asarray(candidates[i], float)) for i in typical
                      if reasons[i] is Reason.COLLISION)
        return "untypical_collision", {"other": hit.most_common(1)[0][0]}
    if code in ("off_table", "unreachable"):
        return f"untypical_{code}", {}
    return "untypical_unstable", {"target": task.target}


def _nearest_other(task: Task, position: np.ndarray) -> str:
    """The object (not the target) whose footprint is nearest the candidate's centre: what it would hit."""
    best, name = np.inf, ""
    for o in task.scene.objects:
        if o.name == task.target:
            continue
        lo, hi = o.aabb()
        d = float(np.hypot(*(position[:2] - np.clip(position[:2], lo[:2], hi[:2]))))
        if d < best:
            best, name = d, o.name
    return name
