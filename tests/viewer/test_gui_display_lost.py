"""Losing the display: `chat --gui --record` whose X server goes away goes on without the window.

Xlib ends the whole process on a lost display unless its I/O error handler never returns
(sim/client.py); then the lines typed after are answered, a lesson is learned, and the recording
gets its footer. Real all the way: pybullet's window on Xvfb, and Xvfb killed under it.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.viewer.chat import Chat
from tests.viewer.desktop import Desktop, missing

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(bool(missing("Xvfb")), reason="needs the Debian package xvfb (.ci/run installs it)"),
]

RERUN = shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")


def test_a_gui_chat_whose_display_goes_away_goes_on_headless_and_closes_its_recording(tmp_path: Path) -> None:
    memory, rec = tmp_path / "m.sqlite", tmp_path / "session.rrd"
    with Desktop(800, 600) as desktop:
        chat = Chat(["--gui", "--memory", str(memory), "--record", str(rec)], env=desktop.env)
        try:
            assert any("cup" in line for line in chat.say("/scene", first_timeout=900))  # the window is up
            assert desktop.process is not None
            desktop.process.kill()
            desktop.process.wait()
            chat.wait_for_stderr("the window's display went away; going on without the window", timeout=120)
            assert any("show me" in line for line in chat.say("put the cup to the right of the plate", first_timeout=300))
            chat.say("/demo", first_timeout=300)
            assert any(line.startswith("robot: Thanks") for line in chat.say("put it here", first_timeout=300))
        finally:
            code = chat.close()
    assert code == 0, chat.err[-5:]
    assert sum("display went away" in line for line in chat.err) == 1
    verify = subprocess.run([RERUN, "rrd", "verify", str(rec)], capture_output=True, timeout=120)
    assert verify.returncode == 0, verify.stderr
