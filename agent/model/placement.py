"""The planner of paper §4.4 step 2: sample candidates, keep the feasible ones, take the most probable.

Pure: the model proposes and scores, the checker (a port, in practice the pybullet world)
says which candidates are feasible and where they would rest. Nothing here knows pybullet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agent.core.ports import FeasibilityChecker, PlacementModel, Reason
from agent.core.world import Task

OK, NO_MODEL, INSUFFICIENT_MODEL = "ok", "no_model", "insufficient_model"


@dataclass(frozen=True)
class Plan:
    """The outcome of planning one task, with every candidate so the dialogue and recorder can show them."""

    status: str
    """"ok" | "no_model" | "insufficient_model"."""
    position: np.ndarray | None
    """The chosen resting position (3,), or None."""
    candidates: np.ndarray
    """(N, 3) resting positions as checked; (0, 3) with no model."""
    scores: np.ndarray
    """(N,) log density of each candidate (at its resting position)."""
    reasons: list[Reason]
    """Feasibility verdict per candidate."""
    best: int | None
    """Index of the chosen candidate."""

    @property
    def ok(self) -> bool:
        return self.status == OK

    @property
    def feasible(self) -> np.ndarray:
        return np.array([r is Reason.OK for r in self.reasons], bool)


def plan(
    task: Task,
    model: PlacementModel | None,
    checker: FeasibilityChecker,
    n: int = 50,
    rng: np.random.Generator | None = None,
) -> Plan:
    """Plan where to put `task.target`: the feasible candidate of highest density (ties: lowest index).

    Densities are evaluated at the *resting* positions the checker returns, because that is
    where the object would really be; a model proposing floating points is not rewarded for it.
    """
    if model is None:
        return Plan(NO_MODEL, None, np.zeros((0, 3)), np.zeros(0), [], None)
    if rng is None:
        raise ValueError("plan() needs an explicit numpy Generator for reproducible sampling")
    proposed = np.asarray(model.propose(task, n, rng), float).reshape(-1, 3)
    if len(proposed) == 0:
        return Plan(INSUFFICIENT_MODEL, None, proposed, np.zeros(0), [], None)
    verdict = checker.check(task, proposed)
    candidates = np.asarray(verdict.positions, float).reshape(-1, 3)
    scores = np.asarray(model.log_density(task, candidates), float).reshape(-1)
    feasible = verdict.feasible
    if not feasible.any():
        return Plan(INSUFFICIENT_MODEL, None, candidates, scores, list(verdict.reasons), None)
    feasible_idx = np.flatnonzero(feasible)
    # NaN scores never win; argmax returns the first of equal maxima, i.e. the lowest index.
    ranked = np.where(np.isnan(scores[feasible_idx]), -np.inf, scores[feasible_idx])
    best = int(feasible_idx[int(np.argmax(ranked))])
    return Plan(OK, candidates[best].copy(), candidates, scores, list(verdict.reasons), best)
