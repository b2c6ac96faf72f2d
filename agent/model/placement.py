"""The planner of paper §4.4 step 2: sample candidates, keep the feasible ones, take the most probable.

Pure: the model proposes and scores, the checker (a port, in practice the pybullet world)
says which candidates are feasible and where they would rest. Nothing here knows pybullet.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TypeGuard

import numpy as np

from agent.core.defaults import PAPER_CANDIDATES
from agent.core.planning import PlanningConfig
from agent.core.ports import FeasibilityChecker, PlacementModel, PlanLike, Reason, SearchedModel
from agent.core.relations import TransferLink
from agent.core.world import Task
from agent.model.transfer import transfer_of

OK, NO_MODEL, INSUFFICIENT_MODEL, UNTYPICAL = "ok", "no_model", "insufficient_model", "untypical"


@dataclass(frozen=True)
class Plan:
    """The outcome of planning one task, with every candidate so the dialogue and recorder can show them."""

    status: str
    """"ok" | "no_model" | "insufficient_model" (nothing feasible after retries) | "untypical"
    (feasible candidates exist, but none inside the model's typical region)."""
    position: np.ndarray | None
    """The chosen resting position (3,), or None."""
    candidates: np.ndarray
    """(N, 3) resting positions as checked; (0, 3) with no model."""
    scores: np.ndarray
    """(N,) log density of each candidate (at its resting position); the default learner's search
    leaves it NaN for an infeasible candidate, which it never ranks."""
    reasons: list[Reason]
    """Feasibility verdict per candidate."""
    best: int | None
    """Index of the chosen candidate."""
    transfer: TransferLink | None = None
    """The model was borrowed from a related relation (agent.model.transfer): which, and how; None: its own."""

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
    n: int = PAPER_CANDIDATES,
    rng: np.random.Generator | None = None,
) -> Plan:
    """Plan where to put `task.target`: the feasible candidate of highest density (ties: lowest index).

    Densities are evaluated at the *resting* positions the checker returns, because that is
    where the object would really be; a model proposing floating points is not rewarded for it.
    A model with a `planning` configuration (agent.core.planning.PlanningConfig, a SearchedModel)
    is planned by `_search` instead: density order, early stop, widen-and-retry, typicality gate.
    A model borrowed from a related relation (agent.model.transfer) gives a plan that says so (`transfer`).
    """
    result = _plan(task, model, checker, n, rng)
    link = transfer_of(model)
    return result if link is None else replace(result, transfer=link)


def _plan(task: Task, model: PlacementModel | None, checker: FeasibilityChecker, n: int,
          rng: np.random.Generator | None) -> Plan:
    if model is None:
        return Plan(NO_MODEL, None, np.zeros((0, 3)), np.zeros(0), [], None)
    if rng is None:
        raise ValueError("plan() needs an explicit numpy Generator for reproducible sampling")
    if _searched(model):
        return _search(task, model, checker, n, rng, model.planning)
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
    if task.degree == "small":
        accepted = feasible_idx[np.asarray(model.accepts(task, candidates[feasible_idx]), bool)]
        best = _least_moved(task, candidates, accepted, best)
    return Plan(OK, candidates[best].copy(), candidates, scores, list(verdict.reasons), best)


def _least_moved(task: Task, candidates: np.ndarray, accepted: np.ndarray, best: int) -> int:
    """"a bit closer": of the accepted candidates, the one that moves the target least from where it
    stands (the first of equals); `best` (the densest) if none is accepted."""
    if len(accepted) == 0:
        return best
    start = task.scene.position(task.target)[:2]
    moved = np.linalg.norm(candidates[accepted, :2] - start, axis=1)
    return int(accepted[int(np.argmin(moved))])


def _searched(model: PlacementModel) -> TypeGuard[SearchedModel]:
    """The port's promise (agent.core.ports.PlacementModel): a model with a PlanningConfig is a SearchedModel."""
    return model.planning is not None


def _search(task: Task, model: SearchedModel, checker: FeasibilityChecker, n: int, rng: np.random.Generator,
            planning: PlanningConfig) -> Plan:
    """Check candidates in order of density and stop at the first chunk that has an acceptable one
    (feasible and, unless the gate is off, typical); in that chunk take the densest at its
    resting position. The first chunk is small (`first_chunk`), so a plan whose densest
    candidates are free costs one small call; later chunks grow by `chunk_growth` (1: all the
    rest at once), so one whose free space is far from the mode still finds the densest free
    candidate of all n. With nothing acceptable (or, without
    `retry_untypical`, nothing feasible), redraw: evenly over the gate's region (`redraw`
    "typical"), or with the spread x growth**k ("widen", and always without a gate); at most
    `budget` candidates are checked in all.

    The model is a SearchedModel (agent.core.ports): `propose_scored(task, n, rng, spread, within)`
    gives the proposals with their log densities, `assess(task, positions, gate)` the log density
    and the gate's verdict at the resting positions.
    """
    if planning.gate is not None and not model.agrees(task):  # contradicting demonstrations: nothing is typical
        return _finish(UNTYPICAL, [], [], [], None)
    checked: list[np.ndarray] = []
    scored: list[np.ndarray] = []
    reasons: list[Reason] = []
    feasible_seen = False
    budget = planning.budget if planning.budget is not None else np.inf
    for k in range(planning.retries + 1):
        if k and planning.redraw == "typical" and planning.gate is not None:
            proposed, density = model.propose_scored(task, n, rng, within=planning.gate)
        else:
            proposed, density = model.propose_scored(task, n, rng, planning.growth**k)
        proposed = np.asarray(proposed, float).reshape(-1, 3)
        density = np.asarray(density, float)
        order = np.argsort(-np.where(np.isnan(density), -np.inf, density), kind="stable")
        for chunk in _chunks(order, planning.first_chunk, planning.chunk_growth):
            if budget <= 0:
                break
            chunk = chunk[:int(min(budget, len(chunk)))]
            budget -= len(chunk)
            verdict = checker.check(task, proposed[chunk])
            rest = np.asarray(verdict.positions, float).reshape(-1, 3)
            offset = sum(len(c) for c in checked)
            feasible = np.asarray(verdict.feasible, bool)
            scores = np.full(len(rest), np.nan)  # an infeasible candidate's density is never used
            checked.append(rest)
            scored.append(scores)
            reasons += list(verdict.reasons)
            if not feasible.any():
                continue
            feasible_seen = True
            typical = np.zeros(len(rest), bool)
            scores[feasible], typical[feasible] = model.assess(task, rest[feasible], planning.gate)
            ok = feasible & typical
            if ok.any():
                idx = np.flatnonzero(ok)
                best = int(idx[int(np.argmax(np.where(np.isnan(scores[idx]), -np.inf, scores[idx])))])
                if task.degree == "small":  # of this chunk's acceptable candidates, the least move
                    best = _least_moved(task, rest, idx, best)
                return _finish(OK, checked, scored, reasons, offset + best)
        if (feasible_seen and not planning.retry_untypical) or budget <= 0:
            break
    return _finish(UNTYPICAL if feasible_seen else INSUFFICIENT_MODEL, checked, scored, reasons, None)


def _chunks(order: np.ndarray, first: int, growth: int) -> list[np.ndarray]:
    """`order` cut into pieces of first, first*growth, first*growth**2, ... (the last one shorter)."""
    pieces, start, size = [], 0, first
    while start < len(order):
        pieces.append(order[start:start + size])
        start += size
        size = size * growth if growth > 1 else len(order)
    return pieces


def _finish(status: str, checked: list[np.ndarray], scored: list[np.ndarray], reasons: list[Reason],
            best: int | None) -> Plan:
    candidates = np.vstack(checked) if checked else np.zeros((0, 3))
    scores = np.concatenate(scored) if scored else np.zeros(0)
    position = None if best is None else candidates[best].copy()
    return Plan(status, position, candidates, scores, reasons, best)


def asked_position(plan: PlanLike) -> np.ndarray | None:
    """Where the robot places and asks "Like this?" (confirmations on): a plan from a model borrowed
    from a related relation (it has never been shown this one), or the tentative place of an
    "untypical" plan; None: act on the plan, or ask to be shown."""
    if plan.ok and transfer_of(plan) is not None and plan.position is not None:
        return np.asarray(plan.position, float).copy()
    return tentative_position(plan)


def tentative_position(plan: PlanLike) -> np.ndarray | None:
    """Where the robot could place the target though unsure: the densest feasible candidate of an
    "untypical" plan (feasible, but outside the model's acceptance test), or None.

    A plan whose demonstrations contradict each other checks no candidate, so it has none: the
    robot cannot tell which side is meant, and a guess would be a coin toss.
    """
    if plan.status != UNTYPICAL:
        return None
    feasible = np.array([r is Reason.OK for r in plan.reasons], bool)
    if not feasible.any():
        return None
    scores = np.asarray(plan.scores, float)
    idx = np.flatnonzero(feasible)
    ranked = np.where(np.isnan(scores[idx]), -np.inf, scores[idx])
    best: np.ndarray = np.asarray(plan.candidates, float)[int(idx[int(np.argmax(ranked))])].copy()
    return best
