"""The robot's eyes on the table: object poses sampled over time, as a camera-based object tracker gives them (issue 26).

`PoseTracker` reads every object's pose from the simulation, never the person's mouse events
or typed commands, and hands each sample (time, scene, what a hand still carries) to a
callback. Two clocks:

- "sim": a sample every `period` simulated seconds, taken after the physics steps the world
  makes (a /move carried over time, a /wait, settling). Time passes only when the world
  steps, so scripts and headless runs are deterministic.
- "wall": a background thread samples every `period` seconds of the wall clock, for the GUI,
  where physics runs in real time and the person drags with the mouse, and for a chat at a
  terminal. Each sample is taken under the world's lock, so never half-way through a step.

What a hand carries is the one thing a camera would not tell apart from an object standing
still in the air; the world knows it (sim.drag while the mouse holds, a /move under way).
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Callable

from agent.core.world import Scene
from sim.world import PybulletWorld

logger = logging.getLogger(__name__)

Sink = Callable[[float, Scene, "str | None"], None]
"""Receives (time in seconds, the scene, the object a hand carries or None)."""

PERIOD = 1.0 / 30.0
"""Seconds between samples: a 30 Hz camera."""


class PoseTracker:
    """Samples the world's object poses on one clock and passes them on (see the module docstring)."""

    def __init__(self, world: PybulletWorld, sink: Sink, clock: str = "sim", period: float = PERIOD,
                 wanted: Callable[[], bool] = lambda: True) -> None:
        if clock not in ("sim", "wall"):
            raise ValueError(f"clock is 'sim' or 'wall', not {clock!r}")
        self.world, self.sink, self.clock, self.period = world, sink, clock, period
        self.wanted = wanted
        """Whether anyone looks now: no samples are taken otherwise (in the GUI each pybullet call costs a frame)."""
        self._last = -float("inf")
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._t0 = time.monotonic()

    def now(self) -> float:
        """The tracker's clock: simulated seconds, or wall seconds since it started."""
        return self.world.sim_time if self.clock == "sim" else time.monotonic() - self._t0

    def start(self) -> None:
        if self.clock == "sim":
            self.world.add_step_listener(self._on_step)
        else:
            self._thread = threading.Thread(target=self._run, name="pose-tracker", daemon=True)
            self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10)
            self._thread = None

    def sample(self) -> None:
        """Take one sample now (with the world's lock held, so a step or a mouse poll is not under way)."""
        with self.world.lock:
            scene, carried = self.world.observe(), self.world.carrying
        self._last = self.now()
        self.sink(self._last, scene, carried)

    def _on_step(self) -> None:
        if not self._stop.is_set() and self.world.sim_time - self._last >= self.period - 1e-9 and self.wanted():
            self.sample()

    def _run(self) -> None:
        while not self._stop.wait(self.period):
            if not self.wanted():
                continue
            try:
                self.sample()
            except Exception as e:
                if self._stop.is_set():  # the world is shutting down under us
                    logger.debug("pose tracker stopped", exc_info=True)
                else:  # it stops for good: say so, the cue still works
                    logger.warning("stopped watching the table (%s): a demonstration now ends only when you say so",
                                   e or type(e).__name__, exc_info=logger.isEnabledFor(logging.DEBUG))
                return
