"""The recording shows the watch for a demonstration's end without a cue (issue 26): its samples and its decision."""

from __future__ import annotations

from pathlib import Path

from app.compose import SessionDriver
from app.script import parse_script, run_script
from app.session import SessionOptions
from tests.dialogue.conftest import SCRIPTS
from tests.dialogue.rrd import columns, scalars, texts

SCRIPT = """@cue optional
> put the cup to the right of the plate
/move cup 0.25 0.0
/wait 2
? reply ~ ^Thanks
"""


def test_the_recording_shows_the_target_moving_then_resting_and_the_decision(tmp_path: Path, understander) -> None:
    rrd = tmp_path / "s.rrd"
    driver = SessionDriver(SessionOptions(scene=str(SCENE), memory=str(tmp_path / "m.sqlite"), record=str(rrd),
                                          image_size=(64, 48), no_cue=True), understander=understander)
    try:
        result = run_script(parse_script(SCRIPT), driver)
    finally:
        driver.close()
    assert result.ok, result.failure
    cols = columns(rrd)
    decisions = texts(cols, "/steps/demo_end")
    assert decisions[0].startswith("watching the cup") and decisions[-1].startswith("demonstration ended: the cup was moved")
    moved, resting, carried = scalars(cols, "/watch/moved_cm"), scalars(cols, "/watch/resting_s"), scalars(cols, "/watch/carried")
    assert max(carried) == 1.0 and carried[-1] == 0.0  # carried by the hand, then let go
    assert moved[0] < 1.0 and moved[-1] > 40.0  # from its start to 55 cm away
    assert resting[-1] >= 0.8 and max(resting[: carried.index(1.0) + 1]) < 0.8


SCENE = SCRIPTS / "scene.json"
