"""Teaching by dragging without a cue (issue 26): the person drags the cup, lets go, says nothing; the robot thanks.

Real all the way, as tests/viewer/test_gui_drag.py: `spatial-teach chat --gui --no-cue` under
Xvfb, the mouse driven by xdotool, the cup found on the screen by its colour. While the mouse
holds the cup (even still) the robot waits; once it is let go and left, the robot's tracker sees
it rest and the robot thanks, on its own, within a few seconds.
"""

from __future__ import annotations

import json
import queue
import time
from typing import Iterator

import pytest

from agent.memory.long_term import LongTermMemory
from tests.viewer.chat import Chat
from tests.viewer.desktop import Desktop, missing
from tests.viewer.test_gui_drag import Gui, plate_and_cup, positions

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(bool(missing("Xvfb", "xdotool", "import")),
                       reason=f"needs the Debian packages {', '.join(missing('Xvfb', 'xdotool', 'import'))} (.ci/run installs them)"),
]


@pytest.fixture(scope="module")
def gui(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Gui]:
    tmp = tmp_path_factory.mktemp("gui-no-cue")
    memory = tmp / "memory.sqlite"
    scene = tmp / "scene.json"
    scene.write_text(json.dumps({"table": {"size": [1.0, 0.7]}, "robot": {"base_position": [0.0, -0.45, 0.0]},
                                 "objects": [{"name": "plate", "position": [0.0, 0.0, 0.01]},
                                             {"name": "cup", "position": [-0.25, -0.1, 0.05]}]}))
    with Desktop(1280, 900) as desktop:
        chat = Chat(["--gui", "--no-cue", "--scene", str(scene), "--memory", str(memory), "--no-record"], env=desktop.env)
        try:
            assert chat.say("/scene", first_timeout=900), chat.err
            desktop.wait_for_window("Bullet", timeout=120)
            yield Gui(desktop, chat, memory, tmp)
        finally:
            chat.close()


def drain(chat: Chat) -> list[str]:
    lines = []
    while True:
        try:
            lines.append(chat.out.get_nowait())
        except queue.Empty:
            return lines


def test_dragging_the_cup_and_letting_go_without_a_cue_is_learned(gui: Gui) -> None:
    reply = gui.chat.say("put the cup to the right of the plate")
    assert any("show me" in line for line in reply), reply
    plate, cup = plate_and_cup(gui.look())
    goal = plate + 0.9 * (plate - cup)
    over = (plate + [0.0, -120.0]).astype(int)
    # Held still for 6 s at the goal before letting go: a carried cup is no end, however still.
    gui.desktop.drag(tuple(int(v) for v in cup), tuple(int(v) for v in goal), steps=25, pause=0.25, hold=6.0,
                     via=(int(over[0]), int(over[1])))
    let_go = time.monotonic()
    early = drain(gui.chat)
    assert not any("Thanks" in line for line in early), early
    line = gui.chat.out.get(timeout=30)  # the robot speaks on its own
    waited = time.monotonic() - let_go
    assert "Thanks, I think I now know the meaning of 'to the right of'" in line, line
    print(f"let go -> thanks: {waited:.2f} s wall")
    assert waited < 10
    with LongTermMemory(gui.memory) as memory:
        (demo,) = memory.demonstrations("right_of")
    where = positions(gui)
    assert where["cup"][0] - where["plate"][0] > 0.05
    assert demo.target_final_position[:2] == pytest.approx(where["cup"][:2], abs=0.01)
