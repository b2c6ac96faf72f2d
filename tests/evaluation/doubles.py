"""Test doubles for the neighbouring parts (memory, planner, feasibility, judge) and hand-made data.

Used only by the unit tests of the scenario loop and the aggregation; the end-to-end tests run
the real memory, model, planner and pybullet feasibility.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from agent.evaluation.scenarios import Parts
from agent.core.ports import CandidateCheck, Reason
from agent.core.relations import RelationRegistry, RelationSpec
from agent.core.world import Demonstration, Scene, SceneObject, Task


def demo(i: int, relation: str = "right_of", dx: float = 0.2, ref_x: float = 0.0) -> Demonstration:
    """Plate at (ref_x, 0); cup starting at (-0.3, 0.2), moved to the plate + (dx, 0)."""
    scene = Scene((
        SceneObject("plate", "cylinder", (0.24, 0.24, 0.02), (ref_x, 0.0, 0.01)),
        SceneObject("cup", "cylinder", (0.08, 0.08, 0.10), (-0.3, 0.2, 0.05)),
    ))
    final = {"cup": ((ref_x + dx, 0.0, 0.05), (0.0, 0.0, 0.0, 1.0))}
    return Demonstration(f"{relation}-{i:03d}", relation, "cup", ("plate",), scene, final)


@dataclass
class OffsetModel:
    """Proposes the reference position plus the mean demonstrated offset, with 2 cm noise."""

    offset: np.ndarray
    planning: ClassVar[None] = None  # the paper's one round

    def propose(self, task: Task, n: int, rng: np.random.Generator) -> np.ndarray:
        ref = task.scene.position(task.references[0])
        return ref + self.offset + rng.normal(0.0, 0.02, (n, 3)) * [1, 1, 0]

    def log_density(self, task: Task, positions: np.ndarray) -> np.ndarray:
        ref = task.scene.position(task.references[0])
        return -np.sum((positions - ref - self.offset) ** 2, axis=1)

    def accepts(self, task: Task, positions: np.ndarray, tolerance: float = 0.0) -> np.ndarray:
        ref = task.scene.position(task.references[0])
        return np.linalg.norm(np.asarray(positions) - ref - self.offset, axis=1) <= 0.05 + tolerance


class OffsetMemory:
    """Remembers demonstrations; its model is their mean offset (the same in both modes)."""

    def __init__(self, mode: str, learner: str = "paper") -> None:
        self.relations = RelationRegistry()
        self.demos: list[Demonstration] = []
        self.closed = False

    def add_relation(self, spec: RelationSpec) -> None:
        self.relations.add(spec)

    def add_demonstration(self, d: Demonstration) -> object:
        assert d.relation in self.relations
        self.demos.append(d)
        return None

    def model(self, relation_id: str) -> OffsetModel | None:
        ds = [d for d in self.demos if d.relation == relation_id]
        if not ds:
            return None
        offsets = [d.target_final_position - d.scene.position(d.references[0]) for d in ds]
        return OffsetModel(np.mean(offsets, axis=0))

    def close(self) -> None:
        self.closed = True


class WallChecker:
    """Feasible unless x > 0.3 (a wall), resting positions as given."""

    def check(self, task: Task, positions: np.ndarray) -> CandidateCheck:
        reasons = [Reason.OK if p[0] <= 0.3 else Reason.OFF_TABLE for p in positions]
        return CandidateCheck(np.asarray(positions, float), reasons)


@dataclass
class SimplePlan:
    ok: bool
    position: np.ndarray | None


def first_feasible_plan(task, model, checker, n, rng) -> SimplePlan:
    if model is None:
        return SimplePlan(False, None)
    proposed = model.propose(task, n, rng)
    check = checker.check(task, proposed)
    feasible = np.flatnonzero(check.feasible)
    if feasible.size == 0:
        return SimplePlan(False, None)
    scores = model.log_density(task, check.positions)
    best = feasible[np.argmax(scores[feasible])]
    return SimplePlan(True, check.positions[best])


def right_of_judge(task: Task, position) -> bool:
    return position[0] > task.scene.position(task.references[0])[0] + 0.15


def make_double_parts() -> Parts:
    return Parts(WallChecker(), right_of_judge, new_memory=OffsetMemory, plan=first_feasible_plan,
                 baseline=lambda rel: OffsetModel(np.array([0.2, 0.0, 0.0])) if rel == "right_of" else None)
