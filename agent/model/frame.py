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
from typing import cast

import numpy as np

from agent.core.relations import STACKING, FrameMode, RelationSpec
from agent.core.world import Task, references_aabb
from agent.model.footprint import ContactDistance

RADIUS_SCALES = ("half_diagonal", "max_half_extent", "none")
HEIGHT_SCALES = ("height", "none")
KINDS = ("paper", "size_aware")
GAPS = ("ray", "footprint")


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
    kind: str = "paper"
    """"paper": the frame above (§4.1); "size_aware": gap radius in metres, height at the
    target's bottom, centroid origin for several references (`size_aware_frame`)."""
    stacking: tuple[str, ...] = STACKING
    """Relations whose target rests on its reference: the size-aware frame keeps their box radius.
    The records' (`stacks = true`); a field because the memory stores the configuration it learned under."""
    gap: str = "ray"
    """Size-aware gap frames: "ray", the centre distance less the contact distance along the
    azimuth; "footprint", the shortest distance between the footprints (what a person means by
    "a few centimetres from it")."""
    contact_shares: tuple[tuple[str, float], ...] = ()
    """Size-aware gap frames of these relations measure r along the ray as the centre distance
    less this share of the contact distance (1: the gap, 0: the centre distance), whatever `gap`
    says: for a relation a person means in both units at once ("far from": far from its centre
    and from its edge), so that neither a marble's nor a tray's size decides alone."""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")
        if self.radius_scale not in RADIUS_SCALES:
            raise ValueError(f"radius_scale must be one of {RADIUS_SCALES}, got {self.radius_scale!r}")
        if self.height_scale not in HEIGHT_SCALES:
            raise ValueError(f"height_scale must be one of {HEIGHT_SCALES}, got {self.height_scale!r}")
        if self.gap not in GAPS:
            raise ValueError(f"gap must be one of {GAPS}, got {self.gap!r}")
        if not self.min_scale > 0:
            raise ValueError(f"min_scale must be positive, got {self.min_scale!r}")
        for relation, share in self.contact_shares:
            if not 0.0 <= share <= 1.0:
                raise ValueError(f"contact share of {relation!r} must be in [0, 1], got {share!r}")

    def contact_share(self, relation: str) -> float:
        """The share of the contact distance a gap frame of `relation` subtracts (see `contact_shares`)."""
        return dict(self.contact_shares).get(relation, 1.0)


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angles wrapped into [-pi, pi)."""
    w = (np.asarray(a, float) + np.pi) % (2.0 * np.pi) - np.pi
    # An angle a hair below -pi wraps to 2pi - tiny, which rounds to 2pi, i.e. +pi: fold it back.
    return cast(np.ndarray, np.where(w >= np.pi, w - 2.0 * np.pi, w))


@dataclass(frozen=True, eq=False)
class CylindricalFrame:
    """One task's cylindrical frame: an origin, two scales and an azimuth offset."""

    origin: np.ndarray
    """(3,) bottom-projected centre of the references' AABB, world frame, metres."""
    radius_scale: float
    height_scale: float
    azimuth_offset: float
    """World azimuth (radians from +x) of phi = 0."""
    contact: ContactDistance | None = None
    """Size-aware gap frames: r is the centre distance minus the contact distance s(azimuth)."""
    lift: float = 0.0
    """Size-aware frames: the target's half height, so that h measures its bottom."""
    footprint_gap: bool = False
    """With `contact`: r is the shortest footprint distance (`ContactDistance.gap`), not the ray's."""
    contact_share: float = 1.0
    """With `contact` along the ray: r is the centre distance less this share of s(azimuth)."""

    def to_cylindrical(self, points: np.ndarray) -> np.ndarray:
        """(N, 3) world positions -> (N, 3) (r, phi, h); phi of a point on the axis is 0."""
        p = np.atleast_2d(np.asarray(points, float)) - self.origin
        r = np.hypot(p[:, 0], p[:, 1])
        world_phi = np.arctan2(p[:, 1], p[:, 0])
        phi = wrap_angle(world_phi - self.azimuth_offset)
        phi = np.where(r > 0.0, phi, 0.0)
        if self.contact is not None and self.footprint_gap:
            r = self.contact.gap(p[:, :2])
        elif self.contact is not None:
            r = r - self.contact_share * self.contact(np.where(r > 0.0, world_phi, self.azimuth_offset))
        z = p[:, 2] - self.lift if self.lift else p[:, 2]
        return np.stack([r / self.radius_scale, phi, z / self.height_scale], axis=1)

    def to_world(self, coords: np.ndarray) -> np.ndarray:
        """(N, 3) (r, phi, h) -> (N, 3) world positions; the inverse of `to_cylindrical`."""
        c = np.atleast_2d(np.asarray(coords, float))
        rho = c[:, 0] * self.radius_scale
        a = c[:, 1] + self.azimuth_offset
        cos, sin = np.cos(a), np.sin(a)
        if self.contact is not None and self.footprint_gap:
            rho = self.contact.centre_distance(a, rho)
        elif self.contact is not None:  # a gap beyond the overlap would cross the centre: stop there
            rho = np.maximum(rho + self.contact_share * self.contact.along(cos, sin), 0.0)
        out = np.empty((len(c), 3))
        out[:, 0] = rho * cos + self.origin[0]
        out[:, 1] = rho * sin + self.origin[1]
        out[:, 2] = c[:, 2] * self.height_scale + self.lift if self.lift else c[:, 2] * self.height_scale
        out[:, 2] += self.origin[2]
        return out


def frame_for(task: Task, spec: RelationSpec, config: FrameConfig = FrameConfig()) -> CylindricalFrame:
    """The frame of `task` for a relation with `spec.frame_mode` (scales: docs/model.md)."""
    if config.kind == "size_aware":
        return size_aware_frame(task, spec, config)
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

    azimuth_offset, dist = toward_target(task, spec, origin, floor)
    if spec.frame_mode is FrameMode.RELATIVE:
        radius_scale = max(dist, floor)
    return CylindricalFrame(origin, radius_scale, height_scale, azimuth_offset)


def toward_target(task: Task, spec: RelationSpec, origin: np.ndarray, floor: float) -> tuple[float, float]:
    """(azimuth of phi = 0, the target's initial horizontal distance from the origin).

    ABSOLUTE relations measure phi from +x. The others measure it from the direction towards
    the target's initial position; a target starting on the axis (closer than `floor`) has no
    direction, and falls back to +x.
    """
    d = task.scene.position(task.target) - origin
    dist = float(np.hypot(d[0], d[1]))
    if spec.frame_mode is FrameMode.ABSOLUTE or dist < floor:
        return 0.0, dist
    return float(np.arctan2(d[1], d[0])), dist


FRAME_CASES = ("gap", "several", "relative", "stacked")
HEIGHT_FLOOR = 1e-3
"""Metres; the size-aware frame's floor on the references' height."""


def frame_case(spec: RelationSpec, config: FrameConfig, n_references: int | None = None) -> str:
    """Which size-aware frame a relation gets: its radius units decide the prior's spread.

    "gap": one reference, metres of gap beyond contact; "several": centroid origin, units of
    the references' mean distance from it; "relative": units of the target's initial
    distance; "stacked": the paper's box radius (the target rests on the reference).
    """
    n = spec.min_references if n_references is None else n_references
    if spec.id in config.stacking:
        return "stacked"
    if n >= 2:
        return "several"
    if spec.frame_mode is FrameMode.RELATIVE:
        return "relative"
    return "gap"


def size_aware_frame(task: Task, spec: RelationSpec, config: FrameConfig) -> CylindricalFrame:
    """The size-aware frame: what a person means by the distance, in the units they mean it.

    Height is the target's bottom above the references' bottom, in units of their height
    (0 on the table, 1 on top). One reference: origin at its bottom-projected box centre;
    several: at the mean of their centres, radius in units of their mean distance from it.
    """
    floor = config.min_scale
    lo, hi = references_aabb(task.scene, task.references)
    target = task.scene.get(task.target)
    t_lo, t_hi = target.aabb()
    lift = float(t_hi[2] - t_lo[2]) / 2.0
    # Not floored at min_scale: a 5 mm placemat must still put its top at h = 1.
    height_scale = max(float(hi[2] - lo[2]), HEIGHT_FLOOR)
    case = frame_case(spec, config, len(task.references))
    contact = None
    if case == "several":
        centres = np.array([task.scene.position(r)[:2] for r in task.references])
        centre = centres.mean(axis=0)
        radius_scale = max(float(np.linalg.norm(centres - centre, axis=1).mean()), floor)
    else:
        centre = (lo[:2] + hi[:2]) / 2.0
        radius_scale = max(0.5 * float(np.hypot(*(hi[:2] - lo[:2]))), floor) if case == "stacked" else 1.0
        if case == "gap":
            contact = ContactDistance(task.scene.get(task.references[0]), target)
    origin = np.array([centre[0], centre[1], lo[2]])
    azimuth_offset, dist = toward_target(task, spec, origin, floor)
    if case == "relative":
        radius_scale = max(dist, floor)
    share = config.contact_share(spec.id)
    return CylindricalFrame(origin, radius_scale, height_scale, azimuth_offset, contact, lift,
                            footprint_gap=config.gap == "footprint" and share == 1.0, contact_share=share)
