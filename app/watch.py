"""Watching for the end of a demonstration while the dialogue waits for one (issue 26: the cue is optional).

The wiring between the tracker (sim.tracker, the robot's eyes), the detector
(agent.dialogue.demo_end, the decision) and the session, which hands a decided end to the
dialogue (`DialogueManager.demonstration_ended`). The session arms the watch whenever the
dialogue starts waiting for a demonstration, and again after each attempt; each sample is
recorded (the target's distance from its start and how long everything has rested) and so is
the decision.
"""

from __future__ import annotations

import threading
from typing import Callable

from agent.core.ports import Recorder
from agent.core.world import Scene
from agent.dialogue.demo_end import End, EndConfig, EndDetector

LOG_PERIOD = 0.1
"""Seconds between recorded samples (the tracker samples at 30 Hz; the plot needs less)."""


class DemoWatch:
    """One pending target at a time; `feed` is the tracker's sink, `take` hands a decided end over once."""

    def __init__(self, recorder: Recorder, config: EndConfig | None = None,
                 waiting: Callable[[], bool] = lambda: True) -> None:
        self.recorder, self.config, self.waiting = recorder, config or EndConfig(), waiting
        self.on_end: Callable[[int], None] | None = None
        """Called (with the generation) when an end is decided; the wall clock's thread uses it to reply at once."""
        self.generation = 0
        """Counts the arms: an end decided before the latest arm is stale."""
        self.target: str | None = None
        self.pending: object | None = None
        """The dialogue's pending task this watch was armed for (a new command re-arms)."""
        self._detector: EndDetector | None = None
        self._end: End | None = None
        self._logged = -float("inf")
        self._lock = threading.Lock()

    @property
    def armed(self) -> bool:
        return self._detector is not None

    def arm(self, target: str, t: float, scene: Scene, pending: object) -> None:
        """Watch `target` from this scene on (where everything stands now is where it started)."""
        with self._lock:
            self.generation += 1
            self.target, self.pending = target, pending
            self._detector, self._end, self._logged = EndDetector(target, t, scene, self.config), None, -float("inf")
        self.recorder.log_demo_end(t, f"watching the {target} for the end of a demonstration")

    def moved_by_robot(self, scene: Scene, names: list[str]) -> None:
        """The robot itself moved these objects while watching ("put it back"): its own motion is no part
        of a demonstration, so where they stand in `scene` counts as where they started."""
        with self._lock:
            detector = self._detector
            if detector is None:
                return
            for name in names:
                if name in scene and name in detector.start:
                    o = scene.get(name)
                    detector.start = detector.start.with_pose(name, o.position, o.orientation)

    def disarm(self) -> None:
        with self._lock:
            self.generation += 1
            self._detector, self._end, self.target, self.pending = None, None, None, None

    def feed(self, t: float, scene: Scene, carried: str | None) -> None:
        """One tracker sample (ignored unless armed and the dialogue is waiting for a demonstration)."""
        with self._lock:
            detector = self._detector
            if detector is None or self._end is not None or not self.waiting():
                return
            end = detector.feed(t, scene, carried)
            generation = self.generation
            watch = detector.watch
            if t - self._logged >= LOG_PERIOD or end is not None:
                self._logged = t
                self.recorder.log_demo_watch(t, watch.moved, watch.resting, watch.carried)
            if end is None:
                return
            self._end = end
        self.recorder.log_demo_end(t, describe_end(detector.target, end))
        if self.on_end is not None:
            self.on_end(generation)

    def take(self, generation: int | None = None) -> End | None:
        """The decided end, once (then the watch is disarmed); None if none, or decided before another arm."""
        with self._lock:
            end = self._end
            if end is None or (generation is not None and generation != self.generation):
                return None
            self._detector, self._end, self.target, self.pending = None, None, None, None
            self.generation += 1
            return end


def describe_end(target: str, end: End) -> str:
    """The decision as the recording shows it."""
    rested = f"everything at rest for {end.t - end.rest_since:.2f} s since t={end.rest_since:.2f} s"
    if end.doubt is None:
        return f"demonstration ended: the {target} was moved and put down; {rested}"
    others = f" ({', '.join(end.others)})" if end.others else ""
    return f"demonstration ended, uncertain: {end.doubt}{others}; {rested}; asking"
