"""Issue 30: "bye" ends a chat as /quit does, piped and at a (pseudo-)terminal."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.dialogue.conftest import SCRIPTS
from tests.dialogue.test_no_cue_terminal import Terminal

GOODBYE = "robot: Goodbye! Thanks for teaching me."


def test_a_piped_chat_ends_at_bye_and_hears_nothing_after_it(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "app", "chat", "--scene", str(SCRIPTS / "scene.json"), "--memory", str(tmp_path / "m.sqlite"),
         "--no-record"], input="hello\nbye\nput the cup to the right of the plate\n", capture_output=True, text=True,
        timeout=120)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[-1] == GOODBYE and not any("show me" in line for line in lines)


@pytest.mark.slow
def test_at_a_terminal_goodbye_ends_the_chat_without_quit(tmp_path: Path) -> None:
    term = Terminal(["--no-record", "--memory", str(tmp_path / "m.sqlite"), "--scene", str(SCRIPTS / "scene.json")])
    try:
        term.wait_for("talk to the robot", timeout=300)
        term.type("goodbye")
        term.wait_for(GOODBYE, timeout=120)
        assert term.process.wait(timeout=60) == 0
        assert term.seen.count("Goodbye!") == 1  # the chat's own farewell is not said twice
    finally:
        term.close()
