"""World <-> cylindrical coordinates about the reference objects (paper §4.1).

A relation's meaning is a distribution over the target's placing position expressed in a
cylindrical frame anchored on the references: origin at the bottom-projected centre of the
axis-aligned box around *all* references, radius and height scaled by that box. Because the
frame scales with the references, one model generalises across object sizes and to several
references ("between", "among").

Some relations only mean something relative to where the target started; their
`FrameMode` (prior knowledge in agent.core.relations) turns the azimuth so that 0 points from
the origin towards the target's initial position, and for RELATIVE relations ("closer")
also measures the radius in units of the target's initial distance.

Coordinates are (r, phi, h): r >= 0 scaled radius, phi in [-pi, pi) azimuth, h scaled
height above the references' bottom. All arrays are (N, 3) float; world units are metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agent.core.relations import FrameMode, RelationSpec
from agent.core.world import Task, references_aabb

RADIUS_SCALES = ("half_diagonal", "max_half_extent", "none")
HEIGHT_SCALES = ("height", "none")


@dataclass(frozen=True)
class FrameConfig:
    """How the cylindrical frame scales with the references (the paper leaves it open)."""

    radius_scale: str = "half_diagonal"
    """"half_diagonal": half the box's horizontal diagonal; "max_half_extent": half its
    longer horizontal side; "none": metres."""
    height_scale: str = "height"
    """"height": the box's height; "none": metres."""
    min_scale: float = 0.01
    """Metres; floors every scale so tiny objects or a target starting on the origin cannot divide by ~0."""

    def __post_init__(self) -> None:
        if self.radius_scale not in RADIUS_SCALES:
            raise ValueError(f"radius_scale must be one of {RADIUS_SCALES}, got {self.radius_scale!r}")
        if self.height_scale not in HEIGHT_SCALES:
            raise ValueError(f"height_scale must be one of {HEIGHT_SCALES}, got {self.height_scale!r}")
        if not self.min_scale > 0:
            raise ValueError(f"min_scale must be positive, got {self.min_scale!r}")


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angles wrapped into [-pi, pi)."""
    w = (np.asarray(a, float) + np.pi) % (2.0 * np.pi) - np.pi
    # An angle a hair below -pi wraps to 2pi - tiny, which rounds to 2pi, i.e. +pi: fold it back.
    return np.where(w >= np.pi, w - 2.0 * np.pi, w)


@dataclass(frozen=True, eq=False)
class CylindricalFrame:
    """One task's cylindrical frame: an origin, two scales and an azimuth offset."""

    origin: np.ndarray
    """(3,) bottom-projected centre of the references' AABB, world frame, metres."""
    radius_scale: float
    height_scale: float
    azimuth_offset: float
    """World azimuth (radians from +x) of phi = 0."""

    def to_cylindrical(self, points: np.ndarray) -> np.ndarray:
        """(N, 3) world positions -> (N, 3) (r, phi, h); phi of a point on the axis is 0."""
        p = np.atleast_2d(np.asarray(points, float)) - self.origin
        r = np.hypot(p[:, 0], p[:, 1])
        phi = wrap_angle(np.arctan2(p[:, 1], p[:, 0]) - self.azimuth_offset)
        phi = np.where(r > 0.0, phi, 0.0)
        return np.stack([r / self.radius_scale, phi, p[:, 2] / self.height_scale], axis=1)

    def to_world(self, coords: np.ndarray) -> np.ndarray:
        """(N, 3) (r, phi, h) -> (N, 3) world positions; the inverse of `to_cylindrical`."""
        c = np.atleast_2d(np.asarray(coords, float))
        rho = c[:, 0] * self.radius_scale
        a = c[:, 1] + self.azimuth_offset
        return self.origin + np.stack([rho * np.cos(a), rho * np.sin(a), c[:, 2] * self.height_scale], axis=1)


def frame_for(task: Task, spec: RelationSpec, config: FrameConfig = FrameConfig()) -> CylindricalFrame:
    """The frame of `task` for a relation with `spec.frame_mode` (scales: docs/model.md)."""
    lo, hi = references_aabb(task.scene, task.references)
    origin = np.array([(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, lo[2]])
    extent = hi - lo
    floor = config.min_scale

    if config.radius_scale == "half_diagonal":
        radius_scale = max(0.5 * float(np.hypot(extent[0], extent[1])), floor)
    elif config.radius_scale == "max_half_extent":
        radius_scale = max(0.5 * float(max(extent[0], extent[1])), floor)
    else:
        radius_scale = 1.0
    height_scale = max(float(extent[2]), floor) if config.height_scale == "height" else 1.0

    azimuth_offset = 0.0
    if spec.frame_mode is not FrameMode.ABSOLUTE:
        d = task.scene.position(task.target) - origin
        dist = float(np.hypot(d[0], d[1]))
        # A target starting on the axis has no direction: fall back to +x (phi measured as ABSOLUTE).
        if dist >= floor:
            azimuth_offset = float(np.arctan2(d[1], d[0]))
        if spec.frame_mode is FrameMode.RELATIVE:
            radius_scale = max(dist, floor)
    return CylindricalFrame(origin, radius_scale, height_scale, azimuth_offset)
