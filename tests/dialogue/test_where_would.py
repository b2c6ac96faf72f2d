""""Where would you put ...?": the robot says where its plan would put the object, and nothing moves.

The place said is the place it would really use: a command said next, the scene unchanged, puts the
object there (the answer plans with a copy of the session's generator, docs/dialogue.md).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from agent.core.world import Scene, SceneObject
from agent.dialogue.checking import would_stand
from agent.model.learning import default_candidates, learner_config
from app.commands.run import resolve_scene
from app.compose import SessionDriver
from app.session import SessionOptions, world_action
from tests.dialogue.conftest import SCRIPTS

SAID = re.compile(r"^I would put the cup (\d+) cm to the right of the plate\.$")


def _scene() -> Scene:
    return Scene(objects=(SceneObject("plate", "cylinder", (0.2, 0.2, 0.02), (0.0, 0.0, 0.01)),
                          SceneObject("bowl", "cylinder", (0.14, 0.14, 0.06), (0.3, 0.0, 0.03)),
                          SceneObject("cup", "cylinder", (0.08, 0.08, 0.1), (-0.3, 0.0, 0.05))))


def test_the_place_is_said_from_the_nearest_reference_in_centimetres_and_a_direction() -> None:
    key, fields = would_stand(_scene(), "cup", (0.0, 0.22, 0.05), ("plate",))
    assert (key, fields) == ("would_near", {"target": "cup", "other": "plate", "distance": 22, "direction": "behind"})


def test_a_place_between_references_is_said_from_their_middle() -> None:
    assert would_stand(_scene(), "cup", (0.15, 0.005, 0.05), ("plate", "bowl")) == (
        "would_middle", {"target": "cup", "references": "the plate and the bowl"})
    assert would_stand(_scene(), "cup", (0.15, -0.06, 0.05), ("plate", "bowl")) == (
        "would_off_middle", {"target": "cup", "references": "the plate and the bowl", "distance": 6, "direction": "in front of"})


def test_a_place_on_another_object_is_said_as_on_top_of_it() -> None:
    key, fields = would_stand(_scene(), "cup", (0.3, 0.0, 0.11), ("plate",))
    assert (key, fields) == ("would_on_top", {"target": "cup", "other": "bowl"})


def _taught(memory: Path, understander) -> SessionDriver:
    """A session that has been shown 'right of' once, the cup back where it started."""
    options = SessionOptions(scene=str(resolve_scene("scene.json", SCRIPTS)), memory=str(memory),
                             seed=3, no_record=True, learner="default",
                             candidates=default_candidates(learner_config("default")))
    driver = SessionDriver(options, understander=understander)
    driver.say("put the cup to the right of the plate")
    world_action(driver.session, "/move cup 0.25 0.0")
    driver.say("put it here")
    world_action(driver.session, "/move cup -0.30 -0.12")
    return driver


def test_the_robot_then_puts_the_object_where_it_said_it_would(tmp_path: Path, understander) -> None:
    driver = _taught(tmp_path / "m.sqlite", understander)
    try:
        start = driver.position("cup")
        replies = driver.say("where would you put the cup to the right of the plate?")
        said = [m for m in map(SAID.match, replies) if m]
        assert said, replies
        assert np.allclose(driver.position("cup"), start)  # nothing moved
        assert driver.demonstrations("right_of") == 1
        assert driver.say("put the cup to the right of the plate")[-1] == "Done."
        cup, plate = driver.position("cup"), driver.position("plate")
        assert abs(100 * math.hypot(*(cup - plate)[:2]) - int(said[0].group(1))) <= 1.0
    finally:
        driver.close()


def test_asking_changes_nothing_the_robot_does_after(tmp_path: Path, understander) -> None:
    """The same session with and without the question places the cup at the very same spot."""
    placed = []
    for ask, name in ((False, "a.sqlite"), (True, "b.sqlite")):
        driver = _taught(tmp_path / name, understander)
        try:
            if ask:
                driver.say("where would you put the cup to the right of the plate?")
            driver.say("put the cup to the right of the plate")
            placed.append(driver.position("cup"))
        finally:
            driver.close()
    assert np.array_equal(placed[0], placed[1])


def test_a_little_closer_is_answered_where_a_little_closer_would_put_it(tmp_path: Path, understander) -> None:
    """A small-degree word changes the place (the accepted one that moves the target least): the
    answer plans with it, as the command does."""
    options = SessionOptions(scene=str(resolve_scene("scene.json", SCRIPTS)), memory=str(tmp_path / "m.sqlite"),
                             seed=3, no_record=True, learner="default",
                             candidates=default_candidates(learner_config("default")))
    driver = SessionDriver(options, understander=understander)
    try:
        driver.say("put the cup closer to the plate")
        world_action(driver.session, "/move cup -0.12 -0.05")
        driver.say("put it here")
        world_action(driver.session, "/move cup -0.30 -0.12")
        replies = driver.say("where would you put the cup a little closer to the plate?")
        said = [m for m in map(re.compile(r"^I would put the cup (\d+) cm .* the plate\.$").match, replies) if m]
        assert said, replies
        assert driver.say("put the cup a little closer to the plate")[-1] == "Done."
        cup, plate = driver.position("cup"), driver.position("plate")
        assert abs(100 * math.hypot(*(cup - plate)[:2]) - int(said[0].group(1))) <= 1.0
    finally:
        driver.close()
