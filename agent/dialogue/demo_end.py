"""When has the person finished showing the pending task? The end of a demonstration without a cue (issue 26).

Fed with timestamped scenes, as a camera-based object tracker would give them, and told
what a hand still carries, `EndDetector` decides that a demonstration has ended when the
target has moved from where it stood, nothing is carried, and nothing has moved for
`rest_time` seconds. The end is *uncertain* (the robot asks "Is this where it goes?" rather
than learn at once) when the target was put down, rested and was moved again, another object
moved too, the target rests leaning, has fallen over or off the table, or never stops
wobbling. Moving only another object is no demonstration (the person may be making room).
Pure: no clock of its own, so the same samples give the same decision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agent.core.world import Quat, Scene, quat_to_matrix


@dataclass(frozen=True)
class EndConfig:
    rest_time: float = 0.8
    """Seconds everything must stay still (and nothing be carried) before the demonstration counts as over."""
    moved: float = 0.02
    """Metres an object must be from where it stood to count as moved (the target: to be a demonstration)."""
    still: float = 0.002
    """Metres (and `still_angle` radians) an object may drift while at rest."""
    still_angle: float = math.radians(2)
    first_rest: float = 0.3
    """Seconds of rest after which moving the target again is a second thought ("moved again")."""
    tilt: float = math.radians(10)
    """Radians the target may lean at rest before the end is uncertain ("tilted"); past `fallen_tilt` it has fallen over."""
    fallen_tilt: float = math.radians(50)
    wobble: float = 0.01
    """Metres: motion that stays this small for `wobble_time` seconds without coming to rest is a wobble."""
    wobble_time: float = 3.0


@dataclass(frozen=True)
class End:
    """A demonstration's end: when it was decided, since when all was still, and why it is uncertain (None: it is not)."""

    t: float
    rest_since: float
    doubt: str | None = None
    """"moved_again" | "other_moved" | "tilted" | "fallen_over" | "off_table" | "wobbling"."""
    others: tuple[str, ...] = ()
    """The other objects that moved (for "other_moved")."""


@dataclass(frozen=True)
class Watch:
    """What the detector sees now, for the recording: how far the target is from its start, and how long all has rested."""

    t: float
    moved: float
    resting: float
    carried: bool


def _lean(q: Quat) -> float:
    """Radians an object's up axis leans from the vertical (objects stand on their local z axis, formats.md)."""
    return math.acos(float(np.clip(quat_to_matrix(q)[2, 2], -1.0, 1.0)))


def _turn(a: Quat, b: Quat) -> float:
    """Radians of the rotation between two orientations."""
    dot = abs(float(np.dot(np.asarray(a, float), np.asarray(b, float))))
    return 2.0 * math.acos(min(1.0, dot))


class EndDetector:
    """Watches one pending target from a first scene on; `feed` each later sample; it answers once."""

    def __init__(self, target: str, t: float, start: Scene, config: EndConfig = EndConfig()) -> None:
        self.target, self.start, self.config = target, start, config
        self._anchor, self._rest_since = start, t
        self._wobble_anchor, self._wobble_since = start, t
        self._moved = False
        self._put_at: np.ndarray | None = None
        """Where the target was put down and left for `first_rest` seconds, after it had moved."""
        self._again = False
        self.end: End | None = None
        self.watch = Watch(t, 0.0, 0.0, False)

    def feed(self, t: float, scene: Scene, carried: str | None) -> End | None:
        """One sample: the scene at time `t` and what a hand carries; the end, once it is decided (then always the same)."""
        if self.end is not None:
            return self.end
        cfg = self.config
        if carried is not None or self._drifted(self._anchor, scene, cfg.still, cfg.still_angle):
            self._anchor, self._rest_since = scene, t
        where = scene.position(self.target)
        if self._put_at is not None and np.linalg.norm(where - self._put_at) > cfg.moved:
            self._again, self._put_at = True, None  # picked up again after it had been put down and left
        moved = float(np.linalg.norm(where - self.start.position(self.target)))
        self._moved = self._moved or moved > cfg.moved
        if carried is not None or self._drifted(self._wobble_anchor, scene, cfg.wobble, math.inf):
            self._wobble_anchor, self._wobble_since = scene, t
        resting = t - self._rest_since
        self.watch = Watch(t, moved, resting, carried is not None)
        if self._moved and resting >= cfg.first_rest:
            self._put_at = where
        if self._moved and resting >= cfg.rest_time:
            self.end = End(t, self._rest_since, *self._doubt(scene))
        elif self._moved and carried is None and t - self._wobble_since >= cfg.wobble_time:
            self.end = End(t, self._rest_since, "wobbling")
        return self.end

    @staticmethod
    def _drifted(before: Scene, now: Scene, metres: float, radians: float) -> bool:
        """Has any object moved more than `metres` or turned more than `radians` since `before`?"""
        return any(np.linalg.norm(np.subtract(o.position, b.position)) > metres or _turn(o.orientation, b.orientation) > radians
                   for o, b in zip(now, before))

    def _doubt(self, scene: Scene) -> tuple[str | None, tuple[str, ...]]:
        cfg, obj = self.config, scene.get(self.target)
        sx, sy = scene.table_size
        x, y, z = obj.position
        if z < 0 or abs(x) > sx / 2 or abs(y) > sy / 2:
            return "off_table", ()
        lean = _lean(obj.orientation)
        if lean > cfg.fallen_tilt:
            return "fallen_over", ()
        others = tuple(n for n in self.start.moved_objects(scene, cfg.moved) if n != self.target)
        if others:
            return "other_moved", others
        if self._again:
            return "moved_again", ()
        if lean > cfg.tilt:
            return "tilted", ()
        return None, ()
