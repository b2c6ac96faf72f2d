"""rerun's web viewer, served on localhost by `spatial-teach view` and `chat --serve`, seen in a real browser.

Chromium (Debian) on a virtual desktop loads the printed URL; the test waits until the
dialogue can be read on the screen (OCR), and checks the picture is not blank. Loading the
viewer with software WebGL takes one to two minutes on a loaded machine.
"""

from __future__ import annotations

import re
import socket
import subprocess
import sys
import urllib.request
from pathlib import Path
from typing import Iterator

import pytest

from tests.dialogue.test_recording import record_a_turn
from tests.viewer.chat import Chat
from tests.viewer.desktop import Browser, Desktop, missing, wait_for_text

NEEDS = ("Xvfb", "import", "chromium", "tesseract")
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(bool(missing(*NEEDS)),
                       reason=f"needs the Debian packages {', '.join(missing(*NEEDS))} (.ci/run installs them)"),
]
EXE = Path(sys.executable).parent / "spatial-teach"
LOAD_TIMEOUT = 420.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def page_is_served(url: str) -> bool:
    try:
        with urllib.request.urlopen(url.split("?")[0], timeout=10) as r:
            return r.status == 200 and b"rerun" in r.read().lower()
    except OSError:
        return False


@pytest.fixture
def desktop() -> Iterator[Desktop]:
    with Desktop() as d:
        yield d


def test_view_serves_a_recording_that_a_browser_shows_with_its_dialogue(desktop: Desktop, tmp_path: Path) -> None:
    rrd = tmp_path / "session.rrd"
    record_a_turn(rrd)
    server = subprocess.Popen([str(EXE), "view", str(rrd), "--web-port", str(free_port()), "--grpc-port", str(free_port())],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert server.stdout is not None
        line = server.stdout.readline()
        url = re.search(r"http://127\.0\.0\.1:\d+/\S+", line)
        assert url, f"{line!r}; stderr: {server.stderr.read() if server.poll() is not None else ''}"  # type: ignore[union-attr]  # started with stderr=PIPE
        with Browser(desktop, url.group(0), tmp_path / "profile") as browser:
            img, text = wait_for_text(desktop, "person: put the cup right of the plate", tmp_path, LOAD_TIMEOUT, browser=browser)
        assert img.astype(float).std() > 20, f"the screenshot is blank (chromium exits: {browser.exits}, see {browser.log})"
        assert "person: put the cup right of the plate" in " ".join(text.split()), text
        # The browser is gone; the server is not: the same URL can be opened again.
        assert server.poll() is None and page_is_served(url.group(0))
    finally:
        server.terminate()
        server.wait(timeout=30)


def test_chat_serve_streams_the_live_session_to_the_browser(desktop: Desktop, tmp_path: Path) -> None:
    web, grpc = free_port(), free_port()
    chat = Chat(["--serve", "--web-port", str(web), "--grpc-port", str(grpc), "--scene", "simple",
                 "--memory", str(tmp_path / "m.sqlite"), "--record", str(tmp_path / "s.rrd")])
    try:
        line = chat.wait_for_stderr("web viewer", timeout=300)
        url = re.search(r"http://127\.0\.0\.1:\d+/\S+", line)
        assert url, line
        assert chat.say("put the cup to the right of the plate", first_timeout=600)
        with Browser(desktop, url.group(0), tmp_path / "profile") as browser:
            img, text = wait_for_text(desktop, "person: put the cup to the right of the plate", tmp_path, LOAD_TIMEOUT, browser=browser)
        assert img.astype(float).std() > 20, f"the screenshot is blank (chromium exits: {browser.exits}, see {browser.log})"
        assert "person: put the cup to the right of the plate" in " ".join(text.split()), text
        assert page_is_served(url.group(0))  # still serving after the browser closed
    finally:
        assert chat.close() == 0, chat.err
    assert not page_is_served(url.group(0))  # a piped chat stops serving with its input
