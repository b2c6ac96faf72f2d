"""Genuine mistakes of a simulated teacher: the demonstration is physically sound, but wrong.

A person who means well still shows left for right, sets the cup beside the plate instead of on
it, swaps closer and farther, shows "far from" close (or "close to" far), or puts the object down
somewhere unrelated. A mistaken demonstration comes to rest upright, disturbs nothing, is
feasible for the robot, and the person's own judge rejects it (docs/simulation.md "Imperfect
teachers").
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from agent.core.ports import Simulator
from agent.core.relations import stacks
from agent.core.world import Scene, Task
from sim import geometry
from sim.person import DIRECTIONS, RULES, SimulatedPerson
from sim.scenes import ACTIVE_REACH, EDGE

MISTAKE_KINDS = ("mirrored", "beside", "swapped", "opposite", "unrelated")
"""mirrored: the opposite direction (left for right); beside: on the table next to the reference
instead of on it; swapped: closer for farther and back; opposite: "far from" shown close and
"close to" shown far; unrelated: a random free spot on the table (any relation)."""

SPECIFIC_SHARE = 0.75
"""A relation with a mistake of its own kind makes that one this often, else an unrelated one."""


def _rule_relation(rule: str) -> str | None:
    return next((rid for rid, r in RULES.items() if r == rule), None)


def mistaken_relation(relation: str, kind: str) -> str | None:
    """The relation a person making mistake `kind` on `relation` shows instead (None: none, or "unrelated")."""
    rule = RULES.get(relation)
    if kind == "mirrored" and rule == "directional":
        flipped = DIRECTIONS[relation] + math.pi
        return next((rid for rid, az in DIRECTIONS.items()
                     if abs(math.remainder(az - flipped, 2 * math.pi)) < 1e-6), None)
    pairs = {("beside", "on_top_of"): "close_to", ("swapped", "closer"): "farther",
             ("swapped", "farther"): "closer", ("opposite", "close_to"): "far_from",
             ("opposite", "far_from"): "close_to"}
    wrong_rule = pairs.get((kind, str(rule)))
    return _rule_relation(wrong_rule) if wrong_rule else None


def kinds_for(relation: str) -> tuple[str, ...]:
    """The mistakes a person can make on `relation`: its own kind (if any) first, then "unrelated"."""
    own = [k for k in MISTAKE_KINDS[:-1] if mistaken_relation(relation, k) is not None]
    return (*own, "unrelated")


def choose_kind(relation: str, rng: np.random.Generator) -> str:
    """Its own kind with probability SPECIFIC_SHARE (if it has one), else "unrelated"."""
    kinds = kinds_for(relation)
    return kinds[0] if len(kinds) > 1 and rng.uniform() < SPECIFIC_SHARE else "unrelated"


def find_unrelated(person: SimulatedPerson, task: Task, rng: np.random.Generator, scene: Scene) -> np.ndarray | None:
    """A random free spot on the table, within the arm's reach, where the relation does not hold."""
    target = task.scene.get(task.target)
    rest = float(geometry.shape_half_extents(target)[2])
    sx, sy = scene.table_size
    base = np.asarray(scene.robot_base[:2], float)
    for _ in range(person.config.tries):
        p = np.array([rng.uniform(-sx / 2 + EDGE, sx / 2 - EDGE), rng.uniform(-sy / 2 + EDGE, sy / 2 - EDGE), rest])
        if not ACTIVE_REACH[0] <= float(np.hypot(*(p[:2] - base))) <= ACTIVE_REACH[1]:
            continue
        if _free_on_table(person, task, scene, p) and not person.judge(task, p):
            return p
    return None


def _free_on_table(person: SimulatedPerson, task: Task, scene: Scene, p: np.ndarray) -> bool:
    """Free by the person's margin from every other object, the reference too (it is put on the table)."""
    if stacks(task.relation):  # `free` spares the support of a stacking relation: not here
        return person.free(replace(task, relation=_rule_relation("close_to") or task.relation), scene, p)
    return person.free(task, scene, p)


def demonstrate_mistake(
    person: SimulatedPerson, sim: Simulator, task: Task, kind: str, rng: np.random.Generator
) -> Scene | None:
    """Move the target in `sim` the way a person making mistake `kind` would; the observed scene,
    or None if this task leaves no room for that mistake."""
    if kind == "unrelated":
        return person.place(sim, task, lambda now: find_unrelated(person, task, rng, now),
                            lambda p: not person.judge(task, p))
    wrong_relation = mistaken_relation(task.relation, kind)
    if wrong_relation is None:
        raise ValueError(f"no {kind!r} mistake for relation {task.relation!r} (one of {', '.join(kinds_for(task.relation))})")
    wrong = replace(task, relation=wrong_relation)
    return person.place(sim, task, lambda now: person.find_position(wrong, rng, now),
                        lambda p: person.judge(wrong, p) and not person.judge(task, p))
