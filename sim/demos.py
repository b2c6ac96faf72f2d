"""Demonstration data: the simulated person demonstrates tasks in random cluttered scenes.

Every demonstration is checked before it is kept: the person's own judge accepts the final
pose, and the world finds it physically sound (on the table or the reference, at rest,
reachable, free of other objects by the person's margin, no other object disturbed).
"""

from __future__ import annotations

import logging
import zlib
from dataclasses import dataclass, replace
from typing import Callable, Iterable

import numpy as np

from agent.core.formats import dump_demonstration, parse_demonstration
from agent.core.ports import Reason
from agent.core.relations import (DEFAULT_RELATIONS, RelationDefinition, RelationSpec, command_phrase, definition,
                                  load_definitions, stacks)
from agent.core.world import Demonstration, Scene, SceneObject, Task
from sim import geometry
from sim.config import SimConfig
from sim.feasibility import FeasibilityChecker
from sim.mistakes import choose_kind, demonstrate_mistake
from sim.person import SimulatedPerson
from sim.scenes import ACTIVE_REACH, LARGE_SIDE, LARGE_TARGET_SHARE, SCENE_MAKERS
from sim.world import PybulletWorld

logger = logging.getLogger(__name__)

def command_text(spec: RelationSpec, target: str, references: Iterable[str]) -> str:
    """ "Put the cup to the right of the plate." / "... between the milk and the bowl." """
    refs = [f"the {r}" for r in references]
    names = refs[0] if len(refs) == 1 else ", ".join(refs[:-1]) + " and " + refs[-1]
    return f"Put the {target} {command_phrase(spec)} {names}."


def _distance(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    return float(np.hypot(a[0] - b[0], a[1] - b[1]))


def _supports(target: SceneObject, refs: list[SceneObject], ratio: float) -> bool:
    """The reference can carry the target: no sphere, its narrower side at least `ratio` × the target's wider."""
    return refs[0].shape != "sphere" and min(refs[0].size[:2]) >= ratio * max(target.size[:2])


def _footprint_gap(target: SceneObject, refs: list[SceneObject]) -> float:
    return geometry.footprint_distance(target, refs[0])


def _reference_spread(refs: list[SceneObject]) -> float:
    centres = np.array([r.position[:2] for r in refs])
    return float(np.linalg.norm(centres - centres.mean(axis=0), axis=1).mean())


TASK_CONDITIONS: dict[str, Callable[[SceneObject, list[SceneObject], float], bool]] = {
    "support_ratio": _supports,
    "min_distance": lambda t, refs, v: _distance(t.position, refs[0].position) >= v,
    "max_distance": lambda t, refs, v: _distance(t.position, refs[0].position) <= v,
    "min_gap": lambda t, refs, v: _footprint_gap(t, refs) > v,
    "min_reference_distance": lambda t, refs, v: _distance(refs[0].position, refs[1].position) >= v,
    "min_reference_spread": lambda t, refs, v: _reference_spread(refs) >= v,
}
"""What each condition a record's `task` table may name asks of a task (templates/relations.toml)."""


def check_task_conditions(definitions: Iterable[RelationDefinition]) -> None:
    """ValueError naming the relation and the condition if a record's `task` names one not above."""
    for d in definitions:
        unknown = sorted(set(d.task) - set(TASK_CONDITIONS))
        if unknown:
            raise ValueError(f"relation {d.id!r}: unknown task condition {unknown[0]!r} "
                             f"(one of {', '.join(TASK_CONDITIONS)})")


check_task_conditions(load_definitions())


def _pickable(obj: SceneObject, scene: Scene) -> bool:
    """Within ACTIVE_REACH of the robot base, where the arm can pick it (true of every active object
    of a catalogue table, by construction)."""
    x, y = obj.position[0], obj.position[1]
    bx, by = scene.robot_base[0], scene.robot_base[1]
    return bool(ACTIVE_REACH[0] <= np.hypot(x - bx, y - by) <= ACTIVE_REACH[1])


def make_task(
    scene: Scene, spec: RelationSpec, person: SimulatedPerson, rng: np.random.Generator, large_targets: float = 0.0
) -> Task | None:
    """A sensible task for `spec` among the scene's active objects, or None if this scene has none.

    With probability `large_targets` the target is one of the large active objects (any, if none).

    "Sensible": the target does not satisfy the relation already, and the relation is not
    degenerate here (e.g. "closer" from a target that is already next to the reference): the
    record's `task` conditions hold.
    """
    active = [o for o in scene.objects if o.active]
    most = spec.max_references if spec.max_references is not None else 3
    n_refs = int(rng.integers(spec.min_references, most + 1))
    if len(active) < n_refs + 1:
        return None
    picks = [active[i] for i in rng.permutation(len(active))[: n_refs + 1]]
    target, refs = picks[0], picks[1:]
    if large_targets > 0 and rng.uniform() < large_targets:
        large = [o for o in active if max(o.size[:2]) >= LARGE_SIDE]
        if large:
            target = large[int(rng.integers(len(large)))]
            refs = [o for o in picks if o is not target][:n_refs]
    if not _pickable(target, scene):
        return None  # an extreme table's far objects are references only (sim/scenes.py)
    record = definition(spec.id)
    if record is not None and not all(TASK_CONDITIONS[k](target, refs, v) for k, v in record.task.items()):
        return None
    task = Task(scene, spec.id, target.name, tuple(r.name for r in refs))
    if person.judge(task, target.position):
        return None
    return task


JUDGE_REJECTS = "the judge does not accept the final position"


@dataclass
class DemoValidator:
    """The checks a demonstration must pass before it is written."""

    person: SimulatedPerson
    checker: FeasibilityChecker

    @classmethod
    def create(cls, person: SimulatedPerson) -> DemoValidator:
        # The person's margin, less a little for physics settling: "free of collisions" for a person.
        margin = max(0.0, person.config.margin - person.config.settle_tolerance)
        return cls(person, FeasibilityChecker(SimConfig(margin=margin, rotations=1)))

    def problem(self, demo: Demonstration) -> str | None:
        """Why `demo` is not a good demonstration, or None if it is."""
        if not self.person.judge(demo.task, demo.target_final_position):
            return JUDGE_REJECTS
        return self.unsound(demo)

    def unsound(self, demo: Demonstration) -> str | None:
        """Why `demo` is not physically sound (infeasible, or not at rest), or None if it is:
        a genuine mistake is sound and still rejected by the judge."""
        task = demo.task
        final = demo.target_final_position
        if stacks(task.relation) and not self.person.judge(task, final):
            # Put down beside its support, not on it (a mistake): judged as standing on the table.
            task = replace(task, relation=next(s.id for s in DEFAULT_RELATIONS if not stacks(s.id)))
        check = self.checker.check(task, final[None, :])
        if check.reasons[0] is not Reason.OK:
            return f"the final position is not feasible: {check.reasons[0].value}"
        if np.linalg.norm(check.positions[0] - final) > self.person.config.settle_tolerance:
            return "the target is not at rest on its support"
        return None

    def close(self) -> None:
        self.checker.shutdown()


@dataclass
class Teaching:
    """What a simulated teacher showed: the demonstrations, and which of them are mistakes (id -> kind)."""

    demos: list[Demonstration]
    mistakes: dict[str, str]


def generate(
    per_relation: int = 10,
    seed: int = 0,
    relations: Iterable[RelationSpec] = DEFAULT_RELATIONS,
    world: PybulletWorld | None = None,
    person: SimulatedPerson | None = None,
    max_attempts: int = 400,
) -> list[Demonstration]:
    """`per_relation` checked demonstrations of each relation by a careful teacher; the same seed
    gives the same list (see `teach` for imperfect teachers)."""
    return teach(per_relation, seed, relations, world, person, max_attempts).demos


MISTAKE_DRAW, MISTAKE_PLACE = 1, 2
"""The streams keyed on (seed, relation, index): whether a demonstration is a mistake, and how it is made."""


def teach(
    per_relation: int = 10,
    seed: int = 0,
    relations: Iterable[RelationSpec] = DEFAULT_RELATIONS,
    world: PybulletWorld | None = None,
    person: SimulatedPerson | None = None,
    max_attempts: int = 400,
    *,
    mistakes: float = 0.0,
    sizes: str = "catalogue",
) -> Teaching:
    """`per_relation` demonstrations of each relation; the share `mistakes` of them genuine mistakes.

    Each relation draws its correct demonstrations from its own generator, seeded by (seed, CRC-32
    of the relation id), so a relation's data does not depend on which other relations are
    generated with it. Whether demonstration i is a mistake, and the mistake itself, come from
    generators keyed on (seed, relation, i) and are made in a world of their own, so the correct
    stream never sees them: with `mistakes=0` the same call gives the same list with each mistake
    replaced by the correct demonstration it stands in for (the clean twin).
    """
    if not 0.0 <= mistakes <= 1.0:
        raise ValueError(f"mistakes must be a share between 0 and 1, got {mistakes}")
    if sizes not in SCENE_MAKERS:
        raise ValueError(f"sizes must be one of {', '.join(SCENE_MAKERS)}, got {sizes!r}")
    make_scene = SCENE_MAKERS[sizes]
    large = LARGE_TARGET_SHARE if sizes == "extreme" else 0.0
    own_world = world is None
    world = world or PybulletWorld()
    person = person or SimulatedPerson()
    validator = DemoValidator.create(person)
    wrong_world: PybulletWorld | None = None
    demos: list[Demonstration] = []
    mistaken: dict[str, str] = {}
    try:
        for spec in relations:
            key = zlib.crc32(spec.id.encode("utf-8"))
            rng = np.random.default_rng([seed, key])
            kept: list[Demonstration] = []
            attempts = 0
            while len(kept) < per_relation:
                attempts += 1
                if attempts > max_attempts * per_relation:
                    raise RuntimeError(f"could not make {per_relation} demonstrations of {spec.id!r}")
                scene = make_scene(rng)
                task = make_task(scene, spec, person, rng, large)
                if task is None:
                    continue
                world.reset(scene)
                final = person.demonstrate(world, task, rng)
                if final is None:
                    continue
                demo = _demonstration(spec, len(kept), task, final)
                problem = validator.problem(demo)
                if problem is not None:
                    logger.debug("%s: rejected (%s)", demo.id, problem)
                    continue
                index = len(kept)
                kept.append(demo)
                if mistakes > 0 and np.random.default_rng([seed, key, index, MISTAKE_DRAW]).uniform() < mistakes:
                    wrong_world = wrong_world or PybulletWorld()
                    mrng = np.random.default_rng([seed, key, index, MISTAKE_PLACE])
                    kept[index], mistaken[demo.id] = _mistake(
                        spec, index, task, mrng, wrong_world, person, validator, make_scene, large, max_attempts)
            logger.info("%s: %d demonstrations from %d attempts", spec.id, len(kept), attempts)
            demos += kept
    finally:
        validator.close()
        if own_world:
            world.shutdown()
        if wrong_world is not None:
            wrong_world.shutdown()
    return Teaching(demos, mistaken)


def _demonstration(spec: RelationSpec, index: int, task: Task, final: Scene) -> Demonstration:
    """The demonstration exactly as the file will hold it."""
    target = final.get(task.target)
    demo = Demonstration(
        id=f"{spec.id}-{index:03d}",
        relation=spec.id,
        target=task.target,
        references=task.references,
        scene=task.scene,
        final={task.target: (target.position, target.orientation)},
        command=command_text(spec, task.target, task.references),
    )
    return parse_demonstration(dump_demonstration(demo))


def _mistake(
    spec: RelationSpec,
    index: int,
    task: Task,
    rng: np.random.Generator,
    world: PybulletWorld,
    person: SimulatedPerson,
    validator: DemoValidator,
    make_scene: Callable[[np.random.Generator], Scene],
    large_targets: float,
    max_attempts: int,
) -> tuple[Demonstration, str]:
    """A genuine mistake standing in for demonstration `index` of `spec`: on the same task if it
    leaves room for one, else on fresh tables from `rng`; an unrelated one once its own kind has
    failed for half the attempts."""
    kind = choose_kind(spec.id, rng)
    current: Task | None = task
    for attempt in range(max_attempts):
        if attempt == max_attempts // 2:
            kind = "unrelated"
        if current is not None:
            world.reset(current.scene)
            final = demonstrate_mistake(person, world, current, kind, rng)
            if final is not None:
                demo = _demonstration(spec, index, current, final)
                if validator.problem(demo) == JUDGE_REJECTS and validator.unsound(demo) is None:
                    return demo, kind
        current = make_task(make_scene(rng), spec, person, rng, large_targets)
    raise RuntimeError(f"could not make a mistaken demonstration of {spec.id!r}")
