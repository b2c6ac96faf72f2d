"""The grid ceiling of "feasible and correct": could any placement have satisfied the judge?

Some tasks have no position that both the robot's feasibility check accepts and the person's
judge calls correct (the person keeps 8 mm of room, the robot 25 mm at every rotation), so no
learner can reach 100 % "correct". This scans every task on a regular grid over the table
(1 cm by default), checks each point through the feasibility port, and asks the judge about
the feasible resting positions. A task counts when one grid point passes both, or, given a
`min_area`, when the cells that pass cover at least that much of the table: a task whose only
correct place is one 1 cm cell is attainable in principle, but only by a learner that knows
where the judge's lines are (docs/evaluation.md, "How marginal the remaining failures are").

The checker and the judge arrive as ports, as in agent.evaluation.scenarios.
"""

from __future__ import annotations

from typing import Callable, Iterator, Sequence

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


AREA_TOLERANCE = 1e-9
"""Square metres: an area within this of a threshold reaches it (9 cells of 1 cm² come to
8.999...e-4 m² in floating point)."""


def _verdicts(task: Task, checker: FeasibilityChecker, judge: Judge, step: float) -> Iterator[bool]:
    """The judge's verdict at each feasible grid point's resting position, lazily (so `any` stops early)."""
    verdict = checker.check(task, table_grid(task, step))
    rest = np.asarray(verdict.positions, float)
    return (bool(judge(task, rest[i].tolist())) for i in np.flatnonzero(verdict.feasible))


def reaches(area: float, threshold: float) -> bool:
    """Some correct cell, and at least `threshold` square metres of them (0: any cell)."""
    return area > 0.0 and area >= threshold - AREA_TOLERANCE


def attainable(task: Task, checker: FeasibilityChecker, judge: Judge, step: float = 0.01,
               min_area: float = 0.0) -> bool:
    """True if some grid point is feasible and, at its resting position, correct; with `min_area`
    (square metres), if such points cover at least that much (`correct_area`)."""
    if min_area > 0.0:
        return reaches(correct_area(task, checker, judge, step), min_area)
    return any(_verdicts(task, checker, judge, step))


def correct_area(task: Task, checker: FeasibilityChecker, judge: Judge, step: float = 0.01) -> float:
    """Square metres of table where the target could be put and be judged correct: the grid
    cells (step x step) whose point is feasible and correct at its resting position."""
    return sum(_verdicts(task, checker, judge, step)) * step * step


def grid_ceiling(demos: Sequence[Demonstration], checker: FeasibilityChecker, judge: Judge,
                 step: float = 0.01, min_area: float = 0.0) -> dict[str, tuple[int, int]]:
    """Per relation (in file order): (tasks with an attainable correct placement, tasks)."""
    out: dict[str, tuple[int, int]] = {}
    for d in demos:
        good, total = out.get(d.relation, (0, 0))
        out[d.relation] = (good + attainable(d.task, checker, judge, step, min_area), total + 1)
    return out


def ceilings_by_area(areas: Sequence[float], thresholds: Sequence[float]) -> list[tuple[float, int]]:
    """(threshold, tasks whose correct area reaches it) for each threshold in square metres; a
    threshold of 0 counts the tasks with any correct cell, as `attainable` does."""
    return [(t, sum(reaches(a, t) for a in areas)) for t in thresholds]
