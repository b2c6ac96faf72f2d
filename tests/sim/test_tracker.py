"""The pose tracker (issue 26): what it does when the watch it feeds fails on its own thread."""

from __future__ import annotations

import logging
import time

import pytest

from sim.tracker import PoseTracker
from sim.world import PybulletWorld


def _failing_sink(t: float, scene: object, carried: object) -> None:
    raise RuntimeError("the watch broke")


def _wait_until_stopped(tracker: PoseTracker) -> None:
    deadline = time.monotonic() + 5.0
    while tracker._thread is not None and tracker._thread.is_alive() and time.monotonic() < deadline:
        time.sleep(0.01)


def test_a_failing_watch_on_the_wall_clock_is_said_as_a_warning_not_swallowed(caplog: pytest.LogCaptureFixture) -> None:
    with PybulletWorld() as world:
        tracker = PoseTracker(world, _failing_sink, clock="wall", period=0.01)
        with caplog.at_level(logging.WARNING, logger="sim.tracker"):
            tracker.start()
            _wait_until_stopped(tracker)
            tracker.stop()
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1
    assert "the watch broke" in warnings[0].getMessage()
    assert "ends only when you say so" in warnings[0].getMessage()


def test_stopping_the_tracker_says_nothing_above_debug(caplog: pytest.LogCaptureFixture) -> None:
    with PybulletWorld() as world:
        samples: list[float] = []
        tracker = PoseTracker(world, lambda t, scene, carried: samples.append(t), clock="wall", period=0.01)
        with caplog.at_level(logging.INFO, logger="sim.tracker"):
            tracker.start()
            time.sleep(0.1)
            tracker.stop()
    assert samples
    assert not [r for r in caplog.records if r.levelno >= logging.INFO]
