"""The grid ceiling of "feasible and correct": could any placement have satisfied the judge?

Some tasks have no position that both the robot's feasibility check accepts and the person's
judge calls correct (the person keeps 8 mm of room, the robot 25 mm at every rotation), so no
learner can reach 100 % "correct". This scans every task on a regular grid over the table
(1 cm by default), checks each point through the feasibility port, and asks the judge about
the feasible resting positions. A task counts when one grid point passes both.

The checker and the judge arrive as ports, as in agent.evaluation.scenarios.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from agent.core.ports import FeasibilityChecker
from agent.core.world import Demonstration, Task

Judge = Callable[[Task, Sequence[float]], bool]


def table_grid(task: Task, step: float) -> np.ndarray:
    """(N, 3) points every `step` metres over the task's table (z = 0: the checker resolves it)."""
    sx, sy = task.scene.table_size
    xs = np.arange(-sx / 2, sx / 2 + 1e-9, step)
    ys = np.arange(-sy / 2, sy / 2 + 1e-9, step)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])


def attainable(task: Task, checker: FeasibilityChecker, judge: Judge, step: float = 0.01) -> bool:
    """True if some grid point is feasible and, at its resting position, correct."""
    verdict = checker.check(task, table_grid(task, step))
    rest = np.asarray(verdict.positions, float)
    return any(judge(task, rest[i].tolist()) for i in np.flatnonzero(verdict.feasible))


def grid_ceiling(demos: Sequence[Demonstration], checker: FeasibilityChecker, judge: Judge,
                 step: float = 0.01) -> dict[str, tuple[int, int]]:
    """Per relation (in file order): (tasks with an attainable correct placement, tasks)."""
    out: dict[str, tuple[int, int]] = {}
    for d in demos:
        good, total = out.get(d.relation, (0, 0))
        out[d.relation] = (good + attainable(d.task, checker, judge, step), total + 1)
    return out
