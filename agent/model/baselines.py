"""The fixed-offset baseline models of the paper's Table 1, behind the PlacementModel interface.

Each baseline proposes exactly one placing position p_trg computed from the reference
position p_ref and the target's initial position p_u. Table 1's text and formulas disagree
for three relations (close to: 20 vs 10 cm; far from: 60 vs 50 cm; among: 20 vs 10 cm); we
use the formulas, which define p_trg, and keep every distance a constructor parameter.

- p_ref is the centre of the references' joint bounding box; for "between" and "among" it is
  the mean of the references' bounding-box centres, as Table 1 writes it.
- dir(v) is the direction of v's horizontal part (a zero vector falls back to +x), so a
  target standing higher or lower than the reference does not tilt the offset into the table.
- z is whatever the formula gives; the simulator resolves the resting height.
- log_density is 0 everywhere: a baseline has no preference among the positions it proposes.

The offsets of each relation are in its record of templates/relations.toml.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, cast

import numpy as np

from agent.core.ports import PlacementModel
from agent.core.relations import load_definitions
from agent.core.world import Task, Vec3, references_aabb

EX = np.array([1.0, 0.0, 0.0])
ACCEPT_RADIUS = 0.01
"""Metres: how far from its one position a baseline still accepts a position."""


def horizontal_direction(v: np.ndarray) -> np.ndarray:
    """dir(v) of Table 1 on the horizontal part of v; +x for a (near) zero vector."""
    h = np.array([v[0], v[1], 0.0], float)
    norm = float(np.hypot(h[0], h[1]))
    return EX.copy() if norm < 1e-9 else h / norm


def reference_centre(task: Task) -> np.ndarray:
    """Centre of the axis-aligned box around all references (a single reference's box centre)."""
    lo, hi = references_aabb(task.scene, task.references)
    return cast(np.ndarray, (lo + hi) / 2.0)


def reference_mean(task: Task) -> np.ndarray:
    """Mean of the references' bounding-box centres (Table 1's 1/n sum p_ref_i)."""
    return cast(np.ndarray, np.mean([np.add(*task.scene.get(r).aabb()) / 2.0 for r in task.references], axis=0))


class _Baseline:
    """One fixed placing position per task; ranks every position equally."""

    relation: str
    planning: ClassVar[None] = None
    """Planned as in the paper (one round): the one position needs no search."""

    def position(self, task: Task) -> np.ndarray:
        raise NotImplementedError

    def propose(self, task: Task, n: int, rng: np.random.Generator) -> np.ndarray:
        """(1, 3): the one fixed position (fewer than n, as the PlacementModel protocol allows)."""
        return self.position(task)[None, :]

    def log_density(self, task: Task, positions: np.ndarray) -> np.ndarray:
        return np.zeros(len(np.atleast_2d(positions)))

    def accepts(self, task: Task, positions: np.ndarray, tolerance: float = 0.0) -> np.ndarray:
        """(N,) bool: within ACCEPT_RADIUS (+ tolerance) of the one position, horizontally (the
        simulator resolves the height): a fixed offset means that one place."""
        d = np.asarray(positions, float).reshape(-1, 3)[:, :2] - self.position(task)[:2]
        return cast(np.ndarray, np.hypot(d[:, 0], d[:, 1]) <= ACCEPT_RADIUS + tolerance)


@dataclass(frozen=True)
class FixedOffset(_Baseline):
    """p_ref + distance * axis (right of, left of, behind, in front of, on top of)."""

    relation: str
    axis: tuple[float, float, float]
    distance: float

    def position(self, task: Task) -> np.ndarray:
        return cast(np.ndarray, reference_centre(task) + self.distance * np.asarray(self.axis, float))


@dataclass(frozen=True)
class TowardTarget(_Baseline):
    """centre + distance * dir(p_u - centre) (close to, far from, among)."""

    relation: str
    distance: float
    use_mean: bool = False
    """Centre is the mean of the references' centres ("among") instead of their box centre."""

    def position(self, task: Task) -> np.ndarray:
        centre = reference_mean(task) if self.use_mean else reference_centre(task)
        return cast(np.ndarray, centre + self.distance * horizontal_direction(task.scene.position(task.target) - centre))


@dataclass(frozen=True)
class ScaledOffset(_Baseline):
    """p_ref + factor * (p_u - p_ref) (closer: 1/2, farther: 2, other side: -1)."""

    relation: str
    factor: float

    def position(self, task: Task) -> np.ndarray:
        ref = reference_centre(task)
        return cast(np.ndarray, ref + self.factor * (task.scene.position(task.target) - ref))


@dataclass(frozen=True)
class MidPoint(_Baseline):
    """1/n sum p_ref_i (between)."""

    relation: str = "between"

    def position(self, task: Task) -> np.ndarray:
        return reference_mean(task)


def baseline_from(relation: str, record: dict[str, Any]) -> _Baseline:
    """The baseline a relation record's `baseline` table describes (templates/relations.toml)."""
    rule = record["rule"]
    if rule == "offset":
        return FixedOffset(relation, cast(Vec3, tuple(float(a) for a in record["axis"])), float(record["distance"]))
    if rule == "toward_target":
        return TowardTarget(relation, float(record["distance"]), use_mean=record.get("centre", "box") == "mean")
    if rule == "scaled":
        return ScaledOffset(relation, float(record["factor"]))
    if rule == "midpoint":
        return MidPoint(relation)
    raise ValueError(f"relation {relation!r}: unknown baseline rule {rule!r}")


def _table1() -> dict[str, _Baseline]:
    return {d.id: baseline_from(d.id, d.baseline) for d in load_definitions() if d.baseline}


BASELINES: dict[str, _Baseline] = _table1()
"""Table 1, by relation id."""


def baseline_model(relation_id: str) -> PlacementModel | None:
    """The Table 1 baseline of a relation, or None for a relation taught at run time."""
    return BASELINES.get(relation_id)
