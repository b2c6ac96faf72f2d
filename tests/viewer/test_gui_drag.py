"""Teaching by dragging in pybullet's window: a person drags the cup with the mouse and says "put it here".

Real all the way: `spatial-teach chat --gui` under Xvfb, the mouse driven by xdotool, the cup
found on the screen by its colour (as a person finds it by eye). The window's start and each
drag are slow with software OpenGL (library-notes: ~25 s to start on a loaded machine), so the
steps share one chat session and run in order.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Iterator

import numpy as np
import pytest
from scipy import ndimage

from agent.memory.long_term import LongTermMemory
from tests.viewer.chat import Chat
from tests.viewer.desktop import Desktop, iter_until, missing

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(bool(missing("Xvfb", "xdotool", "import")),
                       reason=f"needs the Debian packages {', '.join(missing('Xvfb', 'xdotool', 'import'))} (.ci/run installs them)"),
]


class Gui:
    """The chat with its pybullet window on a virtual desktop, and what the test saw."""

    def __init__(self, desktop: Desktop, chat: Chat, memory: Path, shots: Path) -> None:
        self.desktop, self.chat, self.memory, self.shots = desktop, chat, memory, shots
        self.n = 0

    def look(self) -> np.ndarray:
        self.n += 1
        return self.desktop.screenshot(self.shots / f"screen-{self.n}.png")

    def demonstrations(self) -> int:
        lines = self.chat.say("/models")
        found = [int(m.group(1)) for line in lines if (m := re.search(r"(\d+) demonstration", line))]
        return sum(found)


def blob(mask: np.ndarray) -> tuple[int, int] | None:
    """(x, y) pixel centre of the largest connected region of `mask`."""
    labels, n = ndimage.label(mask)
    if n == 0:
        return None
    sizes = ndimage.sum(mask, labels, range(1, n + 1))
    y, x = ndimage.center_of_mass(mask, labels, int(np.argmax(sizes)) + 1)
    return int(round(x)), int(round(y))


def red(img: np.ndarray) -> np.ndarray:
    """The cup (catalogue colour 0.8, 0.2, 0.2), lit or in shade."""
    r, g, b = (img[:, :, k].astype(int) for k in range(3))
    return (r > 90) & (r - g > 60) & (r - b > 60)


def table(img: np.ndarray) -> np.ndarray:
    """The wooden table top (brown)."""
    r, g, b = (img[:, :, k].astype(int) for k in range(3))
    return (r > 100) & (r - b > 45) & (g - b > 15) & (r - g > 20) & (r - g < 90)


def on_the_table(img: np.ndarray) -> np.ndarray:
    """What stands on the table top: the holes in its brown region."""
    top = table(img)
    return ndimage.binary_fill_holes(ndimage.binary_closing(top, iterations=2)) & ~top


def light(img: np.ndarray) -> np.ndarray:
    return img.astype(int).min(axis=2) > 185


@pytest.fixture(scope="module")
def gui(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Gui]:
    tmp = tmp_path_factory.mktemp("gui")
    memory = tmp / "memory.sqlite"
    scene = tmp / "scene.json"  # the plate and the cup alone, so a drag across the table hits nothing
    scene.write_text(json.dumps({"table": {"size": [1.0, 0.7]}, "robot": {"base_position": [0.0, -0.45, 0.0]},
                                 "objects": [{"name": "plate", "position": [0.0, 0.0, 0.01]},
                                             {"name": "cup", "position": [-0.25, -0.1, 0.05]}]}))
    with Desktop(1280, 900) as desktop:
        chat = Chat(["--gui", "--scene", str(scene), "--memory", str(memory), "--no-record"], env=desktop.env)
        try:
            assert chat.say("/scene", first_timeout=900), chat.err  # the window and the NLU are up
            desktop.wait_for_window("Bullet", timeout=120)
            yield Gui(desktop, chat, memory, tmp)
        finally:
            chat.close()


def test_the_window_opens_quietly_with_one_line_of_chat_per_reply(gui: Gui) -> None:
    reply = gui.chat.say("hello")
    assert reply and all(line.startswith("robot: ") for line in reply), reply
    assert not any("Mesa" in line or "numActiveThreads" in line for line in gui.chat.err)


def test_the_robots_right_is_the_screens_right(gui: Gui) -> None:
    img = gui.look()
    top = np.argwhere(table(img))
    cup = blob(red(img))
    assert cup is not None and len(top) > 1000
    # The cup starts at x = -0.25 m, on the robot's left: left of the table's middle on the screen.
    assert cup[0] < top[:, 1].mean()


def positions(gui: Gui) -> dict[str, np.ndarray]:
    """Where the chat says the objects are (/scene), x and y in metres."""
    found = {}
    for line in gui.chat.say("/scene"):
        m = re.match(r"(\w[\w ]*) \(\w+\) at x=(-?[\d.]+) y=(-?[\d.]+) z=(-?[\d.]+)", line)
        if m:
            found[m.group(1)] = np.array([float(m.group(2)), float(m.group(3)), float(m.group(4))])
    return found


def plate_and_cup(img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixel centres of the plate (the light thing on the table) and the cup (red), found by eye."""
    plate, cup = blob(on_the_table(img) & light(img)), blob(red(img))
    assert plate is not None and cup is not None
    return np.array(plate, float), np.array(cup, float)


def test_dragging_the_cup_and_saying_put_it_here_stores_the_sample(gui: Gui) -> None:
    reply = gui.chat.say("put the cup to the right of the plate")
    assert any("show me" in line for line in reply), reply
    plate, cup = plate_and_cup(gui.look())
    # Mirror the cup about the plate: it started left of it (x = -0.25, y = -0.1), so it lands right.
    goal = plate + 0.9 * (plate - cup)
    over = (plate + [0.0, -120.0]).astype(int)  # lift it over the plate rather than push the plate along
    gui.desktop.drag(tuple(int(v) for v in cup), tuple(int(v) for v in goal), steps=25, pause=0.25, hold=6.0,
                     via=(int(over[0]), int(over[1])))
    gui.look()
    reply = gui.chat.say("put it here")
    assert any("Thanks" in line for line in reply), reply
    assert gui.demonstrations() == 1


def test_the_stored_sample_has_the_cup_right_of_the_plate(gui: Gui) -> None:
    where = positions(gui)
    # Right of the plate (the cup lags the mouse on a loaded machine, and may nudge the plate as it lands).
    assert where["cup"][0] - where["plate"][0] > 0.05 and where["cup"][2] > 0, where
    with LongTermMemory(gui.memory) as memory:
        (demo,) = memory.demonstrations("right_of")
    assert demo.target_final_position[:2] == pytest.approx(where["cup"][:2], abs=0.01)


def past_the_edge(img: np.ndarray, start: np.ndarray, direction: np.ndarray, margin: float = 80.0) -> np.ndarray:
    """The pixel `margin` beyond where the table top ends, going from `start` along `direction`."""
    top = ndimage.binary_fill_holes(ndimage.binary_closing(table(img), iterations=2))
    step = direction / np.linalg.norm(direction)
    p = np.array(start, float)
    h, w = top.shape
    while 0 <= p[0] < w and 0 <= p[1] < h and top[int(p[1]), int(p[0])]:
        p += 2.0 * step
    return p + margin * step


def cup_height(gui: Gui, timeout: float = 15.0) -> float:
    """The cup's z once it has stopped falling (or after `timeout`), from /scene."""
    z = positions(gui)["cup"][2]
    for _ in iter_until(timeout, 1.0):
        if z < 0.0:
            break
        z = positions(gui)["cup"][2]
    return float(z)


def test_a_drag_that_drops_the_cup_off_the_table_is_refused(gui: Gui) -> None:
    reply = gui.chat.say("put the cup to the left of the plate")
    assert reply, gui.chat.err
    for _ in range(2):  # on a loaded machine the cup may lag the mouse and land short of the edge: drag again
        img = gui.look()
        plate, cup = plate_and_cup(img)
        # Straight on from the plate through the cup (it stands right of the plate since the first
        # demonstration), past the table's edge: away from the robot, which stands at the other end
        # and could catch a cup carried towards it.
        goal = past_the_edge(img, cup, cup - plate)
        gui.desktop.drag(tuple(int(v) for v in cup), tuple(int(v) for v in goal), steps=40, pause=0.25, hold=6.0)
        gui.look()
        if cup_height(gui) < 0.0:
            break
    assert cup_height(gui) < 0.0  # it fell to the floor
    reply = gui.chat.say("put it here")
    assert not any("Thanks" in line for line in reply), reply
    assert gui.demonstrations() == 1  # still only the right-of sample
