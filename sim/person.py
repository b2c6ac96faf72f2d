"""The simulated person: an oracle with its own ground-truth sense of the twelve relations.

It *judges* placements (the evaluation's semantic check) and *demonstrates* tasks the way a
person would: it picks a gap and a direction from human-like distributions, keeps a small
human margin to other objects (smaller than the robot's 25 mm, which is why the robot cannot
always reproduce a demonstration, as in the paper), and moves the target through the same
`move` a person at the keyboard uses. The ground truth is in docs/simulation.md; which test
judges a relation, and its thresholds, are in the relation's record in templates/relations.toml.

All geometry is horizontal unless said otherwise: "distance" is between bounding-box centres
projected on the table, "gap" is the exact distance between the objects' footprints.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from agent.core.ports import Simulator
from agent.core.relations import RelationDefinition, load_definitions, stacks
from agent.core.world import Scene, SceneObject, Task
from sim import geometry

logger = logging.getLogger(__name__)

DEFINITIONS = load_definitions()
RULES = {d.id: str(d.judge["rule"]) for d in DEFINITIONS}
"""Which of the person's tests judges each relation."""
DIRECTIONS = {d.id: math.radians(d.judge["azimuth_deg"]) for d in DEFINITIONS if d.judge["rule"] == "directional"}
"""Azimuth of each directional relation in the world frame (formats.md: +x right, +y behind)."""
NEAR_RULES = frozenset({"close_to", "on_top_of"})
"""Tests that ask for the target near (or on) its references: being close to them is no discomfort."""


def judge_thresholds(definitions: tuple[RelationDefinition, ...]) -> dict[str, Any]:
    """PersonConfig's thresholds from the records' judge tables (degrees -> radians, lists -> tuples).

    A threshold several relations share (the directional ones) must have one value.
    """
    out: dict[str, object] = {}
    for d in definitions:
        for key, value in d.judge.items():
            if key in ("rule", "azimuth_deg"):
                continue
            name, v = (key[:-4], math.radians(value)) if key.endswith("_deg") else (key, value)
            v = tuple(float(x) for x in v) if isinstance(v, list) else float(v)
            if out.get(name, v) != v:
                raise ValueError(f"relation {d.id!r}: judge threshold {key} disagrees with another relation's")
            out[name] = v
    return out


def check_judge_rules(definitions: tuple[RelationDefinition, ...], tests: Iterable[str]) -> None:
    """ValueError naming the relation if its judge rule is none of the person's `tests`, or is
    "on_top_of" for a relation that does not stack (the target could never be on the table and on top)."""
    names = list(tests)
    for d in definitions:
        rule = str(d.judge["rule"])
        if rule not in names:
            raise ValueError(f"relation {d.id!r}: the person has no test {rule!r} (one of {', '.join(names)})")
        if rule == "on_top_of" and not d.stacks:
            raise ValueError(f"relation {d.id!r}: the judge rule 'on_top_of' needs stacks = true")


_T = judge_thresholds(DEFINITIONS)


@dataclass(frozen=True)
class PersonConfig:
    """The person's sense of each relation (judge) and habits (demonstrate). Metres and radians.

    The judge's thresholds default to the relation records (templates/relations.toml)."""

    direction_tolerance: float = _T["direction_tolerance"]
    """Directional relations: the target lies within this angle of the direction, seen from the reference."""
    max_gap: float = _T["max_gap"]
    """Directional relations: the footprints are at most this far apart."""
    close_gap: float = _T["close_gap"]
    """close_to: the footprints are at most this far apart."""
    far_distance: float = _T["far_distance"]
    far_gap: float = _T["far_gap"]
    """far_from: centre distance at least far_distance and footprint gap at least far_gap."""
    between_t: tuple[float, float] = _T["between_t"]
    """between: the projection onto the segment joining the references lies in this range..."""
    between_lateral: float = _T["between_lateral"]
    between_lateral_max: float = _T["between_lateral_max"]
    """...and the offset from it is at most min(between_lateral × segment length, between_lateral_max)."""
    among_fraction: float = _T["among_fraction"]
    """among: within this fraction of the references' mean distance from their centroid."""
    closer_factor: float = _T["closer_factor"]
    farther_factor: float = _T["farther_factor"]
    """closer / farther: the distance to the reference shrinks below / grows above this × the initial one."""
    other_side_tolerance: float = _T["other_side_tolerance"]
    other_side_range: tuple[float, float] = _T["other_side_range"]
    """other_side: direction flipped (within tolerance) and distance within this range × the initial one."""
    height_tolerance: float = 0.02
    """How far above its resting height the target may be and still count as placed there."""

    margin: float = 0.008
    """The person keeps this much free space around the placed object (the robot keeps 25 mm)."""
    comfort: float = 0.04
    """A person prefers this much room around what they put down: a position with
    clearance c is taken with probability (c - margin) / (comfort - margin) during the first half
    of the tries; after that any position clear by `margin` will do."""
    tries: int = 400
    """Positions the person considers before giving up on a task."""
    placements: int = 3
    """Physical attempts (move, look) before giving up."""
    settle_tolerance: float = 0.003
    """Another object moving more than this while demonstrating spoils the demonstration."""

    direction_noise_deg: float = 15.0
    """How far off the asked direction the person aims (directional, other_side): the standard deviation
    of a normal error, degrees..."""
    direction_noise_max_deg: float = 40.0
    """...clipped to this..."""
    redraw: bool = False
    """...or, if True, drawn again while beyond it (a truncated normal: a sloppy person's errors pile up
    at no one angle)."""
    spread: float = 1.0
    """Scales the spread of the person's other habits (gaps, azimuths, offsets): 1 for a careful person."""

    def __post_init__(self) -> None:
        if self.redraw and not self.direction_noise_max_deg > 0:
            raise ValueError("direction_noise_max_deg must be positive when errors beyond it are drawn again")


SLOPPY = PersonConfig(direction_noise_deg=50.0, direction_noise_max_deg=44.0, redraw=True, spread=1.6)
"""A sloppy person: direction errors of about 20° median, 40° p90 (still within the judge's 45°),
gaps and offsets 1.6 × as spread. docs/simulation.md "Imperfect teachers" has the measured figures."""
NOISE = {"careful": PersonConfig(), "sloppy": SLOPPY}
"""The person's habits for each `--noise` option."""


class SimulatedPerson:
    """Implements the `Person` port."""

    def __init__(self, config: PersonConfig | None = None) -> None:
        self.config = config or PersonConfig()
        tests: dict[str, Callable[[Task, np.ndarray], bool]] = {
            "directional": self._directional,
            "on_top_of": self._on_top_of,
            "close_to": self._close_to,
            "far_from": self._far_from,
            "between": self._between,
            "among": self._among,
            "closer": self._closer,
            "farther": self._farther,
            "other_side": self._other_side,
        }
        check_judge_rules(DEFINITIONS, tests)
        self._judges = {rid: tests[rule] for rid, rule in RULES.items()}

    def knows(self, relation: str) -> bool:
        return relation in self._judges

    # --- judging -------------------------------------------------------------------------------

    def judge(self, task: Task, position: Sequence[float] | np.ndarray) -> bool:
        """Does putting the target's centre at `position` satisfy the relation in `task.scene`?

        A relation the person has no sense of (one taught at run time under a new name) is
        never judged satisfied; ask `knows()` first to tell the cases apart.
        """
        judge = self._judges.get(task.relation)
        if judge is None:
            return False
        p = np.asarray(position, float)
        if not stacks(task.relation) and not self._on_table(task, p):
            return False
        return bool(judge(task, p))

    def _target_at(self, task: Task, p: np.ndarray) -> SceneObject:
        return task.scene.get(task.target).moved(tuple(p))

    def _on_table(self, task: Task, p: np.ndarray) -> bool:
        """Standing on the table (not on an object, not hovering), footprint centre over the table."""
        target = task.scene.get(task.target)
        rest = geometry.shape_half_extents(target)[2]
        sx, sy = task.scene.table_size
        return abs(p[2] - rest) <= self.config.height_tolerance and abs(p[0]) <= sx / 2 and abs(p[1]) <= sy / 2

    def _ref(self, task: Task, i: int = 0) -> SceneObject:
        return task.scene.get(task.references[i])

    def _directional(self, task: Task, p: np.ndarray) -> bool:
        ref = self._ref(task)
        c = np.asarray(ref.position[:2])
        d = p[:2] - c
        u = np.array([math.cos(DIRECTIONS[task.relation]), math.sin(DIRECTIONS[task.relation])])
        along = float(d @ u)
        if along <= 0 or _angle(d, u) > self.config.direction_tolerance:
            return False
        # the centre lies beyond the reference's box on that side
        half = geometry.shape_half_extents(ref)[:2]
        if along <= float(np.abs(u) @ half):
            return False
        return geometry.footprint_distance(self._target_at(task, p), ref) <= self.config.max_gap

    def _close_to(self, task: Task, p: np.ndarray) -> bool:
        return geometry.footprint_distance(self._target_at(task, p), self._ref(task)) <= self.config.close_gap

    def _far_from(self, task: Task, p: np.ndarray) -> bool:
        ref = self._ref(task)
        far = _distance(p, ref.position) >= self.config.far_distance
        return far and geometry.footprint_distance(self._target_at(task, p), ref) >= self.config.far_gap

    def _between(self, task: Task, p: np.ndarray) -> bool:
        a, b = (np.asarray(self._ref(task, i).position[:2]) for i in (0, 1))
        ab = b - a
        length = float(np.linalg.norm(ab))
        if length < 1e-9:
            return False
        t = float((p[:2] - a) @ ab) / length**2
        w = p[:2] - a
        lateral = abs(float(ab[0] * w[1] - ab[1] * w[0])) / length
        lo, hi = self.config.between_t
        limit = min(self.config.between_lateral * length, self.config.between_lateral_max)
        return lo <= t <= hi and lateral <= limit

    def _among(self, task: Task, p: np.ndarray) -> bool:
        centres = np.array([task.scene.get(r).position[:2] for r in task.references])
        centroid = centres.mean(axis=0)
        spread = float(np.linalg.norm(centres - centroid, axis=1).mean())
        return float(np.linalg.norm(p[:2] - centroid)) <= self.config.among_fraction * spread

    def _initial_distance(self, task: Task) -> float:
        return _distance(task.scene.get(task.target).position, self._ref(task).position)

    def _closer(self, task: Task, p: np.ndarray) -> bool:
        return _distance(p, self._ref(task).position) < self.config.closer_factor * self._initial_distance(task)

    def _farther(self, task: Task, p: np.ndarray) -> bool:
        return _distance(p, self._ref(task).position) > self.config.farther_factor * self._initial_distance(task)

    def _other_side(self, task: Task, p: np.ndarray) -> bool:
        c = np.asarray(self._ref(task).position[:2])
        start = np.asarray(task.scene.get(task.target).position[:2]) - c
        d = p[:2] - c
        d0 = float(np.linalg.norm(start))
        if d0 < 1e-9:
            return False
        lo, hi = self.config.other_side_range
        return _angle(d, -start) <= self.config.other_side_tolerance and lo * d0 <= float(np.linalg.norm(d)) <= hi * d0

    def _on_top_of(self, task: Task, p: np.ndarray) -> bool:
        ref = self._ref(task)
        target = task.scene.get(task.target)
        rest = geometry.top_z(ref) + geometry.shape_half_extents(target)[2]
        on_top = bool(geometry.contains_xy(ref, p[None, :2])[0])
        return on_top and abs(p[2] - rest) <= self.config.height_tolerance

    # --- demonstrating -------------------------------------------------------------------------

    def find_position(self, task: Task, rng: np.random.Generator, scene: Scene | None = None) -> np.ndarray | None:
        """Where the person would put the target: satisfies the relation, on the table, free by `margin`.

        `scene` is what the table looks like now (default: the task's initial scene).
        """
        if not self.knows(task.relation):
            return None
        now = scene or task.scene
        cfg = self.config
        for attempt in range(cfg.tries):
            p = self._propose(task, rng)
            if p is None or not self._free(task, now, p) or not self.judge(task, p):
                continue
            if attempt < cfg.tries // 2 and cfg.comfort > cfg.margin:
                ease = (self._clearance(task, now, p) - cfg.margin) / (cfg.comfort - cfg.margin)
                if rng.uniform() >= ease:
                    continue
            return p
        return None

    def _clearance(self, task: Task, scene: Scene, p: np.ndarray) -> float:
        """Distance from the target at `p` to the nearest other object whose nearness the relation
        does not ask for (every object but the target; not the references for the NEAR_RULES)."""
        target = self._target_at(task, p)
        exempt = {task.target}
        if RULES.get(task.relation) in NEAR_RULES:
            exempt |= set(task.references)
        return min(
            (geometry.object_distance(target, o) for o in scene.objects if o.name not in exempt), default=np.inf
        )

    def demonstrate(self, sim: Simulator, task: Task, rng: np.random.Generator) -> Scene | None:
        """Move the target in `sim` so the relation holds; the observed scene, or None if the person fails."""
        return self.place(sim, task, lambda start: self.find_position(task, rng, start),
                          lambda p: self.judge(task, p))

    def place(
        self,
        sim: Simulator,
        task: Task,
        find: Callable[[Scene], np.ndarray | None],
        holds: Callable[[np.ndarray], bool],
    ) -> Scene | None:
        """Move the target to where `find(scene now)` says, until it comes to rest where `holds`,
        upright, nothing else disturbed: the observed scene, or None if the person gives up.

        `demonstrate` places where the relation holds; a mistaken person (sim/mistakes.py) elsewhere.
        """
        start = sim.observe()
        if task.target not in start:
            return None
        for _ in range(self.config.placements):
            p = find(start)
            if p is None:
                return None
            seen = sim.move(task.target, float(p[0]), float(p[1]))
            if holds(np.asarray(seen.get(task.target).position, float)) and self._settled(task, start, seen):
                return seen
            logger.debug("demonstration of %s went wrong (physics); trying again", task.relation)
            sim.reset(start)  # put everything back as it was before trying again
        return None

    def _settled(self, task: Task, start: Scene, seen: Scene) -> bool:
        """The target did not tip over and no other object moved."""
        target = seen.get(task.target)
        if np.max(np.abs(np.subtract(target.orientation, start.get(task.target).orientation))) > 0.02:
            return False  # it tipped over
        return all(
            _distance3(o.position, seen.get(o.name).position) <= self.config.settle_tolerance
            for o in start.without(task.target)
        )

    def free(self, task: Task, scene: Scene, p: np.ndarray) -> bool:
        """The target at `p` stays on the table and `margin` clear of every other object but its support."""
        return self._free(task, scene, p)

    def _free(self, task: Task, scene: Scene, p: np.ndarray) -> bool:
        target = self._target_at(task, p)
        lo, hi = geometry.aabb(target)
        sx, sy = scene.table_size
        stacked = stacks(task.relation)
        if stacked:
            if abs(p[0]) > sx / 2 or abs(p[1]) > sy / 2:
                return False
        elif lo[0] < -sx / 2 or hi[0] > sx / 2 or lo[1] < -sy / 2 or hi[1] > sy / 2:
            return False
        support = task.references[0] if stacked else None
        for other in scene.objects:
            if other.name in (task.target, support):
                continue
            if geometry.object_distance(target, other) < self.config.margin:
                return False
        return True

    def _propose(self, task: Task, rng: np.random.Generator) -> np.ndarray | None:
        """One human-like guess (centre x, y, resting z) for the target; the checks come after."""
        scene, rel = task.scene, RULES.get(task.relation)
        target = scene.get(task.target)
        rest = float(geometry.shape_half_extents(target)[2])
        start = np.asarray(target.position[:2])
        ref = self._ref(task)
        c = np.asarray(ref.position[:2])
        toward = start - c
        az0 = math.atan2(toward[1], toward[0]) if np.linalg.norm(toward) > 1e-9 else float(rng.uniform(-math.pi, math.pi))
        d0 = float(np.linalg.norm(toward))
        k = self.config.spread  # 1.0 for a careful person: the same draws as ever, bit for bit
        if rel == "directional":
            az = DIRECTIONS[task.relation] + self._aim_error(rng)
            gap = float(np.clip(0.03 + rng.gamma(2.0, 0.025 * k), 0.01, 0.18))
            xy = c + _offset_for_gap(ref, target, az, gap)
        elif rel == "close_to":
            az = az0 + float(rng.normal(0.0, math.radians(45 * k)))
            gap = float(np.clip(0.02 + rng.gamma(2.0, 0.012 * k), 0.01, 0.09))
            xy = c + _offset_for_gap(ref, target, az, gap)
        elif rel == "far_from":
            az = az0 + float(rng.normal(0.0, math.radians(50 * k)))
            xy = c + _unit(az) * (self.config.far_distance + 0.03 + float(rng.exponential(0.08 * k)))
        elif rel == "between":
            a, b = (np.asarray(scene.get(r).position[:2]) for r in task.references[:2])
            ab = b - a
            normal = np.array([-ab[1], ab[0]]) / max(float(np.linalg.norm(ab)), 1e-9)
            t = float(np.clip(rng.normal(0.5, 0.07 * k), 0.3, 0.7))
            xy = a + t * ab + normal * float(rng.normal(0.0, 0.02 * k))
        elif rel == "among":
            centres = np.array([scene.get(r).position[:2] for r in task.references])
            centroid = centres.mean(axis=0)
            spread = float(np.linalg.norm(centres - centroid, axis=1).mean())
            xy = centroid + rng.normal(0.0, 0.15 * k * spread, 2)
        elif rel == "closer":
            xy = c + _unit(az0 + float(rng.normal(0.0, math.radians(20 * k)))) * d0 * float(rng.uniform(0.3, 0.7))
        elif rel == "farther":
            xy = c + _unit(az0 + float(rng.normal(0.0, math.radians(20 * k)))) * d0 * float(rng.uniform(1.4, 2.2))
        elif rel == "other_side":
            xy = c + _unit(az0 + math.pi + self._aim_error(rng, clip=False)) * d0 * float(rng.uniform(0.75, 1.4))
        elif rel == "on_top_of":
            half = geometry.shape_half_extents(ref)[:2]
            xy = c + rng.normal(0.0, 0.15 * k, 2) * half
            return np.array([xy[0], xy[1], geometry.top_z(ref) + rest])
        else:
            return None
        return np.array([xy[0], xy[1], rest])

    def _aim_error(self, rng: np.random.Generator, clip: bool = True) -> float:
        """The person's direction error, radians: normal, clipped (careful) or drawn again (sloppy)."""
        sd, most = math.radians(self.config.direction_noise_deg), math.radians(self.config.direction_noise_max_deg)
        if not self.config.redraw:
            e = float(rng.normal(0.0, sd))
            return float(np.clip(e, -most, most)) if clip else e
        while True:  # ends: most > 0 is within a few sd of the mean
            e = float(rng.normal(0.0, sd))
            if abs(e) <= most:
                return e


def _unit(az: float) -> np.ndarray:
    return np.array([math.cos(az), math.sin(az)])


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if na < 1e-12 or nb < 1e-12:
        return math.pi
    return math.acos(float(np.clip((a @ b) / (na * nb), -1.0, 1.0)))


def _distance(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray) -> float:
    return float(math.hypot(a[0] - b[0], a[1] - b[1]))


def _distance3(a: Sequence[float], b: Sequence[float]) -> float:
    return float(np.linalg.norm(np.subtract(a, b)))


def _offset_for_gap(ref: SceneObject, target: SceneObject, az: float, gap: float) -> np.ndarray:
    """Offset from the reference centre along azimuth `az` that leaves about `gap` between the boxes.

    The ray leaves the Minkowski sum of the two boxes' footprints at distance s0; a person's
    gap is then measured roughly along the ray (a proposal only: the judge decides).
    """
    u = _unit(az)
    half = geometry.shape_half_extents(ref)[:2] + geometry.shape_half_extents(target)[:2]
    with np.errstate(divide="ignore"):
        s0 = float(np.min(np.where(np.abs(u) > 1e-9, half / np.abs(u), np.inf)))
    return u * (s0 + gap)
