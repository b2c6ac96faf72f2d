"""The end of a demonstration without a cue (issue 26): the detector's decisions on hand-made pose samples."""

from __future__ import annotations

import math

from agent.dialogue.demo_end import EndDetector
from tests.dialogue.doubles import table_scene

START = table_scene()


def at(x: float, y: float, name: str = "cup", z: float | None = None, lean: float = 0.0):
    o = START.get(name)
    q = (math.sin(lean / 2), 0.0, 0.0, math.cos(lean / 2))
    return START.with_pose(name, (x, y, o.position[2] if z is None else z), q)


def feed(detector: EndDetector, samples, dt: float = 1 / 30):
    """Feed (scene, carried, seconds) segments at 30 Hz; the first end, or None."""
    t = detector.watch.t
    for scene, carried, seconds in samples:
        for _ in range(int(round(seconds / dt))):
            t += dt
            end = detector.feed(t, scene, carried)
            if end is not None:
                return end
    return None


def test_a_target_moved_and_left_for_the_rest_time_is_a_sure_end() -> None:
    d = EndDetector("cup", 0.0, START)
    end = feed(d, [(at(0.2, 0.0), None, 2.0)])
    assert end is not None and end.doubt is None and 0.75 <= end.t - end.rest_since <= 0.85


def test_nothing_ends_while_a_hand_holds_the_target_still() -> None:
    d = EndDetector("cup", 0.0, START)
    assert feed(d, [(at(0.2, 0.0, z=0.2), "cup", 5.0)]) is None


def test_moving_only_another_object_is_no_demonstration() -> None:
    d = EndDetector("cup", 0.0, START)
    assert feed(d, [(at(0.3, -0.3, name="plate"), None, 5.0)]) is None


def test_putting_it_down_and_moving_it_again_is_uncertain() -> None:
    d = EndDetector("cup", 0.0, START)
    end = feed(d, [(at(0.2, 0.0), None, 0.5), (at(0.25, 0.05), None, 2.0)])
    assert end is not None and end.doubt == "moved_again"


def test_another_object_moved_too_is_uncertain_and_named() -> None:
    d = EndDetector("cup", 0.0, START)
    moved = at(0.2, 0.0).with_pose("plate", (0.1, 0.1, START.get("plate").position[2]))
    end = feed(d, [(moved, None, 2.0)])
    assert end is not None and end.doubt == "other_moved" and end.others == ("plate",)


def test_a_target_off_the_table_or_fallen_over_or_leaning_is_uncertain() -> None:
    for scene, doubt in ((at(0.9, 0.0, z=-0.5), "off_table"), (at(0.2, 0.0, lean=math.radians(90)), "fallen_over"),
                         (at(0.2, 0.0, lean=math.radians(20)), "tilted")):
        end = feed(EndDetector("cup", 0.0, START), [(scene, None, 2.0)])
        assert end is not None and end.doubt == doubt


def test_a_target_that_keeps_wobbling_is_uncertain_after_the_wobble_time() -> None:
    d = EndDetector("cup", 0.0, START)
    wobble = [(at(0.2 + 0.004 * (k % 2), 0.0), None, 0.1) for k in range(60)]
    end = feed(d, wobble)
    assert end is not None and end.doubt == "wobbling" and end.t >= 3.0
