"""Objects the robot did not touch stay where they are while it works (real pybullet, real NLU)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.compose import open_session
from app.session import SessionOptions, world_action
from tests.dialogue.conftest import SCRIPTS

DRIFT = 0.002
"""Metres an untouched object may move during the robot's pick-and-place (physics noise)."""


def test_untouched_objects_do_not_drift_while_the_robot_works(tmp_path: Path, understander) -> None:
    options = SessionOptions(scene=str(SCRIPTS / "scene.json"), memory=str(tmp_path / "m.sqlite"), no_record=True)
    with open_session(options, understander=understander) as session:
        session.say("put the cup to the right of the plate")
        world_action(session, "/move cup 0.25 0.0")
        session.say("put it here")
        drifts = []
        for x, y in [(-0.30, -0.12), (-0.25, 0.10), (0.30, -0.20)]:
            world_action(session, f"/move cup {x} {y}")
            before = session.world.observe()
            replies = session.say("put the cup to the right of the plate")
            assert replies[-1] == "Done.", replies
            after = session.world.observe()
            drifts += [float(np.linalg.norm(after.position(o.name) - before.position(o.name)))
                       for o in before if o.name != "cup"]
    print(f"largest drift of an untouched object: {1000 * max(drifts):.2f} mm")
    assert max(drifts) <= DRIFT
