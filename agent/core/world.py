"""Value types of the world frame (formats.md): scenes, objects, tasks and demonstrations.

Everything here is immutable and pure, so a scene snapshot stored in working memory can
never change under the dialogue's feet, and every other module can import it cheaply.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Iterator, Mapping, cast

import numpy as np

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

SHAPES = ("box", "cylinder", "sphere")
DEFAULT_TABLE_SIZE: tuple[float, float] = (1.0, 0.7)
DEFAULT_ROBOT_BASE: Vec3 = (0.0, -0.45, 0.0)
IDENTITY: Quat = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class SceneObject:
    """One object: its geometry (full bounding-box extents) and its pose (bounding-box centre)."""

    name: str
    shape: str
    size: Vec3
    position: Vec3
    orientation: Quat = IDENTITY
    color: Vec3 | None = None
    active: bool = True
    """False for inactive clutter (used by scene generators; not part of formats.md)."""

    def moved(self, position: Vec3, orientation: Quat | None = None) -> SceneObject:
        return replace(
            self,
            position=cast(Vec3, tuple(float(v) for v in position)),
            orientation=self.orientation if orientation is None else cast(Quat, tuple(float(v) for v in orientation)),
        )

    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        """World axis-aligned bounding box (lo, hi), accounting for rotation about any axis."""
        half = np.asarray(self.size, float) / 2.0
        rot = quat_to_matrix(self.orientation)
        extent = np.abs(rot) @ half
        centre = np.asarray(self.position, float)
        return centre - extent, centre + extent


@dataclass(frozen=True)
class Scene:
    """A table with objects on it, in the world frame of formats.md."""

    objects: tuple[SceneObject, ...]
    table_size: tuple[float, float] = DEFAULT_TABLE_SIZE
    robot_base: Vec3 = DEFAULT_ROBOT_BASE

    def __post_init__(self) -> None:
        names = [o.name for o in self.objects]
        if len(set(names)) != len(names):
            raise ValueError(f"object names must be unique in a scene: {names}")

    @property
    def names(self) -> list[str]:
        return [o.name for o in self.objects]

    def __contains__(self, name: object) -> bool:
        return any(o.name == name for o in self.objects)

    def __iter__(self) -> Iterator[SceneObject]:
        return iter(self.objects)

    def __len__(self) -> int:
        return len(self.objects)

    def get(self, name: str) -> SceneObject:
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(name)

    def position(self, name: str) -> np.ndarray:
        return np.asarray(self.get(name).position, float)

    def with_pose(self, name: str, position: Vec3, orientation: Quat | None = None) -> Scene:
        self.get(name)  # raise KeyError for unknown names
        objs = tuple(o.moved(position, orientation) if o.name == name else o for o in self.objects)
        return replace(self, objects=objs)

    def with_object(self, obj: SceneObject) -> Scene:
        return replace(self, objects=tuple(o for o in self.objects if o.name != obj.name) + (obj,))

    def without(self, name: str) -> Scene:
        return replace(self, objects=tuple(o for o in self.objects if o.name != name))

    def moved_objects(self, other: Scene, tolerance: float = 5e-3) -> list[str]:
        """Names of objects whose position differs by more than `tolerance` metres in `other`."""
        out = []
        for o in self.objects:
            if o.name in other:
                d = np.linalg.norm(np.subtract(other.get(o.name).position, o.position))
                if d > tolerance:
                    out.append(o.name)
        return out


@dataclass(frozen=True)
class Task:
    """T = (P_initial, R): move `target` into `relation` with `references`, starting from `scene`."""

    scene: Scene
    relation: str
    target: str
    references: tuple[str, ...]
    degree: str | None = None
    """"small" for a dynamic relation asked with a small-degree word ("a bit closer"): the planner
    prefers the accepted place that moves the target least."""


@dataclass(frozen=True)
class Demonstration:
    """D = (P_initial, R, P_final): one line of a demonstration JSON Lines file."""

    id: str
    relation: str
    target: str
    references: tuple[str, ...]
    scene: Scene
    final: Mapping[str, tuple[Vec3, Quat]] = field(default_factory=dict)
    command: str | None = None

    @property
    def task(self) -> Task:
        return Task(self.scene, self.relation, self.target, self.references)

    @property
    def target_final_position(self) -> np.ndarray:
        return np.asarray(self.final[self.target][0], float)


def quat_to_matrix(q: Quat) -> np.ndarray:
    """Rotation matrix of a unit quaternion [qx, qy, qz, qw] (pybullet order)."""
    x, y, z, w = (float(v) for v in q)
    n = x * x + y * y + z * z + w * w
    if n < 1e-12:
        return np.eye(3)
    s = 2.0 / n
    return np.array(
        [
            [1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
            [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
            [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)],
        ]
    )


def yaw_quat(yaw: float) -> Quat:
    """Quaternion of a rotation by `yaw` radians about +z."""
    return (0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2)))


def references_aabb(scene: Scene, references: tuple[str, ...] | list[str]) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned box enclosing all reference objects: the paper's frame anchor (§4.1)."""
    boxes = [scene.get(r).aabb() for r in references]
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    return lo, hi
